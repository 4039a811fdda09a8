// Leaves of the search tree (tree_builder.hpp): region leaves, and law leaves with their law and
// their boundary checks.
//
// A leaf with one law needs, for a complete partition, only the rows of the feasible set's boundary
// that cross its cell: if theta is in the cell and satisfies them, theta is in the feasible set (a
// segment from a feasible point of the cell to an infeasible one would leave the feasible set
// through a boundary facet inside the cell, whose row theta violates), hence in a region of that law.
// A boundary row is a region row whose neighbour is unknown and whose half-space holds on every region
// (tree_prepare.cpp, find_feasible_rows); a leaf keeps the rows whose facet its parts reach, less those
// that its cell and its other rows imply (also with the leaf tolerance on them, see prune_checks).
// A leaf whose path and checks make too many tests splits its checks between two children
// (check_split_plane).
#include <algorithm>
#include <cmath>
#include <mutex>

#include "empc/qp/lp_solver.hpp"
#include "explicit/tree_builder.hpp"

namespace empc::explicit_::detail {

// ---- The law of a law leaf.

// Whether the law of region `lr` gives part's clamped output on all of the part: beyond its limit.
// Settled on all of the part's region first, once per region and law (cached for every builder
// copy): a law beyond the limit on the region is so on each part of it.
bool Builder::dominates(int lr, Part& part, long& lps) const {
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
  qp::LpSettings ls;
  ls.objective_limit = -(d0 + 2 * tol);  // a point below -tol answers no
  const int law = regions_[static_cast<std::size_t>(lr)].law;
  DominanceCache& cache = *dominance_;
  auto& known = cache.known[static_cast<std::size_t>(part.region)];
  signed char state = -1;
  {
    const std::lock_guard<std::mutex> lock(cache.mutex);
    for (const auto& [l, st] : known)
      if (l == law) state = st;
  }
  if (state < 0) {
    thread_local qp::LpResult res;
    qp::solve_lp(region_table(part.region), d, Eigen::Map<const Vector>(rd.points.data(), p_), res, ls);
    state = res.status == qp::LpStatus::optimal && res.objective + d0 >= -tol ? 1 : 0;
    const std::lock_guard<std::mutex> lock(cache.mutex);
    // Two threads may have solved it at once (the same answer): it is counted once, by the one that
    // stores it, so the count does not depend on the threads' timing.
    const bool stored = std::any_of(known.begin(), known.end(), [&](const auto& e) { return e.first == law; });
    if (!stored) {
      known.emplace_back(law, state);
      ++lps;
    }
  }
  if (state == 1) return true;
  if (part.cuts.empty()) return false;  // the part is the region
  const qp::LpResult& lp = solve_part(part, d, ls);
  ++lps;
  return lp.status == qp::LpStatus::optimal && lp.objective + d0 >= -tol;
}

// The law region of a law leaf for `parts` when one exists (every part has its law, or is a soft
// part that it dominates), else -1 after marking the soft parts it fails on as hard.
int Builder::leaf_law_for(std::vector<Part>& parts) {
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
  std::vector<char> fails(parts.size());
  std::vector<long> lps(static_cast<std::size_t>(workers_), 0);
  int found = -1;
  for (int c : cands) {
    const int law = regions_[static_cast<std::size_t>(c)].law;
    // The parts of other laws, each settled by one thread (its LP matrix is its own).
    pool_->run(parts.size(), [&](int worker, std::size_t k) {
      Part& part = parts[k];
      fails[k] = regions_[static_cast<std::size_t>(part.region)].law != law &&
                 (!soft(part) || !dominates(c, part, lps[static_cast<std::size_t>(worker)]));
    });
    bool ok = true;
    for (std::size_t k = 0; k < parts.size(); ++k) {
      if (!fails[k]) continue;
      ok = false;
      if (cands.size() == 1 && soft(parts[k])) parts[k].hard = true;
    }
    if (ok) {
      found = c;
      break;
    }
  }
  for (long n : lps) lps_ += n;
  if (found < 0 && cands.size() > 1)
    for (auto& part : parts) part.hard = true;
  return found;
}

// ---- The leaves.

int Builder::push_leaf(std::vector<int> regions, int law_region, std::vector<int> checks, const double* point) {
  tree_.leaf_regions.push_back(std::move(regions));
  tree_.leaf_law.push_back(law_region);
  tree_.leaf_checks.push_back(std::move(checks));
  leaf_task_.push_back(-1);
  if (point)
    leaf_point_.insert(leaf_point_.end(), point, point + p_);
  else
    leaf_point_.insert(leaf_point_.end(), static_cast<std::size_t>(p_), std::numeric_limits<double>::quiet_NaN());
  return -static_cast<int>(tree_.leaf_regions.size());
}

int Builder::region_leaf(const std::vector<Part>& parts) {
  std::vector<int> regions;
  for (const auto& part : parts) regions.push_back(part.region);
  std::sort(regions.begin(), regions.end());
  return push_leaf(std::move(regions), -1, {});
}

int Builder::law_leaf(int rep, const std::vector<CheckRow>& rows, const std::vector<Part>& parts) {
  std::vector<int> checks;
  // The builder's plane numbers, in the rows' order: assemble_from() numbers and sorts them.
  for (const CheckRow& c : rows) checks.push_back(2 * c.plane + (c.sg > 0 ? 0 : 1));
  return push_leaf({}, rep, std::move(checks), parts.empty() ? nullptr : parts.front().points.data());
}

// ---- A law leaf's checks.

// Boundary rows whose facet the leaf's parts reach, less those the cell and the others imply. A row
// is reached when the maximum over a part that has it of sg a'x is within tol of sg b: a witness
// shows it, else an LP over the part, unless one LP over the cell and the feasible half-spaces (in
// which the union of the parts lies) shows that no part reaches it. The rows are settled in
// parallel, each by one thread trying its parts in order; the checks come in the order of the
// first part and row that reaches them, as a scan of the parts would find them.
std::vector<CheckRow> Builder::leaf_checks(std::vector<Part>& parts) {
  struct Row {
    int plane = 0;
    double sg = 1;
    std::vector<std::pair<int, int>> at;  // (part, row of its region) that have it, in scan order
    std::pair<int, int> first{-1, -1};    // the first that reaches it
    Vector point;
  };
  std::vector<Row> rows;
  std::vector<std::pair<int, double>> feasible;  // their half-spaces, which hold on every region
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const auto& rd = regions_[static_cast<std::size_t>(parts[k].region)];
    for (std::size_t i = 0; i < rd.plane.size(); ++i) {
      if (!rd.boundary[i]) continue;
      const int pl = rd.plane[i];
      const double sg = rd.sign[i];
      auto it = std::find_if(rows.begin(), rows.end(), [&](const Row& r) { return r.plane == pl && r.sg == sg; });
      if (it == rows.end()) {
        rows.push_back({pl, sg, {}, {-1, -1}, Vector()});
        it = rows.end() - 1;
        feasible.emplace_back(pl, sg);
      }
      it->at.emplace_back(static_cast<int>(k), static_cast<int>(i));
    }
  }
  if (rows.empty()) return {};
  for (auto& part : parts) ensure_matrix(part);  // before the threads share the parts
  const std::pair<Matrix, Vector> cell = feasible_cell(feasible);
  const qp::LpTable cell_table(cell.first, cell.second);  // scaled once for every row's LP
  const Vector start = Eigen::Map<const Vector>(parts.front().points.data(), p_);
  // The witness of `part` that comes nearest `row`'s facet: how far beyond it lies (sg a'x - sg b,
  // negative inside) and the point.
  const auto nearest = [&](const Row& row, const Part& part) {
    const Plane& plane = planes_[static_cast<std::size_t>(row.plane)];
    double best = -INFINITY;
    const double* arg = part.points.data();
    const double* x = part.points.data();
    for (std::size_t j = 0; j < part.points.size(); j += static_cast<std::size_t>(p_), x += p_) {
      double v = -plane.b;
      for (Index l = 0; l < p_; ++l) v += plane.a(l) * x[l];
      if (row.sg * v > best) best = row.sg * v, arg = x;
    }
    return std::pair<double, const double*>(best, arg);
  };
  const auto facet_tol = [&](const Row& row) {
    return 1e-9 * (1.0 + std::abs(planes_[static_cast<std::size_t>(row.plane)].b));
  };
  // The cell LPs start at the optimum (a vertex, or a point of a face) of one of them, solved first here without an
  // objective limit: that of the first row whose first part's witnesses do not reach it (the same for any number of
  // threads). Its answer is that row's.
  std::vector<int> seed;
  Vector seed_point = start;
  std::size_t seeded = rows.size();
  int seed_status = 0;  // of row `seeded`: 1 no part reaches it, 2 the parts' LPs decide
  for (std::size_t r = 0; r < rows.size() && seeded == rows.size(); ++r) {
    const Row& row = rows[r];
    if (nearest(row, parts[static_cast<std::size_t>(row.at.front().first)]).first >= -facet_tol(row)) continue;
    const Plane& plane = planes_[static_cast<std::size_t>(row.plane)];
    thread_local qp::LpResult lp;
    qp::solve_lp(cell_table, Vector(-row.sg * plane.a), start, lp);
    ++lps_;
    seeded = r;
    seed_status = lp.status == qp::LpStatus::optimal && -lp.objective < row.sg * plane.b - facet_tol(row) ? 1 : 2;
    if (lp.status == qp::LpStatus::optimal) seed = lp.basis, seed_point = lp.x;
  }
  std::vector<long> lps(static_cast<std::size_t>(workers_), 0);
  pool_->run(rows.size(), [&](int worker, std::size_t r) {
    Row& row = rows[r];
    const Plane& plane = planes_[static_cast<std::size_t>(row.plane)];
    const double sg = row.sg, tol = facet_tol(row);
    long& n = lps[static_cast<std::size_t>(worker)];
    const Vector c = -sg * plane.a;
    qp::LpSettings ls;
    ls.objective_limit = -(sg * plane.b - tol);  // a point within tol of the facet answers yes
    ls.duals = false;
    bool filtered = false;
    if (r == seeded) {
      if (seed_status == 1) return;  // no part reaches it
      filtered = true;
    }
    for (const auto& [k, i] : row.at) {
      const Part& part = parts[static_cast<std::size_t>(k)];
      const auto [best, arg] = nearest(row, part);
      if (best >= -tol) {
        row.first = {k, i};
        row.point = Eigen::Map<const Vector>(arg, p_);
        return;
      }
      if (!filtered) {
        filtered = true;
        thread_local qp::LpResult lp;
        qp::solve_lp(cell_table, c, seed_point, seed, lp, ls);
        ++n;
        if (lp.status == qp::LpStatus::optimal && -lp.objective < sg * plane.b - tol) return;  // no part reaches it
      }
      const qp::LpResult& lp = solve_shared_part(part, c, ls);  // other rows' threads may solve it too
      ++n;
      if (lp.status == qp::LpStatus::optimal && -lp.objective < sg * plane.b - tol) continue;  // this part does not
      row.first = {k, i};
      // Reached, or the LP cannot tell: checking it is always safe.
      const bool answered = lp.status == qp::LpStatus::optimal || lp.status == qp::LpStatus::objective_limit;
      row.point = answered ? lp.x : Vector(Eigen::Map<const Vector>(part.points.data(), p_));
      return;
    }
  });
  for (long n : lps) lps_ += n;
  std::vector<const Row*> reached;
  for (const Row& row : rows)
    if (row.first.first >= 0) reached.push_back(&row);
  std::sort(reached.begin(), reached.end(), [](const Row* a, const Row* b) { return a->first < b->first; });
  std::vector<CheckRow> checks;
  for (const Row* row : reached) checks.push_back({row->plane, row->sg, row->point});
  if (s_.prune_checks) prune_checks(parts, checks);
  return checks;
}

