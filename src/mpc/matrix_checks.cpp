#include "mpc/matrix_checks.hpp"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>

#include "empc/core/error.hpp"

namespace empc::mpc::detail {

void check_not_nan(const Vector& v, const std::string& what) {
  for (Index i = 0; i < v.size(); ++i)
    if (std::isnan(v(i))) throw Error(fmt::format("{}({}) is NaN", what, i));
}

void check_symmetric(const Matrix& m, const std::string& what) {
  if (m.rows() != m.cols())
    throw Error(fmt::format("{}: expected a square matrix, got {}x{}", what, m.rows(), m.cols()));
  if (m.size() == 0) return;
  const double scale = m.cwiseAbs().maxCoeff();
  const double asym = (m - m.transpose()).cwiseAbs().maxCoeff();
  if (asym > kSymmetryTol * scale)
    throw Error(fmt::format("{}: not symmetric (max |M - M'| = {:.3g}, max |M| = {:.3g})", what, asym, scale));
}

void check_positive_semidefinite(const Matrix& m, const std::string& what) {
  check_symmetric(m, what);
  if (m.size() == 0) return;
  const Matrix sym = 0.5 * (m + m.transpose());
  Eigen::SelfAdjointEigenSolver<Matrix> eig(sym, Eigen::EigenvaluesOnly);
  if (eig.info() != Eigen::Success) throw Error(fmt::format("{}: eigenvalue computation failed", what));
  const double lambda_min = eig.eigenvalues().minCoeff();
  const double scale = sym.cwiseAbs().maxCoeff();
  if (lambda_min < -kPsdTol * scale)
    throw Error(fmt::format("{}: not positive semidefinite (smallest eigenvalue {:.6g})", what, lambda_min));
}

void check_positive_definite(const Matrix& m, const std::string& what) {
  check_symmetric(m, what);
  if (m.size() == 0) return;
  const Matrix sym = 0.5 * (m + m.transpose());
  Eigen::LLT<Matrix> llt(sym);
  if (llt.info() != Eigen::Success) throw Error(fmt::format("{}: not positive definite", what));
}

}  // namespace empc::mpc::detail
