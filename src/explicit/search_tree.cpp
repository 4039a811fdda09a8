// Construction of the binary search tree (Tondel, Johansen and Bemporad 2003) with law leaves, see
// search_tree.hpp and build_search_tree.
//
// A node is a cell C (the half-spaces on its path) and the parts R n C of the regions R that meet C
// with an interior. Every part carries points inside it (witnesses): at the root the Chebyshev
// centre and the LP maximisers along +-each axis, further down the parent's witnesses that lie on
// the child's side plus the maximisers of the LPs that proved a part straddles. The side of a part
// with respect to a hyperplane h is
//   * known exactly when R has a row on h, or R's bounding box lies on one side of h;
//   * "both" for sure when two witnesses lie strictly on opposite sides;
//   * otherwise estimated from the witnesses while scoring, and settled by one or two LPs over R n C
//     for the shortlisted hyperplanes (an LP that finds the part crossing h adds a witness).
// The children receive exactly the parts that meet them with an interior (up to the tolerance).
//
// A leaf with one law needs, for a complete partition, only the rows of the feasible set's boundary
// that cross its cell: if theta is in the cell and satisfies them, theta is in the feasible set (a
// segment from a feasible point of the cell to an infeasible one would leave the feasible set
// through a boundary facet inside the cell, whose row theta violates), hence in a region of that law.
// A boundary row is a region row whose neighbour is unknown and beyond whose facet (just past an
// interior point of it) no region lies; a leaf keeps the rows whose facet its parts reach, less those
// that its cell and its other rows imply (also with the leaf tolerance on them, see prune_checks).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <tuple>

#include <fmt/format.h>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::explicit_ {
namespace {

enum Side : int { side_true = 1, side_false = 2, side_both = 3 };

struct Plane {
  Vector a;  // unit norm, first non-zero entry positive
  double b = 0;
};

struct RegionData {
  std::vector<int> plane;         // per row: plane id
  std::vector<signed char> sign;  // per row: +1 the row is a'x <= b, -1 it is a'x >= b
  std::vector<char> boundary;     // per row: on the boundary of the union of the regions
  std::vector<char> law_change;   // per row: 0 same law across, 1 a change next to a saturated region,
                                  // 2 a change between unsaturated laws (or an unknown neighbour)
  int law = 0;
  int limit = -1;              // the output limit its law equals (a saturated region), or -1
  Vector lo, hi;               // bounding box
  std::vector<double> points;  // witnesses inside the region (p each)
};

// A region's part in a node's cell.
struct Part {
  int region = 0;
  bool hard = false;           // a saturated part that the node's law does not reproduce
  std::vector<double> points;  // witnesses inside R n C (p each, within the tolerance)
  Matrix A;                    // R's rows and the cell's rows (built on first use)
  Vector b;
};

struct Classified {
  int side = 0;
  std::vector<double> extra_true, extra_false;  // new witnesses (p each) found by LP
};

// Boundary checks shared by every law leaf of a subtree, tested once above it. The checks of a
// complete partition's law leaves are facets of the convex feasible set, so failing one anywhere
// means "outside": the test may sit anywhere on the path. A hoisted check at a node costs the paths
// below it one test and saves each of their leaves the same check, so the worst case stays, and the
// stored checks shrink. The node's hyperplane carries the leaf tolerance in its offset (a'theta <=
// b + tol, or -a'theta <= -b + tol), so it answers exactly as the leaf check did, in floating point
// too. Nodes are renumbered in preorder (children after parents).
void hoist_checks(SearchTree& t, double tol, long& hoisted, long& removed) {
  const auto nodes = static_cast<std::size_t>(t.n_nodes());
  if (nodes == 0) return;
  // common[i]: sorted checks made by every law leaf below node i; `any` when no leaf below
  // constrains the choice (only outside leaves: they answer "outside" whatever is tested first).
  std::vector<std::vector<int>> common(nodes);
  std::vector<char> any(nodes, 0);
  std::vector<int> law_leaves(nodes, 0);  // law leaves below each node
  std::vector<int> a, b;
  auto child_set = [&](int c, std::vector<int>& out, bool& free) {
    free = false;
    out.clear();
    if (c >= 0) {
      free = any[static_cast<std::size_t>(c)] != 0;
      out = common[static_cast<std::size_t>(c)];
      return;
    }
    const auto lu = static_cast<std::size_t>(-(c + 1));
    if (t.is_law_leaf(static_cast<Index>(lu))) {
      out = t.leaf_checks[lu];
      std::sort(out.begin(), out.end());
      out.erase(std::unique(out.begin(), out.end()), out.end());
    } else {
      free = t.leaf_regions[lu].empty();  // an outside leaf; a region leaf checks its regions
    }
  };
  for (std::size_t i = nodes; i-- > 0;) {
    for (int c : {t.node_true[i], t.node_false[i]})
      law_leaves[i] += c >= 0 ? law_leaves[static_cast<std::size_t>(c)] : t.is_law_leaf(-(c + 1)) ? 1 : 0;
    bool fa = false, fb = false;
    child_set(t.node_true[i], a, fa);
    child_set(t.node_false[i], b, fb);
    if (fa && fb) {
      any[i] = 1;
    } else if (fa) {
      common[i] = b;
    } else if (fb) {
      common[i] = a;
    } else {
      std::set_intersection(a.begin(), a.end(), b.begin(), b.end(), std::back_inserter(common[i]));
    }
  }
  SearchTree out;
  out.p = t.p;
  out.leaf_regions = t.leaf_regions;
  out.leaf_law = t.leaf_law;
  out.leaf_checks = t.leaf_checks;
  out.leaf_lattice = t.leaf_lattice;
  out.leaf_lattice_terms = t.leaf_lattice_terms;
  out.single_leaf = t.single_leaf;
  std::vector<std::pair<Vector, double>> extra;  // hyperplanes of the hoisted checks
  std::vector<int> plane_of_code(2 * static_cast<std::size_t>(t.hyperplanes.rows()), -1);
  const auto h0 = static_cast<int>(t.hyperplanes.rows());
  auto plane_for = [&](int code) {
    int& id = plane_of_code[static_cast<std::size_t>(code)];
    if (id < 0) {
      const Index h = code >> 1;
      const double off = t.offsets(h);
      if (code & 1) {
        extra.emplace_back(-t.hyperplanes.row(h).transpose(), -(off - tol));
      } else {
        extra.emplace_back(t.hyperplanes.row(h).transpose(), off + tol);
      }
      id = h0 + static_cast<int>(extra.size()) - 1;
    }
    return id;
  };
  auto add_node = [&](int plane) {
    out.node_hyperplane.push_back(plane);
    out.node_true.push_back(0);
    out.node_false.push_back(0);
    return static_cast<int>(out.node_hyperplane.size()) - 1;
  };
  int outside = 0;  // one outside leaf serves every hoisted test
  auto outside_leaf = [&] {
    if (outside == 0) {
      out.leaf_regions.emplace_back();
      out.leaf_law.push_back(-1);
      out.leaf_checks.emplace_back();
      if (!out.leaf_lattice.empty()) {
        out.leaf_lattice.emplace_back();
        out.leaf_lattice_terms.emplace_back();
      }
      outside = -static_cast<int>(out.leaf_regions.size());
    }
    return outside;
  };
  // Emits the subtree of old child c with the checks in `done` (sorted) already tested above.
  std::function<int(int, const std::vector<int>&)> emit = [&](int c, const std::vector<int>& done) -> int {
    if (c < 0) {
      const auto lu = static_cast<std::size_t>(-(c + 1));
      if (t.is_law_leaf(static_cast<Index>(lu)) && !done.empty()) {
        auto& checks = out.leaf_checks[lu];
        const std::size_t before = checks.size();
        checks.erase(std::remove_if(checks.begin(), checks.end(),
                                    [&](int code) { return std::binary_search(done.begin(), done.end(), code); }),
                     checks.end());
        removed += static_cast<long>(before - checks.size());
      }
      return c;
    }
    const auto cu = static_cast<std::size_t>(c);
    std::vector<int> add;
    // A test above fewer law leaves than this stores more than the checks it replaces.
    constexpr int kMinLeaves = 3;
    if (!any[cu] && law_leaves[cu] >= kMinLeaves)
      std::set_difference(common[cu].begin(), common[cu].end(), done.begin(), done.end(), std::back_inserter(add));
    int first = -1, prev = -1;
    for (int code : add) {
      const int n = add_node(plane_for(code));
      out.node_false[static_cast<std::size_t>(n)] = outside_leaf();
      if (prev >= 0) out.node_true[static_cast<std::size_t>(prev)] = n;
      if (first < 0) first = n;
      prev = n;
      ++hoisted;
    }
    const int m = add_node(t.node_hyperplane[cu]);
    if (prev >= 0) out.node_true[static_cast<std::size_t>(prev)] = m;
    std::vector<int> below;
    std::set_union(done.begin(), done.end(), add.begin(), add.end(), std::back_inserter(below));
    const int tc = emit(t.node_true[cu], below);
    out.node_true[static_cast<std::size_t>(m)] = tc;
    const int fc = emit(t.node_false[cu], below);
    out.node_false[static_cast<std::size_t>(m)] = fc;
    return first >= 0 ? first : m;
  };
  emit(0, {});
  out.hyperplanes.resize(h0 + static_cast<Index>(extra.size()), t.p);
  out.offsets.resize(h0 + static_cast<Index>(extra.size()));
  out.hyperplanes.topRows(h0) = t.hyperplanes;
  out.offsets.head(h0) = t.offsets;
  for (std::size_t k = 0; k < extra.size(); ++k) {
    out.hyperplanes.row(h0 + static_cast<Index>(k)) = extra[k].first.transpose();
    out.offsets(h0 + static_cast<Index>(k)) = extra[k].second;
  }
  t = std::move(out);
}

class Builder {
  static constexpr int kMaxStalls = 8;

public:
  Builder(const ExplicitController& law, const TreeSettings& s) : law_(law), s_(s), p_(law.n_parameter()) {
    boundary_mode_ = s.leaf_check == LeafCheck::boundary || (s.leaf_check == LeafCheck::automatic && law.complete());
  }

