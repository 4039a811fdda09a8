// Condensing of the MPC problem (include/empc/mpc/mpc_problem.hpp) into a ParametricQp; the
// formulation is written out in docs/mpc.md.
#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "empc/core/error.hpp"
#include "mpc/matrix_checks.hpp"
#include "empc/model/lqr.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpc/terminal_set.hpp"

namespace empc::mpc {

namespace {

using detail::has_finite;

constexpr double kInf = std::numeric_limits<double>::infinity();

double entry_or(const Vector& v, Index i, double fallback) { return v.size() == 0 ? fallback : v(i); }

// Constraint rows  a z <= b + Bt theta, appended in construction order.
class RowBuilder {
public:
  RowBuilder(Index n, Index p, Index capacity) : A_(capacity, n), b_(capacity), B_(capacity, p) {}

  void add(const Eigen::Ref<const Eigen::RowVectorXd>& a, double b, const Eigen::Ref<const Eigen::RowVectorXd>& bt) {
    if (rows_ == A_.rows()) {
      const Index grow = std::max<Index>(16, rows_);
      A_.conservativeResize(rows_ + grow, Eigen::NoChange);
      b_.conservativeResize(rows_ + grow);
      B_.conservativeResize(rows_ + grow, Eigen::NoChange);
    }
    A_.row(rows_) = a;
    b_(rows_) = b;
    B_.row(rows_) = bt;
    ++rows_;
  }

