#include "empc/sim/mpc_controllers.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "empc/model/lqr.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/sim/closed_loop.hpp"

namespace empc::sim {
namespace {

mpc::MpcProblem fj(int N) { return mpc::flexible_joint_benchmark(N); }

// A closed loop of the problem's model from rest, with its input bounds and outputs.
SimulationSettings loop_settings(const mpc::MpcProblem& problem, double duration) {
  SimulationSettings s;
  s.duration = duration;
  s.dt = problem.model.dt;
  s.x0 = Vector::Zero(problem.model.A.rows());
  s.u_min = problem.u_min;
  s.u_max = problem.u_max;
  s.C = problem.model.C;
  return s;
}

// With the DARE terminal weight and inactive constraints, MPC's first move is the LQR law.
TEST(OnlineMpc, EqualsLqrWhenNoConstraintIsActive) {
  auto problem = fj(5);
  const auto gain = model::dlqr(problem.model.A, problem.model.B, problem.Q, problem.R);
  OnlineMpcController mpc(mpc::condense(problem));
  Vector u, x(4), u_prev = Vector::Zero(1), r = Vector::Constant(1, 0.05);
  x << 0.01, 0.0, 0.0, 0.0;
  ASSERT_EQ(mpc.compute(x, u_prev, r, u), ControlStatus::ok);
  const Vector xref = (Vector(4) << 0.05, 0, 0, 0).finished();
  const Vector u_lqr = -gain.K * (x - xref);
  EXPECT_NEAR(u(0), u_lqr(0), 1e-9);
  EXPECT_TRUE(mpc.last_result().active_set.empty());
}

TEST(OnlineMpc, InfeasibleParameterHoldsTheInput) {
  auto problem = fj(3);
  OnlineMpcController mpc(mpc::condense(problem), problem.u_min, problem.u_max);
  Vector u, x(4), u_prev = Vector::Constant(1, 5.0), r = Vector::Zero(1);
  x << 0.0, 0.0, 200.0, 0.0;  // far too fast to stop inside |theta| <= 0.87
  EXPECT_EQ(mpc.compute(x, u_prev, r, u), ControlStatus::infeasible);
  EXPECT_DOUBLE_EQ(u(0), 1.65);  // previous input clipped to the bound
}

// The explicit law and the online QP produce the same closed loop, step by step.
TEST(ExplicitMpc, ClosedLoopEqualsOnlineMpc) {
  const auto problem = fj(3);
  const auto cm = mpc::condense(problem);
  const auto sol = mpqp::solve_mpqp(cm.qp);
  ASSERT_EQ(sol.status, mpqp::MpqpStatus::solved);
  ExplicitMpcController xmpc(explicit_::ExplicitController(sol, cm.nu), cm.layout, problem.u_min, problem.u_max);
  OnlineMpcController mpc(cm, problem.u_min, problem.u_max);
  const SimulationSettings s = loop_settings(problem, 3.0);
  const Reference ref = Reference::parse("step:0.8");
  LinearPlant p1(problem.model), p2(problem.model);
  IdealSensor s1, s2;
  const Trace a = simulate(p1, s1, xmpc, ref, 1, s);
  const Trace b = simulate(p2, s2, mpc, ref, 1, s);
  ASSERT_EQ(a.steps(), b.steps());
  for (std::size_t k = 0; k < a.steps(); ++k) {
    ASSERT_EQ(a.status[k], 0) << "step " << k;
    ASSERT_NEAR(a.u[k](0), b.u[k](0), 1e-7) << "step " << k;
  }
  // The constrained step of the paper's Fig. 7: no overshoot, no violation.
  MetricSettings ms;
  ms.y_min = problem.y_min;
  ms.y_max = problem.y_max;
  ms.u_min = problem.u_min;
  ms.u_max = problem.u_max;
  ms.du_min = problem.du_min;
  ms.du_max = problem.du_max;
  const Metrics m = compute_metrics(a, ms);
  EXPECT_EQ(m.constraint_violations, 0);
  EXPECT_LT(m.overshoot_percent, 0.5);
}

// The neighbour walk (the default) and the sequential search give the same closed loop; the walk
// starts again from the fallback after reset().
TEST(ExplicitMpc, WalkAndSequentialSearchGiveTheSameClosedLoop) {
  const auto problem = fj(3);
  const auto cm = mpc::condense(problem);
  const auto sol = mpqp::solve_mpqp(cm.qp);
  ExplicitMpcController walk(explicit_::ExplicitController(sol, cm.nu), cm.layout, problem.u_min, problem.u_max);
  ExplicitMpcController seq(explicit_::ExplicitController(sol, cm.nu), cm.layout, problem.u_min, problem.u_max);
  ASSERT_EQ(walk.point_location(), ExplicitMpcController::PointLocation::walk);
  seq.set_point_location(ExplicitMpcController::PointLocation::sequential);
  const SimulationSettings s = loop_settings(problem, 4.0);
  for (const char* spec : {"step:0.8", "sine:0.5:0.5", "ramp:0.4"}) {
    const Reference ref = Reference::parse(spec);
    LinearPlant p1(problem.model), p2(problem.model);
    IdealSensor s1, s2;
    walk.reset();
    const Trace a = simulate(p1, s1, walk, ref, 1, s);
    const Trace b = simulate(p2, s2, seq, ref, 1, s);
    ASSERT_EQ(a.steps(), b.steps());
    for (std::size_t k = 0; k < a.steps(); ++k) {
      ASSERT_EQ(a.status[k], b.status[k]) << spec << " step " << k;
      ASSERT_NEAR(a.u[k](0), b.u[k](0), 1e-9) << spec << " step " << k;
    }
  }
}

}  // namespace
}  // namespace empc::sim

