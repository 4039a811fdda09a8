#include "empc/mpc/mpc_problem.hpp"

#include <fmt/format.h>

#include <Eigen/QR>
#include <cmath>
#include <set>

#include "empc/core/error.hpp"
#include "empc/model/flexible_joint.hpp"
#include "mpc/matrix_checks.hpp"

namespace empc::mpc {

namespace {

constexpr int kMaxHorizon = 1000;

// A lower/upper bound pair: each empty or of size n, no NaN, lower never +inf, upper never -inf,
// lower <= upper where both are given.
void check_bounds(const Vector& lo, const Vector& hi, Index n, const std::string& lo_name, const std::string& hi_name) {
  if (lo.size() != 0) check_size(lo, n, lo_name);
  if (hi.size() != 0) check_size(hi, n, hi_name);
  detail::check_not_nan(lo, lo_name);
  detail::check_not_nan(hi, hi_name);
  for (Index i = 0; i < lo.size(); ++i)
    if (lo(i) == INFINITY) throw Error(fmt::format("{}({}) is +inf", lo_name, i));
  for (Index i = 0; i < hi.size(); ++i)
    if (hi(i) == -INFINITY) throw Error(fmt::format("{}({}) is -inf", hi_name, i));
  if (lo.size() == n && hi.size() == n)
    for (Index i = 0; i < n; ++i)
      if (lo(i) > hi(i)) throw Error(fmt::format("{}({}) > {}({}) ({} > {})", lo_name, i, hi_name, i, lo(i), hi(i)));
}

void check_names(const std::vector<std::string>& names, Index n, const std::string& what) {
  if (!names.empty() && static_cast<Index>(names.size()) != n)
    throw Error(fmt::format("{}: expected {} names (or none), got {}", what, n, names.size()));
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i].empty()) throw Error(fmt::format("{}[{}]: empty name", what, i));
}

}  // namespace

void MpcProblem::validate() const {
  const Matrix& A = model.A;
  if (A.rows() != A.cols())
    throw Error(fmt::format("model.A: expected a square matrix, got {}x{}", A.rows(), A.cols()));
  const Index n_x = A.rows();
  if (n_x == 0) throw Error("model.A: empty (the model has no states)");
  const Index n_u = model.B.cols();
  if (n_u == 0) throw Error("model.B: no inputs");
  check_shape(model.B, n_x, n_u, "model.B");
  const Index n_y = model.C.rows();
  check_shape(model.C, n_y, n_x, "model.C");
  check_shape(model.D, n_y, n_u, "model.D");
  check_finite(model.A, "model.A");
  check_finite(model.B, "model.B");
  check_finite(model.C, "model.C");
  check_finite(model.D, "model.D");

  if (horizon < 1 || horizon > kMaxHorizon)
    throw Error(fmt::format("horizon: must be between 1 and {}, got {}", kMaxHorizon, horizon));

  check_shape(Q, n_x, n_x, "Q");
  check_finite(Q, "Q");
  detail::check_positive_semidefinite(Q, "Q");
  check_shape(R, n_u, n_u, "R");
  check_finite(R, "R");
  detail::check_positive_definite(R, "R");
  if (P.size() != 0) {
    check_shape(P, n_x, n_x, "P");
    check_finite(P, "P");
    detail::check_positive_semidefinite(P, "P");
  }

  std::set<int> seen;
  for (std::size_t j = 0; j < tracked_outputs.size(); ++j) {
    const int k = tracked_outputs[j];
    if (k < 0 || k >= n_y)
      throw Error(fmt::format("tracked_outputs[{}]: output {} does not exist (the model has {} outputs)", j, k, n_y));
    if (!seen.insert(k).second) throw Error(fmt::format("tracked_outputs[{}]: output {} is tracked twice", j, k));
  }
  const Index n_r = static_cast<Index>(tracked_outputs.size());

  check_bounds(u_min, u_max, n_u, "u_min", "u_max");
  check_bounds(du_min, du_max, n_u, "du_min", "du_max");
  check_bounds(x_min, x_max, n_x, "x_min", "x_max");
  check_bounds(y_min, y_max, n_y, "y_min", "y_max");

  if (!(std::isfinite(soft_quadratic_weight) && soft_quadratic_weight > 0))
    throw Error(fmt::format("soft_quadratic_weight: must be positive and finite, got {}", soft_quadratic_weight));
  if (!(std::isfinite(soft_linear_weight) && soft_linear_weight >= 0))
    throw Error(fmt::format("soft_linear_weight: must be nonnegative and finite, got {}", soft_linear_weight));

  if (!move_blocks.empty()) {
    long sum = 0;
    for (std::size_t j = 0; j < move_blocks.size(); ++j) {
      if (move_blocks[j] < 1) throw Error(fmt::format("move_blocks[{}]: must be positive, got {}", j, move_blocks[j]));
      sum += move_blocks[j];
    }
    if (sum != horizon)
      throw Error(fmt::format("move_blocks: lengths must sum to the horizon {}, got {}", horizon, sum));
  }

  check_bounds(x_lb, x_ub, n_x, "x_lb", "x_ub");
  check_bounds(u_prev_lb, u_prev_ub, n_u, "u_prev_lb", "u_prev_ub");
  check_bounds(r_lb, r_ub, n_r, "r_lb", "r_ub");

  check_names(state_names, n_x, "state_names");
  check_names(input_names, n_u, "input_names");
  check_names(output_names, n_y, "output_names");
  if (terminal_set != "none" && terminal_set != "lqr")
    throw Error(fmt::format("mpc.terminal_set: expected \"none\" or \"lqr\", got \"{}\"", terminal_set));
  const Index n_d = disturbance_model(model, disturbance).size();  // throws for an unknown kind
  if (n_d == 0 && (d_lb.size() != 0 || d_ub.size() != 0))
    throw Error("d_lb, d_ub: bound a disturbance, but the problem has no disturbance model");
  check_bounds(d_lb, d_ub, n_d, "d_lb", "d_ub");
}

