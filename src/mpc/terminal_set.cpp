#include "empc/mpc/terminal_set.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <vector>

#include "empc/core/error.hpp"
#include "mpc/matrix_checks.hpp"
#include "empc/model/lqr.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::mpc {
namespace {

using detail::has_finite;

// Rows a w <= b, grown one at a time.
struct Rows {
  Matrix A;
  Vector b;
  Index n = 0;
  explicit Rows(Index dim) : A(0, dim), b(0) {}
  void add(const Eigen::Ref<const Eigen::RowVectorXd>& a, double rhs) {
    if (n == A.rows()) {
      const Index grow = std::max<Index>(32, n);
      A.conservativeResize(n + grow, Eigen::NoChange);
      b.conservativeResize(n + grow);
    }
    A.row(n) = a;
    b(n) = rhs;
    ++n;
  }
  Matrix matrix() const { return A.topRows(n); }
  Vector rhs() const { return b.head(n); }
};

// Bounds lo <= M w <= hi (finite entries only) as rows of Y w <= g.
void bound_rows(Rows& Y, const Matrix& M, const Vector& lo, const Vector& hi) {
  for (Index k = 0; k < M.rows(); ++k) {
    if (hi.size() && std::isfinite(hi(k))) Y.add(M.row(k), hi(k));
    if (lo.size() && std::isfinite(lo(k))) Y.add(-M.row(k), -lo(k));
  }
}

// max a w over {A w <= b}; +inf when unbounded or the LP fails (the row is then kept).
double row_maximum(const Eigen::RowVectorXd& a, const Matrix& A, const Vector& b) {
  const qp::LpResult lp = qp::solve_lp(-a.transpose(), A, b);
  if (lp.status == qp::LpStatus::optimal) return -lp.objective;
  if (lp.status == qp::LpStatus::infeasible)
    throw Error("mpc.terminal_set: the LQR's admissible set is empty (no steady state strictly inside the bounds)");
  return std::numeric_limits<double>::infinity();
}

}  // namespace

