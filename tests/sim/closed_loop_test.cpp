#include "empc/sim/closed_loop.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <numbers>
#include <sstream>
#include <string>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"

namespace empc::sim {
namespace {

/// x+ = x + dt * u for each of n states (one input per state): a known plant without the model stage.
class IntegratorPlant final : public Plant {
public:
  explicit IntegratorPlant(Index n) : x_(Vector::Zero(n)) {}
  void reset(const Vector& x0) override { x_ = x0; }
  void step(const Vector& u, double dt) override {
    x_ += dt * u;
    ++steps;
  }
  const Vector& state() const override { return x_; }
  Index nx() const override { return x_.size(); }
  Index nu() const override { return x_.size(); }
  int steps = 0;

private:
  Vector x_;
};

/// u = gain * (r - x_hat), records what it was given; reports `status_at` steps as infeasible.
class RecordingController final : public Controller {
public:
  RecordingController(Index n, double gain) : n_(n), gain_(gain) {}
  std::string name() const override { return "recording"; }
  Index nu() const override { return n_; }
  void reset() override { ++resets; }
  ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) override {
    seen_x.push_back(x);
    seen_u_prev.push_back(u_prev);
    seen_r.push_back(r);
    u = gain_ * (r - x);
    if (nan_at == static_cast<int>(seen_x.size()) - 1) u[0] = std::nan("");
    return infeasible_at == static_cast<int>(seen_x.size()) - 1 ? ControlStatus::infeasible : ControlStatus::ok;
  }
  std::vector<Vector> seen_x, seen_u_prev, seen_r;
  int resets = 0, infeasible_at = -1, nan_at = -1;

private:
  Index n_;
  double gain_;
};

/// Adds a fixed offset to the measured state: shows that the controller sees the estimate.
class OffsetSensor final : public Sensor {
public:
  explicit OffsetSensor(double offset) : offset_(offset) {}
  void reset(const Vector&) override { ++resets; }
  void measure(const Vector& x_true, Vector& x_hat) override { x_hat = x_true.array() + offset_; }
  int resets = 0;

private:
  double offset_;
};

TEST(Simulate, RecordsRowsAndRunsTheLoopInOrder) {
  IntegratorPlant plant(1);
  OffsetSensor sensor(0.01);
  RecordingController controller(1, 2.0);
  SimulationSettings s;
  s.duration = 1.0;
  s.dt = 0.1;
  s.x0 = Vector::Constant(1, 0.2);
  s.u0 = Vector::Constant(1, -0.3);
  const Reference ref = Reference::parse("step:1:0.25");
  const Trace tr = simulate(plant, sensor, controller, ref, 1, s);

  ASSERT_EQ(tr.steps(), 10u);
  ASSERT_EQ(tr.t.size(), 11u);
  ASSERT_EQ(tr.x.size(), 11u);
  ASSERT_EQ(tr.x_hat.size(), 11u);
  ASSERT_EQ(tr.y.size(), 11u);
  ASSERT_EQ(tr.r.size(), 11u);
  ASSERT_EQ(tr.status.size(), 10u);
  ASSERT_EQ(tr.compute_ns.size(), 10u);
  EXPECT_EQ(plant.steps, 10);
  EXPECT_EQ(sensor.resets, 1);
  EXPECT_EQ(controller.resets, 1);
  EXPECT_EQ(tr.u0, s.u0);

  // Replay the loop by hand.
  double x = 0.2, u_prev = -0.3;
  for (std::size_t k = 0; k <= 10; ++k) {
    const double t = 0.1 * static_cast<double>(k);
    const double r = t >= 0.25 ? 1.0 : 0.0;
    EXPECT_DOUBLE_EQ(tr.t[k], t);
    EXPECT_NEAR(tr.x[k][0], x, 1e-14) << k;
    EXPECT_NEAR(tr.x_hat[k][0], x + 0.01, 1e-14) << k;
    EXPECT_NEAR(tr.y[k][0], x, 1e-14) << k;
    EXPECT_EQ(tr.r[k], r) << k;
    if (k == 10) break;
    EXPECT_NEAR(controller.seen_x[k][0], x + 0.01, 1e-14);
    EXPECT_NEAR(controller.seen_u_prev[k][0], u_prev, 1e-14) << k;
    EXPECT_EQ(controller.seen_r[k][0], r);
    const double u = 2.0 * (r - (x + 0.01));
    EXPECT_NEAR(tr.u[k][0], u, 1e-14) << k;
    EXPECT_EQ(tr.status[k], 0);
    EXPECT_GE(tr.compute_ns[k], 0.0);
    x += 0.1 * u;
    u_prev = u;
  }
}

TEST(Simulate, SaturatesTheInputAndPassesTheSaturatedInputAsUPrev) {
  IntegratorPlant plant(2);
  IdealSensor sensor;
  RecordingController controller(2, 10.0);
  SimulationSettings s;
  s.duration = 0.5;
  s.dt = 0.05;
  s.u_min = Vector::Constant(2, -0.5);
  s.u_max = (Vector(2) << 0.5, 2.0).finished();
  s.C = (Matrix(1, 2) << 1.0, -1.0).finished();
  const Trace tr = simulate(plant, sensor, controller, Reference::parse("step:1"), 2, s);
  ASSERT_EQ(tr.steps(), 10u);
  EXPECT_EQ(tr.u[0][0], 0.5);  // 10 * 1 clipped to 0.5
  EXPECT_EQ(tr.u[0][1], 2.0);  // clipped to 2
  EXPECT_EQ(controller.seen_u_prev[1], tr.u[0]);
  EXPECT_EQ(controller.seen_r[3].size(), 2);
  for (std::size_t k = 0; k < tr.steps(); ++k) {
    EXPECT_LE(tr.u[k][0], 0.5);
    EXPECT_GE(tr.u[k][0], -0.5);
    EXPECT_LE(tr.u[k][1], 2.0);
  }
  for (std::size_t k = 0; k < tr.t.size(); ++k) {
    ASSERT_EQ(tr.y[k].size(), 1);
    EXPECT_DOUBLE_EQ(tr.y[k][0], tr.x[k][0] - tr.x[k][1]);
  }
}

TEST(Simulate, StatusAndNonFiniteInputs) {
  IntegratorPlant plant(1);
  IdealSensor sensor;
  RecordingController controller(1, 1.0);
  controller.infeasible_at = 2;
  controller.nan_at = 4;
  SimulationSettings s;
  s.duration = 0.2;
  s.dt = 0.02;
  s.u_max = Vector::Constant(1, 0.7);
  const Trace tr = simulate(plant, sensor, controller, Reference::parse("step:1"), 1, s);
  ASSERT_EQ(tr.steps(), 10u);
  EXPECT_EQ(tr.status[2], static_cast<int>(ControlStatus::infeasible));
  EXPECT_EQ(tr.status[4], static_cast<int>(ControlStatus::failed));  // NaN input: held previous input
  EXPECT_EQ(tr.u[4], tr.u[3]);
  EXPECT_TRUE(tr.x.back().allFinite());
  MetricSettings ms;
  ms.alpha_output = -1;
  const Metrics m = compute_metrics(tr, ms);
  EXPECT_EQ(m.controller_failures, 2);
}

TEST(Simulate, StepCountIsRoundedAndZeroDurationGivesOneRow) {
  IntegratorPlant plant(1);
  IdealSensor sensor;
  RecordingController controller(1, 1.0);
  SimulationSettings s;
  s.dt = 0.02;
  s.duration = 0.1 - 1e-12;  // 4.99999... periods -> 5 steps
  EXPECT_EQ(simulate(plant, sensor, controller, Reference::parse("step:1"), 1, s).steps(), 5u);
  s.duration = 0.0;
  const Trace tr = simulate(plant, sensor, controller, Reference::parse("step:1"), 1, s);
  EXPECT_EQ(tr.steps(), 0u);
  EXPECT_EQ(tr.t.size(), 1u);
}

TEST(Simulate, RejectsInconsistentSettings) {
  IntegratorPlant plant(2);
  IdealSensor sensor;
  RecordingController controller(2, 1.0);
  RecordingController wrong(1, 1.0);
  const Reference ref;
  SimulationSettings s;
  EXPECT_THROW(simulate(plant, sensor, wrong, ref, 1, s), Error);
  EXPECT_THROW(simulate(plant, sensor, controller, ref, 0, s), Error);
  auto expect_bad = [&](const std::function<void(SimulationSettings&)>& edit) {
    SimulationSettings b;
    edit(b);
    EXPECT_THROW(simulate(plant, sensor, controller, ref, 1, b), Error);
  };
  expect_bad([](SimulationSettings& b) { b.dt = 0.0; });
  expect_bad([](SimulationSettings& b) { b.duration = -1.0; });
  expect_bad([](SimulationSettings& b) { b.x0 = Vector::Zero(3); });
  expect_bad([](SimulationSettings& b) { b.u0 = Vector::Zero(1); });
  expect_bad([](SimulationSettings& b) { b.u_min = Vector::Zero(1); });
  expect_bad([](SimulationSettings& b) {
    b.u_min = Vector::Constant(2, 1.0);
    b.u_max = Vector::Constant(2, 0.0);
  });
  expect_bad([](SimulationSettings& b) { b.C = Matrix::Identity(3, 3); });
}

// ---------------------------------------------------------------------------------------------
// CSV

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

TEST(TraceCsv, WritesHeaderRowsAndEmptyFinalInput) {
  IntegratorPlant plant(2);
  OffsetSensor sensor(0.5);
  RecordingController controller(2, 1.0);
  SimulationSettings s;
  s.duration = 0.5;
  s.dt = 0.25;
  s.C = (Matrix(1, 2) << 1.0, 0.0).finished();
  const Trace tr = simulate(plant, sensor, controller, Reference::parse("step:1"), 2, s);
  const std::string dir = ::testing::TempDir();
  const std::string path = dir + "/empc_sim_trace.csv";
  tr.write_csv(path, {"theta", "alpha"}, {"theta"});  // outputs get the prefix y_
  const std::vector<std::string> lines = lines_of(read_file(path));
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[0], "t,theta,alpha,xhat_theta,xhat_alpha,y_theta,u0,u1,r,status");
  // k = 0: x = 0, x_hat = 0.5, u = r - x_hat = 0.5 for both inputs.
  EXPECT_EQ(lines[1], "0,0,0,0.5,0.5,0,0.5,0.5,1,0");
  // k = 1: x = 0.125, x_hat = 0.625, u = 0.375.
  EXPECT_EQ(lines[2], "0.25,0.125,0.125,0.625,0.625,0.125,0.375,0.375,1,0");
  // Final row t_K: the state reached, no input and no status.
  EXPECT_EQ(lines[3], "0.5,0.21875,0.21875,0.71875,0.71875,0.21875,,,1,");

