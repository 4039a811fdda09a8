#include "empc/qp/primal_active_set.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::qp {

double kkt_residual(const Matrix& H, const Vector& f, const Matrix& A, const Vector& b, const Vector& z,
                    const Vector& lambda) {
  const Vector Hz = H * z;
  const Vector g = Hz + f + A.transpose() * lambda;
  double r = g.cwiseAbs().maxCoeff() / (1.0 + Hz.cwiseAbs().maxCoeff() + f.cwiseAbs().maxCoeff());
  if (A.rows() == 0 || !std::isfinite(r)) return r;
  const double zmax = z.cwiseAbs().maxCoeff();
  for (Index i = 0; i < A.rows(); ++i) {
    const double scale = 1.0 + A.row(i).cwiseAbs().sum() * zmax + std::abs(b(i));
    const double slack = b(i) - A.row(i).dot(z);
    r = std::max({r, -slack / scale, std::abs(lambda(i) * slack) / (scale * (1.0 + std::abs(lambda(i)))), -lambda(i)});
  }
  return r;
}

namespace {

// Whether unit row i is linearly independent of the rows W of U: its distance from their span (the
// last diagonal entry of a QR factor of [U_W; u_i]') above 1e-8.
bool independent_of(const Matrix& U, const std::vector<int>& W, Index i) {
  const Index k = static_cast<Index>(W.size());
  if (k >= U.cols()) return false;
  Matrix cols(U.cols(), k + 1);
  for (Index a = 0; a < k; ++a) cols.col(a) = U.row(W[static_cast<std::size_t>(a)]).transpose();
  cols.col(k) = U.row(i).transpose();
  const Eigen::HouseholderQR<Matrix> qr(cols);
  return std::abs(qr.matrixQR()(k, k)) > 1e-8;
}

}  // namespace