TerminalSet lqr_terminal_set(const MpcProblem& problem, const Matrix& Mx, const Matrix& Mu,
                             const TerminalSetSettings& settings, const Matrix& output_offset) {
  const model::DiscreteLti& sys = problem.model;
  const Index nx = problem.nx(), nu = problem.nu();
  const Index nr = Mx.cols();
  const bool has_du = has_finite(problem.du_min) || has_finite(problem.du_max);
  const Index nl = has_du ? nu : 0;
  const Index nw = nx + nr + nl;
  require(settings.max_steps >= 1, "mpc.terminal_set: max_steps must be at least 1");
  require(settings.steady_state_margin > 0 && settings.steady_state_margin < 1,
          "mpc.terminal_set: the steady-state margin must lie in (0, 1)");

  const model::LqrGain lqr = model::dlqr(sys.A, sys.B, problem.Q, problem.R);
  const Matrix& K = lqr.K;
  const Matrix AK = sys.A - sys.B * K;
  if (AK.eigenvalues().cwiseAbs().maxCoeff() >= 1.0 - 1e-9)
    throw Error("mpc.terminal_set: the LQR of (A, B, Q, R) does not stabilise the model");

  // w+ = Phi w: e+ = AK e, r+ = r, u_last+ = Mu r - K e.
  Matrix Phi = Matrix::Zero(nw, nw);
  Phi.topLeftCorner(nx, nx) = AK;
  if (nr) Phi.block(nx, nx, nr, nr).setIdentity();
  if (nl) {
    Phi.block(nx + nr, 0, nu, nx) = -K;
    if (nr) Phi.block(nx + nr, nx, nu, nr) = Mu;
  }
  // The quantities bounded at every step, as maps of w: x = e + Mx r, u = Mu r - K e, du = u - u_last,
  // y = C x + D u.
  Matrix X = Matrix::Zero(nx, nw), U = Matrix::Zero(nu, nw);
  X.leftCols(nx).setIdentity();
  U.leftCols(nx) = -K;
  if (nr) {
    X.middleCols(nx, nr) = Mx;
    U.middleCols(nx, nr) = Mu;
  }
  Rows Y(nw);
  bound_rows(Y, U, problem.u_min, problem.u_max);
  if (nl) {
    Matrix dU = U;
    dU.rightCols(nl) -= Matrix::Identity(nu, nu);
    bound_rows(Y, dU, problem.du_min, problem.du_max);
  }
  if (!problem.soft_states) bound_rows(Y, X, problem.x_min, problem.x_max);
  if (!problem.soft_outputs && sys.ny() > 0) {
    Matrix Yo = sys.C * X + sys.D * U;
    if (output_offset.size() > 0) {
      check_shape(output_offset, sys.ny(), nr, "mpc.terminal_set: output offset");
      Yo.middleCols(nx, nr) += output_offset;
    }
    bound_rows(Y, Yo, problem.y_min, problem.y_max);
  }
  const Matrix Y0 = Y.matrix();
  const Vector g = Y.rhs();
  if (Y0.rows() == 0) throw Error("mpc.terminal_set: the problem has no hard bound for the terminal set to keep");
  for (Index i = 0; i < g.size(); ++i)
    if (!(g(i) > 0))
      throw Error(
          fmt::format("mpc.terminal_set: the steady state at the origin is not strictly inside the bound of "
                      "row {} (right-hand side {})",
                      i, g(i)));

  // S: steady states [0; r; Mu r] strictly inside, and O_0.
  Rows O(nw);
  Matrix Wss = Matrix::Zero(nw, nw);  // w -> w_ss(r)
  if (nr) {
    Wss.block(nx, nx, nr, nr).setIdentity();
    if (nl) Wss.block(nx + nr, nx, nu, nr) = Mu;
  }
  const Matrix Yss = Y0 * Wss;
  for (Index i = 0; i < Yss.rows(); ++i)
    if (Yss.row(i).norm() > 0) O.add(Yss.row(i), (1.0 - settings.steady_state_margin) * g(i));
  const Index n_steady = O.n;
  for (Index i = 0; i < Y0.rows(); ++i) O.add(Y0.row(i), g(i));

  // Add Y Phi^t w <= g until every new row is redundant.
  Matrix Pt = Phi;
  int t = 1;
  for (;; ++t) {
    if (t > settings.max_steps)
      throw Error(
          fmt::format("mpc.terminal_set: the LQR's admissible set is not determined within {} steps (the "
                      "bounds may not contain a neighbourhood of every admissible steady state)",
                      settings.max_steps));
    const Matrix Yt = Y0 * Pt;
    const Matrix A = O.matrix();
    const Vector b = O.rhs();
    bool all_redundant = true;
    std::vector<Index> needed;
    for (Index i = 0; i < Yt.rows(); ++i)
      if (row_maximum(Yt.row(i), A, b) > g(i) + settings.redundancy_tolerance * std::max(1.0, std::abs(g(i)))) {
        all_redundant = false;
        needed.push_back(i);
      }
    if (all_redundant) break;
    for (Index i : needed) O.add(Yt.row(i), g(i));
    Pt = Pt * Phi;
  }

  // Drop the redundant rows (the steady-state rows stay: they are what bounds the reference).
  Matrix A = O.matrix();
  Vector b = O.rhs();
  std::vector<bool> keep(static_cast<std::size_t>(A.rows()), true);
  for (Index i = n_steady; i < A.rows(); ++i) {
    Matrix Ao(A.rows() - 1, nw);
    Vector bo(A.rows() - 1);
    Index k = 0;
    for (Index j = 0; j < A.rows(); ++j)
      if (j != i && keep[static_cast<std::size_t>(j)]) {
        Ao.row(k) = A.row(j);
        bo(k++) = b(j);
      }
    Ao.conservativeResize(k, Eigen::NoChange);
    bo.conservativeResize(k);
    if (row_maximum(A.row(i), Ao, bo) <= b(i) + settings.redundancy_tolerance * std::max(1.0, std::abs(b(i))))
      keep[static_cast<std::size_t>(i)] = false;
  }
  Index kept = 0;
  for (bool k : keep) kept += k ? 1 : 0;
  TerminalSet out;
  out.steps = t - 1;
  out.rows_before = A.rows();
  out.Hx.resize(kept, nx);
  out.Hr.resize(kept, nr);
  out.Hu.resize(kept, nl);
  out.h.resize(kept);
  Index k = 0;
  for (Index i = 0; i < A.rows(); ++i) {
    if (!keep[static_cast<std::size_t>(i)]) continue;
    out.Hx.row(k) = A.row(i).head(nx);
    out.Hr.row(k) = A.row(i).segment(nx, nr);
    out.Hu.row(k) = A.row(i).tail(nl);
    out.h(k) = b(i);
    ++k;
  }
  return out;
}

}  // namespace empc::mpc
