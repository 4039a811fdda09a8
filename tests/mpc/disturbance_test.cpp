#include "empc/mpc/disturbance.hpp"

#include <gtest/gtest.h>

#include <random>

#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpc/terminal_set.hpp"

namespace empc::mpc {
namespace {

MpcProblem fj_with(const std::string& disturbance, int N = 4) {
  MpcProblem p = flexible_joint_benchmark(N);
  p.disturbance = disturbance;
  return p;
}

// A stable plant without an integrator, where an output disturbance is detectable.
MpcProblem stable_plant(const std::string& disturbance) {
  MpcProblem p;
  Matrix A(2, 2), B(2, 1), C(1, 2);
  A << 0.9, 0.1, 0.0, 0.8;
  B << 0.0, 0.2;
  C << 1.0, 0.0;
  p.model = model::DiscreteLti(A, B, C, Matrix::Zero(1, 1), 0.1);
  p.horizon = 6;
  p.Q = Matrix::Identity(2, 2);
  p.R = Matrix::Identity(1, 1) * 0.1;
  p.tracked_outputs = {0};
  p.u_min = Vector::Constant(1, -2.0);
  p.u_max = Vector::Constant(1, 2.0);
  p.y_min = Vector::Constant(1, -1.0);
  p.y_max = Vector::Constant(1, 1.0);
  p.disturbance = disturbance;
  return p;
}

TEST(DisturbanceModel, KindsAndSizes) {
  const auto sys = flexible_joint_benchmark(2).model;
  const DisturbanceModel in = disturbance_model(sys, "input");
  EXPECT_EQ(in.size(), 1);
  EXPECT_EQ(in.Bd, sys.B);
  const DisturbanceModel out = disturbance_model(sys, "output");
  EXPECT_EQ(out.size(), 2);
  EXPECT_EQ(out.Cd, Matrix::Identity(2, 2));
  EXPECT_EQ(out.Bd.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(disturbance_model(sys, "none").size(), 0);
  EXPECT_THROW(disturbance_model(sys, "state"), Error);
}

// The flexible joint's hub is an integrator: an input disturbance is detectable, an output one
// (which an integrator's offset mimics) is not; the stable plant's output disturbance is.
TEST(DisturbanceModel, DetectabilityByRank) {
  const auto sys = flexible_joint_benchmark(2).model;
  const DisturbanceCheck in = check_disturbance_model(sys, disturbance_model(sys, "input"));
  EXPECT_TRUE(in.detectable);
  EXPECT_EQ(in.rank, 5);
  const DisturbanceCheck out = check_disturbance_model(sys, disturbance_model(sys, "output"));
  EXPECT_FALSE(out.detectable);
  EXPECT_EQ(out.required, 6);
  EXPECT_LT(out.rank, 6);
  EXPECT_NE(out.message.find("rank"), std::string::npos);
  EXPECT_THROW(design_observer(sys, disturbance_model(sys, "output")), Error);
  const auto st = stable_plant("output").model;
  EXPECT_TRUE(check_disturbance_model(st, disturbance_model(st, "output")).detectable);
}

TEST(DisturbanceModel, ObserverConvergesAndIsAugmented) {
  const auto sys = flexible_joint_benchmark(2).model;
  const AugmentedObserver o = design_observer(sys, disturbance_model(sys, "input"));
  EXPECT_EQ(o.nx, 4);
  EXPECT_EQ(o.nd, 1);
  EXPECT_LT(o.error_radius(), 1.0);
  EXPECT_EQ(o.A.block(4, 4, 1, 1)(0, 0), 1.0);  // d+ = d
  EXPECT_EQ(o.A.topRightCorner(4, 1), sys.B);
  ObserverSettings bad;
  bad.measurement_noise = 0.0;
  EXPECT_THROW(design_observer(sys, disturbance_model(sys, "input"), bad), Error);
}

// Measuring every state (measure = "states"): C = [I, 0], detectable for an input disturbance, and an
// estimate at least as fast as from the outputs alone; an output model cannot be measured so.
TEST(DisturbanceModel, MeasuringTheStates) {
  const auto sys = flexible_joint_benchmark(2).model;
  const DisturbanceModel in = disturbance_model(sys, "input");
  EXPECT_TRUE(check_disturbance_model(sys, in, "states").detectable);
  ObserverSettings st;
  st.measure = "states";
  const AugmentedObserver o = design_observer(sys, in, st);
  ASSERT_EQ(o.C.rows(), 4);
  EXPECT_EQ(o.C.leftCols(4), Matrix::Identity(4, 4));
  EXPECT_EQ(o.C.rightCols(1).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LE(o.error_radius(), design_observer(sys, in).error_radius() + 1e-12);
  EXPECT_THROW(check_disturbance_model(sys, disturbance_model(sys, "output"), "states"), Error);
  st.measure = "all";
  EXPECT_THROW(design_observer(sys, in, st), Error);
}

// The steady state that tracks r under d: x_s = A x_s + B u_s + Bd d and C_t x_s + Cd_t d = r.
TEST(DisturbanceModel, TargetCancelsTheDisturbance) {
  for (const char* kind : {"input", "output"}) {
    const MpcProblem p = stable_plant(kind);
    const CondensedMpc c = condense(p);
    const Vector r = Vector::Constant(1, 0.3);
    const Vector d = Vector::Constant(c.layout.nd, 0.25);
    const Vector xs = c.Mx * r + c.Mxd * d, us = c.Mu * r + c.Mud * d;
    EXPECT_LT((p.model.A * xs + p.model.B * us + c.disturbance.Bd * d - xs).norm(), 1e-12) << kind;
    EXPECT_NEAR((p.model.C * xs + c.disturbance.Cd * d)(0), 0.3, 1e-12) << kind;
  }
}

// The condensed QP with d against a direct simulation of x+ = A x + B u + Bd d: its cost differences
// and its constraint rows equal those of the simulated trajectory, for random parameters and moves.
TEST(DisturbanceModel, CondensedQpMatchesDirectSimulation) {
  for (const char* kind : {"input", "output"}) {
    const MpcProblem p = stable_plant(kind);
    const CondensedMpc c = condense(p);
    ASSERT_EQ(c.layout.nd, 1);
    ASSERT_EQ(c.layout.d_offset, 3);
    EXPECT_EQ(c.qp.parameter_names.back(), "d");
    const auto& sys = p.model;
    const Matrix P = c.P;
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> U(-0.8, 0.8);
    auto cost = [&](const Vector& x0, double r, double d, const Vector& z) {
      const Vector rv = Vector::Constant(1, r), dv = Vector::Constant(1, d);
      const Vector xs = c.Mx * rv + c.Mxd * dv, us = c.Mu * rv + c.Mud * dv;
      Vector x = x0;
      double J = 0;
      for (int i = 0; i < p.horizon; ++i) {
        const Vector u = z.segment(i, 1);
        x = sys.A * x + sys.B * u + c.disturbance.Bd * dv;
        const Vector e = x - xs, eu = u - us;
        J += (i + 1 < p.horizon ? e.dot(p.Q * e) : e.dot(P * e)) + eu.dot(p.R * eu);
      }
      return J;
    };
    auto max_output = [&](const Vector& x0, double d, const Vector& z) {  // max over i of y_i - y_max
      Vector x = x0;
      double worst = -1e300;
      for (int i = 0; i < p.horizon; ++i) {
        x = sys.A * x + sys.B * z.segment(i, 1) + c.disturbance.Bd * Vector::Constant(1, d);
        const double y = (sys.C * x)(0) + (c.disturbance.Cd * Vector::Constant(1, d))(0);
        worst = std::max({worst, y - 1.0, -1.0 - y});
      }
      return worst;
    };
    for (int trial = 0; trial < 20; ++trial) {
      const Vector x0 = Vector::NullaryExpr(2, [&](Index) { return U(rng); });
      const double r = U(rng), d = 0.3 * U(rng);
      const Vector theta = c.parameter(x0, Vector(), Vector::Constant(1, r), Vector::Constant(1, d));
      const Vector z1 = Vector::NullaryExpr(c.qp.n(), [&](Index) { return 2 * U(rng); });
      const Vector z2 = Vector::NullaryExpr(c.qp.n(), [&](Index) { return 2 * U(rng); });
      const Vector f = c.qp.f + c.qp.F * theta;
      const double qp_diff = 0.5 * z1.dot(c.qp.H * z1) + f.dot(z1) - 0.5 * z2.dot(c.qp.H * z2) - f.dot(z2);
      EXPECT_NEAR(qp_diff, cost(x0, r, d, z1) - cost(x0, r, d, z2), 1e-9 * (1 + std::abs(qp_diff))) << kind;
      // The output rows: the largest violation among them is the simulated one.
      const Vector slack = c.qp.A * z1 - c.qp.b - c.qp.B * theta;
      double worst_rows = -1e300;
      for (Index i = 0; i < slack.size(); ++i)
        if (i >= 2 * p.horizon) worst_rows = std::max(worst_rows, slack(i));
      EXPECT_NEAR(worst_rows, max_output(x0, d, z1), 1e-10) << kind;
    }
  }
}

TEST(DisturbanceModel, RegionOfInterestAndValidation) {
  const CondensedMpc c = condense(fj_with("input"));
  ASSERT_EQ(c.layout.d_offset, 6);
  EXPECT_DOUBLE_EQ(c.qp.theta_ub(6), 0.125 * 3.3);  // a quarter of the half-range of u
  EXPECT_DOUBLE_EQ(c.qp.theta_lb(6), -0.125 * 3.3);
  MpcProblem p = fj_with("input");
  p.d_lb = Vector::Constant(1, -0.2);
  p.d_ub = Vector::Constant(1, 0.3);
  const CondensedMpc c2 = condense(p);
  EXPECT_DOUBLE_EQ(c2.qp.theta_lb(6), -0.2);
  EXPECT_DOUBLE_EQ(c2.qp.theta_ub(6), 0.3);
  p.d_ub = Vector::Constant(2, 0.3);
  EXPECT_THROW(p.validate(), Error);
  MpcProblem q = flexible_joint_benchmark(3);
  q.d_lb = Vector::Constant(1, -0.2);
  EXPECT_THROW(q.validate(), Error);  // no disturbance model to bound
  q.d_lb.resize(0);
  q.disturbance = "inputs";
  EXPECT_THROW(q.validate(), Error);
}

// With a terminal set, the d-dependent rows keep the LQR's steady state under d admissible: at the
// target (x_s, u_s) of an admissible (r, d), x_N = x_s satisfies every terminal row.
TEST(DisturbanceModel, TerminalSetHoldsAtTheDisturbedSteadyState) {
  MpcProblem p = fj_with("input", 3);
  p.terminal_set = "lqr";
  const CondensedMpc c = condense(p);
  EXPECT_GT(c.terminal_set_rows, 0);
  const Vector r = Vector::Constant(1, 0.4), d = Vector::Constant(1, 0.2);
  const Vector xs = c.Mx * r + c.Mxd * d, us = c.Mu * r + c.Mud * d;
  // At the steady state every move equal to u_s keeps x = x_s: all rows hold.
  const Vector theta = c.parameter(xs, us, r, d);
  Vector z = Vector::Zero(c.qp.n());
  for (Index j = 0; j < c.n_blocks; ++j) z.segment(j, 1) = us;
  const Vector slack = c.qp.A * z - c.qp.b - c.qp.B * theta;
  EXPECT_LE(slack.maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace empc::mpc
