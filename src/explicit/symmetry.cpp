#include "empc/explicit/symmetry.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::explicit_ {
namespace {

// A region reaching at most kTouch x its scale beyond the mirror's plane counts as on one side: its
// part beyond is thinner than the controller's tolerance (1e-9) for scales up to 1000.
constexpr double kTouch = 1e-12;

bool close(double a, double b, double tol) {
  return std::abs(a - b) <= tol * (1.0 + std::max(std::abs(a), std::abs(b)));
}

// What the checks and the cut need of every region: its rows, a point inside and its extent.
struct RegionGeometry {
  PwaRegion region;
  Vector center;
  double radius = 0.0;
  Vector lo, hi;  // bounding box (from the LPs along the axes)
  double scale = 1.0;
};

class Symmetry {
public:
  Symmetry(const ExplicitController& law, const SymmetrySettings& s) : law_(law), s_(s), p_(law.n_parameter()) {}

  long lps() const { return lps_; }

  // The rows, law and Chebyshev centre of region r (one LP, on first use); false (with reason_) when
  // the region has no interior.
  bool centre(int r) {
    RegionGeometry& g = geo_[static_cast<std::size_t>(r)];
    if (g.center.size() > 0) return true;
    const qp::ChebyshevBall ball = qp::chebyshev_ball(g.region.E, g.region.e);
    ++lps_;
    // (A sliver's ball can come out of radius 0 to rounding; a centre its rows hold within the
    // tolerance serves.)
    if (ball.status != qp::LpStatus::optimal ||
        !(ball.radius > 0 || (g.region.E * ball.center - g.region.e).maxCoeff() <= s_.tolerance)) {
      reason_ = fmt::format("region {} has no interior point", r);
      return false;
    }
    g.center = ball.center;
    g.radius = ball.radius;
    return true;
  }

  // The bounding boxes (2 p LPs per region), needed only once the law is known to be symmetric.
  bool boxes() {
    for (int r = 0; r < static_cast<int>(geo_.size()); ++r) {
      if (!centre(r)) return false;
      RegionGeometry& g = geo_[static_cast<std::size_t>(r)];
      g.lo = g.center;
      g.hi = g.center;
      for (Index j = 0; j < p_; ++j)
        for (int sg : {-1, 1}) {
          Vector c = Vector::Zero(p_);
          c(j) = -sg;
          const qp::LpResult lp = qp::solve_lp(c, g.region.E, g.region.e, g.center);
          ++lps_;
          const double v = lp.status == qp::LpStatus::optimal ? lp.x(j) : sg * INFINITY;
          (sg > 0 ? g.hi : g.lo)(j) = v;
        }
      g.scale = 1.0 + std::max(g.lo.lpNorm<Eigen::Infinity>(), g.hi.lpNorm<Eigen::Infinity>());
      if (!std::isfinite(g.scale)) {
        reason_ = fmt::format("region {} is unbounded", r);
        return false;
      }
    }
    return true;
  }

  // Every region paired with its mirror image (rows and law), and odd clamps.
  bool check() {
    if (law_.mirrored()) return fail("the controller is already one half of a point-symmetric law");
    const std::string fault = ExplicitController::odd_clamps_fault(law_.clamps_output(), law_.output_min(),
                                                                   law_.output_max(), law_.output_limits());
    if (!fault.empty()) return fail(fault);
    // Candidates by the constant term of the first output, which the mirror image negates (laws
    // first: a law that is not odd fails at once, before any LP).
    const int R = static_cast<int>(law_.n_regions());
    geo_.resize(static_cast<std::size_t>(R));
    for (int r = 0; r < R; ++r) geo_[static_cast<std::size_t>(r)].region = law_.region(r);
    std::vector<int> order(static_cast<std::size_t>(R));
    std::iota(order.begin(), order.end(), 0);
    auto k0 = [&](int r) { return geo_[static_cast<std::size_t>(r)].region.k(0); };
    std::sort(order.begin(), order.end(), [&](int a, int b) { return k0(a) < k0(b) || (k0(a) == k0(b) && a < b); });
    std::vector<double> keys;
    for (int r : order) keys.push_back(k0(r));
    for (int r = 0; r < R; ++r) {
      const double target = -k0(r);
      const double slack = 2.0 * s_.tolerance * (1.0 + std::abs(target));  // wider than close(): it decides
      auto it = std::lower_bound(keys.begin(), keys.end(), target - slack);
      bool found = false;
      for (; it != keys.end() && *it <= target + slack && !found; ++it) {
        const int s = order[static_cast<std::size_t>(it - keys.begin())];
        if (!same_law_mirrored(r, s)) continue;
        if (!centre(r)) return false;
        found = mirror_of(r, s);
      }
      if (!found)
        return fail(
            fmt::format("region {} has no mirror image: no region holds -theta for its centre theta with "
                        "the same rows mirrored and the law negated",
                        r));
    }
    return true;
  }

