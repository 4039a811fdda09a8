#pragma once
// Test support for the mpc stage: seeded random MPC problems and a direct, step-by-step evaluation of
// the MPC cost and constraints (the independent reference the condensed QP is compared with).
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "empc/mpc/mpc_problem.hpp"
#include "support/numbers.hpp"

namespace empc::mpc::testing {

using empc::testing::kInf;

/// Seeded generator of random matrices with entries uniform in [-1, 1].
class Random {
public:
  explicit Random(unsigned seed) : gen_(seed) {}
  double uniform(double lo = -1.0, double hi = 1.0) { return std::uniform_real_distribution<double>(lo, hi)(gen_); }
  Matrix matrix(Index rows, Index cols) {
    Matrix m(rows, cols);
    for (Index j = 0; j < cols; ++j)
      for (Index i = 0; i < rows; ++i) m(i, j) = uniform();
    return m;
  }
  Vector vector(Index n, double scale = 1.0) { return scale * matrix(n, 1); }
  /// Symmetric positive definite with eigenvalues >= shift.
  Matrix spd(Index n, double shift = 0.1) {
    const Matrix g = matrix(n, n);
    return g * g.transpose() + shift * Matrix::Identity(n, n);
  }
  /// Symmetric positive semidefinite of the given rank.
  Matrix psd(Index n, Index rank) {
    const Matrix g = matrix(n, rank);
    return g * g.transpose();
  }

private:
  std::mt19937 gen_;
};

/// A random discrete system with spectral radius `rho` (so predictions stay of moderate size).
inline model::DiscreteLti random_system(Random& rnd, Index nx, Index nu, Index ny, bool feedthrough,
                                        double rho = 1.05) {
  model::DiscreteLti sys;
  Matrix A = rnd.matrix(nx, nx);
  const double radius = A.eigenvalues().cwiseAbs().maxCoeff();
  sys.A = A * (rho / radius);
  sys.B = rnd.matrix(nx, nu);
  sys.C = rnd.matrix(ny, nx);
  sys.D = feedthrough ? Matrix(rnd.matrix(ny, nu)) : Matrix(Matrix::Zero(ny, nu));
  sys.dt = 0.1;
  return sys;
}

/// Symmetric bounds [-w, w] with random widths in [lo, hi].
inline void random_bounds(Random& rnd, Index n, double lo, double hi, Vector& vmin, Vector& vmax) {
  vmax.resize(n);
  for (Index i = 0; i < n; ++i) vmax(i) = rnd.uniform(lo, hi);
  vmin = -vmax;
  for (Index i = 0; i < n; ++i) vmin(i) += rnd.uniform(-0.2, 0.2) * vmax(i);  // not symmetric
}

/// The MPC problem evaluated step by step.
struct DirectEvaluation {
  double cost = 0.0;             ///< the full MPC cost, x_0 term included
  std::vector<double> rows;      ///< constraint values g <= 0 in the documented row order
  double max_violation = -kInf;  ///< max over every constraint of every step (per-step semantics)
};

inline double entry_or(const Vector& v, Index i, double fallback) { return v.size() == 0 ? fallback : v(i); }

inline bool any_finite(const Vector& v) {
  return std::any_of(v.data(), v.data() + v.size(), [](double x) { return std::isfinite(x); });
}

/// Evaluates the MPC cost and constraints for the decision z = [v_1..v_nb, eps] by simulation.
/// P, Mx, Mu are the terminal weight and the tracking target (taken as given).
inline DirectEvaluation evaluate_directly(const MpcProblem& p, const Matrix& P, const Matrix& Mx, const Matrix& Mu,
                                          const Vector& x0, const Vector& u_prev, const Vector& r, const Vector& z) {
  const Index nx = p.nx(), nu = p.nu(), N = p.horizon;
  std::vector<int> blocks = p.move_blocks;
  if (blocks.empty()) blocks.assign(static_cast<std::size_t>(N), 1);
  const Index nb = static_cast<Index>(blocks.size());
  const bool soft_x = p.soft_states && (any_finite(p.x_min) || any_finite(p.x_max));
  const bool soft_y = p.soft_outputs && (any_finite(p.y_min) || any_finite(p.y_max));
  const bool has_slack = soft_x || soft_y;
  const double eps = has_slack ? z(z.size() - 1) : 0.0;
  const Vector xr = Mx.cols() > 0 ? Vector(Mx * r) : Vector(Vector::Zero(nx));
  const Vector ur = Mu.cols() > 0 ? Vector(Mu * r) : Vector(Vector::Zero(nu));

  // Inputs step by step.
  std::vector<Vector> u;
  for (Index j = 0; j < nb; ++j)
    for (int s = 0; s < blocks[static_cast<std::size_t>(j)]; ++s) u.push_back(z.segment(j * nu, nu));
  // States x_0 .. x_N.
  std::vector<Vector> x{x0};
  for (Index i = 0; i < N; ++i)
    x.push_back(p.model.A * x[static_cast<std::size_t>(i)] + p.model.B * u[static_cast<std::size_t>(i)]);

  DirectEvaluation out;
  for (Index i = 0; i < N; ++i) {
    const Vector dx = x[static_cast<std::size_t>(i)] - xr, du = u[static_cast<std::size_t>(i)] - ur;
    out.cost += dx.dot(p.Q * dx) + du.dot(p.R * du);
  }
  const Vector dxN = x[static_cast<std::size_t>(N)] - xr;
  out.cost += dxN.dot(P * dxN);
  if (has_slack) out.cost += p.soft_quadratic_weight * eps * eps + p.soft_linear_weight * eps;

  auto push = [&out](double g) { out.rows.push_back(g); };
  auto bound_rows = [&](const Vector& q, const Vector& qmin, const Vector& qmax, double relax) {
    for (Index k = 0; k < q.size(); ++k) {
      const double hi = entry_or(qmax, k, kInf), lo = entry_or(qmin, k, -kInf);
      if (std::isfinite(hi)) push(q(k) - hi - relax);
      if (std::isfinite(lo)) push(lo - q(k) - relax);
    }
  };
  auto output = [&](Index i) {  // y_i with u_N := u_{N-1}
    const Index step = std::min(i, N - 1);
    return Vector(p.model.C * x[static_cast<std::size_t>(i)] + p.model.D * u[static_cast<std::size_t>(step)]);
  };

  // Rows in the documented order: u per block, du per block, x_1..x_N, y_1..y_N, eps >= 0.
  const bool has_du = any_finite(p.du_min) || any_finite(p.du_max);
  for (Index j = 0; j < nb; ++j) bound_rows(z.segment(j * nu, nu), p.u_min, p.u_max, 0.0);
  if (has_du)
    for (Index j = 0; j < nb; ++j)
      bound_rows(Vector(z.segment(j * nu, nu) - (j == 0 ? u_prev : Vector(z.segment((j - 1) * nu, nu)))), p.du_min,
                 p.du_max, 0.0);
  for (Index i = 1; i <= N; ++i) bound_rows(x[static_cast<std::size_t>(i)], p.x_min, p.x_max, soft_x ? eps : 0.0);
  if (p.ny() > 0)
    for (Index i = 1; i <= N; ++i) bound_rows(output(i), p.y_min, p.y_max, soft_y ? eps : 0.0);
  if (has_slack) push(-eps);

  // Per-step semantics (every step's input and rate, no knowledge of blocks): the maximum violation.
  std::vector<double> all;
  auto collect = [&all](const Vector& q, const Vector& qmin, const Vector& qmax, double relax) {
    for (Index k = 0; k < q.size(); ++k) {
      if (std::isfinite(entry_or(qmax, k, kInf))) all.push_back(q(k) - qmax(k) - relax);
      if (std::isfinite(entry_or(qmin, k, -kInf))) all.push_back(qmin(k) - q(k) - relax);
    }
  };
  for (Index i = 0; i < N; ++i) {
    collect(u[static_cast<std::size_t>(i)], p.u_min, p.u_max, 0.0);
    if (has_du)
      collect(Vector(u[static_cast<std::size_t>(i)] - (i == 0 ? u_prev : u[static_cast<std::size_t>(i - 1)])), p.du_min,
              p.du_max, 0.0);
    collect(x[static_cast<std::size_t>(i + 1)], p.x_min, p.x_max, soft_x ? eps : 0.0);
    if (p.ny() > 0) collect(output(i + 1), p.y_min, p.y_max, soft_y ? eps : 0.0);
  }
  if (has_slack) all.push_back(-eps);
  for (double g : all) out.max_violation = std::max(out.max_violation, g);
  return out;
}

}  // namespace empc::mpc::testing
