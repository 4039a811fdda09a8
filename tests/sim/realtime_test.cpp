// The real-time loop: releases and statistics of a short run, the closed loop against the offline
// simulator step for step (the independent reference: same deterministic plant, sensor and
// controller), deadline misses of artificially slow controllers (skip and hold), the scheduling
// requests, nothing allocated inside the loop, the CSV. Timing is never asserted tightly: a loaded
// machine may wake the loop late, so "no miss" is only expected at a generous period (20 ms).
#include "empc/sim/realtime.hpp"

#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/model/lqr.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/sim/mpc_controllers.hpp"
#include "support/allocation_counter.hpp"

namespace empc::sim {
namespace {

const mpc::MpcProblem& fj3() {
  static const mpc::MpcProblem p = mpc::flexible_joint_benchmark(3);
  return p;
}

const mpc::CondensedMpc& fj3_condensed() {
  static const mpc::CondensedMpc cm = mpc::condense(fj3());
  return cm;
}

const mpqp::ExplicitSolution& fj3_solution() {
  static const mpqp::ExplicitSolution sol = mpqp::solve_mpqp(fj3_condensed().qp);
  return sol;
}

std::unique_ptr<Controller> make(const std::string& kind) {
  const auto& p = fj3();
  if (kind == "lqr") {
    const auto g = model::dlqr(p.model.A, p.model.B, p.Q, p.R);
    Matrix Mx = Matrix::Zero(4, 1), Mu = Matrix::Zero(1, 1);
    Mx(0, 0) = 1.0;
    return std::make_unique<LqrController>(g.K, Mx, Mu);
  }
  if (kind == "mpc") return std::make_unique<OnlineMpcController>(fj3_condensed(), p.u_min, p.u_max);
  return std::make_unique<ExplicitMpcController>(explicit_::ExplicitController(fj3_solution(), fj3_condensed().nu),
                                                 fj3_condensed().layout, p.u_min, p.u_max);
}

SimulationSettings settings(double duration, double dt = 0.02) {
  SimulationSettings s;
  s.duration = duration;
  s.dt = dt;
  s.x0 = Vector::Zero(4);
  s.u_min = fj3().u_min;
  s.u_max = fj3().u_max;
  s.C = fj3().model.C;
  return s;
}

model::DiscreteLti model_at(double dt) { return model::discretize_zoh(model::flexible_joint_paper_eq7(), dt); }

void busy_wait(std::chrono::nanoseconds d) {
  const auto until = std::chrono::steady_clock::now() + d;
  while (std::chrono::steady_clock::now() < until) {
  }
}

/// An LQR that busy-waits `delay` in the calls listed in `slow_calls` (all calls when empty).
class SlowController final : public Controller {
public:
  SlowController(std::chrono::nanoseconds delay, std::vector<int> slow_calls = {})
      : inner_(make("lqr")), delay_(delay), slow_(std::move(slow_calls)) {}
  std::string name() const override { return "slow"; }
  Index nu() const override { return 1; }
  void reset() override { calls_ = 0; }
  ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) override {
    bool slow = slow_.empty();
    for (int c : slow_) slow = slow || c == calls_;
    ++calls_;
    if (slow) busy_wait(delay_);
    return inner_->compute(x, u_prev, r, u);
  }

private:
  std::unique_ptr<Controller> inner_;
  std::chrono::nanoseconds delay_;
  std::vector<int> slow_;
  int calls_ = 0;
};

/// A linear plant that records every input it is stepped with.
class RecordingPlant final : public Plant {
public:
  explicit RecordingPlant(model::DiscreteLti sys) : inner_(std::move(sys)) { inputs.reserve(1000); }
  void reset(const Vector& x0) override {
    inputs.clear();
    inner_.reset(x0);
  }
  void step(const Vector& u, double dt) override {
    inputs.push_back(u[0]);
    inner_.step(u, dt);
  }
  const Vector& state() const override { return inner_.state(); }
  Index nx() const override { return inner_.nx(); }
  Index nu() const override { return inner_.nu(); }
  std::vector<double> inputs;

private:
  LinearPlant inner_;
};

/// The loop at a generous period, run again (up to three times in all) when the machine stalled it for
/// more than a period: a step-for-step comparison needs a run without misses.
RealtimeReport run_without_misses(Plant& plant, Sensor& sensor, Controller& controller, const Reference& ref,
                                  const SimulationSettings& s) {
  RealtimeReport rep;
  for (int attempt = 0; attempt < 3; ++attempt) {
    rep = run_realtime(plant, sensor, controller, ref, 1, s);
    if (rep.deadline_misses == 0) break;
  }
  return rep;
}

void expect_ordered(const TickTimeReport& s, const char* what) {
  EXPECT_LE(s.min_ns, s.median_ns) << what;
  EXPECT_LE(s.median_ns, s.p99_ns) << what;
  EXPECT_LE(s.p99_ns, s.max_ns) << what;
  EXPECT_LE(s.min_ns, s.mean_ns) << what;
  EXPECT_LE(s.mean_ns, s.max_ns) << what;
}

TEST(Realtime, ShortRunServesEveryReleaseWithOrderedStatistics) {
  const double dt = 0.002;
  LinearPlant plant(model_at(dt));
  IdealSensor sensor;
  auto lqr = make("lqr");  // designed at 20 ms; only the loop's timing matters here
  const auto start = std::chrono::steady_clock::now();
  const RealtimeReport rep = run_realtime(plant, sensor, *lqr, Reference::parse("step:0.5"), 1, settings(0.2, dt));
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(rep.periods, 100);
  EXPECT_EQ(rep.ticks + rep.skipped_periods, rep.periods);
  if (rep.deadline_misses == 0) {
    EXPECT_EQ(rep.ticks, 100);
  }
  EXPECT_LE(rep.late_wakeups, rep.deadline_misses);
  EXPECT_GE(elapsed, 0.2) << "the loop runs in real time";
  ASSERT_EQ(rep.tick.size(), static_cast<std::size_t>(rep.ticks));
  EXPECT_EQ(rep.compute.samples, rep.ticks);
  EXPECT_EQ(rep.latency.samples, rep.ticks);
  EXPECT_EQ(rep.interval.samples, rep.ticks - 1);
  expect_ordered(rep.compute, "compute");
  expect_ordered(rep.plant, "plant");
  expect_ordered(rep.work, "work");
  expect_ordered(rep.latency, "latency");
  expect_ordered(rep.interval, "interval");
  EXPECT_GE(rep.latency.min_ns, 0.0);
  EXPECT_GT(rep.compute.min_ns, 0.0);
  EXPECT_LE(rep.compute.max_ns, rep.work.max_ns);
  EXPECT_DOUBLE_EQ(rep.compute_budget, rep.compute.max_ns * 1e-9 / dt);
  // Releases are absolute: served releases increase, and the tick-to-tick interval averages the period
  // (wake-up k minus wake-up 0 = k periods plus the difference of two latencies).
  for (std::size_t i = 1; i < rep.tick.size(); ++i) EXPECT_GT(rep.tick[i].release, rep.tick[i - 1].release);
  long span = 0;
  for (std::size_t i = 1; i < rep.tick.size(); ++i) span += rep.tick[i].interval_ns;
  const double expected = static_cast<double>(rep.tick.back().release - rep.tick.front().release) * dt * 1e9;
  EXPECT_NEAR(static_cast<double>(span), expected,
              static_cast<double>(rep.tick.back().latency_ns + rep.tick.front().latency_ns) + 1.0);
  // The trace: one row per served tick plus the final state.
  ASSERT_TRUE(rep.trace_recorded);
  EXPECT_EQ(rep.trace.t.size(), static_cast<std::size_t>(rep.ticks) + 1);
  EXPECT_EQ(rep.trace.steps(), static_cast<std::size_t>(rep.ticks));
  EXPECT_DOUBLE_EQ(rep.trace.t.back(), 0.2);
  for (std::size_t i = 0; i < rep.tick.size(); ++i) {
    EXPECT_EQ(rep.trace.t[i], static_cast<double>(rep.tick[i].release) * dt);
    EXPECT_EQ(rep.trace.compute_ns[i], static_cast<double>(rep.tick[i].compute_ns));
  }
}

class RealtimeEqualsOffline : public ::testing::TestWithParam<const char*> {};

// At a generous period (20 ms against microseconds of work) no release is missed (a run that the
// machine stalled is repeated), and the loop is the offline simulate() step for step: same inputs,
// states and estimates, bit for bit.
TEST_P(RealtimeEqualsOffline, SameInputsStatesAndEstimates) {
  const std::string kind = GetParam();
  const SimulationSettings s = settings(0.3);
  const Reference ref = Reference::parse("step:0.5");
  LinearPlant p1(fj3().model), p2(fj3().model);
  IdealSensor s1, s2;
  auto c1 = make(kind), c2 = make(kind);
  const Trace offline = simulate(p1, s1, *c1, ref, 1, s);
  const RealtimeReport rep = run_without_misses(p2, s2, *c2, ref, s);
  ASSERT_EQ(rep.deadline_misses, 0) << "a 20 ms period was missed in three runs: the machine is badly overloaded";
  ASSERT_EQ(rep.ticks, 15);
  const Trace& online = rep.trace;
  ASSERT_EQ(online.steps(), offline.steps());
  ASSERT_EQ(online.t.size(), offline.t.size());
  for (std::size_t k = 0; k < offline.t.size(); ++k) {
    EXPECT_EQ(online.t[k], offline.t[k]) << k;
    EXPECT_EQ(online.x[k], offline.x[k]) << k;
    EXPECT_EQ(online.x_hat[k], offline.x_hat[k]) << k;
    EXPECT_EQ(online.y[k], offline.y[k]) << k;
    EXPECT_EQ(online.r[k], offline.r[k]) << k;
    if (k < offline.steps()) {
      EXPECT_EQ(online.u[k], offline.u[k]) << k;
      EXPECT_EQ(online.status[k], offline.status[k]) << k;
    }
  }
  EXPECT_GT(std::abs(online.u.front()[0]), 0.1) << "the step moves the input";
}

INSTANTIATE_TEST_SUITE_P(Controllers, RealtimeEqualsOffline, ::testing::Values("lqr", "mpc", "explicit"));

// The nonlinear plant with the encoder and observer (stateful sensor, RK4 substeps): still identical.
TEST(Realtime, NonlinearPlantWithEncoderEqualsOffline) {
  const model::FlexibleJointParameters params;
  NonlinearFlexibleJointPlant p1(params, model::default_spring_geometry(params.K_s)), p2 = p1;
  EncoderSettings es;
  es.dt = 0.02;
  EncoderObserverSensor s1(es), s2(es);
  auto c1 = make("explicit"), c2 = make("explicit");
  const SimulationSettings s = settings(0.3);
  const Reference ref = Reference::parse("step:0.5");
  const Trace offline = simulate(p1, s1, *c1, ref, 1, s);
  const RealtimeReport rep = run_without_misses(p2, s2, *c2, ref, s);
  ASSERT_EQ(rep.deadline_misses, 0) << "a 20 ms period was missed in three runs: the machine is badly overloaded";
  ASSERT_EQ(rep.trace.steps(), offline.steps());
  for (std::size_t k = 0; k < offline.steps(); ++k) {
    EXPECT_EQ(rep.trace.u[k], offline.u[k]) << k;
    EXPECT_EQ(rep.trace.x_hat[k], offline.x_hat[k]) << k;
  }
  EXPECT_EQ(rep.trace.x.back(), offline.x.back());
}

// A controller that needs 1.5 periods misses every deadline; each miss skips the release already
// past (no burst), the plant is still advanced over every period of the run.
TEST(Realtime, SlowControllerMissesEveryDeadlineAndSkipsWithoutBurst) {
  const double dt = 0.002;
  RecordingPlant plant(model_at(dt));
  IdealSensor sensor;
  SlowController slow(std::chrono::microseconds(3000));
  const RealtimeReport rep = run_realtime(plant, sensor, slow, Reference::parse("step:0.5"), 1, settings(0.1, dt));
  EXPECT_EQ(rep.periods, 50);
  EXPECT_EQ(rep.deadline_misses, rep.ticks);
  EXPECT_EQ(rep.ticks + rep.skipped_periods, rep.periods);
  EXPECT_LE(rep.ticks, 26);
  EXPECT_GE(rep.skipped_periods, rep.ticks - 1);
  for (std::size_t i = 0; i < rep.tick.size(); ++i) {
    EXPECT_TRUE(rep.tick[i].missed) << i;
    EXPECT_GE(rep.tick[i].compute_ns, 3'000'000) << i;
    if (i > 0) {
      EXPECT_GE(rep.tick[i].release - rep.tick[i - 1].release, 2) << i;
    }
  }
  EXPECT_GT(rep.compute_budget, 1.5);
  EXPECT_EQ(plant.inputs.size(), 50u) << "the plant runs every period, served or not";
  EXPECT_DOUBLE_EQ(rep.trace.t.back(), 0.1);
}

// One slow call (2.5 periods of work) at the fifth tick: that tick misses, the releases already past
// are skipped and the plant holds the tick's input over them; the loop then runs on time again.
TEST(Realtime, OneOverrunSkipsThePastReleasesAndHoldsTheInput) {
  const double dt = 0.004;
  RecordingPlant plant(model_at(dt));
  IdealSensor sensor;
  SlowController slow(std::chrono::microseconds(10000), {4});
  const RealtimeReport rep = run_realtime(plant, sensor, slow, Reference::parse("step:0.5"), 1, settings(0.1, dt));
  ASSERT_GE(rep.tick.size(), 6u);
  const TickRecord& t4 = rep.tick[4];
  const TickRecord& t5 = rep.tick[5];
  EXPECT_TRUE(t4.missed);
  EXPECT_GE(t4.compute_ns, 10'000'000);
  const long skipped = static_cast<long>(t5.release - t4.release) - 1;
  EXPECT_GE(skipped, 2);  // 10 ms of work at a 4 ms period: releases t4+1 and t4+2 are past
  EXPECT_GE(rep.deadline_misses, 1);
  EXPECT_GE(rep.skipped_periods, skipped);
  EXPECT_EQ(rep.ticks + rep.skipped_periods, rep.periods);
  ASSERT_EQ(plant.inputs.size(), 25u);
  for (long j = 0; j <= skipped; ++j)  // u of tick 4 held over its period and the skipped ones
    EXPECT_EQ(plant.inputs[static_cast<std::size_t>(t4.release + j)], rep.trace.u[4][0]) << j;
  EXPECT_NE(plant.inputs[static_cast<std::size_t>(t5.release)], rep.trace.u[4][0]);
  EXPECT_EQ(plant.inputs[static_cast<std::size_t>(t5.release)], rep.trace.u[5][0]);
}

TEST(Realtime, NothingIsAllocatedInsideTheLoop) {
  if (!testing::kAllocationCounting) GTEST_SKIP() << "allocation counting is off under AddressSanitizer";
  const double dt = 0.002;
  for (const char* kind : {"lqr", "mpc", "explicit"}) {
    for (bool nonlinear : {false, true}) {
      std::unique_ptr<Plant> plant;
      std::unique_ptr<Sensor> sensor;
      const model::FlexibleJointParameters params;
      if (nonlinear) {
        plant = std::make_unique<NonlinearFlexibleJointPlant>(params, model::default_spring_geometry(params.K_s));
        EncoderSettings es;
        es.dt = dt;
        sensor = std::make_unique<EncoderObserverSensor>(es);
      } else {
        plant = std::make_unique<LinearPlant>(model_at(dt));
        sensor = std::make_unique<IdealSensor>();
      }
      auto controller = make(kind);
      long first = -1, last = -1, calls = 0;
      RealtimeSettings o;
      o.progress_interval = 0;  // after every tick
      o.progress = [&](const RealtimeProgress&) {
        const long a = testing::g_allocations.load();
        if (first < 0) first = a;
        last = a;
        ++calls;
      };
      testing::g_allocations = 0;
      testing::g_count_allocations = true;
      const RealtimeReport rep =
          run_realtime(*plant, *sensor, *controller, Reference::parse("step:0.5"), 1, settings(0.04, dt), o);
      testing::g_count_allocations = false;
      EXPECT_EQ(calls, rep.ticks) << kind;
      EXPECT_GE(calls, 2) << kind;
      EXPECT_EQ(last, first) << kind << (nonlinear ? " nonlinear" : " linear") << ": allocations between ticks";
    }
  }
}

TEST(Realtime, ProgressIsReportedAboutOncePerInterval) {
  LinearPlant plant(model_at(0.002));
  IdealSensor sensor;
  auto lqr = make("lqr");
  RealtimeSettings o;
  o.progress_interval = 0.05;
  std::vector<RealtimeProgress> seen;
  seen.reserve(100);
  o.progress = [&](const RealtimeProgress& p) { seen.push_back(p); };
  const RealtimeReport rep =
      run_realtime(plant, sensor, *lqr, Reference::parse("step:0.5"), 1, settings(0.2, 0.002), o);
  ASSERT_GE(seen.size(), 1u);
  EXPECT_LE(seen.size(), 5u);
  for (std::size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(seen[i].periods, 100);
    EXPECT_GE(seen[i].elapsed, 0.05 * static_cast<double>(i + 1) - 1e-9);
    if (i > 0) {
      EXPECT_GT(seen[i].ticks, seen[i - 1].ticks);
    }
  }
  EXPECT_LE(seen.back().ticks, rep.ticks);
}

// The requests are tried and reported; afterwards the thread has its old policy and affinity back.
TEST(Realtime, SchedulingRequestsAreReportedAndUndone) {
  int policy_before = -1;
  sched_param param_before{};
  ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy_before, &param_before), 0);
  cpu_set_t cpus_before;
  ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof(cpus_before), &cpus_before), 0);
  int cpu = 0;
  while (cpu < CPU_SETSIZE && !CPU_ISSET(cpu, &cpus_before)) ++cpu;

  LinearPlant plant(model_at(0.02));
  IdealSensor sensor;
  auto lqr = make("lqr");
  RealtimeSettings o;
  o.priority = 10;
  o.lock_memory = true;
  o.cpu = cpu;
  const RealtimeReport rep = run_realtime(plant, sensor, *lqr, Reference::parse("step:0.5"), 1, settings(0.06), o);
  const SchedulingReport& s = rep.scheduling;
  if (s.priority_error.empty()) {
    EXPECT_EQ(s.policy, "SCHED_FIFO");
    EXPECT_EQ(s.priority, 10);
  } else {
    EXPECT_NE(s.policy, "SCHED_FIFO");
  }
  EXPECT_NE(s.memory_locked, !s.memory_lock_error.empty());
  if (s.cpu_error.empty()) {
    EXPECT_EQ(s.cpu, cpu);
  }
  EXPECT_EQ(s.timer_slack_ns, 1);

  int policy_after = -1;
  sched_param param_after{};
  ASSERT_EQ(pthread_getschedparam(pthread_self(), &policy_after, &param_after), 0);
  EXPECT_EQ(policy_after, policy_before);
  EXPECT_EQ(param_after.sched_priority, param_before.sched_priority);
  cpu_set_t cpus_after;
  ASSERT_EQ(pthread_getaffinity_np(pthread_self(), sizeof(cpus_after), &cpus_after), 0);
  EXPECT_TRUE(CPU_EQUAL(&cpus_after, &cpus_before));

  // Not asked: nothing is changed.
  const RealtimeReport plain = run_realtime(plant, sensor, *lqr, Reference::parse("step:0.5"), 1, settings(0.04));
  EXPECT_TRUE(plain.scheduling.priority_error.empty());
  EXPECT_FALSE(plain.scheduling.memory_locked);
  EXPECT_EQ(plain.scheduling.cpu, -1);
}