  tr.write_csv(path);  // default names
  EXPECT_EQ(lines_of(read_file(path))[0], "t,x0,x1,xhat_x0,xhat_x1,y0,u0,u1,r,status");
  EXPECT_THROW(tr.write_csv(path, {"a"}), Error);
  EXPECT_THROW(tr.write_csv(path, {"a,b", "c"}), Error);
  EXPECT_THROW(tr.write_csv(dir + "/no_such_folder/x.csv"), Error);
  std::filesystem::remove(path);
}

TEST(TraceCsv, NumbersRoundTrip) {
  Trace tr;
  tr.t = {0.0, 0.1};
  tr.x = {Vector::Constant(1, 1.0 / 3.0), Vector::Constant(1, -1e-300)};
  tr.x_hat = tr.x;
  tr.y = tr.x;
  tr.u = {Vector::Constant(1, 0.1 + 0.2)};
  tr.r = {0.5, 0.5};
  tr.status = {1};
  const std::string path = ::testing::TempDir() + "/empc_sim_roundtrip.csv";
  tr.write_csv(path);
  const std::vector<std::string> lines = lines_of(read_file(path));
  ASSERT_EQ(lines.size(), 3u);
  const std::string third = lines[1].substr(2, lines[1].find(',', 2) - 2);
  EXPECT_EQ(std::stod(third), 1.0 / 3.0);
  EXPECT_NE(lines[1].find(",0.30000000000000004,"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("-1e-300"), std::string::npos) << lines[2];
  std::filesystem::remove(path);
  Trace bad = tr;
  bad.status.clear();
  EXPECT_THROW(bad.write_csv(path), Error);
}

// ---------------------------------------------------------------------------------------------
// Metrics on hand-built traces

/// A trace sampled from y(t) (outputs [y, alpha]) with constant reference r; u and du from u(t).
Trace sampled(
    double duration, double dt, double r, const std::function<double(double)>& y,
    const std::function<double(double)>& alpha = [](double) { return 0.0; },
    const std::function<double(double)>& u = [](double) { return 0.0; }) {
  Trace tr;
  const auto n = static_cast<std::size_t>(std::llround(duration / dt));
  tr.u0 = Vector::Zero(1);
  for (std::size_t k = 0; k <= n; ++k) {
    const double t = static_cast<double>(k) * dt;
    tr.t.push_back(t);
    tr.y.push_back((Vector(2) << y(t), alpha(t)).finished());
    tr.x.push_back(tr.y.back());
    tr.x_hat.push_back(tr.y.back());
    tr.r.push_back(r);
    if (k < n) {
      tr.u.push_back(Vector::Constant(1, u(t)));
      tr.status.push_back(0);
    }
  }
  return tr;
}

TEST(Metrics, FirstOrderResponse) {
  const double tau = 0.2;
  const Trace tr = sampled(3.0, 1e-3, 1.0, [&](double t) { return 1.0 - std::exp(-t / tau); });
  const Metrics m = compute_metrics(tr, MetricSettings{});
  EXPECT_NEAR(m.rise_time, tau * std::log(9.0), 1e-6);
  EXPECT_NEAR(m.settling_time, tau * std::log(50.0), 1e-6);
  EXPECT_EQ(m.overshoot_percent, 0.0);
  EXPECT_EQ(m.peak_abs_alpha, 0.0);
  // RMS of exp(-t/tau) over [0, 3]: sqrt(tau / 2 / 3) for the continuous signal (sampling error ~dt).
  EXPECT_NEAR(m.tracking_rms, std::sqrt(tau / 2.0 / 3.0), 2e-3);
  EXPECT_EQ(m.constraint_violations, 0);
  EXPECT_EQ(m.controller_failures, 0);
}

TEST(Metrics, FirstOrderResponseFromAnOffsetAndDownwards) {
  const double tau = 0.15;
  // From y0 = 0.2 up to 0.5.
  Metrics m = compute_metrics(sampled(3.0, 1e-3, 0.5, [&](double t) { return 0.2 + 0.3 * (1.0 - std::exp(-t / tau)); }),
                              MetricSettings{});
  EXPECT_NEAR(m.rise_time, tau * std::log(9.0), 1e-6);
  EXPECT_NEAR(m.settling_time, tau * std::log(50.0), 1e-6);
  // Down from 0 to -0.5.
  m = compute_metrics(sampled(3.0, 1e-3, -0.5, [&](double t) { return -0.5 * (1.0 - std::exp(-t / tau)); }),
                      MetricSettings{});
  EXPECT_NEAR(m.rise_time, tau * std::log(9.0), 1e-6);
  EXPECT_NEAR(m.settling_time, tau * std::log(50.0), 1e-6);
  EXPECT_EQ(m.overshoot_percent, 0.0);
}

TEST(Metrics, SecondOrderUnderdampedOvershoot) {
  for (const double zeta : {0.1, 0.3, 0.6}) {
    const double wn = 10.0, wd = wn * std::sqrt(1.0 - zeta * zeta);
    auto y = [&](double t) {
      return 1.0 -
             std::exp(-zeta * wn * t) * (std::cos(wd * t) + zeta / std::sqrt(1.0 - zeta * zeta) * std::sin(wd * t));
    };
    const Trace tr = sampled(8.0, 1e-4, 1.0, y);
    const Metrics m = compute_metrics(tr, MetricSettings{});
    const double expected = 100.0 * std::exp(-zeta * std::numbers::pi / std::sqrt(1.0 - zeta * zeta));
    EXPECT_NEAR(m.overshoot_percent, expected, 1e-4) << zeta;
    // Settling: the envelope bound exp(-zeta wn t) / sqrt(1 - zeta^2) = 0.02 is an upper bound.
    const double envelope = std::log(50.0 / std::sqrt(1.0 - zeta * zeta)) / (zeta * wn);
    EXPECT_LE(m.settling_time, envelope) << zeta;
    EXPECT_GT(m.settling_time, 0.5 * envelope) << zeta;
    // Just after the settling time the response is inside the band, just before it outside.
    const double ts = m.settling_time;
    EXPECT_LE(std::abs(y(ts + 1e-3) - 1.0), 0.02);
    EXPECT_GT(std::abs(y(ts - 1e-3) - 1.0), 0.02);
    EXPECT_GT(m.rise_time, 0.0);
  }
}

TEST(Metrics, PiecewiseLinearTraceExactValues) {
  Trace tr;
  tr.t = {0, 1, 2, 3, 4};
  const std::vector<double> y = {0.0, 1.1, 0.97, 1.01, 1.0};
  for (double v : y) tr.y.push_back((Vector(2) << v, -2.0 * v).finished());
  tr.r = {1, 1, 1, 1, 1};
  tr.u0 = Vector::Constant(1, 0.5);
  tr.u = {Vector::Constant(1, 1.5), Vector::Constant(1, -1.0), Vector::Constant(1, -0.2), Vector::Constant(1, 0.0)};
  tr.status = {0, 2, 0, 1};
  MetricSettings ms;
  ms.y_max = (Vector(2) << 1.05, 10.0).finished();
  ms.y_min = (Vector(2) << -1.0, -2.1).finished();  // alpha = -2.2 at t = 1 violates by 0.1
  ms.u_min = Vector::Constant(1, -1.0);
  ms.u_max = Vector::Constant(1, 1.2);    // u_0 = 1.5 violates by 0.3
  ms.du_min = Vector::Constant(1, -2.0);  // du_1 = -2.5 violates by 0.5
  ms.du_max = Vector::Constant(1, 0.8);   // du_0 = 1.0 violates by 0.2, du_2 = 0.8 is on the limit
  const Metrics m = compute_metrics(tr, ms);
  EXPECT_NEAR(m.rise_time, 0.9 / 1.1 - 0.1 / 1.1, 1e-12);
  EXPECT_NEAR(m.settling_time, 2.25, 1e-12);  // leaves 0.97 at t = 2, reaches 0.98 at t = 2.25
  EXPECT_NEAR(m.overshoot_percent, 10.0, 1e-12);
  EXPECT_NEAR(m.peak_abs_alpha, 2.2, 1e-12);
  EXPECT_NEAR(m.max_abs_u, 1.5, 1e-12);
  EXPECT_NEAR(m.max_abs_du, 2.5, 1e-12);
  // Row 0: u 0.3 and du 0.2 over; row 1: y 0.05 over, alpha 0.1 under, du 0.5 under; rows 2-4 fine.
  EXPECT_EQ(m.constraint_violations, 2);
  EXPECT_NEAR(m.max_violation, 0.5, 1e-12);
  EXPECT_EQ(m.controller_failures, 2);
  double sq = 0;
  for (double v : y) sq += (v - 1.0) * (v - 1.0);
  EXPECT_NEAR(m.tracking_rms, std::sqrt(sq / 5.0), 1e-15);

  // Tolerance: a violation must exceed it.
  MetricSettings loose = ms;
  loose.tolerance = 0.4;
  const Metrics l = compute_metrics(tr, loose);
  EXPECT_EQ(l.constraint_violations, 1);  // only row 1 (0.5 > 0.4); row 0's worst is 0.3
  EXPECT_NEAR(l.max_violation, 0.5, 1e-12);
}

TEST(Metrics, ViolationToleranceAndDu0AgainstU0) {
  Trace tr;
  tr.t = {0, 1, 2};
  tr.y = {Vector::Zero(1), Vector::Zero(1), Vector::Zero(1)};
  tr.r = {0, 0, 0};
  tr.u = {Vector::Constant(1, 1.0), Vector::Constant(1, 1.0)};
  tr.status = {0, 0};
  MetricSettings ms;
  ms.alpha_output = -1;
  ms.du_max = Vector::Constant(1, 0.5);
  ms.du_min = Vector::Constant(1, -0.5);
  tr.u0 = Vector::Constant(1, 0.6);  // du_0 = 0.4: fine
  Metrics m = compute_metrics(tr, ms);
  EXPECT_EQ(m.constraint_violations, 0);
  EXPECT_NEAR(m.max_abs_du, 0.4, 1e-15);
  tr.u0 = Vector();  // empty: du_0 from 0 = 1.0, violates by 0.5
  m = compute_metrics(tr, ms);
  EXPECT_EQ(m.constraint_violations, 1);
  EXPECT_NEAR(m.max_violation, 0.5, 1e-15);
  EXPECT_NEAR(m.max_abs_du, 1.0, 1e-15);
  tr.u0 = Vector::Constant(1, 0.5 - 1e-7);  // over the limit by 1e-7 < tolerance 1e-6
  m = compute_metrics(tr, ms);
  EXPECT_EQ(m.constraint_violations, 0);
  EXPECT_EQ(m.max_violation, 0.0);
  // Zero step: no rise or settling, no overshoot.
  EXPECT_TRUE(std::isnan(m.rise_time));
  EXPECT_TRUE(std::isnan(m.settling_time));
  EXPECT_EQ(m.overshoot_percent, 0.0);
}

TEST(Metrics, NeverSettlingOrNeverRising) {
  // Stays at 0 with r = 1.
  Metrics m = compute_metrics(sampled(1.0, 0.01, 1.0, [](double) { return 0.0; }), MetricSettings{});
  EXPECT_TRUE(std::isnan(m.rise_time));
  EXPECT_TRUE(std::isnan(m.settling_time));
  EXPECT_NEAR(m.tracking_rms, 1.0, 1e-15);
  // Oscillates around the target with 5 % amplitude to the end: rises, never settles.
  m = compute_metrics(
      sampled(2.0, 0.01, 1.0, [](double t) { return t < 0.5 ? 2.0 * t : 1.0 + 0.05 * std::sin(20.0 * t); }),
      MetricSettings{});
  EXPECT_NEAR(m.rise_time, 0.4, 1e-12);
  EXPECT_TRUE(std::isnan(m.settling_time));
  EXPECT_NEAR(m.overshoot_percent, 5.0, 0.01);
}

TEST(Metrics, RejectsInconsistentInput) {
  Trace tr = sampled(0.1, 0.01, 1.0, [](double t) { return t; });
  MetricSettings ms;
  ms.tracked_output = 2;
  EXPECT_THROW(compute_metrics(tr, ms), Error);
  ms = MetricSettings{};
  ms.alpha_output = 5;
  EXPECT_THROW(compute_metrics(tr, ms), Error);
  ms = MetricSettings{};
  ms.u_max = Vector::Zero(2);
  EXPECT_THROW(compute_metrics(tr, ms), Error);
  Trace bad = tr;
  bad.r.pop_back();
  EXPECT_THROW(compute_metrics(bad, MetricSettings{}), Error);
  EXPECT_THROW(compute_metrics(Trace{}, MetricSettings{}), Error);
}

}  // namespace
}  // namespace empc::sim