  SearchTree run(TreeReport* report) {
    const auto t0 = std::chrono::steady_clock::now();
    start_ = t0;
    prepare();
    tree_.p = p_;
    used_.assign(planes_.size(), -1);
    on_path_.assign(planes_.size(), 0);
    law_stamp_true_.assign(static_cast<std::size_t>(n_laws_), 0);
    law_stamp_false_.assign(static_cast<std::size_t>(n_laws_), 0);
    weight_.assign(planes_.size(), 0);
    std::vector<Part> parts;
    for (int r = 0; r < law_.n_regions(); ++r) {
      const auto& rd = regions_[static_cast<std::size_t>(r)];
      if (rd.points.empty()) continue;  // no interior (cannot hold a parameter robustly)
      parts.push_back({r, false, rd.points, Matrix(), Vector()});
    }
    const int root = build(parts, 0);
    if (root < 0) tree_.single_leaf = -(root + 1);
    Matrix H(static_cast<Index>(used_order_.size()), p_);
    Vector b(static_cast<Index>(used_order_.size()));
    for (std::size_t i = 0; i < used_order_.size(); ++i) {
      const auto& pl = planes_[static_cast<std::size_t>(used_order_[i])];
      H.row(static_cast<Index>(i)) = pl.a.transpose();
      b(static_cast<Index>(i)) = pl.b;
    }
    tree_.hyperplanes = std::move(H);
    tree_.offsets = std::move(b);
    make_lattice_leaves();
    long hoisted = 0, removed = 0;
    if (s_.hoist_checks && !tree_.leaf_checks.empty()) hoist_checks(tree_, law_.tolerance(), hoisted, removed);
    if (report) {
      report->hoisted_tests = hoisted;
      report->checks_removed = removed;
      report->checks_pruned = pruned_;
      report->check_splits = check_splits_;
      report->lattice_leaves = lattice_leaves_;
      report->lattice_nodes_removed = lattice_removed_;
      report->nodes = static_cast<long>(tree_.n_nodes());
      report->leaves = static_cast<long>(tree_.n_leaves());
      // Counted on the finished tree: the lattice leaves replace law leaves, hoisting adds one
      // outside leaf.
      report->law_leaves = report->region_leaves = report->outside_leaves = 0;
      for (Index l = 0; l < tree_.n_leaves(); ++l) {
        const auto lu = static_cast<std::size_t>(l);
        if (tree_.is_law_leaf(l)) {
          if (lu >= tree_.leaf_lattice.size() || tree_.leaf_lattice[lu].empty()) ++report->law_leaves;
        } else if (tree_.leaf_regions[lu].empty()) {
          ++report->outside_leaves;
        } else {
          ++report->region_leaves;
        }
      }
      report->laws = n_laws_;
      report->saturated_regions = saturated_;
      report->planes = n_planes_;
      report->law_change_planes = n_change_planes_;
      report->lps = lps_;
      // Tests on the longest path, hoisted ones included: the deepest node (every path ends in a leaf).
      const std::vector<int> depth = tree_.node_depths();
      report->depth = depth.empty() ? 0 : *std::max_element(depth.begin(), depth.end());
      report->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    }
    return std::move(tree_);
  }

private:
  // ---- Preparation: planes, laws, boxes, witnesses, boundary rows.
  void prepare() {
    const Index R = law_.n_regions();
    const auto& E = law_.E_table();
    const auto& e = law_.e_table();
    const auto& start = law_.start_table();
    const auto pu = static_cast<std::size_t>(p_);
    std::map<std::vector<long long>, int> plane_index;
    std::map<std::vector<long long>, std::vector<int>> law_index;  // rounded law -> law ids
    std::vector<int> law_rep;                                      // law id -> first region
    regions_.resize(static_cast<std::size_t>(R));
    for (Index r = 0; r < R; ++r) {
      auto& rd = regions_[static_cast<std::size_t>(r)];
      const Index rows = law_.region_rows(static_cast<int>(r));
      const auto s0 = static_cast<std::size_t>(start[static_cast<std::size_t>(r)]);
      for (Index i = 0; i < rows; ++i) {
        const std::size_t gi = s0 + static_cast<std::size_t>(i);
        Vector a = Eigen::Map<const Vector>(E.data() + gi * pu, p_);
        double bb = e[gi];
        const double nrm = a.norm();
        int id = -1;
        signed char sg = 1;
        if (nrm > 0) {
          a /= nrm;
          bb /= nrm;
          Index first = 0;
          while (first < p_ && std::abs(a(first)) < 1e-12) ++first;
          if (first < p_ && a(first) < 0) {
            a = -a;
            bb = -bb;
            sg = -1;
          }
          std::vector<long long> key(pu + 1);
          for (Index j = 0; j < p_; ++j) key[static_cast<std::size_t>(j)] = std::llround(a(j) * 1e9);
          key[pu] = std::llround(bb * 1e9);
          auto [it, inserted] = plane_index.emplace(std::move(key), static_cast<int>(planes_.size()));
          if (inserted) planes_.push_back({a, bb});
          id = it->second;
        }
        rd.plane.push_back(id);
        rd.sign.push_back(sg);
      }
      // Law id: regions with the same stored law (ExplicitController::same_law) share one.
      std::vector<long long> key;
      const auto w = static_cast<std::size_t>(law_.n_output() * (p_ + 1));
      const double* L = law_.law_table().data() + static_cast<std::size_t>(r) * w;
      for (std::size_t k = 0; k < w; ++k) key.push_back(std::llround(L[k] * 1e6));
      auto& ids = law_index[key];
      rd.law = -1;
      for (int id : ids)
        if (law_.same_law(law_rep[static_cast<std::size_t>(id)], static_cast<int>(r))) rd.law = id;
      if (rd.law < 0) {
        rd.law = static_cast<int>(law_rep.size());
        law_rep.push_back(static_cast<int>(r));
        ids.push_back(rd.law);
      }
      // Box and witnesses: the Chebyshev centre and the maximisers along +-each axis.
      const PwaRegion reg = law_.region(static_cast<int>(r));
      rd.lo = Vector::Constant(p_, -INFINITY);
      rd.hi = Vector::Constant(p_, INFINITY);
      const qp::ChebyshevBall ball = qp::chebyshev_ball(reg.E, reg.e);
      if (ball.status != qp::LpStatus::optimal || !(ball.radius > s_.tolerance)) continue;
      rd.points.insert(rd.points.end(), ball.center.data(), ball.center.data() + p_);
      for (Index j = 0; j < p_; ++j) {
        for (int sgn : {-1, 1}) {
          Vector c = Vector::Zero(p_);
          c(j) = -sgn;
          const qp::LpResult lp = qp::solve_lp(c, reg.E, reg.e, ball.center);
          ++lps_;
          if (lp.status != qp::LpStatus::optimal) continue;
          (sgn > 0 ? rd.hi : rd.lo)(j) = lp.x(j);
          rd.points.insert(rd.points.end(), lp.x.data(), lp.x.data() + p_);
        }
      }
    }
    n_laws_ = static_cast<long>(law_rep.size());
    find_saturated();
    n_planes_ = static_cast<long>(planes_.size());
    find_boundary_rows();
    std::set<int> change_planes;
    for (Index r = 0; r < R; ++r) {
      auto& rd = regions_[static_cast<std::size_t>(r)];
      rd.law_change.assign(rd.plane.size(), 0);
      for (std::size_t i = 0; i < rd.plane.size(); ++i) {
        if (rd.plane[i] < 0 || rd.boundary[i]) continue;
        if (on_mirror(planes_[static_cast<std::size_t>(rd.plane[i])].a,
                      planes_[static_cast<std::size_t>(rd.plane[i])].b))
          continue;  // no parameter lies beyond it
        const int n = law_.neighbour(static_cast<int>(r), static_cast<Index>(i));
        if (n >= 0 && regions_[static_cast<std::size_t>(n)].law == rd.law) continue;
        const bool saturated = rd.limit >= 0 || (n >= 0 && regions_[static_cast<std::size_t>(n)].limit >= 0);
        rd.law_change[i] = saturated ? 1 : 2;
        change_planes.insert(rd.plane[i]);
      }
    }
    n_change_planes_ = static_cast<long>(change_planes.size());
  }