TEST(Realtime, MisuseIsRefused) {
  LinearPlant plant(model_at(0.02));
  IdealSensor sensor;
  auto lqr = make("lqr");
  const Reference ref = Reference::parse("step:0.5");
  auto run = [&](const SimulationSettings& s, const RealtimeSettings& o = {}) {
    return run_realtime(plant, sensor, *lqr, ref, 1, s, o);
  };
  RealtimeSettings bad_priority;
  bad_priority.priority = 100;
  EXPECT_THROW(run(settings(0.1), bad_priority), Error);
  RealtimeSettings bad_cpu;
  bad_cpu.cpu = -2;
  EXPECT_THROW(run(settings(0.1), bad_cpu), Error);
  EXPECT_THROW(run(settings(0.009)), Error);       // less than half a period: no release
  EXPECT_THROW(run(settings(2.1e5)), Error);       // 1.05e7 periods of 20 ms
  EXPECT_THROW(run(settings(0.1, -0.02)), Error);  // SimulationSettings::validate
  EXPECT_THROW(run(settings(NAN)), Error);
  EXPECT_THROW(run_realtime(plant, sensor, *lqr, ref, 0, settings(0.1)), Error);  // nr
  LinearPlant plant_2ms(model_at(0.002));  // the plant's own check, at the first step
  EXPECT_THROW(run_realtime(plant_2ms, sensor, *lqr, ref, 1, settings(0.1, 0.02)), Error);
}

