// Uses the installed empc: the flexible joint, DLQR, and one explicit MPC evaluation; the installed
// version header agrees with the package version.
#include <cstdio>
#include <string_view>

#include "empc/core/version.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/model/flexible_joint.hpp"
#include "empc/model/lqr.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

int main() {
  if (empc::kVersion != std::string_view(EMPC_PACKAGE_VERSION)) {
    std::printf("version.hpp says %s, the package %s\n", empc::kVersion.data(), EMPC_PACKAGE_VERSION);
    return 1;
  }
  const auto sys = empc::model::discretize_zoh(empc::model::flexible_joint_paper_eq7(), 0.02);
  const auto gain = empc::model::dlqr(sys.A, sys.B, Eigen::Vector4d(10, 1, 1, 1).asDiagonal().toDenseMatrix(),
                                      Eigen::MatrixXd::Identity(1, 1));
  const auto cm = empc::mpc::condense(empc::mpc::flexible_joint_benchmark(2));
  const auto sol = empc::mpqp::solve_mpqp(cm.qp);
  const empc::explicit_::ExplicitController law(sol, cm.nu);
  Eigen::VectorXd theta = Eigen::VectorXd::Zero(6), u;
  theta(5) = 0.1;
  const bool found = law.evaluate(theta, u) == empc::explicit_::EvalStatus::found;
  std::printf("K(0) = %g, regions = %zu, u = %g\n", gain.K(0, 0), sol.regions.size(), found ? u(0) : 0.0);
  return found && sol.regions.size() > 1 ? 0 : 1;
}