  // Whether region s has the mirrored law of region r: the same K, the opposite k.
  bool same_law_mirrored(int r, int s) const {
    const PwaRegion& a = geo_[static_cast<std::size_t>(r)].region;
    const PwaRegion& b = geo_[static_cast<std::size_t>(s)].region;
    for (Index i = 0; i < a.K.rows(); ++i) {
      if (!close(a.k(i), -b.k(i), s_.tolerance)) return false;
      for (Index j = 0; j < p_; ++j)
        if (!close(a.K(i, j), b.K(i, j), s_.tolerance)) return false;
    }
    return true;
  }

  // Whether region s (with the mirrored law) is the mirror image of region r (its centre known).
  bool mirror_of(int r, int s) {
    const RegionGeometry& a = geo_[static_cast<std::size_t>(r)];
    const RegionGeometry& b = geo_[static_cast<std::size_t>(s)];
    const double tol = s_.tolerance;
    const Vector m = -a.center;
    if (!law_.contains_stored(s, m.data())) return false;
    // Each row (a_i, b_i) of r mirrors to (-a_i, b_i), which must be a row of s (rows compared as
    // unit vectors with scaled offsets) or hold on all of s (an LP): the minimal descriptions of a
    // sliver and of its mirror image can differ by a row that is redundant in one to rounding. (Every
    // region is checked against its image, so the rows of s are held to r's in turn.)
    for (Index i = 0; i < a.region.E.rows(); ++i) {
      const double na = a.region.E.row(i).norm();
      if (!(na > 0)) return false;
      bool match = false;
      for (Index k = 0; k < b.region.E.rows() && !match; ++k) {
        const double nb = b.region.E.row(k).norm();
        if (!(nb > 0)) continue;
        match = close(a.region.e(i) / na, b.region.e(k) / nb, tol);
        for (Index j = 0; j < p_ && match; ++j) match = std::abs(a.region.E(i, j) / na + b.region.E(k, j) / nb) <= tol;
      }
      if (!match && !holds_on(s, Vector(-a.region.E.row(i).transpose() / na), a.region.e(i) / na)) return false;
    }
    return true;
  }

  // Whether c'theta <= d on all of region s (within the tolerance): an LP over its rows.
  bool holds_on(int s, const Vector& c, double d) {
    if (!centre(s)) return false;
    const RegionGeometry& g = geo_[static_cast<std::size_t>(s)];
    const qp::LpResult lp = qp::solve_lp(-c, g.region.E, g.region.e, g.center);
    ++lps_;
    return lp.status == qp::LpStatus::optimal && -lp.objective <= d + s_.tolerance * (1.0 + std::abs(d));
  }

  // Range of c'theta over region r: the box first, the LPs only when the box straddles.
  void range(int r, const Vector& c, double& mn, double& mx) {
    const RegionGeometry& g = geo_[static_cast<std::size_t>(r)];
    mn = 0;
    mx = 0;
    for (Index j = 0; j < p_; ++j) {
      mn += std::min(c(j) * g.lo(j), c(j) * g.hi(j));
      mx += std::max(c(j) * g.lo(j), c(j) * g.hi(j));
    }
    const double margin = 1e-6 * g.scale;
    if (mx < -margin || mn > margin) return;  // on one side with room: the box's range will do
    int axes = 0;
    for (Index j = 0; j < p_; ++j) axes += c(j) != 0 ? 1 : 0;
    if (axes == 1) return;  // along an axis the box's range is exact
    const qp::LpResult lo = qp::solve_lp(c, g.region.E, g.region.e, g.center);
    const qp::LpResult hi = qp::solve_lp(-c, g.region.E, g.region.e, g.center);
    lps_ += 2;
    if (lo.status == qp::LpStatus::optimal) mn = lo.objective;
    if (hi.status == qp::LpStatus::optimal) mx = -hi.objective;
  }