  // Saturated regions: with one output, constant bounds or affine limits on it and law leaves, a
  // region whose law is one of the limits needs no leaf of its own: any law L that lies beyond the
  // limit on the region's part in a leaf's cell (L >= an upper limit, L <= a lower one) gives the same
  // clamped output there. Such parts are "soft" until a node finds its law does not reproduce them.
  void find_saturated() {
    if (!boundary_mode_ || law_.n_output() != 1) return;
    if (law_.clamps_output()) {
      limits_.push_back({Vector::Zero(p_), law_.output_max()(0), true});
      limits_.push_back({Vector::Zero(p_), law_.output_min()(0), false});
    }
    for (const OutputLimit& lim : law_.output_limits()) limits_.push_back({lim.a, lim.b, lim.upper});
    const auto w = static_cast<std::size_t>(p_ + 1);
    for (int r = 0; r < law_.n_regions(); ++r) {
      const double* L = law_.law_table().data() + static_cast<std::size_t>(r) * w;
      for (std::size_t k = 0; k < limits_.size(); ++k) {
        const Limit& lim = limits_[k];
        if (!std::isfinite(lim.b)) continue;
        bool equal = std::abs(L[p_] - lim.b) <= 1e-9 * (1.0 + std::abs(lim.b));
        for (Index j = 0; j < p_ && equal; ++j) equal = std::abs(L[j] - lim.a(j)) <= 1e-9 * (1.0 + std::abs(lim.a(j)));
        if (equal) {
          regions_[static_cast<std::size_t>(r)].limit = static_cast<int>(k);
          ++saturated_;
          break;
        }
      }
    }
  }

  // Whether a'theta <= b (either orientation) is the boundary of a point-symmetric controller's half,
  // which a mirrored parameter always satisfies.
  bool on_mirror(const Vector& a, double b) const {
    if (!law_.mirrored()) return false;
    const double n = a.norm();
    if (!(n > 0) || std::abs(b) > 1e-9 * n) return false;
    const Vector u = a / n;
    return (u - law_.mirror()).lpNorm<Eigen::Infinity>() <= 1e-9 ||
           (u + law_.mirror()).lpNorm<Eigen::Infinity>() <= 1e-9;
  }

  bool soft(const Part& part) const { return !part.hard && regions_[static_cast<std::size_t>(part.region)].limit >= 0; }

  // Whether the law of region `lr` gives part's clamped output on all of the part: beyond its limit.
  bool dominates(int lr, Part& part) {
    const auto& rd = regions_[static_cast<std::size_t>(part.region)];
    const Limit& lim = limits_[static_cast<std::size_t>(rd.limit)];
    const auto w = static_cast<std::size_t>(p_ + 1);
    const double* L = law_.law_table().data() + static_cast<std::size_t>(lr) * w;
    // d = sign (L - limit) must be >= -tol on the part; sign = +1 for an upper limit.
    const double sg = lim.upper ? 1.0 : -1.0;
    Vector d(p_);
    for (Index j = 0; j < p_; ++j) d(j) = sg * (L[j] - lim.a(j));
    const double d0 = sg * (L[p_] - lim.b);
    const double tol = 1e-9 * (1.0 + std::abs(lim.b));
    const double* x = part.points.data();
    for (std::size_t k = 0; k < part.points.size(); k += static_cast<std::size_t>(p_), x += p_) {
      double v = d0;
      for (Index j = 0; j < p_; ++j) v += d(j) * x[j];
      if (v < -tol) return false;
    }
    ensure_matrix(part);
    const Vector start = Eigen::Map<const Vector>(part.points.data(), p_);
    const qp::LpResult lp = qp::solve_lp(d, part.A, part.b, start);
    ++lps_;
    return lp.status == qp::LpStatus::optimal && lp.objective + d0 >= -tol;
  }

  // The law region of a law leaf for `parts` when one exists (every part has its law, or is a soft
  // part that it dominates), else -1 after marking the soft parts it fails on as hard.
  int leaf_law_for(std::vector<Part>& parts) {
    std::vector<int> cands;  // regions whose law to try
    for (const auto& part : parts)
      if (!soft(part)) {
        cands.push_back(part.region);
        break;
      }
    if (cands.empty()) {
      ++stamp_;
      for (const auto& part : parts) {
        const auto law = static_cast<std::size_t>(regions_[static_cast<std::size_t>(part.region)].law);
        if (law_stamp_true_[law] != stamp_) law_stamp_true_[law] = stamp_, cands.push_back(part.region);
      }
    }
    for (int c : cands) {
      const int law = regions_[static_cast<std::size_t>(c)].law;
      bool ok = true;
      for (auto& part : parts) {
        if (regions_[static_cast<std::size_t>(part.region)].law == law) continue;
        if (!soft(part) || !dominates(c, part)) {
          ok = false;
          if (cands.size() == 1 && soft(part)) part.hard = true;
        }
      }
      if (ok) return c;
    }
    if (cands.size() > 1)
      for (auto& part : parts) part.hard = true;
    return -1;
  }

  // Whether a region other than `except` holds x (within the controller's tolerance), by box filter
  // and sequential check.
  bool covered(const Vector& x, int except) const {
    for (int r = 0; r < law_.n_regions(); ++r) {
      if (r == except) continue;
      const auto& rd = regions_[static_cast<std::size_t>(r)];
      bool in_box = true;
      for (Index j = 0; j < p_ && in_box; ++j) in_box = x(j) >= rd.lo(j) - 1e-7 && x(j) <= rd.hi(j) + 1e-7;
      if (in_box && law_.contains_stored(r, x.data())) return true;
    }
    return false;
  }

  void find_boundary_rows() {
    for (int r = 0; r < law_.n_regions(); ++r) {
      auto& rd = regions_[static_cast<std::size_t>(r)];
      rd.boundary.assign(rd.plane.size(), 0);
      if (!boundary_mode_ || rd.points.empty()) continue;
      const PwaRegion reg = law_.region(r);
      const Index rows = reg.E.rows();
      for (Index i = 0; i < rows; ++i) {
        if (law_.neighbour(r, i) >= 0 || rd.plane[static_cast<std::size_t>(i)] < 0) continue;
        if (on_mirror(reg.E.row(i).transpose(), reg.e(i))) continue;  // always holds: theta is mirrored first
        // An interior point of facet i: maximise t with a_j'x + |a_j| t <= b_j (j != i), a_i'x = b_i.
        Matrix A = Matrix::Zero(rows + 2, p_ + 1);
        Vector b(rows + 2);
        for (Index j = 0; j < rows; ++j) {
          A.row(j).head(p_) = reg.E.row(j);
          A(j, p_) = j == i ? 0.0 : reg.E.row(j).norm();
          b(j) = reg.e(j);
        }
        A.row(rows).head(p_) = -reg.E.row(i);
        b(rows) = -reg.e(i);
        A(rows + 1, p_) = 1.0;
        b(rows + 1) = 1e3;
        Vector c = Vector::Zero(p_ + 1);
        c(p_) = -1.0;
        const qp::LpResult lp = qp::solve_lp(c, A, b);
        ++lps_;
        if (lp.status != qp::LpStatus::optimal) {
          rd.boundary[static_cast<std::size_t>(i)] = 1;  // cannot tell: checking it is always safe
          continue;
        }
        const double t = lp.x(p_);
        if (!(t > 1e-12)) continue;  // not a facet: the region's other rows bound it there
        const Vector x = lp.x.head(p_);
        const Vector n = reg.E.row(i).transpose() / reg.E.row(i).norm();
        // Just beyond the facet lies the neighbour, unless the facet is on the boundary; a neighbour
        // may be a thin sliver, so several distances are tried, the shortest well above the tolerance.
        const double scale = std::max(1.0, x.lpNorm<Eigen::Infinity>());
        bool inside = false;
        for (double d : {1e-8, 1e-6, 1e-4}) {
          const double delta = std::min(0.5 * t, d * scale);
          if (covered(x + delta * n, r)) {
            inside = true;
            break;
          }
        }
        rd.boundary[static_cast<std::size_t>(i)] = inside ? 0 : 1;
      }
    }
  }