PrimalActiveSetResult solve_qp_primal(const Matrix& H, const Vector& f, const Matrix& A, const Vector& b,
                                      const Vector& z_start, int max_iterations) {
  const Index n = H.rows(), m = A.rows();
  check_shape(H, n, n, "H");
  check_size(f, n, "f");
  check_shape(A, m, n, "A");
  check_size(b, m, "b");
  check_finite(H, "H");
  check_finite(f, "f");
  check_finite(A, "A");
  check_finite(b, "b");
  require(H.llt().info() == Eigen::Success, "H must be symmetric positive definite");
  PrimalActiveSetResult res;
  res.z = Vector::Zero(n);
  res.lambda = Vector::Zero(m);

  // Unit rows (zero rows are checked against b and left out).
  Matrix U(m, n);
  Vector c(m), norm(m);
  std::vector<char> used(static_cast<std::size_t>(m), 0);
  for (Index i = 0; i < m; ++i) {
    norm(i) = A.row(i).norm();
    if (norm(i) == 0) {
      if (b(i) < 0) {
        res.status = QpStatus::infeasible;
        return res;
      }
      U.row(i).setZero();
      c(i) = 0;
      continue;
    }
    used[static_cast<std::size_t>(i)] = 1;
    U.row(i) = A.row(i) / norm(i);
    c(i) = b(i) / norm(i);
  }
  auto strictly_feasible = [&](const Vector& z) {
    for (Index i = 0; i < m; ++i)
      if (used[static_cast<std::size_t>(i)] && !(U.row(i).dot(z) < c(i))) return false;
    return true;
  };
  Vector z;
  if (z_start.size() == n && z_start.allFinite() && strictly_feasible(z_start)) {
    z = z_start;
  } else {
    // max t  s.t.  u_i'z + t <= c_i,  t <= 1
    Matrix J = Matrix::Zero(m + 1, n + 1);
    Vector h(m + 1);
    J.topLeftCorner(m, n) = U;
    for (Index i = 0; i < m; ++i) J(i, n) = used[static_cast<std::size_t>(i)] ? 1.0 : 0.0;
    h.head(m) = c;
    J(m, n) = 1.0;
    h(m) = 1.0;
    Vector cost = Vector::Zero(n + 1);
    cost(n) = -1.0;
    const LpResult lp = solve_lp(cost, J, h);
    if (lp.status != LpStatus::optimal || !(lp.x(n) > 0) || !strictly_feasible(lp.x.head(n))) {
      res.status = QpStatus::infeasible;
      return res;
    }
    z = lp.x.head(n);
  }

  const int cap = max_iterations > 0 ? max_iterations : static_cast<int>(10 * (m + n) + 100);
  std::vector<int> W;
  std::vector<char> in_W(static_cast<std::size_t>(m), 0);
  Vector lam_w;
  bool at_minimiser = false;  // after a full step: z minimises over the working set (p is rounding noise)
  res.status = QpStatus::iteration_limit;
  for (int it = 0; it < cap; ++it) {
    res.iterations = it + 1;
    // The working set's equality-constrained QP for the step p: [H U_W'; U_W 0] [p; lam] = [-(Hz + f); 0].
    const Index k = static_cast<Index>(W.size());
    Matrix K = Matrix::Zero(n + k, n + k);
    K.topLeftCorner(n, n) = H;
    for (Index a = 0; a < k; ++a) {
      K.block(n + a, 0, 1, n) = U.row(W[static_cast<std::size_t>(a)]);
      K.block(0, n + a, n, 1) = U.row(W[static_cast<std::size_t>(a)]).transpose();
    }
    Vector rhs = Vector::Zero(n + k);
    const Vector grad = H * z + f;
    rhs.head(n) = -grad;
    const Eigen::PartialPivLU<Matrix> lu(K);
    const Vector sol = lu.solve(rhs);
    if (!sol.allFinite()) {
      res.status = QpStatus::numerical_error;
      break;
    }
    const Vector p = sol.head(n);
    lam_w = sol.tail(k);
    const double zscale = 1.0 + z.cwiseAbs().maxCoeff();
    if (at_minimiser || p.cwiseAbs().maxCoeff() <= 1e-12 * zscale) {
      // At the working set's minimiser: optimal unless a multiplier is negative.
      Index worst = -1;
      const double tol = 1e-11 * (1.0 + grad.cwiseAbs().maxCoeff());
      for (Index a = 0; a < k; ++a)
        if (lam_w(a) < -tol && (worst < 0 || lam_w(a) < lam_w(worst))) worst = a;
      if (worst < 0) {
        res.status = QpStatus::optimal;
        break;
      }
      in_W[static_cast<std::size_t>(W[static_cast<std::size_t>(worst)])] = 0;
      W.erase(W.begin() + worst);
      at_minimiser = false;
      continue;
    }
    // Step along p to the nearest blocking row (ties: the smallest index). A row in the span of the
    // working rows cannot block in exact arithmetic (p is orthogonal to them); one that seems to, by
    // rounding (a duplicate of a working row), is left out rather than made dependent.
    double alpha = 1.0;
    Index block = -1;
    const double pscale = p.cwiseAbs().maxCoeff();
    std::vector<char> skip(static_cast<std::size_t>(m), 0);
    for (;;) {
      alpha = 1.0;
      block = -1;
      for (Index i = 0; i < m; ++i) {
        if (!used[static_cast<std::size_t>(i)] || in_W[static_cast<std::size_t>(i)] ||
            skip[static_cast<std::size_t>(i)])
          continue;
        const double up = U.row(i).dot(p);
        if (!(up > 1e-14 * pscale)) continue;
        const double ratio = std::max(0.0, c(i) - U.row(i).dot(z)) / up;
        if (ratio < alpha) {
          alpha = ratio;
          block = i;
        }
      }
      if (block < 0 || independent_of(U, W, block)) break;
      skip[static_cast<std::size_t>(block)] = 1;
    }
    z += alpha * p;
    if (block >= 0) {
      W.push_back(static_cast<int>(block));
      in_W[static_cast<std::size_t>(block)] = 1;
    } else {
      at_minimiser = true;
    }
  }
  res.z = z;
  for (std::size_t a = 0; a < W.size(); ++a)
    if (static_cast<Index>(a) < lam_w.size()) res.lambda(W[a]) = lam_w(static_cast<Index>(a)) / norm(W[a]);
  res.active_set = W;
  std::sort(res.active_set.begin(), res.active_set.end());
  res.kkt_residual = kkt_residual(H, f, A, b, res.z, res.lambda);
  if (res.status == QpStatus::optimal && !(res.kkt_residual <= 1e-8)) res.status = QpStatus::numerical_error;
  res.objective = 0.5 * res.z.dot(H * res.z) + f.dot(res.z);
  return res;
}

}  // namespace empc::qp