  // Regions that c cuts, or -1 when a region lies within a sliver of the boundary (a part thinner
  // than 1e-6 of its scale on one side): such a boundary is not used.
  long cuts(const Vector& c, std::vector<double>* mins = nullptr, std::vector<double>* maxs = nullptr) {
    long n = 0;
    for (int r = 0; r < static_cast<int>(geo_.size()); ++r) {
      double mn = 0, mx = 0;
      range(r, c, mn, mx);
      const double s = geo_[static_cast<std::size_t>(r)].scale, thin = 1e-6 * s, touch = kTouch * s;
      if ((mn < -touch && mn > -thin && mx > touch) || (mx > touch && mx < thin && mn < -touch)) return -1;
      if (mn < -touch && mx > touch) ++n;
      if (mins) mins->push_back(mn);
      if (maxs) maxs->push_back(mx);
    }
    return n;
  }

  // The boundary: the axis or random direction cutting the fewest regions (axes first on ties).
  Vector choose() {
    std::mt19937 gen(s_.seed);
    std::normal_distribution<double> normal;
    long best = -1;
    Vector best_c;
    for (int t = 0; t < static_cast<int>(p_) + std::max(0, s_.random_directions); ++t) {
      Vector c = Vector::Zero(p_);
      if (t < static_cast<int>(p_)) {
        c(t) = 1.0;
      } else {
        // Alternately a random direction and a perturbation of the best one so far.
        const bool local = best >= 0 && (t - p_) % 2 == 1;
        for (Index j = 0; j < p_; ++j) c(j) = (local ? best_c(j) : 0.0) + (local ? 0.2 : 1.0) * normal(gen);
        if (!(c.norm() > 0)) continue;
        c.normalize();
      }
      const long n = cuts(c);
      if (n >= 0 && (best < 0 || n < best)) {
        best = n;
        best_c = c;
      }
    }
    return best_c;
  }

  ExplicitController half(const Vector& c, SymmetryReport& rep) {
    std::vector<double> mins, maxs;
    rep.cut_regions = cuts(c, &mins, &maxs);
    const int R = static_cast<int>(geo_.size());
    std::vector<int> index(static_cast<std::size_t>(R), -1);
    std::vector<PwaRegion> out;
    std::vector<int> origin;
    for (int r = 0; r < R; ++r) {
      const auto ru = static_cast<std::size_t>(r);
      const double touch = kTouch * geo_[ru].scale;
      if (mins[ru] >= -touch) continue;  // in the other half
      index[ru] = static_cast<int>(out.size());
      origin.push_back(r);
      PwaRegion reg = geo_[ru].region;
      if (maxs[ru] > touch) reg = cut(reg, c);
      out.push_back(std::move(reg));
    }
    for (auto& reg : out)
      for (int& n : reg.neighbours)
        if (n >= 0) n = index[static_cast<std::size_t>(n)];
    ExplicitController h(out, p_, law_.n_output());
    h.set_complete(law_.complete());  // the half of a convex set, cut by a plane: convex
    if (law_.clamps_output()) h.set_output_bounds(law_.output_min(), law_.output_max());
    h.set_output_limits(law_.output_limits());
    h.set_max_walk_steps(law_.max_walk_steps());
    h.set_mirror(c);
    return h;
  }