  // ---- Lattice leaves (TreeSettings::max_lattice_laws), on the finished tree before hoisting.
  //
  // With one output u, clamps lo(theta) <= u <= hi(theta) (lo the largest lower limit, hi the
  // smallest upper one) and g_j = clamp(L_j): on a subtree whose law leaves c (law L_c, cell C_c,
  // checks; the output there is g_c) satisfy the lattice form, its output is max over terms T of min
  // over j in T of g_j, i.e. clamp of the same max-min of the L_j (clamp is monotone). The term of leaf
  // c is I_c = {c} and every j with g_j >= g_c on C_c within its checks; the terms are the minimal I_c;
  // the form holds when every term has, for every leaf c, a law with g_j <= g_c there (then the term
  // I_c, or a subset of it, equals g_c and no term exceeds it). Each such relation is one LP: g_j >
  // g_c somewhere needs L_j > L_c, L_c < hi and L_j > lo at one point, so the largest t with
  // L_j - L_c >= t, hi_k - L_c >= t for every upper limit k and L_j - lo_k >= t for every lower one must
  // be <= tol (or the polytope empty). The leaf's checks are the union of those below: every check is
  // a facet of the convex feasible set, valid for all of the cell.
  void make_lattice_leaves() {
    const int max_laws = s_.max_lattice_laws;
    SearchTree& t = tree_;
    if (max_laws < 2 || !boundary_mode_ || law_.n_output() != 1 || t.n_nodes() == 0) return;
    const auto nodes = static_cast<std::size_t>(t.n_nodes());
    const auto leaves = static_cast<std::size_t>(t.n_leaves());
    // Parents (children are numbered after their parents); a leaf with two parents is left alone.
    std::vector<int> parent_of_node(nodes, -1), parent_of_leaf(leaves, -1);
    std::vector<char> leaf_shared(leaves, 0);
    for (std::size_t i = 0; i < nodes; ++i)
      for (int c : {t.node_true[i], t.node_false[i]}) {
        const int code = static_cast<int>(2 * i) + (c == t.node_true[i] ? 0 : 1);
        if (c >= 0) {
          parent_of_node[static_cast<std::size_t>(c)] = code;
        } else {
          const auto lu = static_cast<std::size_t>(-(c + 1));
          if (parent_of_leaf[lu] >= 0) leaf_shared[lu] = 1;
          parent_of_leaf[lu] = code;
        }
      }
    const std::vector<int> depth = t.node_depths();  // tests on the path to a node, its own included
    // The worst path of the tree as it is: what a lattice leaf may not exceed.
    long worst = 0;
    for (std::size_t l = 0; l < leaves; ++l) {
      if (parent_of_leaf[l] < 0) continue;
      worst = std::max(worst, static_cast<long>(depth[static_cast<std::size_t>(parent_of_leaf[l] / 2)]) +
                                  static_cast<long>(t.leaf_checks[l].size()));
    }
    // Row a'x <= b of a code 2 h + s (s = 1: a'x >= b).
    auto row = [&](int code, Matrix& A, Vector& b, Index k) {
      const double sg = (code & 1) ? -1.0 : 1.0;
      A.row(k).head(p_) = sg * t.hyperplanes.row(code >> 1);
      A(k, p_) = 0.0;
      b(k) = sg * t.offsets(code >> 1);
    };
    auto law_of = [&](int region) { return regions_[static_cast<std::size_t>(region)].law; };
    const auto w = static_cast<std::size_t>(p_ + 1);
    auto coeffs = [&](int region) { return law_.law_table().data() + static_cast<std::size_t>(region) * w; };
    std::map<int, int> rep;  // law id -> a region with it (from the leaves)
    std::vector<Matrix> cellA(leaves);
    std::vector<Vector> cellb(leaves);
    // Whether clamp(L_j) <= clamp(L_c) (want_min: >=) on leaf c's cell within its checks.
    std::map<std::tuple<std::size_t, int, bool>, bool> memo;
    auto dominated = [&](std::size_t c, int j, bool want_min) {
      const auto key = std::make_tuple(c, j, want_min);
      if (const auto it = memo.find(key); it != memo.end()) return it->second;
      if (cellA[c].rows() == 0) {
        std::vector<int> codes = t.leaf_checks[c];
        for (int code = parent_of_leaf[c]; code >= 0;) {
          const auto node = static_cast<std::size_t>(code / 2);
          codes.push_back(2 * t.node_hyperplane[node] + (code & 1));
          code = parent_of_node[node];
        }
        cellA[c] = Matrix::Zero(static_cast<Index>(codes.size()), p_ + 1);
        cellb[c].resize(static_cast<Index>(codes.size()));
        for (std::size_t k = 0; k < codes.size(); ++k) row(codes[k], cellA[c], cellb[c], static_cast<Index>(k));
      }
      const double* Lc = coeffs(t.leaf_law[c]);
      const double* Lj = coeffs(rep.at(j));
      // Rows g'x + t <= h of "f(x) >= t" for f = a'x + a0: -a'x + t <= a0.
      std::vector<std::pair<Vector, double>> gt;
      auto at_least = [&](const Vector& a, double a0) { gt.emplace_back(a, a0); };
      Vector diff(p_);
      for (Index k = 0; k < p_; ++k) diff(k) = want_min ? Lc[k] - Lj[k] : Lj[k] - Lc[k];
      at_least(diff, want_min ? Lc[p_] - Lj[p_] : Lj[p_] - Lc[p_]);
      // max: hi_k - L_c >= t and L_j - lo_k >= t; min: L_c - lo_k >= t and hi_k - L_j >= t.
      for (const Limit& lim : limits_) {
        if (!std::isfinite(lim.b)) continue;
        const double* L = (lim.upper != want_min) ? Lc : Lj;
        Vector a(p_);
        for (Index k = 0; k < p_; ++k) a(k) = lim.upper ? lim.a(k) - L[k] : L[k] - lim.a(k);
        at_least(a, lim.upper ? lim.b - L[p_] : L[p_] - lim.b);
      }
      const Index base = cellA[c].rows();
      Matrix A(base + static_cast<Index>(gt.size()) + 1, p_ + 1);
      Vector b(A.rows());
      A.topRows(base) = cellA[c];
      b.head(base) = cellb[c];
      for (std::size_t k = 0; k < gt.size(); ++k) {
        const auto r = base + static_cast<Index>(k);
        A.row(r).head(p_) = -gt[k].first.transpose();
        A(r, p_) = 1.0;
        b(r) = gt[k].second;
      }
      A.row(A.rows() - 1).setZero();
      A(A.rows() - 1, p_) = 1.0;
      b(A.rows() - 1) = 1.0;
      Vector obj = Vector::Zero(p_ + 1);
      obj(p_) = -1.0;
      const qp::LpResult lp = qp::solve_lp(obj, A, b);
      ++lps_;
      const bool ok =
          lp.status == qp::LpStatus::infeasible || (lp.status == qp::LpStatus::optimal && -lp.objective <= kLatticeTol);
      memo.emplace(key, ok);
      return ok;
    };
    // Bottom-up: the laws and law leaves below each node, and the lattice form of its output.
    struct Info {
      bool usable = true;           // only unshared law leaves below, at most max_laws laws
      bool valid = false;           // the lattice form below reproduces every leaf
      std::vector<int> laws;        // sorted law ids
      std::vector<int> leaves;      // law leaves
      std::vector<unsigned> terms;  // bit masks over `laws`: max over terms of min over bits
      long checks = 0;              // distinct checks over the leaves
      long internal = 0;            // internal nodes of the subtree
    };
    std::vector<Info> info(nodes);
    auto child_info = [&](int c) -> Info {
      if (c >= 0) {
        const Info& in = info[static_cast<std::size_t>(c)];
        Info out;
        out.usable = in.usable;
        out.laws = in.laws;
        out.leaves = in.leaves;
        out.internal = in.internal;
        return out;
      }
      Info in;
      const auto lu = static_cast<std::size_t>(-(c + 1));
      if (!t.is_law_leaf(static_cast<Index>(lu)) || leaf_shared[lu]) {
        in.usable = false;
        return in;
      }
      const int law = law_of(t.leaf_law[lu]);
      rep.emplace(law, t.leaf_law[lu]);
      in.laws = {law};
      in.leaves = {static_cast<int>(lu)};
      return in;
    };
    auto union_checks = [&](const std::vector<int>& ls) {
      std::vector<int> all;
      for (int l : ls) {
        const auto& ch = t.leaf_checks[static_cast<std::size_t>(l)];
        all.insert(all.end(), ch.begin(), ch.end());
      }
      std::sort(all.begin(), all.end());
      all.erase(std::unique(all.begin(), all.end()), all.end());
      return all;
    };
    for (std::size_t i = nodes; i-- > 0;) {
      Info a = child_info(t.node_true[i]);
      Info b = child_info(t.node_false[i]);
      Info& in = info[i];
      in.usable = a.usable && b.usable;
      in.internal = 1 + a.internal + b.internal;
      if (in.usable) {
        std::set_union(a.laws.begin(), a.laws.end(), b.laws.begin(), b.laws.end(), std::back_inserter(in.laws));
        in.usable = static_cast<int>(in.laws.size()) <= max_laws;
      }
      if (!in.usable) {
        in.laws.clear();
        continue;
      }
      in.leaves = std::move(a.leaves);
      in.leaves.insert(in.leaves.end(), b.leaves.begin(), b.leaves.end());
      // Leaf c's term: its own law and those at least as large on its cell (I_c of the lattice form).
      const auto k = in.laws.size();
      auto index_of = [&](int law) {
        return static_cast<unsigned>(std::lower_bound(in.laws.begin(), in.laws.end(), law) - in.laws.begin());
      };
      std::vector<unsigned> masks;
      for (int c : in.leaves) {
        const auto cu = static_cast<std::size_t>(c);
        const unsigned own = index_of(law_of(t.leaf_law[cu]));
        unsigned m = 1u << own;
        for (unsigned j = 0; j < k; ++j)
          if (j != own && dominated(cu, in.laws[j], true)) m |= 1u << j;
        masks.push_back(m);
      }
      std::sort(masks.begin(), masks.end());
      masks.erase(std::unique(masks.begin(), masks.end()), masks.end());
      for (unsigned m : masks) {  // a term over a superset of another's laws never is the largest
        bool minimal = true;
        for (unsigned o : masks) minimal = minimal && (o == m || (o & m) != o);
        if (minimal) in.terms.push_back(m);
      }
      // Every term must be at most leaf c's law on its cell: one of its laws is.
      in.valid = static_cast<int>(in.terms.size()) <= kMaxLatticeTerms;
      for (std::size_t x = 0; in.valid && x < in.leaves.size(); ++x) {
        const auto cu = static_cast<std::size_t>(in.leaves[x]);
        const unsigned own = index_of(law_of(t.leaf_law[cu]));
        for (unsigned m : in.terms) {
          if (m & (1u << own)) continue;
          bool below = false;
          for (unsigned j = 0; j < k && !below; ++j) below = (m & (1u << j)) && dominated(cu, in.laws[j], false);
          if (!below) {
            in.valid = false;
            break;
          }
        }
      }
      if (in.valid) in.checks = static_cast<long>(union_checks(in.leaves).size());
    }
    // Top-down: the highest nodes that may become lattice leaves within the worst path.
    SearchTree out;
    out.p = t.p;
    out.hyperplanes = t.hyperplanes;
    out.offsets = t.offsets;
    bool any_lattice = false;
    auto new_leaf = [&](int law_region, std::vector<int> checks, std::vector<int> lattice,
                        std::vector<unsigned> terms) {
      out.leaf_regions.emplace_back();
      out.leaf_law.push_back(law_region);
      out.leaf_checks.push_back(std::move(checks));
      any_lattice = any_lattice || !lattice.empty();
      out.leaf_lattice.push_back(std::move(lattice));
      out.leaf_lattice_terms.push_back(std::move(terms));
      return -static_cast<int>(out.leaf_regions.size());
    };
    std::function<int(int)> emit = [&](int c) -> int {
      if (c < 0) {
        const auto lu = static_cast<std::size_t>(-(c + 1));
        out.leaf_regions.push_back(t.leaf_regions[lu]);
        out.leaf_law.push_back(t.leaf_law[lu]);
        out.leaf_checks.push_back(t.leaf_checks[lu]);
        out.leaf_lattice.emplace_back();
        out.leaf_lattice_terms.emplace_back();
        return -static_cast<int>(out.leaf_regions.size());
      }
      const auto cu = static_cast<std::size_t>(c);
      const Info& in = info[cu];
      if (in.usable && in.valid) {
        const long above = depth[cu] - 1;
        const long cost = above + SearchTree::lattice_extra_tests(in.laws.size(), in.terms) + in.checks;
        if (cost <= (s_.lattice_path_tests > 0 ? static_cast<long>(s_.lattice_path_tests) : worst)) {
          lattice_removed_ += in.internal;
          const int law_region = t.leaf_law[static_cast<std::size_t>(in.leaves.front())];
          const int first = law_of(law_region);
          std::vector<int> lattice;
          std::vector<unsigned> terms;
          if (in.laws.size() > 1) {
            ++lattice_leaves_;
            // Laws in the leaf's order: its own law first, then the others by id.
            std::vector<unsigned> position(in.laws.size());
            lattice.push_back(law_region);
            for (std::size_t j = 0; j < in.laws.size(); ++j) {
              if (in.laws[j] == first) {
                position[j] = 0;
                continue;
              }
              position[j] = static_cast<unsigned>(lattice.size());
              lattice.push_back(rep.at(in.laws[j]));
            }
            for (unsigned m : in.terms) {
              unsigned r = 0;
              for (std::size_t j = 0; j < in.laws.size(); ++j)
                if (m & (1u << j)) r |= 1u << position[j];
              terms.push_back(r);
            }
          }
          return new_leaf(law_region, union_checks(in.leaves), std::move(lattice), std::move(terms));
        }
      }
      out.node_hyperplane.push_back(t.node_hyperplane[cu]);
      out.node_true.push_back(0);
      out.node_false.push_back(0);
      const auto m = out.node_hyperplane.size() - 1;
      const int tc = emit(t.node_true[cu]);
      out.node_true[m] = tc;
      const int fc = emit(t.node_false[cu]);
      out.node_false[m] = fc;
      return static_cast<int>(m);
    };
    const int root = emit(0);
    if (root < 0) out.single_leaf = -(root + 1);
    if (!any_lattice) {
      out.leaf_lattice.clear();
      out.leaf_lattice_terms.clear();
    }
    // Keep only the hyperplanes still tested or checked, in their order.
    std::vector<int> keep(static_cast<std::size_t>(out.hyperplanes.rows()), -1);
    for (int h : out.node_hyperplane) keep[static_cast<std::size_t>(h)] = 0;
    for (const auto& checks : out.leaf_checks)
      for (int code : checks) keep[static_cast<std::size_t>(code >> 1)] = 0;
    Index kept = 0;
    for (int& k : keep)
      if (k == 0) k = static_cast<int>(kept++);
    Matrix H(kept, p_);
    Vector off(kept);
    for (std::size_t h = 0; h < keep.size(); ++h)
      if (keep[h] >= 0) {
        H.row(keep[h]) = out.hyperplanes.row(static_cast<Index>(h));
        off(keep[h]) = out.offsets(static_cast<Index>(h));
      }
    out.hyperplanes = std::move(H);
    out.offsets = std::move(off);
    for (int& h : out.node_hyperplane) h = keep[static_cast<std::size_t>(h)];
    for (auto& checks : out.leaf_checks)
      for (int& code : checks) code = 2 * keep[static_cast<std::size_t>(code >> 1)] + (code & 1);
    t = std::move(out);
  }
  static constexpr double kLatticeTol = 1e-9;
  static constexpr int kMaxLatticeTerms = 8;

