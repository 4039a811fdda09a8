#include "empc/model/lqr.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <optional>
#include <string>

#include "empc/core/error.hpp"
#include "empc/model/lti.hpp"

// Method (docs/model.md): the structure-preserving doubling algorithm (SDA) gives a first solution, a
// few Newton (Kleinman/Hewer) steps in correction form polish it. When SDA does not reach a stabilising
// solution (typically Q only semidefinite with (A, Q) not detectable), a stabilising gain from SDA on
// Q + s I starts Hewer's iteration, which converges to the stabilising solution whenever one exists.
// Every returned P is checked: A - B K must be Schur stable and the DARE residual small.

namespace empc::model {

namespace {

using Complex = std::complex<double>;
using ComplexMatrix = Eigen::MatrixXcd;

constexpr double kRankTolerance = 1e-7;     // relative PBH rank threshold
constexpr double kUnitCircleWindow = 1e-6;  // eigenvalues this close to |lambda| = 1 count as on it
constexpr double kAcceptResidual = 1.5e-8;  // sqrt(eps): larger residuals are reported as failures
constexpr double kTargetResidual = 1e-15;

std::string format_complex(Complex z) {
  if (z.imag() == 0.0) return fmt::format("{:.6g}", z.real());
  return fmt::format("{:.6g}{:+.6g}i", z.real(), z.imag());
}

double spectral_radius(const Matrix& A) {
  Eigen::EigenSolver<Matrix> solver(A, false);
  if (solver.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return solver.eigenvalues().cwiseAbs().maxCoeff();
}

double smallest_singular_value(const ComplexMatrix& M) {
  Eigen::JacobiSVD<ComplexMatrix> svd(M);
  const auto& s = svd.singularValues();
  // A wide or tall matrix has min(rows, cols) singular values; rank deficiency needs the smallest one.
  return s.size() == 0 ? 0.0 : s(s.size() - 1);
}

void check_pair(const Matrix& A, const Matrix& B) {
  if (A.rows() != A.cols()) throw Error(fmt::format("A: expected a square matrix, got {}x{}", A.rows(), A.cols()));
  if (A.rows() == 0) throw Error("A: expected at least one state, got a 0x0 matrix");
  if (B.rows() != A.rows()) throw Error(fmt::format("B: expected {} rows, got {}", A.rows(), B.rows()));
  if (B.cols() == 0) throw Error(fmt::format("B: expected at least one input column, got {}x0", B.rows()));
  check_finite(A, "A");
  check_finite(B, "B");
}

// First eigenvalue with |lambda| >= 1 - tol that fails the PBH rank test for (A, B), if any.
std::optional<Complex> unstabilisable_mode(const Matrix& A, const Matrix& B, double tol) {
  const Index n = A.rows(), m = B.cols();
  const Eigen::VectorXcd lambda = eigenvalues_of(A);
  Matrix AB(n, n + m);
  AB << A, B;
  const double scale = std::max(1.0, AB.norm());
  for (Index i = 0; i < lambda.size(); ++i) {
    if (std::abs(lambda(i)) < 1.0 - tol) continue;
    ComplexMatrix M(n, n + m);
    M.leftCols(n) = A.cast<Complex>() - lambda(i) * ComplexMatrix::Identity(n, n);
    M.rightCols(m) = B.cast<Complex>();
    if (smallest_singular_value(M) <= kRankTolerance * scale) return lambda(i);
  }
  return std::nullopt;
}

// First eigenvalue on the unit circle that is unobservable through Q (PBH on [A - lambda I; Q]). Such a
// mode is an eigenvalue of the symplectic pencil on the unit circle: no stabilising solution exists.
std::optional<Complex> unobservable_unit_circle_mode(const Matrix& A, const Matrix& Q) {
  const Index n = A.rows();
  const Eigen::VectorXcd lambda = eigenvalues_of(A);
  const double scale = std::max(1.0, std::sqrt(A.squaredNorm() + Q.squaredNorm()));
  for (Index i = 0; i < lambda.size(); ++i) {
    if (std::abs(std::abs(lambda(i)) - 1.0) > kUnitCircleWindow) continue;
    ComplexMatrix M(2 * n, n);
    M.topRows(n) = A.cast<Complex>() - lambda(i) * ComplexMatrix::Identity(n, n);
    M.bottomRows(n) = Q.cast<Complex>();
    if (smallest_singular_value(M) <= kRankTolerance * scale) return lambda(i);
  }
  return std::nullopt;
}

void check_weights(const Matrix& Q, const Matrix& R, Index nx, Index nu) {
  check_shape(Q, nx, nx, "Q");
  check_shape(R, nu, nu, "R");
  check_finite(Q, "Q");
  check_finite(R, "R");
  const double q_scale = std::max(1.0, Q.norm()), r_scale = std::max(1.0, R.norm());
  if ((Q - Q.transpose()).norm() > 1e-10 * q_scale)
    throw Error(fmt::format("Q: expected a symmetric matrix, |Q - Q'|_F = {:.3g}", (Q - Q.transpose()).norm()));
  if ((R - R.transpose()).norm() > 1e-10 * r_scale)
    throw Error(fmt::format("R: expected a symmetric matrix, |R - R'|_F = {:.3g}", (R - R.transpose()).norm()));
  const Matrix Qs = 0.5 * (Q + Q.transpose()), Rs = 0.5 * (R + R.transpose());
  const double q_min = Eigen::SelfAdjointEigenSolver<Matrix>(Qs, Eigen::EigenvaluesOnly).eigenvalues()(0);
  if (q_min < -1e-10 * q_scale)
    throw Error(fmt::format("Q: expected a positive semidefinite matrix, smallest eigenvalue {:.6g}", q_min));
  const double r_min = Eigen::SelfAdjointEigenSolver<Matrix>(Rs, Eigen::EigenvaluesOnly).eigenvalues()(0);
  if (!(r_min > 1e-13 * r_scale))
    throw Error(fmt::format("R: expected a positive definite matrix, smallest eigenvalue {:.6g}", r_min));
}

// K = (R + B'PB)^{-1} B'PA and the DARE residual A'PA - P + Q - A'PB K (symmetrised).
struct Evaluation {
  Matrix K, residual;
};

Evaluation evaluate(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R, const Matrix& P) {
  const Matrix PA = P * A, PB = P * B;
  const Matrix S = R + B.transpose() * PB;
  Evaluation e;
  Eigen::LDLT<Matrix> ldlt(0.5 * (S + S.transpose()));
  e.K = ldlt.solve(PB.transpose() * A);
  Matrix res = A.transpose() * PA - P + Q - (A.transpose() * PB) * e.K;
  e.residual = 0.5 * (res + res.transpose());
  return e;
}

double relative(const Matrix& residual, const Matrix& P) { return residual.norm() / std::max(1.0, P.norm()); }

// Solves the Stein equation X - F' X F = W for Schur-stable F.
Matrix solve_stein(const Matrix& F, const Matrix& W) {
  const Index n = F.rows();
  if (n <= 20) {
    // vec(F' X F) = (F' kron F') vec(X).
    Matrix K = Matrix::Identity(n * n, n * n);
    for (Index l = 0; l < n; ++l)
      for (Index j = 0; j < n; ++j) {
        const double f_lj = F(l, j);
        if (f_lj == 0.0) continue;
        for (Index k = 0; k < n; ++k)
          for (Index i = 0; i < n; ++i) K(i + n * j, k + n * l) -= f_lj * F(k, i);
      }
    const Vector x = K.partialPivLu().solve(Eigen::Map<const Vector>(W.data(), n * n));
    Matrix X = Eigen::Map<const Matrix>(x.data(), n, n);
    return 0.5 * (X + X.transpose());
  }
  // Squared Smith iteration: X = sum_k (F')^k W F^k, doubling the number of terms each step.
  Matrix X = W, Fk = F;
  for (int it = 0; it < 64; ++it) {
    const Matrix term = Fk.transpose() * X * Fk;
    X += term;
    Fk = Fk * Fk;
    if (term.norm() <= 1e-17 * X.norm() || Fk.norm() == 0.0) break;
  }
  return 0.5 * (X + X.transpose());
}

// Structure-preserving doubling for X = A'X(I + G X)^{-1}A + H, G = B R^{-1} B'. Returns H_k on
// convergence (which may still be a non-stabilising solution: the caller checks).
std::optional<Matrix> sda(const Matrix& A, const Matrix& G, const Matrix& H) {
  const Index n = A.rows();
  const Matrix I = Matrix::Identity(n, n);
  Matrix Ak = A, Gk = G, Hk = H;
  for (int it = 0; it < 100; ++it) {
    const Eigen::PartialPivLU<Matrix> lu(I + Gk * Hk);
    const Matrix WA = lu.solve(Ak), WG = lu.solve(Gk);
    const Matrix A_next = Ak * WA;
    Matrix G_next = Gk + Ak * WG * Ak.transpose();
    Matrix H_next = Hk + Ak.transpose() * Hk * WA;
    G_next = 0.5 * (G_next + G_next.transpose());
    H_next = 0.5 * (H_next + H_next.transpose());
    if (!A_next.allFinite() || !G_next.allFinite() || !H_next.allFinite()) return std::nullopt;
    const double change = (H_next - Hk).norm();
    Ak = A_next;
    Gk = std::move(G_next);
    Hk = std::move(H_next);
    if (change <= 1e-14 * Hk.norm() || Ak.norm() <= 1e-300) return Hk;
  }
  return std::nullopt;
}

struct Refined {
  Matrix P;
  double residual = std::numeric_limits<double>::infinity();
  bool stabilising = false;
};

// Newton's method on the DARE in correction form: with K = K(P) and F = A - B K, solve
// Delta - F' Delta F = residual(P) and set P += Delta. Each step is Hewer's iteration; it is quadratically
// convergent near the stabilising solution. Only stabilising iterates are kept.
Refined newton(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R, Matrix P, int max_steps) {
  Refined best;
  double previous = std::numeric_limits<double>::infinity();
  for (int step = 0; step <= max_steps; ++step) {
    const Evaluation e = evaluate(A, B, Q, R, P);
    const Matrix F = A - B * e.K;
    if (!e.K.allFinite() || !(spectral_radius(F) < 1.0)) break;
    const double rel = relative(e.residual, P);
    if (rel < best.residual) {
      best.P = P;
      best.residual = rel;
      best.stabilising = true;
    }
    if (rel <= kTargetResidual) break;
    if (rel < 1e-11 && rel > 0.25 * previous) break;  // rounding floor reached
    previous = rel;
    P += solve_stein(F, e.residual);
    P = 0.5 * (P + P.transpose());
    if (!P.allFinite()) break;
  }
  return best;
}

}  // namespace

bool is_stabilisable(const Matrix& A, const Matrix& B, double tol) {
  check_pair(A, B);
  if (!std::isfinite(tol) || tol < 0.0)
    throw Error(fmt::format("tol: expected a finite nonnegative value, got {}", tol));
  return !unstabilisable_mode(A, B, tol).has_value();
}

Matrix solve_dare(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  check_pair(A, B);
  const Index nx = A.rows(), nu = B.cols();
  check_weights(Q, R, nx, nu);
  if (const auto mode = unstabilisable_mode(A, B, 1e-9))
    throw Error(fmt::format("(A, B) is not stabilisable: the mode at lambda = {} (|lambda| = {:.6g}) is uncontrollable",
                            format_complex(*mode), std::abs(*mode)));
  if (const auto mode = unobservable_unit_circle_mode(A, Q))
    throw Error(
        fmt::format("DARE: no stabilising solution: the mode at lambda = {} lies on the unit circle and is "
                    "unobservable through Q",
                    format_complex(*mode)));
  const Matrix Qs = 0.5 * (Q + Q.transpose()), Rs = 0.5 * (R + R.transpose());

  // G = B R^{-1} B' = Y'Y with Y = L^{-1} B', R = L L'.
  const Eigen::LLT<Matrix> r_llt(Rs);
  const Matrix Y = r_llt.matrixL().solve(B.transpose());
  const Matrix G = Y.transpose() * Y;

  Refined result;
  if (const auto P0 = sda(A, G, Qs)) result = newton(A, B, Qs, Rs, *P0, 8);
  if (!result.stabilising || result.residual > kAcceptResidual) {
    // Fallback: a stabilising gain from the regularised problem (Q + s I is positive definite, so SDA
    // converges to its stabilising solution), then Hewer's iteration on the true problem.
    const double s = std::max(1.0, Qs.norm());
    if (const auto P_reg = sda(A, G, Qs + s * Matrix::Identity(nx, nx))) {
      const Matrix K0 = evaluate(A, B, Qs + s * Matrix::Identity(nx, nx), Rs, *P_reg).K;
      const Matrix F0 = A - B * K0;
      if (K0.allFinite() && spectral_radius(F0) < 1.0) {
        const Matrix P1 = solve_stein(F0, Qs + K0.transpose() * Rs * K0);
        const Refined hewer = newton(A, B, Qs, Rs, P1, 100);
        if (hewer.stabilising && (!result.stabilising || hewer.residual < result.residual)) result = hewer;
      }
    }
  }
  if (!result.stabilising || result.residual > kAcceptResidual)
    throw Error(
        fmt::format("DARE: no stabilising solution found (best relative residual {:.3g}); (A, B) passed the "
                    "stabilisability test, so the problem is numerically ill-conditioned",
                    result.residual));
  return result.P;
}

LqrGain dlqr(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  LqrGain out;
  out.P = solve_dare(A, B, Q, R);
  const Matrix Qs = 0.5 * (Q + Q.transpose()), Rs = 0.5 * (R + R.transpose());
  const Evaluation e = evaluate(A, B, Qs, Rs, out.P);
  out.K = e.K;
  out.residual = relative(e.residual, out.P);
  out.closed_loop_eigenvalues = eigenvalues_of(A - B * out.K);
  return out;
}

}  // namespace empc::model
