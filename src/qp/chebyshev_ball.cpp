// The Chebyshev ball of a polyhedron (lp_solver.hpp) as an LP for the primal simplex (simplex.hpp).
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"
#include "qp/simplex.hpp"

namespace empc::qp {

namespace {
ChebyshevBall chebyshev_ball_from(const Matrix& A, const Vector& b, const Vector* x_start, double radius_cap,
                                  const LpSettings& settings) {
  const Index n = A.cols(), m = A.rows();
  if (n == 0) throw Error("A: expected at least one column");
  if (b.size() != m) throw Error(fmt::format("b: expected a vector of size {} (the rows of A), got {}", m, b.size()));
  if (!(radius_cap > 0) || !std::isfinite(radius_cap)) throw Error("radius_cap: must be positive and finite");
  if (!A.allFinite()) check_finite(A, "A");
  if (!b.allFinite()) check_finite(b, "b");
  if (settings.max_iterations < 0) throw Error("settings.max_iterations: must be >= 0");
  ChebyshevBall ball;
  ball.center = Vector::Zero(n);
  const double feas_tol = settings.feasibility_tolerance;
  // Variables (x, r): a_i'x + |a_i| r <= b_i, r <= cap, -r <= cap; maximise r. Row i scaled by
  // 1 / (sqrt 2 |a_i|) (unit norm); zero rows of A are checked against b and dropped.
  const int nn = static_cast<int>(n) + 1, mm = static_cast<int>(m);
  detail::Workspace& w = detail::workspace();
  detail::Table& t = w.table;
  t.reset(nn, mm + 2);
  thread_local std::vector<double> sq;
  detail::row_squared_norms(A, sq);
  double max_norm = 1.0 / std::sqrt(2.0);  // the cap rows, relative to the factor sqrt 2 below
  for (int i = 0; i < mm; ++i) max_norm = std::max(max_norm, sq[static_cast<size_t>(i)]);
  max_norm = std::sqrt(max_norm);
  double r0 = radius_cap;
  for (int i = 0; i < mm; ++i) {
    const double nrm = std::sqrt(sq[static_cast<size_t>(i)]);
    if (nrm == 0.0 || nrm <= 1e-13 * max_norm) {
      if (b(i) < -feas_tol) {
        ball.status = LpStatus::infeasible;
        ball.radius = -std::numeric_limits<double>::infinity();
        return ball;
      }
      continue;
    }
    const int r = t.rows++;
    const double inv = 1.0 / (std::sqrt(2.0) * nrm);
    for (int k = 0; k + 1 < nn; ++k) t.at(r, k) = A(i, k) * inv;
    t.at(r, nn - 1) = std::sqrt(0.5);
    t.bh[static_cast<size_t>(r)] = b(i) * inv;
    const double ri = (x_start ? b(i) - A.row(i).dot(*x_start) : b(i)) / nrm;  // the radius row i allows at the start
    r0 = std::min(r0, ri);
  }
  for (const double sign : {1.0, -1.0}) {
    const int r = t.rows++;
    for (int k = 0; k + 1 < nn; ++k) t.at(r, k) = 0.0;
    t.at(r, nn - 1) = sign;
    t.bh[static_cast<size_t>(r)] = radius_cap;
  }
  t.finish();
  // Feasible start (x, r) = (start or 0, r0) unless r0 < -cap (then Phase I from the origin).
  thread_local std::vector<double> start, cost;
  start.assign(static_cast<size_t>(nn), 0.0);
  if (x_start)
    for (int k = 0; k + 1 < nn; ++k) start[static_cast<size_t>(k)] = (*x_start)(k);
  start[static_cast<size_t>(nn - 1)] = r0;
  const bool start_ok = r0 >= -radius_cap;
  cost.assign(static_cast<size_t>(nn), 0.0);
  cost[static_cast<size_t>(nn - 1)] = -1.0;
  int iterations = 0;
  bool ran2 = false;
  const LpStatus st =
      detail::solve_table(t, w, settings, start_ok ? start.data() : nullptr, 1.0, iterations, ran2, cost);
  ball.status = st;
  ball.iterations = iterations;
  if (st == LpStatus::optimal) {
    for (int k = 0; k + 1 < nn; ++k) ball.center(k) = w.s2.x[static_cast<size_t>(k)];
    ball.radius = w.s2.x[static_cast<size_t>(nn - 1)];
  } else if (st == LpStatus::infeasible) {
    ball.radius = -std::numeric_limits<double>::infinity();
  }
  return ball;
}
}  // namespace

ChebyshevBall chebyshev_ball(const Matrix& A, const Vector& b, double radius_cap, const LpSettings& settings) {
  return chebyshev_ball_from(A, b, nullptr, radius_cap, settings);
}

ChebyshevBall chebyshev_ball(const Matrix& A, const Vector& b, const Vector& start, double radius_cap,
                             const LpSettings& settings) {
  if (start.size() != A.cols())
    throw Error(fmt::format("start: expected a vector of size {} (the columns of A), got {}", A.cols(), start.size()));
  if (!start.allFinite()) check_finite(start, "start");
  return chebyshev_ball_from(A, b, &start, radius_cap, settings);
}

}  // namespace empc::qp