  // ---- Classification of parts.
  void ensure_matrix(Part& part) const {
    if (part.A.rows() > 0) return;
    const PwaRegion reg = law_.region(part.region);
    const Index rows = reg.E.rows();
    const auto cells = static_cast<Index>(path_.size());
    part.A.resize(rows + cells, p_);
    part.b.resize(rows + cells);
    part.A.topRows(rows) = reg.E;
    part.b.head(rows) = reg.e;
    for (Index k = 0; k < cells; ++k) {
      const auto [pl, sg] = path_[static_cast<std::size_t>(k)];
      const Plane& plane = planes_[static_cast<std::size_t>(pl)];
      part.A.row(rows + k) = sg * plane.a.transpose();
      part.b(rows + k) = sg * plane.b;
    }
  }

  // Side known without LP or witnesses: a row of the region on the plane, or the box. 0: unknown.
  int known_side(const Part& part, int pl) const {
    const auto& rd = regions_[static_cast<std::size_t>(part.region)];
    for (std::size_t i = 0; i < rd.plane.size(); ++i)
      if (rd.plane[i] == pl) return rd.sign[i] > 0 ? side_true : side_false;
    const Plane& plane = planes_[static_cast<std::size_t>(pl)];
    double lo = -plane.b, hi = -plane.b;
    for (Index j = 0; j < p_; ++j) {
      const double a = plane.a(j);
      if (a == 0) continue;
      lo += a * (a > 0 ? rd.lo(j) : rd.hi(j));
      hi += a * (a > 0 ? rd.hi(j) : rd.lo(j));
    }
    if (hi <= s_.tolerance) return side_true;  // also false for NaN / unbounded boxes
    if (lo >= -s_.tolerance) return side_false;
    return 0;
  }

  // Signed distances of the witnesses: min and max of a'x - b.
  void witness_range(const Part& part, const Plane& plane, double& lo, double& hi) const {
    lo = INFINITY;
    hi = -INFINITY;
    const double* x = part.points.data();
    for (std::size_t k = 0; k < part.points.size(); k += static_cast<std::size_t>(p_), x += p_) {
      double v = -plane.b;
      for (Index j = 0; j < p_; ++j) v += plane.a(j) * x[j];
      lo = std::min(lo, v);
      hi = std::max(hi, v);
    }
  }

  int estimated_side(const Part& part, int pl) const {
    if (const int k = known_side(part, pl)) return k;
    double lo = 0, hi = 0;
    witness_range(part, planes_[static_cast<std::size_t>(pl)], lo, hi);
    if (lo < -s_.tolerance && hi > s_.tolerance) return side_both;
    return hi <= s_.tolerance ? side_true : side_false;
  }

