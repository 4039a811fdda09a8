// Offset-free MPC in closed loop: the observer, and zero steady-state error of the online and the
// explicit law against an input disturbance and against model mismatch, where the standard MPC
// keeps an offset.
#include "empc/sim/disturbance_observer.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "empc/core/error.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/sim/backup_controller.hpp"
#include "empc/sim/closed_loop.hpp"
#include "empc/sim/mpc_controllers.hpp"

namespace empc::sim {
namespace {

SimulationSettings settings_of(const mpc::MpcProblem& p, double duration) {
  SimulationSettings s;
  s.duration = duration;
  s.dt = p.model.dt;
  s.x0 = Vector::Zero(p.model.nx());
  s.u_min = p.u_min;
  s.u_max = p.u_max;
  s.C = p.model.C;
  return s;
}

MetricSettings limits_of(const mpc::MpcProblem& p) {
  MetricSettings m;
  m.y_min = p.y_min;
  m.y_max = p.y_max;
  m.u_min = p.u_min;
  m.u_max = p.u_max;
  m.du_min = p.du_min;
  m.du_max = p.du_max;
  m.alpha_output = p.model.ny() > 1 ? 1 : -1;
  return m;
}

// The final tracking error |y_tracked - r| of a closed loop.
double final_error(const Trace& tr, Index output = 0) { return std::abs(tr.y.back()(output) - tr.r.back()); }

TEST(DisturbanceObserver, EstimatesAConstantInputDisturbance) {
  const auto sys = mpc::flexible_joint_benchmark(2).model;
  const auto model = mpc::design_observer(sys, mpc::disturbance_model(sys, "input"));
  DisturbanceObserver obs(model);
  LinearPlant plant(sys);
  plant.reset(Vector::Zero(4));
  Vector u = Vector::Constant(1, 0.05), ud = u;
  ud(0) += 0.1;  // the plant sees u + 0.1
  for (int k = 0; k < 300; ++k) {
    obs.update(plant.state(), u);
    plant.step(ud, sys.dt);
  }
  obs.update(plant.state(), u);
  EXPECT_NEAR(obs.d_hat()(0), 0.1, 1e-6);
  EXPECT_LT((obs.x_hat() - plant.state()).norm(), 1e-6);
  obs.reset();
  obs.update(plant.state(), u);
  EXPECT_EQ(obs.d_hat()(0), 0.0);  // starts over at [x_meas; 0]
  EXPECT_THROW(obs.update(Vector::Zero(2), u), Error);
}

// FJ-5 on its linear model with a constant input disturbance of 0.1 (6 % of the input range): the
// standard MPC settles with an offset, the offset-free online and explicit laws at r, within the limits.
TEST(OffsetFree, RemovesAnInputDisturbanceOnlineAndExplicit) {
  mpc::MpcProblem standard = mpc::flexible_joint_benchmark(5);
  mpc::MpcProblem offset_free = standard;
  offset_free.disturbance = "input";
  const auto cm = mpc::condense(offset_free);
  const auto observer = mpc::design_observer(standard.model, cm.disturbance);
  const Reference ref = Reference::parse("step:0.4");
  const SimulationSettings s = settings_of(standard, 6.0);
  auto run = [&](Controller& c) {
    InputDisturbedPlant plant(std::make_unique<LinearPlant>(standard.model), Vector::Constant(1, 0.1));
    IdealSensor sensor;
    return simulate(plant, sensor, c, ref, 1, s);
  };
  OnlineMpcController plain(mpc::condense(standard), standard.u_min, standard.u_max);
  const Trace t0 = run(plain);
  EXPECT_GT(final_error(t0), 0.05);

  OnlineMpcController online(cm, standard.u_min, standard.u_max);
  EXPECT_THROW(
      {
        Vector u;
        online.compute(Vector::Zero(4), Vector::Zero(1), Vector::Zero(1), u);
      },
      Error);  // no observer set
  online.set_observer(observer);
  const Trace t1 = run(online);
  EXPECT_LT(final_error(t1), 1e-6);
  // The trace records the estimate at every step; the CSV has its column.
  ASSERT_EQ(t1.d_hat.size(), t1.u.size());
  EXPECT_NEAR(t1.d_hat.back()(0), 0.1, 1e-6);
  EXPECT_TRUE(t0.d_hat.empty());
  const std::string csv = (std::filesystem::temp_directory_path() / "empc_offset_free_trace.csv").string();
  t1.write_csv(csv);
  std::ifstream in(csv);
  std::string header;
  std::getline(in, header);
  EXPECT_NE(header.find(",status,dhat0"), std::string::npos) << header;
  const Metrics m1 = compute_metrics(t1, limits_of(standard));
  EXPECT_EQ(m1.constraint_violations, 0);
  EXPECT_EQ(m1.controller_failures, 0);

  const auto sol = mpqp::solve_mpqp(cm.qp);
  ASSERT_EQ(sol.status, mpqp::MpqpStatus::solved);
  ExplicitMpcController xmpc(explicit_::ExplicitController(sol, cm.nu), cm.layout, standard.u_min, standard.u_max);
  xmpc.set_observer(observer);
  const Trace t2 = run(xmpc);
  EXPECT_LT(final_error(t2), 1e-6);
  for (std::size_t k = 0; k < t1.u.size(); ++k) ASSERT_NEAR(t1.u[k](0), t2.u[k](0), 1e-8) << "step " << k;
  EXPECT_EQ(compute_metrics(t2, limits_of(standard)).constraint_violations, 0);
}

// A primary that fails on some steps (here: steps 20 .. 39) and otherwise is the offset-free MPC.
class FailingSometimes final : public Controller {
public:
  explicit FailingSometimes(std::unique_ptr<OnlineMpcController> inner) : inner_(std::move(inner)) {}
  std::string name() const override { return "failing"; }
  Index nu() const override { return inner_->nu(); }
  void reset() override {
    inner_->reset();
    k_ = 0;
  }
  ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) override {
    const ControlStatus st = inner_->compute(x, u_prev, r, u);
    const long k = k_++;
    return k >= 20 && k < 40 ? ControlStatus::failed : st;
  }
  void observe(const Vector& x, const Vector& u_prev) override { inner_->observe(x, u_prev); }
  const Vector* disturbance_estimate() const override { return inner_->disturbance_estimate(); }

private:
  std::unique_ptr<OnlineMpcController> inner_;
  long k_ = 0;
};

// The backup of an offset-free MPC keeps its own estimate current on the steps it is not used: when it
// takes over, and at the end, its estimate is the primary's (both observers saw every sample).
TEST(OffsetFree, TheBackupsEstimateFollowsEverySample) {
  mpc::MpcProblem p = mpc::flexible_joint_benchmark(4);
  p.disturbance = "input";
  const auto cm = mpc::condense(p);
  const auto observer = mpc::design_observer(p.model, cm.disturbance);
  auto inner = std::make_unique<OnlineMpcController>(cm, p.u_min, p.u_max);
  inner->set_observer(observer);
  auto backup = std::make_unique<OnlineMpcController>(cm, p.u_min, p.u_max);
  backup->set_observer(observer);
  BackupController c(std::make_unique<FailingSometimes>(std::move(inner)), std::move(backup), FailurePolicy::soft,
                     p.u_min, p.u_max, p.du_min, p.du_max);
  InputDisturbedPlant plant(std::make_unique<LinearPlant>(p.model), Vector::Constant(1, 0.1));
  IdealSensor sensor;
  const Trace t = simulate(plant, sensor, c, Reference::parse("step:0.3"), 1, settings_of(p, 4.0));
  EXPECT_EQ(c.backup_steps(), 20);
  const Vector* dp = c.primary().disturbance_estimate();
  const Vector* db = c.backup()->disturbance_estimate();
  ASSERT_TRUE(dp && db);
  EXPECT_NEAR((*dp)(0), (*db)(0), 1e-12);
  EXPECT_NEAR((*db)(0), 0.1, 1e-6);
  EXPECT_LT(final_error(t), 1e-6);
}

// A stable plant whose actuator gain is 30 % above the model's and whose pole is off: the standard
// MPC's steady state misses r; the offset-free MPC with an input or an output disturbance model does
// not (explicit and online).
TEST(OffsetFree, RemovesTheOffsetOfModelMismatch) {
  mpc::MpcProblem p;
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
  Matrix At = A;
  At(1, 1) = 0.75;
  const model::DiscreteLti truth(At, 1.3 * B, C, Matrix::Zero(1, 1), 0.1);
  const Reference ref = Reference::parse("step:0.5");
  const SimulationSettings s = settings_of(p, 20.0);
  auto run = [&](Controller& c) {
    LinearPlant plant(truth);
    IdealSensor sensor;
    return simulate(plant, sensor, c, ref, 1, s);
  };
  OnlineMpcController plain(mpc::condense(p), p.u_min, p.u_max);
  EXPECT_GT(final_error(run(plain)), 0.003);
  for (const char* kind : {"input", "output"}) {
    mpc::MpcProblem q = p;
    q.disturbance = kind;
    const auto cm = mpc::condense(q);
    const auto observer = mpc::design_observer(q.model, cm.disturbance);
    OnlineMpcController online(cm, p.u_min, p.u_max);
    online.set_observer(observer);
    EXPECT_LT(final_error(run(online)), 1e-6) << kind;
    const auto sol = mpqp::solve_mpqp(cm.qp);
    ASSERT_EQ(sol.status, mpqp::MpqpStatus::solved) << kind;
    ExplicitMpcController xmpc(explicit_::ExplicitController(sol, cm.nu), cm.layout, p.u_min, p.u_max);
    xmpc.set_observer(observer);
    const Trace t = run(xmpc);
    EXPECT_LT(final_error(t), 1e-6) << kind;
    EXPECT_EQ(compute_metrics(t, limits_of(p)).controller_failures, 0) << kind;
  }
}

// The nonlinear flexible joint with hub friction, a stiffer spring (K_s + 20 %) and a load of 0.1: the
// offset-free MPC ends a step within 1e-3 rad of r, the standard one does not.
TEST(OffsetFree, NonlinearPlantWithFrictionAndMismatch) {
  mpc::MpcProblem standard = mpc::flexible_joint_benchmark(5);
  mpc::MpcProblem offset_free = standard;
  offset_free.disturbance = "input";
  const auto cm = mpc::condense(offset_free);
  const auto observer = mpc::design_observer(standard.model, cm.disturbance);
  model::FlexibleJointParameters p;
  p.K_s *= 1.2;
  model::SpringGeometry g = model::default_spring_geometry(p.K_s);
  model::HubFriction f;
  f.coulomb = 0.05;
  f.viscous = 0.002;
  f.velocity = 0.05;
  const Reference ref = Reference::parse("step:0.5");
  const SimulationSettings s = settings_of(standard, 6.0);
  auto run = [&](Controller& c) {
    InputDisturbedPlant plant(std::make_unique<NonlinearFlexibleJointPlant>(p, g, 1e-3, f), Vector::Constant(1, 0.1));
    IdealSensor sensor;
    return simulate(plant, sensor, c, ref, 1, s);
  };
  OnlineMpcController plain(mpc::condense(standard), standard.u_min, standard.u_max);
  EXPECT_GT(final_error(run(plain)), 0.01);
  OnlineMpcController online(cm, standard.u_min, standard.u_max);
  online.set_observer(observer);
  const Trace t = run(online);
  EXPECT_LT(final_error(t), 1e-3);
  EXPECT_EQ(compute_metrics(t, limits_of(standard)).constraint_violations, 0);
}

}  // namespace
}  // namespace empc::sim