  void finish(ParametricQp& qp) {
    qp.A = A_.topRows(rows_);
    qp.b = b_.head(rows_);
    qp.B = B_.topRows(rows_);
  }

private:
  Matrix A_;
  Vector b_;
  Matrix B_;
  Index rows_ = 0;
};

// Bounds on the components of a quantity  q = G z + W theta + c0  (rows of G, W): for every finite
// q_max(k) the row  G_k z [- eps] <= q_max(k) - c0_k - W_k theta, for every finite q_min(k) the
// row  -G_k z [- eps] <= -q_min(k) + c0_k + W_k theta. Upper before lower, component by component.
void add_bounds(RowBuilder& rows, const Matrix& G, const Matrix& W, const Vector& q_min, const Vector& q_max, bool soft,
                Index slack_index) {
  for (Index k = 0; k < G.rows(); ++k) {
    const double hi = entry_or(q_max, k, kInf), lo = entry_or(q_min, k, -kInf);
    if (std::isfinite(hi)) {
      Eigen::RowVectorXd a = G.row(k);
      if (soft) a(slack_index) = -1.0;
      rows.add(a, hi, -W.row(k));
    }
    if (std::isfinite(lo)) {
      Eigen::RowVectorXd a = -G.row(k);
      if (soft) a(slack_index) = -1.0;
      rows.add(a, -lo, W.row(k));
    }
  }
}

// Where output j is a single state: y_j = c x_k with D_j = 0 and exactly one nonzero c in C_j.
// Returns k (and c) or -1.
Index single_state_of_output(const model::DiscreteLti& sys, Index j, double& c) {
  if (sys.D.row(j).cwiseAbs().maxCoeff() != 0.0 && sys.nu() > 0) return -1;
  Index k = -1;
  for (Index i = 0; i < sys.nx(); ++i) {
    if (sys.C(j, i) == 0.0) continue;
    if (k >= 0) return -1;
    k = i;
  }
  if (k >= 0) c = sys.C(j, k);
  return k;
}

// Intersects [lo, hi] with the bounds [q_lo, q_hi] / c of a quantity c * s.
void intersect_scaled(double& lo, double& hi, double q_lo, double q_hi, double c) {
  double a = q_lo / c, b = q_hi / c;
  if (c < 0) std::swap(a, b);
  lo = std::max(lo, a);
  hi = std::min(hi, b);
}

std::string indexed_name(const std::string& base, Index count, Index i) {
  return count == 1 ? base : fmt::format("{}{}", base, i + 1);
}

// The condensed problem's sizes and features (as condense() settles them).
struct Shape {
  Index nx = 0, nu = 0, ny = 0, N = 0;
  Index nb = 0;          // input blocks
  Index nv = 0, n = 0;   // block inputs, decision variables (with the slack)
  Index slack = -1;      // the slack's index, -1: none
  Index nr = 0, nd = 0;  // references, disturbances
  bool has_du = false, soft_x = false, soft_y = false;
  std::vector<Index> block_of_step;
};

// The predictions over the horizon: U = T v, X = [x_1; ..; x_N] = Phi x_0 + GT v + Psi d.
struct Prediction {
  Matrix T, Phi, GT, Psi;
};

Prediction predict(const model::DiscreteLti& sys, const DisturbanceModel& dm, const Shape& sh) {
  const Index N = sh.N, nx = sh.nx, nu = sh.nu, nd = sh.nd;
  Prediction pr;
  // Input expansion (U = [u_0; ..; u_{N-1}], v = [v_1; ..; v_nb]).
  pr.T = Matrix::Zero(N * nu, sh.nv);
  for (Index i = 0; i < N; ++i)
    pr.T.block(i * nu, sh.block_of_step[static_cast<std::size_t>(i)] * nu, nu, nu).setIdentity();

  // Predictions X = [x_1; ..; x_N] = Phi x_0 + Gamma U.
  pr.Phi.resize(N * nx, nx);
  Matrix Gamma = Matrix::Zero(N * nx, N * nu);
  Matrix Ai = sys.A;               // A^(i+1)
  std::vector<Matrix> AkB{sys.B};  // A^k B, k = 0..N-1
  for (Index k = 1; k < N; ++k) AkB.push_back(sys.A * AkB.back());
  for (Index i = 0; i < N; ++i) {
    pr.Phi.middleRows(i * nx, nx) = Ai;
    Ai = sys.A * Ai;
    for (Index k = 0; k <= i; ++k) Gamma.block(i * nx, k * nu, nx, nu) = AkB[static_cast<std::size_t>(i - k)];
  }
  pr.GT = Gamma * pr.T;
  pr.Psi = Matrix::Zero(N * nx, nd);  // x_{i+1} gains sum_{j<=i} A^j Bd d
  if (nd > 0) {
    Matrix acc = dm.Bd, AjBd = dm.Bd;
    for (Index i = 0; i < N; ++i) {
      pr.Psi.middleRows(i * nx, nx) = acc;
      AjBd = sys.A * AjBd;
      acc += AjBd;
    }
  }

  return pr;
}

// The cost, up to theta-only terms:  sum_{i=1}^N |x_i - x_ref|^2_{Q or P} + sum_{i=0}^{N-1} |u_i - u_ref|^2_R.
void add_cost(const MpcProblem& problem, const Shape& sh, const Prediction& pr, CondensedMpc& out) {
  const Index N = sh.N, nx = sh.nx, nu = sh.nu, nv = sh.nv, n = sh.n, nr = sh.nr, nd = sh.nd, slack = sh.slack;
  const Index p = out.layout.size();
  const ParameterLayout& lay = out.layout;
  const Matrix &T = pr.T, &GT = pr.GT, &Phi = pr.Phi, &Psi = pr.Psi;
  Matrix Qbar = Matrix::Zero(N * nx, N * nx), Rbar = Matrix::Zero(N * nu, N * nu);
  for (Index i = 0; i < N; ++i) {
    Qbar.block(i * nx, i * nx, nx, nx) = i + 1 < N ? problem.Q : out.P;
    Rbar.block(i * nu, i * nu, nu, nu) = problem.R;
  }
  Matrix Sx(N * nx, nr), Su(N * nu, nr);  // X_ref = Sx r, U_ref = Su r
  for (Index i = 0; i < N; ++i) {
    Sx.middleRows(i * nx, nx) = out.Mx;
    Su.middleRows(i * nu, nu) = out.Mu;
  }
  ParametricQp& qp = out.qp;
  const Matrix QG = Qbar * GT;
  const Matrix RT = Rbar * T;
  qp.H = Matrix::Zero(n, n);
  qp.H.topLeftCorner(nv, nv) = 2.0 * (GT.transpose() * QG + T.transpose() * RT);
  qp.f = Vector::Zero(n);
  qp.F = Matrix::Zero(n, p);
  qp.F.block(0, lay.x_offset, nv, nx) = 2.0 * QG.transpose() * Phi;
  if (nr > 0) qp.F.block(0, lay.r_offset, nv, nr) = -2.0 * (QG.transpose() * Sx + RT.transpose() * Su);
  if (nd > 0) {
    Matrix Sxd(N * nx, nd), Sud(N * nu, nd);  // the disturbance's part of X_ref, U_ref
    for (Index i = 0; i < N; ++i) {
      Sxd.middleRows(i * nx, nx) = out.Mxd;
      Sud.middleRows(i * nu, nu) = out.Mud;
    }
    qp.F.block(0, lay.d_offset, nv, nd) = 2.0 * (QG.transpose() * (Psi - Sxd) - RT.transpose() * Sud);
  }
  if (out.has_slack) {
    qp.H(slack, slack) = 2.0 * problem.soft_quadratic_weight;
    qp.f(slack) = problem.soft_linear_weight;
  }
  qp.H = 0.5 * (qp.H + qp.H.transpose());
}

// The constraint rows: input, move, state and output bounds, the terminal set, eps >= 0.
void add_constraints(const MpcProblem& problem, const Shape& sh, const Prediction& pr, CondensedMpc& out) {
  const model::DiscreteLti& sys = problem.model;
  const Index N = sh.N, nx = sh.nx, nu = sh.nu, ny = sh.ny, nb = sh.nb, nv = sh.nv, n = sh.n, nr = sh.nr, nd = sh.nd;
  const Index slack = sh.slack, p = out.layout.size();
  const bool has_du = sh.has_du, soft_x = sh.soft_x, soft_y = sh.soft_y;
  const ParameterLayout& lay = out.layout;
  const DisturbanceModel& dm = out.disturbance;
  const Matrix &T = pr.T, &GT = pr.GT, &Phi = pr.Phi, &Psi = pr.Psi;
  ParametricQp& qp = out.qp;
  RowBuilder rows(n, p, 8 * N + 1);
  // Input bounds, one set per block (the input is constant within a block).
  if (has_finite(problem.u_min) || has_finite(problem.u_max)) {
    for (Index j = 0; j < nb; ++j) {
      Matrix G = Matrix::Zero(nu, n);
      G.block(0, j * nu, nu, nu).setIdentity();
      add_bounds(rows, G, Matrix::Zero(nu, p), problem.u_min, problem.u_max, false, slack);
    }
  }
  // Input-rate bounds: u_0 - u_prev, then v_j - v_{j-1} between consecutive blocks.
  if (has_du) {
    for (Index j = 0; j < nb; ++j) {
      Matrix G = Matrix::Zero(nu, n);
      Matrix W = Matrix::Zero(nu, p);
      G.block(0, j * nu, nu, nu).setIdentity();
      if (j == 0)
        W.block(0, lay.u_prev_offset, nu, nu) = -Matrix::Identity(nu, nu);
      else
        G.block(0, (j - 1) * nu, nu, nu) = -Matrix::Identity(nu, nu);
      add_bounds(rows, G, W, problem.du_min, problem.du_max, false, slack);
    }
  }
  // State bounds on x_1 .. x_N.
  if (has_finite(problem.x_min) || has_finite(problem.x_max)) {
    for (Index i = 0; i < N; ++i) {
      Matrix G = Matrix::Zero(nx, n);
      Matrix W = Matrix::Zero(nx, p);
      G.leftCols(nv) = GT.middleRows(i * nx, nx);
      W.middleCols(lay.x_offset, nx) = Phi.middleRows(i * nx, nx);
      if (nd > 0) W.middleCols(lay.d_offset, nd) = Psi.middleRows(i * nx, nx);
      add_bounds(rows, G, W, problem.x_min, problem.x_max, soft_x, slack);
    }
  }
  // Output bounds on y_1 .. y_N, y_i = C x_i + D u_i (u_N := u_{N-1}, the last input held).
  if (ny > 0 && (has_finite(problem.y_min) || has_finite(problem.y_max))) {
    for (Index i = 0; i < N; ++i) {
      const Index step = std::min(i + 1, N - 1);
      Matrix G = Matrix::Zero(ny, n);
      Matrix W = Matrix::Zero(ny, p);
      G.leftCols(nv) = sys.C * GT.middleRows(i * nx, nx) + sys.D * T.middleRows(step * nu, nu);
      W.middleCols(lay.x_offset, nx) = sys.C * Phi.middleRows(i * nx, nx);
      if (nd > 0) W.middleCols(lay.d_offset, nd) = sys.C * Psi.middleRows(i * nx, nx) + dm.Cd;
      add_bounds(rows, G, W, problem.y_min, problem.y_max, soft_y, slack);
    }
  }
  // The terminal set: Hx (x_N - Mx r - Mxd d) + Hr [r; d] + Hu u_{N-1} <= h, with x_N = Phi_N x_0 +
  // GT_N v + Psi_N d and u_{N-1} the last block's input.
  if (problem.terminal_set == "lqr") {
    Matrix Mw(nx, nr + nd), Uw(nu, nr + nd), Yw = Matrix::Zero(ny, nr + nd);
    Mw << out.Mx, out.Mxd;
    Uw << out.Mu, out.Mud;
    if (nd > 0) Yw.rightCols(nd) = dm.Cd;
    const TerminalSet ts = lqr_terminal_set(problem, Mw, Uw, {}, Yw);
    const Index last = (N - 1) * nx;
    Matrix G = Matrix::Zero(ts.rows(), n);
    Matrix W = Matrix::Zero(ts.rows(), p);
    G.leftCols(nv) = ts.Hx * GT.middleRows(last, nx);
    if (ts.Hu.cols() > 0) G.middleCols((nb - 1) * nu, nu) += ts.Hu;
    W.middleCols(lay.x_offset, nx) = ts.Hx * Phi.middleRows(last, nx);
    if (nr > 0) W.middleCols(lay.r_offset, nr) = ts.Hr.leftCols(nr) - ts.Hx * out.Mx;
    if (nd > 0) W.middleCols(lay.d_offset, nd) = ts.Hr.rightCols(nd) + ts.Hx * (Psi.middleRows(last, nx) - out.Mxd);
    for (Index i = 0; i < ts.rows(); ++i) rows.add(G.row(i), ts.h(i), -W.row(i));
    out.terminal_set_rows = ts.rows();
    out.terminal_set_steps = ts.steps;
  }
  // eps >= 0.
  if (out.has_slack) {
    Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(n);
    a(slack) = -1.0;
    rows.add(a, 0.0, Eigen::RowVectorXd::Zero(p));
  }
  rows.finish(qp);
}

// The region of interest of the parameters: the spec's, else what the bounds imply.
void set_region_of_interest(const MpcProblem& problem, const Shape& sh, CondensedMpc& out) {
  const model::DiscreteLti& sys = problem.model;
  const Index nx = sh.nx, nu = sh.nu, ny = sh.ny, nr = sh.nr, nd = sh.nd, p = out.layout.size();
  const bool has_du = sh.has_du;
  const ParameterLayout& lay = out.layout;
  const DisturbanceModel& dm = out.disturbance;
  ParametricQp& qp = out.qp;
  qp.theta_lb = Vector::Constant(p, -kInf);
  qp.theta_ub = Vector::Constant(p, kInf);
  if (problem.x_lb.size() != 0) qp.theta_lb.segment(lay.x_offset, nx) = problem.x_lb;
  if (problem.x_ub.size() != 0) qp.theta_ub.segment(lay.x_offset, nx) = problem.x_ub;
  if (problem.x_lb.size() == 0 || problem.x_ub.size() == 0) {
    // A soft bound can be exceeded in closed loop, so its default region of interest reaches beyond
    // it: the interval twice as wide about the same centre (a bound with one side free stays so).
    auto widened = [](double& a, double& b, bool soft) {
      if (!soft || !std::isfinite(a) || !std::isfinite(b)) return;
      const double w = 0.5 * (b - a);
      a -= w;
      b += w;
    };
    Vector lo = Vector::Constant(nx, -kInf), hi = Vector::Constant(nx, kInf);
    for (Index k = 0; k < nx; ++k) {
      lo(k) = entry_or(problem.x_min, k, -kInf);
      hi(k) = entry_or(problem.x_max, k, kInf);
      widened(lo(k), hi(k), problem.soft_states);
    }
    for (Index j = 0; j < ny; ++j) {
      double c = 0.0;
      const Index k = single_state_of_output(sys, j, c);
      double a = entry_or(problem.y_min, j, -kInf), b = entry_or(problem.y_max, j, kInf);
      widened(a, b, problem.soft_outputs);
      if (k >= 0) intersect_scaled(lo(k), hi(k), a, b, c);
    }
    if (problem.x_lb.size() == 0) qp.theta_lb.segment(lay.x_offset, nx) = lo;
    if (problem.x_ub.size() == 0) qp.theta_ub.segment(lay.x_offset, nx) = hi;
  }
  if (has_du) {
    for (Index k = 0; k < nu; ++k) {
      qp.theta_lb(lay.u_prev_offset + k) =
          problem.u_prev_lb.size() != 0 ? problem.u_prev_lb(k) : entry_or(problem.u_min, k, -kInf);
      qp.theta_ub(lay.u_prev_offset + k) =
          problem.u_prev_ub.size() != 0 ? problem.u_prev_ub(k) : entry_or(problem.u_max, k, kInf);
    }
  }
  for (Index j = 0; j < nr; ++j) {
    const Index out_row = problem.tracked_outputs[static_cast<std::size_t>(j)];
    double lo = entry_or(problem.y_min, out_row, -kInf), hi = entry_or(problem.y_max, out_row, kInf);
    double c = 0.0;
    const Index k = single_state_of_output(sys, out_row, c);
    if (k >= 0) {  // r = c x_k: the state bounds bound r as well
      double a = c * entry_or(problem.x_min, k, -kInf), b = c * entry_or(problem.x_max, k, kInf);
      if (c < 0) std::swap(a, b);
      lo = std::max(lo, a);
      hi = std::min(hi, b);
    }
    qp.theta_lb(lay.r_offset + j) = problem.r_lb.size() != 0 ? problem.r_lb(j) : lo;
    qp.theta_ub(lay.r_offset + j) = problem.r_ub.size() != 0 ? problem.r_ub(j) : hi;
  }
  if (nd > 0) {
    // A quarter of the half-range of what d acts on, about zero.
    const Vector& lo = dm.kind == "input" ? problem.u_min : problem.y_min;
    const Vector& hi = dm.kind == "input" ? problem.u_max : problem.y_max;
    for (Index j = 0; j < nd; ++j) {
      const double a = entry_or(lo, j, -kInf), b = entry_or(hi, j, kInf);
      const double w = std::isfinite(a) && std::isfinite(b) ? 0.125 * (b - a) : kInf;
      qp.theta_lb(lay.d_offset + j) = problem.d_lb.size() != 0 ? problem.d_lb(j) : -w;
      qp.theta_ub(lay.d_offset + j) = problem.d_ub.size() != 0 ? problem.d_ub(j) : w;
    }
  }
  qp.theta_A = Matrix::Zero(0, p);
  qp.theta_b = Vector::Zero(0);
}

// The parameters' names: the states', u_prev, r, d.
void name_parameters(const MpcProblem& problem, const Shape& sh, CondensedMpc& out) {
  const Index nx = sh.nx, nr = sh.nr, nd = sh.nd;
  const ParameterLayout& lay = out.layout;
  ParametricQp& qp = out.qp;
  qp.parameter_names.clear();
  for (Index k = 0; k < nx; ++k)
    qp.parameter_names.push_back(problem.state_names.empty() ? fmt::format("x{}", k + 1)
                                                             : problem.state_names[static_cast<std::size_t>(k)]);
  for (Index k = 0; k < lay.nu_prev; ++k) qp.parameter_names.push_back(indexed_name("u_prev", lay.nu_prev, k));
  for (Index k = 0; k < nr; ++k) qp.parameter_names.push_back(indexed_name("r", nr, k));
  for (Index k = 0; k < nd; ++k) qp.parameter_names.push_back(indexed_name("d", nd, k));
  qp.name = fmt::format("mpc_N{}", sh.N);
}

}  // namespace

CondensedMpc condense(const MpcProblem& problem) {
  problem.validate();
  const model::DiscreteLti& sys = problem.model;
  Shape sh;
  sh.nx = problem.nx(), sh.nu = problem.nu(), sh.ny = problem.ny();
  sh.N = problem.horizon;
  const Index nx = sh.nx, nu = sh.nu;

  CondensedMpc out;
  out.nu = nu;

  // Blocks of the input: block j covers steps start[j] .. start[j] + len[j] - 1.
  std::vector<int> blocks = problem.move_blocks;
  if (blocks.empty()) blocks.assign(static_cast<std::size_t>(sh.N), 1);
  sh.nb = static_cast<Index>(blocks.size());
  out.n_blocks = sh.nb;
  for (Index j = 0; j < sh.nb; ++j)
    for (int s = 0; s < blocks[static_cast<std::size_t>(j)]; ++s) sh.block_of_step.push_back(j);

  // Terminal weight and tracking target.
  out.P = problem.P.size() != 0 ? problem.P : model::solve_dare(sys.A, sys.B, problem.Q, problem.R);
  out.P = 0.5 * (out.P + out.P.transpose());
  tracking_target(sys, problem.tracked_outputs, out.Mx, out.Mu);
  sh.nr = static_cast<Index>(problem.tracked_outputs.size());
  out.disturbance = disturbance_model(sys, problem.disturbance);
  const DisturbanceModel& dm = out.disturbance;
  sh.nd = dm.size();
  disturbance_target(sys, problem.tracked_outputs, dm, out.Mxd, out.Mud);

  // Which features exist.
  sh.has_du = has_finite(problem.du_min) || has_finite(problem.du_max);
  sh.soft_x = problem.soft_states && (has_finite(problem.x_min) || has_finite(problem.x_max));
  sh.soft_y = problem.soft_outputs && (has_finite(problem.y_min) || has_finite(problem.y_max));
  out.has_slack = sh.soft_x || sh.soft_y;
  sh.nv = sh.nb * nu;
  sh.n = sh.nv + (out.has_slack ? 1 : 0);
  sh.slack = out.has_slack ? sh.n - 1 : -1;

  ParameterLayout& lay = out.layout;
  lay.x_offset = 0;
  lay.nx = nx;
  if (sh.has_du) {
    lay.u_prev_offset = nx;
    lay.nu_prev = nu;
  }
  if (sh.nr > 0) {
    lay.r_offset = nx + lay.nu_prev;
    lay.nr = sh.nr;
  }
  if (sh.nd > 0) {
    lay.d_offset = nx + lay.nu_prev + lay.nr;
    lay.nd = sh.nd;
  }

  const Prediction pr = predict(sys, dm, sh);
  add_cost(problem, sh, pr, out);
  add_constraints(problem, sh, pr, out);
  set_region_of_interest(problem, sh, out);
  name_parameters(problem, sh, out);
  out.qp.validate();
  return out;
}

}  // namespace empc::mpc