  Classified exact_side(Part& part, int pl) {
    Classified out;
    if (const int k = known_side(part, pl)) {
      out.side = k;
      return out;
    }
    const Plane& plane = planes_[static_cast<std::size_t>(pl)];
    double lo = 0, hi = 0;
    witness_range(part, plane, lo, hi);
    if (lo < -s_.tolerance && hi > s_.tolerance) {
      out.side = side_both;
      return out;
    }
    ensure_matrix(part);
    const Vector start = Eigen::Map<const Vector>(part.points.data(), p_);
    bool reaches_false = hi > s_.tolerance, reaches_true = lo < -s_.tolerance;
    if (!reaches_false) {  // does the part cross into a'x > b?
      const qp::LpResult lp = qp::solve_lp(-plane.a, part.A, part.b, start);
      ++lps_;
      if (lp.status != qp::LpStatus::optimal) {
        reaches_false = true;  // cannot tell: both sides is always safe
      } else if (-lp.objective > plane.b + s_.tolerance) {
        reaches_false = true;
        out.extra_false.assign(lp.x.data(), lp.x.data() + p_);
      }
    }
    if (!reaches_true) {
      const qp::LpResult lp = qp::solve_lp(plane.a, part.A, part.b, start);
      ++lps_;
      if (lp.status != qp::LpStatus::optimal) {
        reaches_true = true;
      } else if (lp.objective < plane.b - s_.tolerance) {
        reaches_true = true;
        out.extra_true.assign(lp.x.data(), lp.x.data() + p_);
      }
    }
    // A part within the tolerance of the plane on both sides (a sliver along it) goes to both.
    out.side = (reaches_true ? side_true : 0) | (reaches_false ? side_false : 0);
    if (out.side == 0) out.side = side_both;
    return out;
  }

  // ---- Leaves.
  int push_leaf(std::vector<int> regions, int law_region, std::vector<int> checks) {
    tree_.leaf_regions.push_back(std::move(regions));
    tree_.leaf_law.push_back(law_region);
    tree_.leaf_checks.push_back(std::move(checks));
    return -static_cast<int>(tree_.leaf_regions.size());
  }

  int region_leaf(const std::vector<Part>& parts) {
    std::vector<int> regions;
    for (const auto& part : parts) regions.push_back(part.region);
    std::sort(regions.begin(), regions.end());
    return push_leaf(std::move(regions), -1, {});
  }

  // A boundary check of a law leaf: the row sg a'x <= sg b of a plane.
  struct CheckRow {
    int plane = 0;
    double sg = 1;
    Vector at;  // a point of the leaf's parts on (or within the tolerance of) the facet
  };

  // Boundary rows whose facet the leaf's parts reach, less those the cell and the others imply.
  std::vector<CheckRow> leaf_checks(std::vector<Part>& parts) {
    std::vector<CheckRow> checks;
    for (auto& part : parts) {
      const auto& rd = regions_[static_cast<std::size_t>(part.region)];
      for (std::size_t i = 0; i < rd.plane.size(); ++i) {
        if (!rd.boundary[i]) continue;
        const int pl = rd.plane[i];
        const double sg = rd.sign[i];
        if (std::any_of(checks.begin(), checks.end(), [&](const CheckRow& c) { return c.plane == pl && c.sg == sg; }))
          continue;
        const Plane& plane = planes_[static_cast<std::size_t>(pl)];
        // Row: sg a'x <= sg b. Reached when max over the part of sg a'x is within tol of sg b.
        const double tol = 1e-9 * (1.0 + std::abs(plane.b));
        double best = -INFINITY;
        const double* arg = part.points.data();
        const double* x = part.points.data();
        for (std::size_t k = 0; k < part.points.size(); k += static_cast<std::size_t>(p_), x += p_) {
          double v = -plane.b;
          for (Index j = 0; j < p_; ++j) v += plane.a(j) * x[j];
          if (sg * v > best) best = sg * v, arg = x;
        }
        if (best >= -tol) {
          checks.push_back({pl, sg, Eigen::Map<const Vector>(arg, p_)});
          continue;
        }
        ensure_matrix(part);
        const Vector start = Eigen::Map<const Vector>(part.points.data(), p_);
        const qp::LpResult lp = qp::solve_lp(Vector(-sg * plane.a), part.A, part.b, start);
        ++lps_;
        if (lp.status != qp::LpStatus::optimal)
          checks.push_back({pl, sg, start});  // cannot tell: checking it is always safe
        else if (-lp.objective >= sg * plane.b - tol)
          checks.push_back({pl, sg, lp.x});
      }
    }
    if (s_.prune_checks) prune_checks(parts, checks);
    return checks;
  }

  int law_leaf(int rep, const std::vector<CheckRow>& rows) {
    std::vector<int> checks;
    for (const CheckRow& c : rows) checks.push_back(2 * plane_id(c.plane) + (c.sg > 0 ? 0 : 1));
    std::sort(checks.begin(), checks.end());
    return push_leaf({}, rep, std::move(checks));
  }

  // Drops the checks that the cell and the other checks imply (one LP each: the maximum of the row
  // over the cell and the remaining checks, all checks with the leaf tolerance added, is at most its
  // offset plus that tolerance). A facet that the parts reach only along a lower-dimensional face (a
  // ridge on the cell's boundary) is such a check. The leaf accepts the same parameters as before.
  void prune_checks(const std::vector<Part>& parts, std::vector<CheckRow>& checks) {
    const auto n = static_cast<Index>(checks.size());
    if (n < 2 || parts.empty()) return;
    const auto cells = static_cast<Index>(path_.size());
    Matrix A(cells + n, p_);
    Vector b(cells + n);
    for (Index k = 0; k < cells; ++k) {
      const auto [pl, sg] = path_[static_cast<std::size_t>(k)];
      const Plane& plane = planes_[static_cast<std::size_t>(pl)];
      A.row(k) = sg * plane.a.transpose();
      b(k) = sg * plane.b;
    }
    // The checks with the leaf tolerance on them, as the leaf tests them (the planes have unit
    // normals): a dropped check then holds within the tolerance wherever the kept ones do, so the
    // leaf answers as before also for parameters within the tolerance of a facet.
    const double tol = law_.tolerance();
    for (Index k = 0; k < n; ++k) {
      const CheckRow& c = checks[static_cast<std::size_t>(k)];
      const Plane& plane = planes_[static_cast<std::size_t>(c.plane)];
      A.row(cells + k) = c.sg * plane.a.transpose();
      b(cells + k) = c.sg * plane.b + tol;
    }
    const Vector start = Eigen::Map<const Vector>(parts.front().points.data(), p_);
    std::vector<char> keep(static_cast<std::size_t>(n), 1);
    for (Index k = 0; k < n; ++k) {
      // Row k relaxed (its offset far away) while it is tested.
      const Vector c = -A.row(cells + k).transpose();
      const double bk = b(cells + k);
      b(cells + k) = bk + 1e6 * (1.0 + std::abs(bk));
      const qp::LpResult lp = qp::solve_lp(c, A, b, start);
      ++lps_;
      if (lp.status == qp::LpStatus::optimal && -lp.objective <= bk + 1e-11 * (1.0 + std::abs(bk))) {
        keep[static_cast<std::size_t>(k)] = 0;  // implied: stays relaxed
      } else {
        b(cells + k) = bk;
      }
    }
    std::size_t w = 0;
    for (std::size_t k = 0; k < checks.size(); ++k)
      if (keep[k]) checks[w++] = std::move(checks[k]);
    pruned_ += static_cast<long>(checks.size() - w);
    checks.resize(w);
  }

  // A plane that divides a law leaf's checks: the bisector (n_k - n_l)'x = c_k - c_l of two checks
  // n'x <= c (unit normals). On the feasible set facet k lies on its >= side and facet l on its <=
  // side, and on the >= side check l follows from check k (n_l'x = n_k'x - (n_k - n_l)'x <= c_l, also
  // with the tolerance on both), so pruning drops it there; likewise k on the other side. The pair is
  // the one whose larger side keeps the fewest checks, judged by the point of each check's facet.
  // Returns a new plane, or -1 when no pair is judged to leave each side two checks fewer.
  int check_split_plane(const std::vector<CheckRow>& checks) {
    const std::size_t n = checks.size();
    long best = static_cast<long>(n) - 1;
    Vector best_v;
    double best_d = 0;
    for (std::size_t k = 0; k < n; ++k)
      for (std::size_t l = k + 1; l < n; ++l) {
        const Plane& pk = planes_[static_cast<std::size_t>(checks[k].plane)];
        const Plane& pl = planes_[static_cast<std::size_t>(checks[l].plane)];
        Vector v = checks[k].sg * pk.a - checks[l].sg * pl.a;
        double d = checks[k].sg * pk.b - checks[l].sg * pl.b;
        const double nrm = v.norm();
        if (!(nrm > 1e-6)) continue;
        v /= nrm;
        d /= nrm;
        long ge = 0, le = 0;
        for (std::size_t m = 0; m < n; ++m) {
          if (m == k || m == l) continue;
          const double val = v.dot(checks[m].at) - d;
          ge += val > -1e-9 ? 1 : 0;
          le += val < 1e-9 ? 1 : 0;
        }
        const long worst = std::max(ge, le) + 1;  // each side keeps one of k and l
        if (worst < best) best = worst, best_v = v, best_d = d;
      }
    if (best >= static_cast<long>(n) - 1) return -1;
    Index first = 0;
    while (first < p_ && std::abs(best_v(first)) < 1e-12) ++first;
    if (first < p_ && best_v(first) < 0) best_v = -best_v, best_d = -best_d;
    planes_.push_back({best_v, best_d});
    used_.push_back(-1);
    on_path_.push_back(0);
    weight_.push_back(0);
    ++check_splits_;
    return static_cast<int>(planes_.size()) - 1;
  }