namespace empc::sim {
namespace {

// Every limit of the settings is reported by name, with its count, largest excess and first time;
// states count, soft limits apart, and the first controller failure is timed.
TEST(Metrics, EveryLimitByNameStatesAndSoftApart) {
  Trace tr;
  tr.t = {0, 0.1, 0.2, 0.3};
  tr.x = {(Vector(2) << 0.0, 0.0).finished(), (Vector(2) << 0.5, 0.7).finished(), (Vector(2) << 0.9, 0.4).finished(),
          (Vector(2) << 1.2, 0.1).finished()};
  for (const auto& x : tr.x) tr.y.push_back((Vector(1) << x(0) - x(1)).finished());  // y = x0 - x1
  tr.r = {1, 1, 1, 1};
  tr.u0 = Vector::Zero(1);
  tr.u = {Vector::Constant(1, 0.5), Vector::Constant(1, 0.5), Vector::Constant(1, 0.5)};
  tr.status = {0, 1, 1};
  MetricSettings ms;
  ms.alpha_output = -1;
  ms.x_min = Vector::Constant(2, -1.0);
  ms.x_max = (Vector(2) << 1.0, 0.6).finished();  // x1 over at t = 0.1 (0.1); x0 over at t = 0.3 (0.2)
  ms.y_min = Vector::Constant(1, -0.3);
  ms.y_max = Vector::Constant(1, 0.3);  // y = -0.2, 0.5, 1.1: over at 0.2 (0.2) and 0.3 (0.8)
  ms.soft_outputs = true;
  ms.state_names = {"x1", "v2"};
  ms.output_names = {"deflection"};
  const Metrics m = compute_metrics(tr, ms);
  ASSERT_EQ(m.limits.size(), 3u);
  EXPECT_EQ(m.limits[0].name, "x[x1]");
  EXPECT_EQ(m.limits[0].count, 1);
  EXPECT_NEAR(m.limits[0].max_excess, 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(m.limits[0].first_time, 0.3);
  EXPECT_EQ(m.limits[1].name, "x[v2]");
  EXPECT_EQ(m.limits[1].count, 1);
  EXPECT_NEAR(m.limits[1].max_excess, 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(m.limits[1].first_time, 0.1);
  EXPECT_FALSE(m.limits[1].soft);
  EXPECT_EQ(m.limits[2].name, "y[deflection]");
  EXPECT_TRUE(m.limits[2].soft);
  EXPECT_EQ(m.limits[2].count, 2);
  EXPECT_NEAR(m.limits[2].max_excess, 0.8, 1e-12);
  EXPECT_DOUBLE_EQ(m.limits[2].first_time, 0.2);
  EXPECT_EQ(m.constraint_violations, 2);  // hard: rows 1 and 3
  EXPECT_NEAR(m.max_violation, 0.2, 1e-12);
  EXPECT_DOUBLE_EQ(m.first_violation_time, 0.1);
  EXPECT_EQ(m.soft_violations, 2);
  EXPECT_NEAR(m.max_soft_violation, 0.8, 1e-12);
  EXPECT_EQ(m.controller_failures, 2);
  EXPECT_DOUBLE_EQ(m.first_failure_time, 0.1);
  EXPECT_TRUE(m.failed());
  // The CSV carries the same per row.
  const auto path = std::filesystem::temp_directory_path() / "empc_metrics_limits.csv";
  tr.x_hat = tr.x;
  tr.write_csv(path.string(), ms.state_names, {"deflection"}, &ms);
  std::ifstream in(path);
  std::string header, row0, row1, row2, row3;
  std::getline(in, header);
  std::getline(in, row0);
  std::getline(in, row1);
  std::getline(in, row2);
  std::getline(in, row3);
  EXPECT_NE(header.find(",hard_excess,soft_excess,violated"), std::string::npos) << header;
  EXPECT_EQ(row0.substr(row0.size() - 5), ",0,0,");  // no excess, no names
  EXPECT_NE(row1.find("x[v2]"), std::string::npos) << row1;
  EXPECT_NE(row3.find("x[x1];y[deflection]"), std::string::npos) << row3;
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace empc::sim