namespace empc::sim {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Soft output bounds: the region of interest reaches beyond them (docs/mpc.md), so the explicit law
// answers where the online MPC uses its slack. From a deflection beyond its (soft) bound the two
// closed loops are the same, with no failure; with the bounds hard the online MPC is infeasible there.
TEST(ExplicitMpc, SoftOutputsEqualOnlineMpcBeyondTheBounds) {
  auto problem = fj(3);
  problem.soft_outputs = true;
  const auto cm = mpc::condense(problem);
  EXPECT_NEAR(cm.qp.theta_ub(1), 2 * 0.61, 1e-12);  // alpha's interval twice as wide
  EXPECT_NEAR(cm.qp.theta_lb(0), -2 * 0.87, 1e-12);
  const auto sol = mpqp::solve_mpqp(cm.qp);
  ASSERT_EQ(sol.status, mpqp::MpqpStatus::solved);
  ExplicitMpcController xmpc(explicit_::ExplicitController(sol, cm.nu), cm.layout, problem.u_min, problem.u_max);
  OnlineMpcController mpc(cm, problem.u_min, problem.u_max);
  SimulationSettings s = loop_settings(problem, 2.0);
  s.x0 = (Vector(4) << 0.0, 0.7, 0.0, 0.0).finished();  // alpha 0.7 > 0.61
  const Reference ref = Reference::parse("step:0.5");
  LinearPlant p1(problem.model), p2(problem.model);
  IdealSensor s1, s2;
  const Trace a = simulate(p1, s1, xmpc, ref, 1, s);
  const Trace b = simulate(p2, s2, mpc, ref, 1, s);
  ASSERT_EQ(a.steps(), b.steps());
  for (std::size_t k = 0; k < a.steps(); ++k) {
    ASSERT_EQ(a.status[k], 0) << "step " << k;
    ASSERT_EQ(b.status[k], 0) << "step " << k;
    ASSERT_NEAR(a.u[k](0), b.u[k](0), 1e-7) << "step " << k;
  }
  // With the region of interest at the soft bounds themselves, the explicit law has no region there.
  auto narrow = problem;
  narrow.x_lb = (Vector(4) << -0.87, -0.61, -kInf, -kInf).finished();
  narrow.x_ub = -narrow.x_lb;
  const auto cn = mpc::condense(narrow);
  ExplicitMpcController nmpc(explicit_::ExplicitController(mpqp::solve_mpqp(cn.qp), cn.nu), cn.layout, narrow.u_min,
                             narrow.u_max);
  Vector u;
  EXPECT_EQ(nmpc.compute(s.x0, Vector::Zero(1), Vector::Constant(1, 0.5), u), ControlStatus::infeasible);
  EXPECT_EQ(mpc.compute(s.x0, Vector::Zero(1), Vector::Constant(1, 0.5), u), ControlStatus::ok);
}

}  // namespace
}  // namespace empc::sim
