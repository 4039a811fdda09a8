#pragma once
// The parametric QP that both the online controller and the explicit (mpQP) solver consume:
//   minimize_z  1/2 z'Hz + (f + F theta)'z   subject to   A z <= b + B theta,
// over a region of interest  theta_lb <= theta <= theta_ub  (entries may be +-infinity, meaning "no
// explicit bound": the constraints bound that parameter implicitly) and theta_A theta <= theta_b.
// The letters follow the mpQP exchange format (docs/formats.md).
#include <string>
#include <vector>

#include "empc/core/types.hpp"

namespace empc::mpc {

struct ParametricQp {
  Matrix H;                                  ///< n x n, symmetric positive definite
  Vector f;                                  ///< n
  Matrix F;                                  ///< n x p
  Matrix A;                                  ///< m x n
  Vector b;                                  ///< m
  Matrix B;                                  ///< m x p
  Vector theta_lb, theta_ub;                 ///< p each; -inf / +inf allowed
  Matrix theta_A;                            ///< k x p (k may be 0)
  Vector theta_b;                            ///< k
  std::vector<std::string> parameter_names;  ///< p names ("theta0".. when not given)
  std::string name;

  Index n() const { return H.rows(); }
  Index m() const { return A.rows(); }
  Index p() const { return F.cols(); }

  /// Throws empc::Error (naming the field and the reason) on inconsistent sizes, non-finite
  /// entries (bounds excepted), lb > ub, or H not symmetric positive definite.
  void validate() const;
};

/// The same problem with every constraint row (a_i, b_i, B_i) divided by |a_i|, or, for a row whose a_i
/// is zero or below 1e-12 of its largest entry, by that entry (all-zero rows stay). Solutions and active
/// sets do not change; the multiplier of row i becomes lambda_i * scale(i). Tolerances applied to the
/// result mean the same for a row however it was scaled. `scale` (when given) receives the divisors.
ParametricQp with_unit_rows(const ParametricQp& qp, Vector* scale = nullptr);

}  // namespace empc::mpc
