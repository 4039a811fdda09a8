// The side of a region's part in a node's cell with respect to a plane (tree_builder.hpp): known
// without LP (a row of the region on the plane, or its box on one side), "both" for sure from two
// witnesses on opposite sides, else estimated from the witnesses while scoring and settled exactly by
// one or two LPs over the part for the shortlisted planes.
#include <algorithm>
#include <cmath>

#include "empc/qp/lp_solver.hpp"
#include "explicit/tree_builder.hpp"

namespace empc::explicit_::detail {

// The part's rows: its region's and those of the cell's planes that cut it, built on first use.
void Builder::ensure_matrix(Part& part) const {
  if (part.lp.empty()) part.lp = region_table(part.region, part.cuts);
}

qp::LpTable Builder::region_table(int r, const std::vector<std::pair<int, int>>& cuts) const {
  const Index rows = law_.region_rows(r);
  const auto first = static_cast<std::size_t>(law_.start_table()[static_cast<std::size_t>(r)]);
  const double* E = law_.E_table().data() + first * static_cast<std::size_t>(p_);  // row-major
  const double* e = law_.e_table().data() + first;
  const auto cells = static_cast<Index>(cuts.size());
  thread_local Matrix A;
  thread_local Vector b;
  A.resize(rows + cells, p_);
  b.resize(rows + cells);
  for (Index i = 0; i < rows; ++i) {
    for (Index j = 0; j < p_; ++j) A(i, j) = E[i * p_ + j];
    b(i) = e[i];
  }
  for (Index k = 0; k < cells; ++k) {
    const auto [pl, sg] = cuts[static_cast<std::size_t>(k)];
    put_row(A, b, rows + k, pl, sg, 0.0);
  }
  return qp::LpTable(A, b);
}

const qp::LpResult& Builder::solve_part(Part& part, const Vector& c, const qp::LpSettings& ls) const {
  ensure_matrix(part);
  const qp::LpResult& res = solve_shared_part(part, c, ls);
  if (res.status == qp::LpStatus::optimal && res.basis.size() == static_cast<std::size_t>(p_))
    add_start(part, res.basis.data(), res.x.data());
  return res;
}

const qp::LpResult& Builder::solve_shared_part(const Part& part, const Vector& c, const qp::LpSettings& ls) const {
  thread_local qp::LpResult res;
  thread_local std::vector<int> rows;
  // From the stored vertex of least cost (each is one of this part: a child keeps those on its side),
  // else from the first witness.
  const auto p = static_cast<std::size_t>(p_);
  const std::size_t n = part.start_rows.size() / p;
  std::size_t best = n;
  double least = INFINITY;
  for (std::size_t k = 0; k < n; ++k) {
    const double v = c.dot(Eigen::Map<const Vector>(part.start_points.data() + k * p, p_));
    if (v < least) least = v, best = k;
  }
  rows.clear();
  if (best < n)
    rows.assign(part.start_rows.begin() + static_cast<std::ptrdiff_t>(best * p),
                part.start_rows.begin() + static_cast<std::ptrdiff_t>((best + 1) * p));
  qp::LpSettings settings = ls;
  settings.duals = false;  // never read here
  qp::solve_lp(part.lp, c, Eigen::Map<const Vector>(part.points.data(), p_), rows, res, settings);
  return res;
}

void Builder::add_start(Part& part, const int* rows, const double* point) const {
  const auto p = static_cast<std::size_t>(p_);
  for (std::size_t k = 0; k < part.start_rows.size(); k += p)
    if (std::equal(rows, rows + p, part.start_rows.begin() + static_cast<std::ptrdiff_t>(k))) return;  // known
  if (part.start_rows.size() >= kStarts * p) {
    part.start_rows.erase(part.start_rows.begin(), part.start_rows.begin() + static_cast<std::ptrdiff_t>(p));
    part.start_points.erase(part.start_points.begin(), part.start_points.begin() + static_cast<std::ptrdiff_t>(p));
  }
  part.start_rows.insert(part.start_rows.end(), rows, rows + p);
  part.start_points.insert(part.start_points.end(), point, point + p);
}

void Builder::put_row(Matrix& A, Vector& b, Index k, int pl, double sg, double slack) const {
  const Plane& plane = planes_[static_cast<std::size_t>(pl)];
  A.row(k) = sg * plane.a.transpose();
  b(k) = sg * plane.b + slack;
}

// Side known without LP or witnesses: a row of the region on the plane, or the box. 0: unknown.
int Builder::known_side(const Part& part, int pl) const {
  const auto& rd = regions_[static_cast<std::size_t>(part.region)];
  // The rows: a pass without branches over the signed plane ids (side_true + 1 for a'x >= b).
  int row = 0;
  const int* sp = rd.signed_plane.data();
  const std::size_t n = rd.signed_plane.size();
  for (std::size_t i = 0; i < n; ++i) row |= (sp[i] >> 1) == pl ? 1 + (sp[i] & 1) : 0;
  if (row) return row == 1 ? side_true : row == 2 ? side_false : 0;  // 3: rows on both sides, left to LP
  const Plane& plane = planes_[static_cast<std::size_t>(pl)];
  double lo = -plane.b, hi = -plane.b;
  if (rd.finite_box) {  // a'x - b over the box: a'centre - b -+ |a|'radius
    double mid = -plane.b, half = 0.0;
    for (Index j = 0; j < p_; ++j) {
      mid += plane.a(j) * rd.centre(j);
      half += plane.abs_a(j) * rd.radius(j);
    }
    lo = mid - half;
    hi = mid + half;
  } else {
    for (Index j = 0; j < p_; ++j) {
      const double a = plane.a(j);
      if (a == 0) continue;
      lo += a * (a > 0 ? rd.lo(j) : rd.hi(j));
      hi += a * (a > 0 ? rd.hi(j) : rd.lo(j));
    }
  }
  if (hi <= s_.tolerance) return side_true;  // also false for NaN / unbounded boxes
  if (lo >= -s_.tolerance) return side_false;
  return 0;
}

// Signed distances of the witnesses: min and max of a'x - b.
void Builder::witness_range(const Part& part, const Plane& plane, double& lo, double& hi) const {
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

int Builder::estimated_side(const Part& part, int pl) const {
  if (const int k = known_side(part, pl)) return k;
  double lo = 0, hi = 0;
  witness_range(part, planes_[static_cast<std::size_t>(pl)], lo, hi);
  if (lo < -s_.tolerance && hi > s_.tolerance) return side_both;
  return hi <= s_.tolerance ? side_true : side_false;
}

Classified Builder::exact_side(Part& part, int pl, long& lps) const {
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
  // An ancestor's part that lay on one side says that this subset of it does not reach the other: that
  // LP is skipped (the one towards the side it lies on may still find a deeper witness).
  int settled = 0;
  for (const auto& [q, side] : part.settled)
    if (q == pl) settled = side;
  bool reaches_false = hi > s_.tolerance, reaches_true = lo < -s_.tolerance;
  if ((settled == side_true && reaches_false) || (settled == side_false && reaches_true)) settled = 0;
  if (settled == side_true && reaches_true) {
    out.side = side_true;
    return out;
  }
  if (settled == side_false && reaches_false) {
    out.side = side_false;
    return out;
  }
  if (!reaches_false && settled != side_true) {  // does the part cross into a'x > b?
    thread_local Vector minus_a;
    minus_a = -plane.a;
    const qp::LpResult& lp = solve_part(part, minus_a);
    ++lps;
    if (lp.status != qp::LpStatus::optimal) {
      reaches_false = true;  // cannot tell: both sides is always safe
    } else if (-lp.objective > plane.b + s_.tolerance) {
      reaches_false = true;
      out.extra_false.assign(lp.x.data(), lp.x.data() + p_);
      out.basis_false = lp.basis;
    }
  }
  if (!reaches_true && settled != side_false) {
    const qp::LpResult& lp = solve_part(part, plane.a);
    ++lps;
    if (lp.status != qp::LpStatus::optimal) {
      reaches_true = true;
    } else if (lp.objective < plane.b - s_.tolerance) {
      reaches_true = true;
      out.extra_true.assign(lp.x.data(), lp.x.data() + p_);
      out.basis_true = lp.basis;
    }
  }
  // A part within the tolerance of the plane on both sides (a sliver along it) goes to both.
  out.side = (reaches_true ? side_true : 0) | (reaches_false ? side_false : 0);
  if (out.side == 0) out.side = side_both;
  if (out.side != side_both && settled == 0) part.settled.emplace_back(pl, out.side);
  return out;
}

}  // namespace empc::explicit_::detail