TEST(Realtime, CsvHasTheTraceAndThePerTickTimings) {
  LinearPlant plant(model_at(0.02));
  IdealSensor sensor;
  auto lqr = make("lqr");
  const RealtimeReport rep = run_realtime(plant, sensor, *lqr, Reference::parse("step:0.5"), 1, settings(0.1));
  const auto path = std::filesystem::temp_directory_path() / ("empc_realtime_" + std::to_string(::getpid()) + ".csv");
  rep.write_csv(path.string(), {"theta", "alpha", "dtheta", "dalpha"}, {"theta", "alpha"});
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  std::filesystem::remove(path);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(rep.ticks) + 2);
  EXPECT_EQ(lines[0],
            "t,theta,alpha,dtheta,dalpha,xhat_theta,xhat_alpha,xhat_dtheta,xhat_dalpha,y_theta,y_alpha,u0,r,status,"
            "release,latency_ns,compute_ns,plant_ns,work_ns,interval_ns,missed");
  auto fields = [](const std::string& line) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) f.push_back(cell);
    if (!line.empty() && line.back() == ',') f.push_back("");
    return f;
  };
  const auto row1 = fields(lines[1]);
  ASSERT_EQ(row1.size(), 21u);
  EXPECT_EQ(row1[0], "0");
  EXPECT_EQ(row1[14], "0");  // release
  EXPECT_EQ(row1[16], std::to_string(rep.tick[0].compute_ns));
  const auto last = fields(lines.back());
  ASSERT_EQ(last.size(), 21u);
  EXPECT_EQ(last[0], "0.1");
  EXPECT_EQ(last[12], "0.5");  // r
  for (std::size_t i : {11u, 13u, 14u, 16u, 20u}) EXPECT_EQ(last[i], "") << i;

  RealtimeSettings o;
  o.record_trace = false;
  const RealtimeReport bare = run_realtime(plant, sensor, *lqr, Reference::parse("step:0.5"), 1, settings(0.04), o);
  EXPECT_FALSE(bare.trace_recorded);
  EXPECT_TRUE(bare.trace.t.empty());
  EXPECT_THROW(bare.write_csv(path.string()), Error);
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace empc::sim
