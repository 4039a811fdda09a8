#pragma once
// A second, independent dense QP solver for checking the others:
//   minimize 1/2 z'Hz + f'z   subject to   A z <= b,
// by the primal active-set method (Nocedal and Wright, Numerical Optimization, 2nd ed., Algorithm
// 16.3) from a strictly feasible start found by an LP (the point of largest least slack over the
// unit rows, qp::solve_lp), with an empty working set. Each iteration solves the equality-constrained
// QP of the working set through its KKT system (LU with partial pivoting), steps to the nearest
// blocking constraint, which joins the working set, or, at the working set's minimiser, drops the
// constraint of most negative multiplier; it ends when every multiplier is non-negative. The
// working set stays linearly independent by construction (a blocking row is not in the span of the
// working rows, since the step is orthogonal to them). It shares no code with the dual active-set
// solver (qp_solver.hpp), so the two can check each other; it is meant for that, not for speed.
#include <vector>

#include "empc/core/types.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::qp {

struct PrimalActiveSetResult {
  QpStatus status = QpStatus::numerical_error;  ///< optimal, infeasible (no strictly feasible start), iteration_limit
  Vector z;
  Vector lambda;                ///< multipliers of A z <= b (m), >= 0 at an optimum
  std::vector<int> active_set;  ///< the final working set, sorted
  double kkt_residual = 0.0;    ///< see kkt_residual()
  double objective = 0.0;
  int iterations = 0;
};

/// Throws empc::Error on size mismatch or non-finite data, or when H is not positive definite.
/// Starts at z_start when it satisfies every row strictly (else from the LP's point); a QP whose
/// constraints have no interior point is reported infeasible.
PrimalActiveSetResult solve_qp_primal(const Matrix& H, const Vector& f, const Matrix& A, const Vector& b,
                                      const Vector& z_start = Vector(), int max_iterations = 0);

/// The KKT residual of (z, lambda): the largest of |Hz + f + A'lambda| (relative to 1 + |Hz| + |f|),
/// max(0, a_i'z - b_i) and |lambda_i (b_i - a_i'z)| (relative to each row's size), and max(0, -lambda).
double kkt_residual(const Matrix& H, const Vector& f, const Matrix& A, const Vector& b, const Vector& z,
                    const Vector& lambda);

}  // namespace empc::qp
