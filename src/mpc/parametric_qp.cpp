#include "empc/mpc/parametric_qp.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "empc/core/error.hpp"
#include "mpc/matrix_checks.hpp"

namespace empc::mpc {

namespace {

// The number of parameters that most fields agree on (F first on a tie), so that the error names the
// field that disagrees rather than the one checked first.
Index agreed_parameter_count(const ParametricQp& qp) {
  std::array<Index, 4> votes{qp.F.cols(), qp.theta_lb.size(), qp.theta_ub.size(), qp.B.cols()};
  const int voters = qp.B.rows() > 0 ? 4 : 3;
  Index best = votes[0];
  int best_count = 0;
  for (int i = 0; i < voters; ++i) {
    int count = 0;
    for (int j = 0; j < voters; ++j) count += votes[j] == votes[i] ? 1 : 0;
    if (count > best_count) {
      best = votes[i];
      best_count = count;
    }
  }
  return best;
}

}  // namespace

void ParametricQp::validate() const {
  if (H.rows() != H.cols()) throw Error(fmt::format("H: expected a square matrix, got {}x{}", H.rows(), H.cols()));
  const Index nz = H.rows();
  if (nz == 0) throw Error("H: empty (the QP has no decision variables)");
  const Index np = agreed_parameter_count(*this);
  check_size(f, nz, "f");
  check_shape(F, nz, np, "F");
  const Index nc = A.rows();
  check_shape(A, nc, nz, "A");
  check_size(b, nc, "b");
  check_shape(B, nc, np, "B");
  check_size(theta_lb, np, "theta_lb");
  check_size(theta_ub, np, "theta_ub");
  const Index nk = theta_A.rows();
  if (!(nk == 0 && theta_b.size() == 0)) {  // an empty theta_A of any width means "no constraints"
    check_shape(theta_A, nk, np, "theta_A");
    check_size(theta_b, nk, "theta_b");
  }
  if (!parameter_names.empty() && static_cast<Index>(parameter_names.size()) != np)
    throw Error(fmt::format("parameter_names: expected {} names (or none), got {}", np, parameter_names.size()));

  check_finite(H, "H");
  check_finite(f, "f");
  check_finite(F, "F");
  check_finite(A, "A");
  check_finite(b, "b");
  check_finite(B, "B");
  check_finite(theta_A, "theta_A");
  check_finite(theta_b, "theta_b");
  detail::check_not_nan(theta_lb, "theta_lb");
  detail::check_not_nan(theta_ub, "theta_ub");
  for (Index i = 0; i < np; ++i) {
    if (theta_lb(i) == INFINITY) throw Error(fmt::format("theta_lb({}) is +inf", i));
    if (theta_ub(i) == -INFINITY) throw Error(fmt::format("theta_ub({}) is -inf", i));
    if (theta_lb(i) > theta_ub(i))
      throw Error(fmt::format("theta_lb({}) > theta_ub({}) ({} > {})", i, i, theta_lb(i), theta_ub(i)));
  }
  detail::check_symmetric(H, "H");
  detail::check_positive_definite(H, "H");
}

ParametricQp with_unit_rows(const ParametricQp& qp, Vector* scale) {
  ParametricQp out = qp;
  if (scale) *scale = Vector::Ones(qp.m());
  for (Index i = 0; i < qp.m(); ++i) {
    const double a = qp.A.row(i).norm();
    const double size = std::max({a, qp.B.row(i).norm(), std::abs(qp.b(i))});
    const double s = a > 1e-12 * size ? a : size;
    if (!(s > 0) || !std::isfinite(s)) continue;
    out.A.row(i) /= s;
    out.B.row(i) /= s;
    out.b(i) /= s;
    if (scale) (*scale)(i) = s;
  }
  return out;
}

}  // namespace empc::mpc
