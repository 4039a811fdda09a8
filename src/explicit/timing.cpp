#include "empc/explicit/timing.hpp"

#include <cmath>

#include "empc/qp/lp_solver.hpp"

namespace empc::explicit_ {

TimingReport summarize_ns(std::vector<double>& ns) {
  TimingReport s;
  s.samples = static_cast<long>(ns.size());
  if (ns.empty()) return s;
  std::sort(ns.begin(), ns.end());
  s.median_ns = ns[ns.size() / 2];
  s.p99_ns = ns[std::min(ns.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(ns.size())))];
  s.max_ns = ns.back();
  double sum = 0;
  for (double v : ns) sum += v;
  s.mean_ns = sum / static_cast<double>(ns.size());
  return s;
}

double timer_overhead_ns(int samples) {
  std::vector<double> ns;
  ns.reserve(static_cast<std::size_t>(samples));
  for (int k = 0; k < samples; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto t1 = std::chrono::steady_clock::now();
    ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  return summarize_ns(ns).median_ns;
}

std::vector<WorstPath> costliest_paths(const ExplicitController& law, int count) {
  std::vector<WorstPath> out;
  if (!law.has_search_tree() || count <= 0) return out;
  const SearchTree& t = law.search_tree();
  const Index p = law.n_parameter();
  // Parent of every node and leaf (the tree is a tree: one parent each), with the side taken.
  const auto nodes = static_cast<std::size_t>(t.n_nodes());
  std::vector<std::pair<int, bool>> node_parent(nodes, {-1, true}),
      leaf_parent(static_cast<std::size_t>(t.n_leaves()), {-1, true});
  for (std::size_t i = 0; i < nodes; ++i)
    for (bool side : {true, false}) {
      const int c = side ? t.node_true[i] : t.node_false[i];
      (c >= 0 ? node_parent[static_cast<std::size_t>(c)] : leaf_parent[static_cast<std::size_t>(-(c + 1))]) = {
          static_cast<int>(i), side};
    }
  const std::vector<int> depth = t.node_depths();
  std::vector<std::pair<long, int>> cost;  // (tests, leaf)
  for (Index l = 0; l < t.n_leaves(); ++l) {
    if (!t.is_law_leaf(l)) continue;
    const auto [parent, side] = leaf_parent[static_cast<std::size_t>(l)];
    const long d = parent >= 0 ? depth[static_cast<std::size_t>(parent)] : 0;
    const long extra = t.leaf_extra_tests(l);  // a lattice leaf's work, as in ExplicitController::tree_cost
    cost.push_back(
        {d + static_cast<long>(t.leaf_checks[static_cast<std::size_t>(l)].size()) + extra, static_cast<int>(l)});
  }
  std::sort(cost.begin(), cost.end(),
            [](const auto& a, const auto& b) { return a.first != b.first ? a.first > b.first : a.second < b.second; });
  for (const auto& [tests, leaf] : cost) {
    if (static_cast<int>(out.size()) >= count) break;
    // The cell: the tests on the path, each on the side taken, and the leaf's checks.
    std::vector<std::pair<Vector, double>> rows;
    for (std::pair<int, bool> at = leaf_parent[static_cast<std::size_t>(leaf)]; at.first >= 0;
         at = node_parent[static_cast<std::size_t>(at.first)]) {
      const int h = t.node_hyperplane[static_cast<std::size_t>(at.first)];
      const double sg = at.second ? 1.0 : -1.0;
      rows.emplace_back(sg * t.hyperplanes.row(h).transpose(), sg * t.offsets(h));
    }
    for (int code : t.leaf_checks[static_cast<std::size_t>(leaf)]) {
      const double sg = (code & 1) ? -1.0 : 1.0;
      rows.emplace_back(sg * t.hyperplanes.row(code >> 1).transpose(), sg * t.offsets(code >> 1));
    }
    // A point-symmetric half's tree neither tests nor checks its mirror's plane (a mirrored parameter
    // lies on its side): the centre must lie there too, or locate_tree would time -centre's path.
    if (law.mirrored()) rows.emplace_back(law.mirror(), 0.0);
    Matrix A(static_cast<Index>(rows.size()), p);
    Vector b(static_cast<Index>(rows.size()));
    for (std::size_t k = 0; k < rows.size(); ++k) {
      A.row(static_cast<Index>(k)) = rows[k].first.transpose();
      b(static_cast<Index>(k)) = rows[k].second;
    }
    const qp::ChebyshevBall ball = qp::chebyshev_ball(A, b);
    if (ball.status != qp::LpStatus::optimal || !(ball.radius > 1e-9)) continue;  // a sliver: try the next
    // The centre must reach this leaf (walked here as locate_tree walks) and get a law (it is in the
    // feasible set).
    int at = t.n_nodes() > 0 ? 0 : -(t.single_leaf + 1);
    while (at >= 0) {
      const auto au = static_cast<std::size_t>(at);
      const int h = t.node_hyperplane[au];
      at = t.hyperplanes.row(h).dot(ball.center) <= t.offsets(h) ? t.node_true[au] : t.node_false[au];
    }
    if (-(at + 1) != leaf || law.locate_tree(ball.center.data()) < 0) continue;
    out.push_back({ball.center, tests});
  }
  return out;
}

WorstPathTiming time_worst_paths(const ExplicitController& law, const std::vector<Vector>& disturb, int paths,
                                 long calls) {
  WorstPathTiming out;
  const std::vector<WorstPath> worst = costliest_paths(law, paths);
  if (worst.empty()) return out;
  out.tests = worst.front().tests;
  out.paths = static_cast<int>(worst.size());
  std::vector<double> u(static_cast<std::size_t>(law.n_output()));
  volatile double sink = 0;
  std::vector<double> warm, cold;
  for (const WorstPath& w : worst) {
    const TimingReport s = time_calls(
        calls, 1, [&](long) { sink = sink + static_cast<double>(law.evaluate_tree(w.theta.data(), u.data())); });
    warm.push_back(s.median_ns);
  }
  for (long k = 0; k < calls; ++k) {
    const WorstPath& w = worst[static_cast<std::size_t>(k) % worst.size()];
    if (!disturb.empty())
      sink = sink + static_cast<double>(
                        law.evaluate_tree(disturb[static_cast<std::size_t>(k) % disturb.size()].data(), u.data()));
    const auto t0 = std::chrono::steady_clock::now();
    sink = sink + static_cast<double>(law.evaluate_tree(w.theta.data(), u.data()));
    const auto t1 = std::chrono::steady_clock::now();
    cold.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  out.warm = summarize_ns(warm);
  out.cold = summarize_ns(cold);
  return out;
}

void sampling_box(const mpqp::ExplicitSolution& solution, Vector& lo, Vector& hi) {
  const Index p = solution.p;
  lo = solution.theta_lb.size() == p ? solution.theta_lb : Vector::Constant(p, -INFINITY);
  hi = solution.theta_ub.size() == p ? solution.theta_ub : Vector::Constant(p, INFINITY);
  for (Index j = 0; j < p; ++j) {
    for (int side : {-1, 1}) {
      double& bound = side < 0 ? lo(j) : hi(j);
      if (std::isfinite(bound)) continue;
      double extent = side < 0 ? INFINITY : -INFINITY;
      for (const auto& r : solution.regions) {
        Vector c = Vector::Zero(p);
        c(j) = -side;
        const qp::LpResult lp = qp::solve_lp(c, r.E, r.e);
        if (lp.status == qp::LpStatus::optimal)
          extent = side < 0 ? std::min(extent, lp.x(j)) : std::max(extent, lp.x(j));
        else if (lp.status == qp::LpStatus::unbounded)
          extent = side < 0 ? -1e3 : 1e3;
      }
      bound = std::isfinite(extent) ? extent : static_cast<double>(side);
    }
  }
}

}  // namespace empc::explicit_
