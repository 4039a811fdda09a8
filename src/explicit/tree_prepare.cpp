// The search tree builder's preparation (tree_builder.hpp): each region's rows as planes (unit
// normals, one id per distinct plane), its law id (regions with the same stored law share one), its
// bounding box and witnesses, the saturated regions, the rows on the boundary of the feasible set and
// the rows across which the law changes (the candidate planes of the splits).
#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "empc/qp/lp_solver.hpp"
#include "explicit/tree_builder.hpp"

namespace empc::explicit_::detail {

void Builder::prepare() {
  std::map<std::vector<long long>, int> plane_index;
  std::map<std::vector<long long>, std::vector<int>> law_index;  // rounded law -> law ids
  std::vector<int> law_rep;                                      // law id -> first region
  regions_.resize(static_cast<std::size_t>(law_.n_regions()));
  for (int r = 0; r < law_.n_regions(); ++r) {
    add_rows(r, plane_index);
    assign_law(r, law_index, law_rep);
  }
  // The witnesses of each region on its own (LPs over its rows): shared among the threads.
  std::vector<long> lps(static_cast<std::size_t>(workers_), 0);
  pool_->run(regions_.size(), [&](int worker, std::size_t r) {
    add_witnesses(static_cast<int>(r), lps[static_cast<std::size_t>(worker)]);
  });
  for (long n : lps) lps_ += n;
  std::vector<double> lo, hi;
  for (const auto& rd : regions_) {
    lo.insert(lo.end(), rd.lo.data(), rd.lo.data() + p_);
    hi.insert(hi.end(), rd.hi.data(), rd.hi.data() + p_);
  }
  boxes_ = std::make_shared<const BoxIndex>(law_, std::move(lo), std::move(hi));
  for (auto& rd : regions_) {
    rd.finite_box = rd.lo.allFinite() && rd.hi.allFinite();
    rd.centre = 0.5 * (rd.lo + rd.hi);
    rd.radius = 0.5 * (rd.hi - rd.lo);
    rd.signed_plane.clear();
    for (std::size_t i = 0; i < rd.plane.size(); ++i)
      rd.signed_plane.push_back(rd.plane[i] < 0 ? -2 : 2 * rd.plane[i] + (rd.sign[i] < 0 ? 1 : 0));
  }
  n_laws_ = static_cast<long>(law_rep.size());
  find_saturated();
  n_planes_ = static_cast<long>(planes_.size());
  find_boundary_rows();
  find_feasible_rows();
  mark_law_changes();
}

// Region r's rows: per row its plane (normalised, its first non-zero entry positive) and its sign.
void Builder::add_rows(int r, std::map<std::vector<long long>, int>& plane_index) {
  const auto& E = law_.E_table();
  const auto& e = law_.e_table();
  const auto pu = static_cast<std::size_t>(p_);
  auto& rd = regions_[static_cast<std::size_t>(r)];
  const Index rows = law_.region_rows(r);
  const auto s0 = static_cast<std::size_t>(law_.start_table()[static_cast<std::size_t>(r)]);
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
      if (inserted) planes_.push_back({a, bb, a.cwiseAbs()});
      id = it->second;
    }
    rd.plane.push_back(id);
    rd.sign.push_back(sg);
  }
}

// Law id: regions with the same stored law (ExplicitController::same_law) share one.
void Builder::assign_law(int r, std::map<std::vector<long long>, std::vector<int>>& law_index,
                         std::vector<int>& law_rep) {
  auto& rd = regions_[static_cast<std::size_t>(r)];
  std::vector<long long> key;
  const auto w = static_cast<std::size_t>(law_.n_output() * (p_ + 1));
  const double* L = law_.law_table().data() + static_cast<std::size_t>(r) * w;
  for (std::size_t k = 0; k < w; ++k) key.push_back(std::llround(L[k] * 1e6));
  auto& ids = law_index[key];
  rd.law = -1;
  for (int id : ids)
    if (law_.same_law(law_rep[static_cast<std::size_t>(id)], r)) rd.law = id;
  if (rd.law < 0) {
    rd.law = static_cast<int>(law_rep.size());
    law_rep.push_back(r);
    ids.push_back(rd.law);
  }
}

