#include "empc/mpqp/feasible_extent.hpp"

#include <cmath>
#include <limits>

#include "empc/qp/lp_solver.hpp"

namespace empc::mpqp {

void feasible_extent(const mpc::ParametricQp& qp, Vector& lo, Vector& hi, bool only_unbounded) {
  const Index n = qp.n(), m = qp.m(), p = qp.p();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  lo = only_unbounded ? qp.theta_lb : Vector::Constant(p, -kInf);
  hi = only_unbounded ? qp.theta_ub : Vector::Constant(p, kInf);
  // The rows of the feasible set in (z, theta).
  std::vector<std::pair<Index, double>> box;  // (+-(j + 1), bound): theta_j <= bound or -theta_j <= -bound
  for (Index j = 0; j < p; ++j) {
    if (std::isfinite(qp.theta_ub(j))) box.emplace_back(j + 1, qp.theta_ub(j));
    if (std::isfinite(qp.theta_lb(j))) box.emplace_back(-(j + 1), -qp.theta_lb(j));
  }
  const Index q = static_cast<Index>(box.size()), k = qp.theta_A.rows();
  Matrix J = Matrix::Zero(m + q + k, n + p);
  Vector h(m + q + k);
  J.topLeftCorner(m, n) = qp.A;
  J.topRightCorner(m, p) = -qp.B;
  h.head(m) = qp.b;
  for (Index i = 0; i < q; ++i) {
    const auto [j, bound] = box[static_cast<std::size_t>(i)];
    J(m + i, n + std::abs(j) - 1) = j > 0 ? 1.0 : -1.0;
    h(m + i) = bound;
  }
  if (k > 0) {
    J.bottomRightCorner(k, p) = qp.theta_A;
    h.tail(k) = qp.theta_b;
  }
  for (Index j = 0; j < p; ++j) {
    if (only_unbounded && std::isfinite(qp.theta_lb(j)) && std::isfinite(qp.theta_ub(j))) continue;
    Vector cost = Vector::Zero(n + p);
    cost(n + j) = 1.0;
    const qp::LpResult a = qp::solve_lp(cost, J, h), b = qp::solve_lp(-cost, J, h);
    lo(j) = a.status == qp::LpStatus::optimal ? a.x(n + j) : -kInf;
    hi(j) = b.status == qp::LpStatus::optimal ? b.x(n + j) : kInf;
  }
}

}  // namespace empc::mpqp
