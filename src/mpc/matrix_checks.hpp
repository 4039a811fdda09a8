#pragma once
// Checks on vectors, weight and Hessian matrices shared by the mpc stage (internal).
#include <cmath>
#include <string>

#include "empc/core/types.hpp"

namespace empc::mpc::detail {

/// Relative tolerance of the symmetry test: |M - M'|_max <= kSymmetryTol * |M|_max.
inline constexpr double kSymmetryTol = 1e-9;
/// Relative tolerance of the semidefiniteness test: lambda_min >= -kPsdTol * |M|_max.
inline constexpr double kPsdTol = 1e-9;

/// Throws "<what>: not symmetric (...)" unless M is symmetric to relative kSymmetryTol.
void check_symmetric(const Matrix& m, const std::string& what);
/// Throws "<what>: not positive semidefinite (...)" unless the symmetric part of M is PSD.
void check_positive_semidefinite(const Matrix& m, const std::string& what);
/// Throws "<what>: not positive definite" unless the Cholesky factorisation of M succeeds.
void check_positive_definite(const Matrix& m, const std::string& what);
/// Throws "<what>(i) is NaN" for the first NaN entry of v.
void check_not_nan(const Vector& v, const std::string& what);

/// Whether v has a finite entry (a bound vector that bounds something).
inline bool has_finite(const Vector& v) {
  for (Index i = 0; i < v.size(); ++i)
    if (std::isfinite(v(i))) return true;
  return false;
}

}  // namespace empc::mpc::detail