void tracking_target(const model::DiscreteLti& sys, const std::vector<int>& tracked, Matrix& Mx, Matrix& Mu) {
  const Index n_x = sys.nx(), n_u = sys.nu(), n_y = sys.ny();
  check_shape(sys.A, n_x, n_x, "model.A");
  check_shape(sys.B, n_x, n_u, "model.B");
  check_shape(sys.C, n_y, n_x, "model.C");
  check_shape(sys.D, n_y, n_u, "model.D");
  const Index n_r = static_cast<Index>(tracked.size());
  for (Index j = 0; j < n_r; ++j)
    if (tracked[j] < 0 || tracked[j] >= n_y)
      throw Error(
          fmt::format("tracked_outputs[{}]: output {} does not exist (the model has {} outputs)", j, tracked[j], n_y));
  Mx = Matrix::Zero(n_x, n_r);
  Mu = Matrix::Zero(n_u, n_r);
  if (n_r == 0) return;

  // [A - I, B; C_t, D_t] [Mx; Mu] = [0; I]
  Matrix K(n_x + n_r, n_x + n_u);
  K.topLeftCorner(n_x, n_x) = sys.A - Matrix::Identity(n_x, n_x);
  K.topRightCorner(n_x, n_u) = sys.B;
  for (Index j = 0; j < n_r; ++j) {
    K.block(n_x + j, 0, 1, n_x) = sys.C.row(tracked[j]);
    K.block(n_x + j, n_x, 1, n_u) = sys.D.row(tracked[j]);
  }
  Matrix rhs = Matrix::Zero(n_x + n_r, n_r);
  rhs.bottomRows(n_r).setIdentity();
  const Eigen::CompleteOrthogonalDecomposition<Matrix> cod(K);
  const Matrix sol = cod.solve(rhs);
  const double k_norm = K.norm();
  for (Index j = 0; j < n_r; ++j) {
    const double residual = (K * sol.col(j) - rhs.col(j)).norm();
    if (!std::isfinite(residual) || residual > 1e-8 * (1.0 + k_norm * sol.col(j).norm()))
      throw Error(fmt::format("cannot track output {}: no steady state (residual {:.3g})", tracked[j], residual));
  }
  Mx = sol.topRows(n_x);
  Mu = sol.bottomRows(n_u);
}