  // The part of a region in c'theta <= 0: its rows that stay facets, and the boundary row.
  PwaRegion cut(const PwaRegion& reg, const Vector& c) {
    const Index rows = reg.E.rows();
    Matrix A(rows + 1, p_);
    Vector b(rows + 1);
    A.topRows(rows) = reg.E;
    A.row(rows) = c.transpose();
    b.head(rows) = reg.e;
    b(rows) = 0.0;
    std::vector<Index> keep;
    std::vector<char> dropped(static_cast<std::size_t>(rows), 0);
    for (Index i = 0; i < rows; ++i) {
      // Row i stays unless the rows still kept (a row already dropped cannot vouch for another: two
      // duplicates would drop each other) and the boundary bound a'theta by b_i already.
      Matrix Ai(rows, p_);
      Vector bi(rows);
      Index k = 0;
      for (Index j = 0; j <= rows; ++j) {
        if (j == i || (j < rows && dropped[static_cast<std::size_t>(j)])) continue;
        Ai.row(k) = A.row(j);
        bi(k) = b(j);
        ++k;
      }
      Vector obj = -reg.E.row(i).transpose();
      const qp::LpResult lp = qp::solve_lp(obj, Ai.topRows(k), bi.head(k));
      ++lps_;
      const bool redundant =
          lp.status == qp::LpStatus::optimal && -lp.objective <= reg.e(i) + 1e-10 * (1.0 + std::abs(reg.e(i)));
      if (redundant)
        dropped[static_cast<std::size_t>(i)] = 1;
      else
        keep.push_back(i);
    }
    PwaRegion out;
    out.K = reg.K;
    out.k = reg.k;
    out.E.resize(static_cast<Index>(keep.size()) + 1, p_);
    out.e.resize(static_cast<Index>(keep.size()) + 1);
    for (std::size_t k = 0; k < keep.size(); ++k) {
      out.E.row(static_cast<Index>(k)) = reg.E.row(keep[k]);
      out.e(static_cast<Index>(k)) = reg.e(keep[k]);
      out.neighbours.push_back(reg.neighbours.empty() ? -1 : reg.neighbours[static_cast<std::size_t>(keep[k])]);
    }
    out.E.row(static_cast<Index>(keep.size())) = c.transpose();
    out.e(static_cast<Index>(keep.size())) = 0.0;
    out.neighbours.push_back(-1);  // beyond it: the mirrored half
    return out;
  }

  const std::string& reason() const { return reason_; }

private:
  bool fail(std::string why) {
    reason_ = std::move(why);
    return false;
  }

  const ExplicitController& law_;
  const SymmetrySettings& s_;
  Index p_;
  std::vector<RegionGeometry> geo_;
  std::string reason_;
  long lps_ = 0;
};

void check_settings(const SymmetrySettings& s) {
  require(s.tolerance > 0 && s.tolerance < 1, "symmetry: tolerance must be in (0, 1)");
  require(s.random_directions >= 0, "symmetry: random_directions must be >= 0");
}

}  // namespace

bool is_point_symmetric(const ExplicitController& law, std::string* reason, const SymmetrySettings& settings) {
  check_settings(settings);
  Symmetry sym(law, settings);
  const bool ok = law.n_regions() > 0 && sym.check();
  if (reason) *reason = law.n_regions() == 0 ? "the controller has no region" : sym.reason();
  return ok;
}

ExplicitController symmetric_half(const ExplicitController& law, const SymmetrySettings& settings,
                                  SymmetryReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  check_settings(settings);
  require(law.n_regions() > 0, "symmetric_half: the controller has no region");
  Symmetry sym(law, settings);
  if (!sym.check()) throw Error("symmetric_half: the law is not point symmetric: " + sym.reason());
  SymmetryReport rep;
  rep.regions_before = static_cast<long>(law.n_regions());
  if (!sym.boxes()) throw Error("symmetric_half: " + sym.reason());
  const Vector c = sym.choose();
  if (c.size() == 0)
    throw Error("symmetric_half: every candidate boundary passes within a sliver of some region (none is used)");
  ExplicitController out = sym.half(c, rep);
  rep.symmetric = true;
  rep.normal = c;
  rep.regions_after = static_cast<long>(out.n_regions());
  rep.lps = sym.lps();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;
  return out;
}

}  // namespace empc::explicit_