// Box and witnesses: the Chebyshev centre and the maximisers along +-each axis (none for a region
// without an interior).
void Builder::add_witnesses(int r, long& lps) {
  auto& rd = regions_[static_cast<std::size_t>(r)];
  const PwaRegion reg = law_.region(r);
  rd.lo = Vector::Constant(p_, -INFINITY);
  rd.hi = Vector::Constant(p_, INFINITY);
  const qp::ChebyshevBall ball = qp::chebyshev_ball(reg.E, reg.e);
  if (ball.status != qp::LpStatus::optimal || !(ball.radius > s_.tolerance)) return;
  rd.points.insert(rd.points.end(), ball.center.data(), ball.center.data() + p_);
  rd.ball_radius = ball.radius;
  for (Index j = 0; j < p_; ++j) {
    for (int sgn : {-1, 1}) {
      Vector c = Vector::Zero(p_);
      c(j) = -sgn;
      const qp::LpResult lp = qp::solve_lp(c, reg.E, reg.e, ball.center);
      ++lps;
      if (lp.status != qp::LpStatus::optimal) continue;
      (sgn > 0 ? rd.hi : rd.lo)(j) = lp.x(j);
      rd.points.insert(rd.points.end(), lp.x.data(), lp.x.data() + p_);
    }
  }
}

