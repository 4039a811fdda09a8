#include "empc/model/lti.hpp"

#include <fmt/format.h>

#include <cmath>
#include <unsupported/Eigen/MatrixFunctions>
#include <utility>

#include "empc/core/error.hpp"

namespace empc::model {

namespace {

// Validates (A, B, C, D) in place; an empty D becomes the ny x nu zero matrix.
void validate_matrices(const Matrix& A, const Matrix& B, const Matrix& C, Matrix& D) {
  if (A.rows() != A.cols()) throw Error(fmt::format("A: expected a square matrix, got {}x{}", A.rows(), A.cols()));
  if (A.rows() == 0) throw Error("A: expected at least one state, got a 0x0 matrix");
  const Index nx = A.rows();
  if (B.rows() != nx) throw Error(fmt::format("B: expected {} rows, got {}", nx, B.rows()));
  if (C.cols() != nx) throw Error(fmt::format("C: expected {} columns, got {}", nx, C.cols()));
  if (D.size() == 0) D = Matrix::Zero(C.rows(), B.cols());
  check_shape(D, C.rows(), B.cols(), "D");
  check_finite(A, "A");
  check_finite(B, "B");
  check_finite(C, "C");
  check_finite(D, "D");
}

void check_sampling_time(double dt) {
  if (!std::isfinite(dt) || dt <= 0.0)
    throw Error(fmt::format("dt: expected a finite positive sampling time, got {}", dt));
}

}  // namespace

Eigen::VectorXcd eigenvalues_of(const Matrix& A) {
  Eigen::EigenSolver<Matrix> solver(A, false);
  if (solver.info() != Eigen::Success) throw Error("A: eigenvalue computation did not converge");
  return solver.eigenvalues();
}

LtiSystem::LtiSystem(Matrix A_, Matrix B_, Matrix C_, Matrix D_)
    : A(std::move(A_)), B(std::move(B_)), C(std::move(C_)), D(std::move(D_)) {
  validate_matrices(A, B, C, D);
}

Eigen::VectorXcd LtiSystem::eigenvalues() const { return eigenvalues_of(A); }

DiscreteLti::DiscreteLti(Matrix A_, Matrix B_, Matrix C_, Matrix D_, double dt_)
    : A(std::move(A_)), B(std::move(B_)), C(std::move(C_)), D(std::move(D_)), dt(dt_) {
  validate_matrices(A, B, C, D);
  check_sampling_time(dt);
}

Eigen::VectorXcd DiscreteLti::eigenvalues() const { return eigenvalues_of(A); }

DiscreteLti discretize_zoh(const LtiSystem& sys, double dt) {
  check_sampling_time(dt);
  const Index nx = sys.nx(), nu = sys.nu();
  // Van Loan: exp([A B; 0 0] dt) = [Ad Bd; 0 I] with Bd = int_0^dt exp(A s) ds B.
  Matrix M = Matrix::Zero(nx + nu, nx + nu);
  M.topLeftCorner(nx, nx) = sys.A * dt;
  M.topRightCorner(nx, nu) = sys.B * dt;
  const Matrix E = M.exp();
  Matrix Ad = E.topLeftCorner(nx, nx);
  Matrix Bd = E.topRightCorner(nx, nu);
  check_finite(Ad, "discretize_zoh: A*dt (matrix exponential overflowed)");
  return DiscreteLti(std::move(Ad), std::move(Bd), sys.C, sys.D, dt);
}

}  // namespace empc::model