  int plane_id(int pl) {
    if (used_[static_cast<std::size_t>(pl)] < 0) {
      used_[static_cast<std::size_t>(pl)] = static_cast<int>(used_order_.size());
      used_order_.push_back(pl);
    }
    return used_[static_cast<std::size_t>(pl)];
  }

  // Distinct laws on either side of a split, the larger side's parts as tie-break. The cost is the
  // number of laws the children hold together (each straddling law counted twice) plus `balance`
  // times the larger child's: with balance 0 the least duplication, the larger the more balanced.
  struct Score {
    bool splits = false;  // both children get parts, and (unless allowed) not a stall
    long worst_laws = 0, worst_parts = 0;
    double cost = 0;
    bool stall = false;  // one side keeps every part and every law
    bool operator<(const Score& o) const {
      if (stall != o.stall) return !stall;  // progress first
      if (cost != o.cost) return cost < o.cost;
      if (worst_laws != o.worst_laws) return worst_laws < o.worst_laws;
      return worst_parts < o.worst_parts;
    }
  };

  template <class SideOf>
  Score score(const std::vector<Part>& parts, SideOf&& side_of) {
    ++stamp_;
    long lt = 0, lf = 0, nt = 0, nf = 0;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const int side = side_of(k);
      const auto law = static_cast<std::size_t>(regions_[static_cast<std::size_t>(parts[k].region)].law);
      const bool counted = !soft(parts[k]);
      if (side & side_true) {
        ++nt;
        if (counted && law_stamp_true_[law] != stamp_) law_stamp_true_[law] = stamp_, ++lt;
      }
      if (side & side_false) {
        ++nf;
        if (counted && law_stamp_false_[law] != stamp_) law_stamp_false_[law] = stamp_, ++lf;
      }
    }
    // No split, or no progress: one side keeps every part and every law (the same node again).
    const auto n = static_cast<long>(parts.size());
    const bool stall = std::max(nt, nf) >= n && std::max(lt, lf) >= n_laws_node_;
    // Both children keeping every part is no progress on either side (and, taken repeatedly, would
    // double the subtree each time): never a split.
    if (nt == 0 || nf == 0 || (stall && !allow_stall_) || std::min(nt, nf) >= n) return {};
    return {true, std::max(lt, lf), std::max(nt, nf),
            static_cast<double>(lt + lf) + s_.balance * static_cast<double>(std::max(lt, lf)), stall};
  }

  void report_progress() {
    if (!s_.progress || (tree_.node_hyperplane.size() + tree_.leaf_regions.size()) % 64 != 0) return;
    const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (t < next_report_) return;
    next_report_ = t + 1.0;
    s_.progress(static_cast<long>(tree_.n_nodes()), static_cast<long>(tree_.n_leaves()), pending_, t);
  }

  // Returns the node index (>= 0) or the leaf code -(leaf + 1).
  // `stalls`: splits in a row on the path that kept every part and law on one side; `max_checks`: a
  // law leaf may split its checks only if it has fewer than this (below a split of checks).
  int build(std::vector<Part>& parts, int depth, int stalls = 0, long max_checks = std::numeric_limits<long>::max()) {
    report_progress();
    if (parts.empty()) return region_leaf(parts);
    const auto count_laws = [&] {
      ++stamp_;
      long n = 0;
      for (const auto& part : parts) {
        if (soft(part)) continue;
        const auto law = static_cast<std::size_t>(regions_[static_cast<std::size_t>(part.region)].law);
        if (law_stamp_true_[law] != stamp_) law_stamp_true_[law] = stamp_, ++n;
      }
      return n;
    };
    long laws = count_laws();
    if (laws <= 1) {
      if (!boundary_mode_) return region_leaf(parts);
      const int rep = leaf_law_for(parts);
      if (rep >= 0) {
        std::vector<CheckRow> checks = leaf_checks(parts);
        const auto n = static_cast<long>(checks.size());
        // A path whose tests and checks exceed the budget: split the checks between two children.
        if (s_.max_path_tests > 0 && depth + n > s_.max_path_tests && depth < s_.max_path_tests && n >= 3 &&
            n < max_checks && depth < s_.max_depth) {
          const int pl = check_split_plane(checks);
          if (pl >= 0) {
            std::vector<Classified> cls(parts.size());
            for (std::size_t k = 0; k < parts.size(); ++k) cls[k] = exact_side(parts[k], pl);
            return split(parts, pl, cls, depth, 0, n);
          }
        }
        return law_leaf(rep, checks);
      }
      laws = count_laws();  // with the parts found hard
    }
    n_laws_node_ = laws;
    if (depth >= s_.max_depth) return region_leaf(parts);

    int best = -1;
    bool best_stall = false;
    std::vector<Classified> best_cls;
    allow_stall_ = boundary_mode_ || static_cast<long>(parts.size()) <= s_.max_leaf_regions;
    Score best_score;
    for (int round = 0; round < 2 && (best < 0 || best_stall); ++round) {
      // Candidates: planes of rows across which the law changes (round 1: of every interior row),
      // by the number of such rows in the node.
      std::vector<int> cands;
      for (const auto& part : parts) {
        const auto& rd = regions_[static_cast<std::size_t>(part.region)];
        for (std::size_t i = 0; i < rd.plane.size(); ++i) {
          const int pl = rd.plane[i];
          if (pl < 0 || on_path_[static_cast<std::size_t>(pl)] || rd.boundary[i]) continue;
          if (round == 0 && !(rd.law_change[i] == 2 || (rd.law_change[i] == 1 && part.hard))) continue;
          if (weight_[static_cast<std::size_t>(pl)]++ == 0) cands.push_back(pl);
        }
      }
      std::sort(cands.begin(), cands.end(), [&](int a, int b) {
        const int wa = weight_[static_cast<std::size_t>(a)], wb = weight_[static_cast<std::size_t>(b)];
        return wa != wb ? wa > wb : a < b;
      });
      for (int pl : cands) weight_[static_cast<std::size_t>(pl)] = 0;

      // Estimate (the first max_candidates that split the node, by weight), shortlist, settle exactly.
      std::vector<std::pair<Score, int>> scored;
      // Stalled splits (boundary mode) do not use up the budget, up to four times as many estimates.
      int splitting = 0, estimated = 0;
      for (int pl : cands) {
        if (splitting >= s_.max_candidates || estimated >= 4 * s_.max_candidates) break;
        const Score sc = score(parts, [&](std::size_t k) { return estimated_side(parts[k], pl); });
        if (!sc.splits) continue;
        ++estimated;
        if (!sc.stall) ++splitting;
        scored.push_back({sc, pl});
        std::sort(scored.begin(), scored.end());
        if (scored.size() > static_cast<std::size_t>(s_.shortlist)) scored.pop_back();
      }
      for (const auto& [est, pl] : scored) {
        std::vector<Classified> cls(parts.size());
        for (std::size_t k = 0; k < parts.size(); ++k) cls[k] = exact_side(parts[k], pl);
        const Score sc = score(parts, [&](std::size_t k) { return cls[k].side; });
        if (!sc.splits) continue;
        if (best < 0 || sc < best_score) {
          best_score = sc;
          best_stall = sc.stall;
          best = pl;
          best_cls = std::move(cls);
        }
      }
    }
    // A node small enough whose best split makes no progress ends as a region leaf, except with law
    // leaves: there the split is made anyway (kMaxStalls times in a row at most), since the side that
    // keeps everything has a smaller cell and the plane cannot come again on the path, and the
    // other side often needs one law only (a region surrounded by another law's regions is
    // isolated facet by facet, far cheaper than checking every region's rows in a leaf).
    if (best < 0) return region_leaf(parts);
    if (best_stall && (!boundary_mode_ || stalls >= kMaxStalls)) return region_leaf(parts);
    return split(parts, best, best_cls, depth, best_stall ? stalls + 1 : 0, std::numeric_limits<long>::max());
  }