void disturbance_target(const model::DiscreteLti& sys, const std::vector<int>& tracked, const DisturbanceModel& dm,
                        Matrix& Mxd, Matrix& Mud) {
  const Index n_x = sys.nx(), n_u = sys.nu(), n_d = dm.size();
  const Index n_r = static_cast<Index>(tracked.size());
  check_shape(dm.Bd, n_x, n_d, "disturbance Bd");
  check_shape(dm.Cd, sys.ny(), n_d, "disturbance Cd");
  Mxd = Matrix::Zero(n_x, n_d);
  Mud = Matrix::Zero(n_u, n_d);
  if (n_d == 0) return;
  Matrix K(n_x + n_r, n_x + n_u);
  K.topLeftCorner(n_x, n_x) = sys.A - Matrix::Identity(n_x, n_x);
  K.topRightCorner(n_x, n_u) = sys.B;
  Matrix rhs(n_x + n_r, n_d);
  rhs.topRows(n_x) = -dm.Bd;
  for (Index j = 0; j < n_r; ++j) {
    K.block(n_x + j, 0, 1, n_x) = sys.C.row(tracked[static_cast<std::size_t>(j)]);
    K.block(n_x + j, n_x, 1, n_u) = sys.D.row(tracked[static_cast<std::size_t>(j)]);
    rhs.row(n_x + j) = -dm.Cd.row(tracked[static_cast<std::size_t>(j)]);
  }
  const Eigen::CompleteOrthogonalDecomposition<Matrix> cod(K);
  const Matrix sol = cod.solve(rhs);
  const double k_norm = K.norm();
  for (Index j = 0; j < n_d; ++j) {
    const double residual = (K * sol.col(j) - rhs.col(j)).norm();
    if (!std::isfinite(residual) || residual > 1e-8 * (1.0 + k_norm * sol.col(j).norm() + rhs.col(j).norm()))
      throw Error(
          fmt::format("mpc.disturbance = \"{}\": no steady state cancels disturbance {} at the tracked "
                      "outputs (residual {:.3g})",
                      dm.kind, j, residual));
  }
  Mxd = sol.topRows(n_x);
  Mud = sol.bottomRows(n_u);
}

Vector CondensedMpc::parameter(const Vector& x, const Vector& u_prev, const Vector& r, const Vector& d) const {
  check_size(x, layout.nx, "x");
  Vector theta(layout.size());
  theta.segment(layout.x_offset, layout.nx) = x;
  if (layout.nu_prev > 0) {
    check_size(u_prev, layout.nu_prev, "u_prev");
    theta.segment(layout.u_prev_offset, layout.nu_prev) = u_prev;
  }
  if (layout.nr > 0) {
    check_size(r, layout.nr, "r");
    theta.segment(layout.r_offset, layout.nr) = r;
  }
  if (layout.nd > 0) {
    check_size(d, layout.nd, "d");
    theta.segment(layout.d_offset, layout.nd) = d;
  }
  return theta;
}

MpcProblem flexible_joint_benchmark(int horizon, double dt) {
  MpcProblem p;
  p.model = model::discretize_zoh(model::flexible_joint_paper_eq7(), dt);
  p.horizon = horizon;
  p.Q = Eigen::Vector4d(10.0, 1.0, 1.0, 1.0).asDiagonal();
  p.R = Matrix::Identity(1, 1);
  p.tracked_outputs = {0};
  p.u_min = Vector::Constant(1, -1.65);
  p.u_max = Vector::Constant(1, 1.65);
  p.du_min = Vector::Constant(1, -1.2);
  p.du_max = Vector::Constant(1, 1.2);
  p.y_min = Eigen::Vector2d(-0.87, -0.61);
  p.y_max = Eigen::Vector2d(0.87, 0.61);
  p.state_names = {"theta", "alpha", "dtheta", "dalpha"};
  p.input_names = {"u"};
  p.output_names = {"theta", "alpha"};
  p.validate();
  return p;
}

}  // namespace empc::mpc