// The rows of the cell (each relaxed by the tolerance) and of the feasible half-spaces `rows`
// (relaxed by kFeasibleSlack): a polyhedron that holds every part of the node.
std::pair<Matrix, Vector> Builder::feasible_cell(const std::vector<std::pair<int, double>>& rows) const {
  const auto cells = static_cast<Index>(path_.size()), nr = static_cast<Index>(rows.size());
  Matrix A(cells + nr, p_);
  Vector b(cells + nr);
  for (Index k = 0; k < cells; ++k) {
    const auto [q, sg] = path_[static_cast<std::size_t>(k)];
    put_row(A, b, k, q, sg, s_.tolerance);
  }
  for (Index k = 0; k < nr; ++k) {
    const auto [q, sg] = rows[static_cast<std::size_t>(k)];
    put_row(A, b, cells + k, q, sg, kFeasibleSlack * (1.0 + std::abs(planes_[static_cast<std::size_t>(q)].b)));
  }
  return {std::move(A), std::move(b)};
}

// Drops the checks that the cell and the other checks imply (one LP each: the maximum of the row
// over the cell and the remaining checks, all checks with the leaf tolerance added, is at most its
// offset plus that tolerance). A facet that the parts reach only along a lower-dimensional face (a
// ridge on the cell's boundary) is such a check. The leaf accepts the same parameters as before.
void Builder::prune_checks(const std::vector<Part>& parts, std::vector<CheckRow>& checks) {
  const auto n = static_cast<Index>(checks.size());
  if (n < 2 || parts.empty()) return;
  const auto cells = static_cast<Index>(path_.size());
  Matrix A(cells + n, p_);
  Vector b(cells + n);
  for (Index k = 0; k < cells; ++k) {
    const auto [pl, sg] = path_[static_cast<std::size_t>(k)];
    put_row(A, b, k, pl, sg, 0.0);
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
    // A point beyond bk + 1e-7 (1 + |bk|) answers "not implied" (far beyond what the LP's feasibility
    // tolerance could add to the maximum): the LP stops there.
    qp::LpSettings ls;
    ls.objective_limit = -(bk + 1e-7 * (1.0 + std::abs(bk)));
    ls.duals = false;
    const qp::LpResult lp = qp::solve_lp(c, A, b, start, ls);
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
int Builder::check_split_plane(const std::vector<CheckRow>& checks) {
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
  planes_.push_back({best_v, best_d, best_v.cwiseAbs()});
  used_.push_back(-1);
  on_path_.push_back(0);
  weight_.push_back(0);
  ++check_splits_;
  return static_cast<int>(planes_.size()) - 1;
}

}  // namespace empc::explicit_::detail
