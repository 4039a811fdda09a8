// FJ-N (shared/benchmarks/flexible-joint.md): sizes, parameter names and region of interest.
#include <gtest/gtest.h>

#include <limits>

#include "empc/core/error.hpp"
#include "support/numbers.hpp"
#include "empc/model/flexible_joint.hpp"
#include "empc/model/lqr.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "mpc/mpc_reference.hpp"

namespace empc::mpc {
namespace {

using empc::testing::kInf;

TEST(FlexibleJointBenchmark, ProblemAsSpecified) {
  const MpcProblem p = flexible_joint_benchmark(4);
  EXPECT_EQ(p.horizon, 4);
  EXPECT_DOUBLE_EQ(p.model.dt, 0.02);
  EXPECT_EQ(p.nx(), 4);
  EXPECT_EQ(p.nu(), 1);
  EXPECT_EQ(p.ny(), 2);
  EXPECT_EQ(p.Q, Eigen::Vector4d(10, 1, 1, 1).asDiagonal().toDenseMatrix());
  EXPECT_EQ(p.R, Matrix::Identity(1, 1));
  EXPECT_EQ(p.P.size(), 0);
  EXPECT_EQ(p.tracked_outputs, std::vector<int>{0});
  EXPECT_FALSE(p.soft_outputs || p.soft_states);
  // The model is the ZOH discretisation of Eq. 7: theta integrates dtheta.
  const model::DiscreteLti ref = model::discretize_zoh(model::flexible_joint_paper_eq7(), 0.02);
  EXPECT_EQ(p.model.A, ref.A);
  EXPECT_EQ(p.model.B, ref.B);
  EXPECT_NEAR(p.model.A(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(p.model.B(2) / 0.02, 437.9316, 437.9316 * 0.1);
  EXPECT_DOUBLE_EQ(flexible_joint_benchmark(5, 0.01).model.dt, 0.01);
  EXPECT_THROW(flexible_joint_benchmark(0), Error);
}

TEST(FlexibleJointBenchmark, CondensedSizesNamesAndRegion) {
  for (int N : {4, 5}) {
    const CondensedMpc c = condense(flexible_joint_benchmark(N));
    EXPECT_EQ(c.qp.n(), N);
    EXPECT_EQ(c.qp.m(), 8 * N);
    EXPECT_EQ(c.qp.p(), 6);
    EXPECT_FALSE(c.has_slack);
    EXPECT_EQ(c.n_blocks, N);
    EXPECT_EQ(c.qp.parameter_names, (std::vector<std::string>{"theta", "alpha", "dtheta", "dalpha", "u_prev", "r"}));
    EXPECT_EQ(c.layout.x_offset, 0);
    EXPECT_EQ(c.layout.u_prev_offset, 4);
    EXPECT_EQ(c.layout.r_offset, 5);
    const Vector lb = (Vector(6) << -0.87, -0.61, -kInf, -kInf, -1.65, -0.87).finished();
    EXPECT_EQ(c.qp.theta_lb, lb);
    EXPECT_EQ(c.qp.theta_ub, Vector(-lb));
    EXPECT_EQ(c.qp.theta_A.rows(), 0);
    // Tracked theta: x_ref = [r, 0, 0, 0], u_ref = 0.
    EXPECT_LT((c.Mx - Eigen::Vector4d(1, 0, 0, 0)).norm(), 1e-9);
    EXPECT_LT(c.Mu.norm(), 1e-9);
    // Terminal weight: the DARE solution.
    const MpcProblem p = flexible_joint_benchmark(N);
    EXPECT_LT((c.P - model::solve_dare(p.model.A, p.model.B, p.Q, p.R)).norm(), 1e-9 * c.P.norm());
  }
}

TEST(FlexibleJointBenchmark, CondensedQpMatchesSimulation) {
  const MpcProblem p = flexible_joint_benchmark(5);
  const CondensedMpc c = condense(p);
  testing::Random rnd(55);
  for (int s = 0; s < 20; ++s) {
    const Vector x0 =
        (Vector(4) << rnd.uniform(-0.87, 0.87), rnd.uniform(-0.61, 0.61), rnd.uniform(-20, 20), rnd.uniform(-20, 20))
            .finished();
    const Vector up = Vector::Constant(1, rnd.uniform(-1.65, 1.65));
    const Vector r = Vector::Constant(1, rnd.uniform(-0.87, 0.87));
    const Vector theta = c.parameter(x0, up, r);
    const Vector z = rnd.vector(5, 2.0);
    const auto d = testing::evaluate_directly(p, c.P, c.Mx, c.Mu, x0, up, r, z);
    const auto d0 = testing::evaluate_directly(p, c.P, c.Mx, c.Mu, x0, up, r, Vector::Zero(5));
    const double obj = 0.5 * z.dot(c.qp.H * z) + (c.qp.f + c.qp.F * theta).dot(z);
    EXPECT_NEAR(obj, d.cost - d0.cost, 1e-9 * (1 + std::abs(d.cost)));
    const Vector g = c.qp.A * z - c.qp.b - c.qp.B * theta;
    ASSERT_EQ(static_cast<std::size_t>(g.size()), d.rows.size());
    for (Index i = 0; i < g.size(); ++i) EXPECT_NEAR(g(i), d.rows[static_cast<std::size_t>(i)], 1e-9);
  }
}

}  // namespace
}  // namespace empc::mpc