  // Splits the node by plane `best` (the parts' sides in `best_cls`) and builds both children.
  int split(std::vector<Part>& parts, int best, const std::vector<Classified>& best_cls, int depth, int child_stalls,
            long max_checks) {
    const Plane& plane = planes_[static_cast<std::size_t>(best)];
    std::vector<Part> in_true, in_false;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const Classified& c = best_cls[k];
      for (int side : {side_true, side_false}) {
        if (!(c.side & side)) continue;
        Part child;
        child.region = parts[k].region;
        const double* x = parts[k].points.data();
        for (std::size_t i = 0; i < parts[k].points.size(); i += static_cast<std::size_t>(p_), x += p_) {
          double v = -plane.b;
          for (Index j = 0; j < p_; ++j) v += plane.a(j) * x[j];
          if (side == side_true ? v <= s_.tolerance : v >= -s_.tolerance)
            child.points.insert(child.points.end(), x, x + p_);
        }
        const auto& extra = side == side_true ? c.extra_true : c.extra_false;
        child.points.insert(child.points.end(), extra.begin(), extra.end());
        if (child.points.empty()) {
          // No witness on this side yet (the part was put there conservatively): find one.
          ensure_matrix(parts[k]);
          const Vector start = Eigen::Map<const Vector>(parts[k].points.data(), p_);
          const qp::LpResult lp =
              qp::solve_lp(side == side_true ? plane.a : Vector(-plane.a), parts[k].A, parts[k].b, start);
          ++lps_;
          if (lp.status == qp::LpStatus::optimal)
            child.points.assign(lp.x.data(), lp.x.data() + p_);
          else
            child.points = parts[k].points;
        }
        (side == side_true ? in_true : in_false).push_back(std::move(child));
      }
    }
    // Free the parent's matrices before descending (they are rebuilt with the longer path).
    for (auto& part : parts) {
      part.A.resize(0, 0);
      part.b.resize(0);
    }
    const int node = static_cast<int>(tree_.node_hyperplane.size());
    tree_.node_hyperplane.push_back(plane_id(best));
    tree_.node_true.push_back(0);
    tree_.node_false.push_back(0);
    on_path_[static_cast<std::size_t>(best)] = 1;
    path_.push_back({best, 1});
    ++pending_;  // the false child waits
    const int t = build(in_true, depth + 1, child_stalls, max_checks);
    --pending_;
    in_true.clear();
    in_true.shrink_to_fit();
    path_.back().second = -1;
    const int f = build(in_false, depth + 1, child_stalls, max_checks);
    path_.pop_back();
    on_path_[static_cast<std::size_t>(best)] = 0;
    tree_.node_true[static_cast<std::size_t>(node)] = t;
    tree_.node_false[static_cast<std::size_t>(node)] = f;
    return node;
  }

  const ExplicitController& law_;
  TreeSettings s_;
  Index p_;
  bool boundary_mode_ = false;
  std::vector<RegionData> regions_;
  std::vector<Plane> planes_;
  struct Limit {
    Vector a;
    double b;
    bool upper;
  };
  std::vector<Limit> limits_;
  long n_laws_ = 0;
  std::vector<int> used_, used_order_, weight_;
  std::vector<char> on_path_;
  std::vector<std::pair<int, int>> path_;  // (plane, +1: a'x <= b holds, -1: a'x >= b)
  std::vector<long> law_stamp_true_, law_stamp_false_;
  long n_planes_ = 0, n_change_planes_ = 0, saturated_ = 0;
  long stamp_ = 0, n_laws_node_ = 0;
  bool allow_stall_ = false;
  std::chrono::steady_clock::time_point start_;
  double next_report_ = 1.0;
  long pending_ = 0;
  long pruned_ = 0, check_splits_ = 0;
  long lps_ = 0;
  long lattice_leaves_ = 0, lattice_removed_ = 0;
  SearchTree tree_;
};

}  // namespace

std::string SearchTree::lattice_fault(Index n_regions, Index n_output) const {
  if (!leaf_lattice.empty() && static_cast<Index>(leaf_lattice.size()) != n_leaves())
    return "leaf_lattice must be empty or have one entry per leaf";
  if (leaf_lattice_terms.size() != leaf_lattice.size())
    return "leaf_lattice_terms must have one entry per leaf_lattice entry";
  for (std::size_t lu = 0; lu < leaf_lattice.size(); ++lu) {
    const auto& lat = leaf_lattice[lu];
    const auto& terms = leaf_lattice_terms[lu];
    if (lat.empty()) {
      if (!terms.empty()) return fmt::format("leaf {}: lattice terms without lattice laws", lu);
      continue;
    }
    if (n_output != 1) return "lattice leaves need a law with one output";
    if (!is_law_leaf(static_cast<Index>(lu)) || lat.size() < 2 ||
        lat.size() > static_cast<std::size_t>(kMaxLatticeLaws) || lat.front() != leaf_law[lu])
      return fmt::format("leaf {}: a lattice leaf is a law leaf listing 2 to {} law regions, its own first", lu,
                         kMaxLatticeLaws);
    for (int r : lat)
      if (r < 0 || r >= n_regions)
        return fmt::format("leaf {}: lattice law region {}, the controller has {}", lu, r, n_regions);
    if (terms.empty()) return fmt::format("leaf {}: a lattice leaf without terms", lu);
    for (unsigned m : terms)
      if (m == 0 || (m >> lat.size()) != 0)
        return fmt::format("leaf {}: lattice term {} names laws the leaf does not have", lu, m);
  }
  return {};
}

std::vector<int> SearchTree::node_depths() const {
  std::vector<int> depth(node_hyperplane.size(), 1);
  for (std::size_t i = 0; i < depth.size(); ++i)
    for (int c : {node_true[i], node_false[i]})
      if (c >= 0) depth[static_cast<std::size_t>(c)] = depth[i] + 1;
  return depth;
}

void TreeSettings::validate() const {
  require(max_depth >= 0, "build_search_tree: max_depth must be >= 0");
  require(max_candidates >= 1, "build_search_tree: max_candidates must be >= 1");
  require(shortlist >= 1, "build_search_tree: shortlist must be >= 1");
  require(tolerance >= 0, "build_search_tree: tolerance must be >= 0");
  require(balance >= 0 && std::isfinite(balance), "build_search_tree: balance must be >= 0");
  require(max_path_tests >= 0, "build_search_tree: max_path_tests must be >= 0");
  require(lattice_path_tests >= 0, "build_search_tree: lattice_path_tests must be >= 0");
  require(max_lattice_laws >= 1 && max_lattice_laws <= SearchTree::kMaxLatticeLaws,
          fmt::format("build_search_tree: max_lattice_laws must be between 1 and {}", SearchTree::kMaxLatticeLaws));
}

SearchTree build_search_tree(const ExplicitController& law, const TreeSettings& settings, TreeReport* report) {
  settings.validate();
  require(law.n_parameter() >= 1, "build_search_tree: the controller is empty");
  if (settings.leaf_check == LeafCheck::boundary)
    require(law.complete(), "build_search_tree: boundary leaf checks need a complete controller");
  return Builder(law, settings).run(report);
}

void install_search_tree(ExplicitController& law, const TreeSettings& settings, TreeReport* report) {
  law.set_search_tree(build_search_tree(law, settings, report));
}

std::string SearchTree::fault(Index n_parameter, Index n_regions, Index n_output) const {
  if (p != n_parameter) return fmt::format("the tree has {} parameters, the controller {}", p, n_parameter);
  const Index h = hyperplanes.rows();
  if (hyperplanes.cols() != p && h > 0)
    return fmt::format("hyperplanes: expected {} columns, got {}", p, hyperplanes.cols());
  if (offsets.size() != h) return fmt::format("offsets: expected {} entries, got {}", h, offsets.size());
  const Index nodes = n_nodes(), leaves = n_leaves();
  if (static_cast<Index>(node_true.size()) != nodes || static_cast<Index>(node_false.size()) != nodes)
    return "node_hyperplane, node_true and node_false must have one entry per node";
  if (leaves < 1) return "the tree has no leaf";
  if (nodes == 0 && !(single_leaf >= 0 && single_leaf < leaves))
    return fmt::format("a tree without internal node needs single_leaf, one of its {} leaves (got {})", leaves,
                       single_leaf);
  for (Index i = 0; i < nodes; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    if (node_hyperplane[iu] < 0 || node_hyperplane[iu] >= h)
      return fmt::format("node {} tests hyperplane {}, the tree has {}", i, node_hyperplane[iu], h);
    for (int c : {node_true[iu], node_false[iu]}) {
      if (c < 0 && -(static_cast<Index>(c) + 1) >= leaves)
        return fmt::format("node {} has leaf child {}, the tree has {} leaves", i, -(c + 1), leaves);
      if (c >= 0 && (c <= i || c >= nodes))
        return fmt::format("node {} has child node {}: children come after their parent and below {} nodes", i, c,
                           nodes);
    }
  }
  if (!leaf_law.empty() && static_cast<Index>(leaf_law.size()) != leaves)
    return "leaf_law must be empty or have one entry per leaf";
  if (!leaf_checks.empty() && static_cast<Index>(leaf_checks.size()) != leaves)
    return "leaf_checks must be empty or have one entry per leaf";
  for (Index l = 0; l < leaves; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    for (int r : leaf_regions[lu])
      if (r < 0 || r >= n_regions)
        return fmt::format("leaf {} lists region {}, the controller has {}", l, r, n_regions);
    if (!is_law_leaf(l)) continue;
    if (leaf_law[lu] >= n_regions || !leaf_regions[lu].empty())
      return fmt::format("leaf {}: a law leaf needs a law region below {} and no region list", l, n_regions);
    if (lu < leaf_checks.size())
      for (int code : leaf_checks[lu])
        if (code < 0 || code / 2 >= h)
          return fmt::format("leaf {} checks hyperplane code {}, the tree has {} hyperplanes", l, code, h);
  }
  return lattice_fault(n_regions, n_output);
}

}  // namespace empc::explicit_