// Saturated regions: with one output, constant bounds or affine limits on it and law leaves, a
// region whose law is one of the limits needs no leaf of its own: any law L that lies beyond the
// limit on the region's part in a leaf's cell (L >= an upper limit, L <= a lower one) gives the same
// clamped output there. Such parts are "soft" until a node finds its law does not reproduce them.
void Builder::find_saturated() {
  if (!boundary_mode_ || law_.n_output() != 1) return;
  if (law_.clamps_output()) {
    limits_.push_back({Vector::Zero(p_), law_.output_max()(0), true});
    limits_.push_back({Vector::Zero(p_), law_.output_min()(0), false});
  }
  for (const OutputLimit& lim : law_.output_limits()) limits_.push_back({lim.a, lim.b, lim.upper});
  dominance_ = std::make_shared<DominanceCache>();
  dominance_->known.resize(static_cast<std::size_t>(law_.n_regions()));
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
bool Builder::on_mirror(const Vector& a, double b) const {
  if (!law_.mirrored()) return false;
  const double n = a.norm();
  if (!(n > 0) || std::abs(b) > 1e-9 * n) return false;
  const Vector u = a / n;
  return (u - law_.mirror()).lpNorm<Eigen::Infinity>() <= 1e-9 || (u + law_.mirror()).lpNorm<Eigen::Infinity>() <= 1e-9;
}

// Whether a region other than `except` holds x (within the controller's tolerance): the regions
// whose box (widened by 1e-7) holds x, found through the boxes' hierarchy.
bool Builder::covered(const Vector& x, int except) const {
  return boxes_->any(x.data(), 1e-7, [&](int r) { return r != except && law_.contains_stored(r, x.data()); });
}

// Candidate boundary rows (law leaves only): a region row whose neighbour is unknown and beyond whose
// facet (just past an interior point of it) no region lies; find_feasible_rows then proves or refutes
// each. The regions in parallel (each writes its own rows).
void Builder::find_boundary_rows() {
  std::vector<long> lps(static_cast<std::size_t>(workers_), 0);
  pool_->run(static_cast<std::size_t>(law_.n_regions()), [&](int worker, std::size_t ru) {
    const int r = static_cast<int>(ru);
    auto& rd = regions_[ru];
    rd.boundary.assign(rd.plane.size(), 0);
    if (!boundary_mode_ || rd.points.empty()) return;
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
      ++lps[static_cast<std::size_t>(worker)];
      if (lp.status != qp::LpStatus::optimal) {
        rd.boundary[static_cast<std::size_t>(i)] = 2;  // cannot tell: find_feasible_rows settles it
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
      // The steps stay below t/2 so as not to pass another row of the region. Past it, a region other
      // than this one that holds the point still lies beyond the plane: the row is interior.
      for (double d : {1e-8, 1e-6, 1e-4}) {
        if (inside || d * scale <= 0.5 * t) continue;
        inside = covered(x + d * scale * n, r);
      }
      // A facet too thin for the steps (t/2 below 1e-6 x scale, narrower than the slivers that the
      // mpQP leaves out as lower-dimensional may be) may have its neighbour only farther: a candidate
      // that find_feasible_rows settles (2).
      if (!inside) rd.boundary[static_cast<std::size_t>(i)] = 0.5 * t < 1e-6 * scale ? 2 : 1;
    }
  });
  for (long n : lps) lps_ += n;
}

// The boundary rows settled: a candidate row (boundary 1 or 2) is on the boundary of the feasible set
// exactly when its half-space holds on every region. When the law is complete, its regions cover the
// feasible set, a convex set, and a facet with a part on that set's boundary lies in a plane that
// supports it; a facet whose plane some region crosses lies inside, whatever the step beyond it found
// (a thin facet beside a sliver that the partition lacks can make every step land in no region). A
// region refutes a half-space when a ball of half its Chebyshev radius fits in its part beyond the plane
// (reaches_beyond): the regions beyond an interior facet lie wholly beyond it, whereas a region that
// crosses a boundary plane only by a sliver much thinner than itself (rows that the mpQP found
// redundant to within its tolerances) leaves the plane on the boundary, as it should: the sliver is
// lost, not the check on all of the plane. The regions tried are those whose box crosses the plane:
// all of them for a candidate with a facet too thin for the steps (2), else those with a witness
// beyond (the steps found no region just beyond its facet). Rows of a refuted half-space become
// interior rows (boundary 0); the others are boundary rows (1): their half-spaces hold on every region.
void Builder::find_feasible_rows() {
  std::map<std::pair<int, int>, std::size_t> seen;
  std::vector<std::pair<int, int>> cands;
  std::vector<char> thin;  // per candidate: one of its rows is a facet too thin for the steps
  for (const auto& rd : regions_)
    for (std::size_t i = 0; i < rd.boundary.size(); ++i) {
      if (rd.boundary[i] == 0) continue;
      const auto [it, fresh] = seen.emplace(std::make_pair(rd.plane[i], static_cast<int>(rd.sign[i])), cands.size());
      if (fresh) {
        cands.emplace_back(rd.plane[i], rd.sign[i]);
        thin.push_back(0);
      }
      if (rd.boundary[i] == 2) thin[it->second] = 1;
    }
  std::vector<char> valid(cands.size(), 1);
  std::vector<long> lps(static_cast<std::size_t>(workers_), 0);
  pool_->run(cands.size(), [&](int worker, std::size_t h) {
    const auto [pl, sg] = cands[h];
    const Plane& plane = planes_[static_cast<std::size_t>(pl)];
    const Vector a = sg * plane.a;
    const double b = sg * plane.b, slack = kBoundaryStop * (1.0 + std::abs(b));
    const int own = 2 * pl + (sg < 0 ? 1 : 0);
    for (std::size_t r = 0; r < regions_.size(); ++r) {
      const auto& rd = regions_[r];
      // A region without witnesses has no interior (the tree leaves it out): it holds no parameter robustly.
      if (rd.points.empty()) continue;
      double hi = -b;
      for (Index j = 0; j < p_; ++j) hi += a(j) * (a(j) > 0 ? rd.hi(j) : rd.lo(j));
      if (hi <= slack) continue;  // false for an unbounded box
      if (std::find(rd.signed_plane.begin(), rd.signed_plane.end(), own) != rd.signed_plane.end()) continue;  // its row
      bool beyond = thin[h] != 0;
      const double* x = rd.points.data();
      for (std::size_t k = 0; !beyond && k < rd.points.size(); k += static_cast<std::size_t>(p_), x += p_)
        beyond = a.dot(Eigen::Map<const Vector>(x, p_)) - b > slack;
      if (!beyond) continue;
      if (reaches_beyond(static_cast<int>(r), a, b + slack, lps[static_cast<std::size_t>(worker)])) {
        valid[h] = 0;
        return;
      }
    }
  });
  for (long n : lps) lps_ += n;
  std::set<std::pair<int, int>> interior;
  for (std::size_t h = 0; h < cands.size(); ++h)
    if (!valid[h]) interior.insert(cands[h]);
  for (auto& rd : regions_)
    for (std::size_t i = 0; i < rd.boundary.size(); ++i)
      if (rd.boundary[i] != 0) rd.boundary[i] = interior.count({rd.plane[i], rd.sign[i]}) ? 0 : 1;
}

// Whether a ball of half region r's Chebyshev radius fits in its part beyond the plane a'x = level (a of
// unit norm): its centre, when it lies that far beyond, else the Chebyshev ball of that part, capped at
// the region's radius (counted in `lps`). Otherwise unanswered, the region counts as reaching beyond: a
// check that holds may be missed (an answer just beyond the boundary), never one that cuts a region.
bool Builder::reaches_beyond(int r, const Vector& a, double level, long& lps) const {
  const auto& rd = regions_[static_cast<std::size_t>(r)];
  const double need = 0.5 * rd.ball_radius;
  const Eigen::Map<const Vector> centre(rd.points.data(), p_);
  if (a.dot(centre) - level >= need) return true;
  const PwaRegion reg = law_.region(r);
  const Index rows = reg.E.rows();
  Matrix A(rows + 1, p_);
  Vector e(rows + 1);
  A.topRows(rows) = reg.E;
  A.row(rows) = -a.transpose();
  e.head(rows) = reg.e;
  e(rows) = -level;
  const qp::ChebyshevBall ball = qp::chebyshev_ball(A, e, Vector(centre), rd.ball_radius);
  ++lps;
  if (ball.status == qp::LpStatus::infeasible) return false;  // its part beyond is empty
  return ball.status != qp::LpStatus::optimal || ball.radius >= need;
}

// Rows across which the law changes: 1 next to a saturated region, 2 between unsaturated laws or
// towards an unknown neighbour; none on the boundary or on the mirror's plane.
void Builder::mark_law_changes() {
  std::set<int> change_planes;
  for (int r = 0; r < law_.n_regions(); ++r) {
    auto& rd = regions_[static_cast<std::size_t>(r)];
    rd.law_change.assign(rd.plane.size(), 0);
    for (std::size_t i = 0; i < rd.plane.size(); ++i) {
      if (rd.plane[i] < 0 || rd.boundary[i]) continue;
      if (on_mirror(planes_[static_cast<std::size_t>(rd.plane[i])].a, planes_[static_cast<std::size_t>(rd.plane[i])].b))
        continue;  // no parameter lies beyond it
      const int n = law_.neighbour(r, static_cast<Index>(i));
      if (n >= 0 && regions_[static_cast<std::size_t>(n)].law == rd.law) continue;
      const bool saturated = rd.limit >= 0 || (n >= 0 && regions_[static_cast<std::size_t>(n)].limit >= 0);
      rd.law_change[i] = saturated ? 1 : 2;
      change_planes.insert(rd.plane[i]);
    }
  }
  n_change_planes_ = static_cast<long>(change_planes.size());
}

}  // namespace empc::explicit_::detail
