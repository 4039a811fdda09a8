// The mpQP solver's entry points; the exploration itself is in explorer.hpp.
#include "empc/mpqp/mpqp_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "empc/core/error.hpp"
#include "mpqp/explorer.hpp"

namespace empc::mpqp {

std::string_view to_string(MpqpStatus status) {
  switch (status) {
    case MpqpStatus::solved: return "solved";
    case MpqpStatus::time_limit: return "time_limit";
    case MpqpStatus::region_limit: return "region_limit";
    case MpqpStatus::memory_limit: return "memory_limit";
    case MpqpStatus::no_feasible_parameter: return "no_feasible_parameter";
    case MpqpStatus::numerical_error: return "numerical_error";
  }
  return "unknown";
}

ExplicitSolution solve_mpqp(const mpc::ParametricQp& problem, const MpqpSettings& settings) {
  problem.validate();
  for (Index j = 0; j < problem.p(); ++j)
    if (std::isfinite(problem.theta_lb(j)) &&
        problem.theta_ub(j) - problem.theta_lb(j) <= 1e-12 * std::max(1.0, std::abs(problem.theta_lb(j))))
      throw Error(
          fmt::format("theta_ub({0}) - theta_lb({0}) = {1:.3g}: the region of interest is not "
                      "full-dimensional (substitute the fixed parameter into f and b)",
                      j, problem.theta_ub(j) - problem.theta_lb(j)));
  if (problem.n() > 0) {
    const Eigen::SelfAdjointEigenSolver<Matrix> es(0.5 * (problem.H + problem.H.transpose()), Eigen::EigenvaluesOnly);
    const double lo = es.eigenvalues().minCoeff(), hi = es.eigenvalues().maxCoeff();
    if (!(lo > 0) || hi > kMaxHessianCondition * lo)
      throw Error(
          fmt::format("H: condition number {:.3g} is above {:.0e}: the explicit solution cannot be "
                      "computed to its accuracy (rescale the decision variables, or raise the smallest "
                      "weights)",
                      lo > 0 ? hi / lo : INFINITY, kMaxHessianCondition));
  }
  if (settings.time_limit < 0) throw Error("time_limit: must be non-negative");
  if (settings.region_limit < 0) throw Error("region_limit: must be non-negative");
  if (settings.memory_limit < 0) throw Error("memory_limit: must be non-negative");
  // Rows of unit norm: the tolerances then mean the same for a row however it was scaled.
  Vector scale;
  const mpc::ParametricQp scaled = mpc::with_unit_rows(problem, &scale);
  Explorer explorer(scaled, settings);
  ExplicitSolution solution = explorer.run();
  // The multipliers of the scaled rows, of the problem's: lambda_i = lambda_scaled_i / scale_i.
  for (CriticalRegion& reg : solution.regions)
    for (std::size_t a = 0; a < reg.active_set.size() && static_cast<Index>(a) < reg.K_dual.rows(); ++a) {
      const double s = scale(reg.active_set[a]);
      reg.K_dual.row(static_cast<Index>(a)) /= s;
      reg.k_dual(static_cast<Index>(a)) /= s;
    }
  return solution;
}

int find_region(const ExplicitSolution& solution, const Vector& theta, double tolerance) {
  for (std::size_t r = 0; r < solution.regions.size(); ++r) {
    const auto& reg = solution.regions[r];
    if (((reg.E * theta - reg.e).array() <= tolerance).all()) return static_cast<int>(r);
  }
  return -1;
}

}  // namespace empc::mpqp
