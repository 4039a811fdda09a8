// `empc run` through the real CLI: the JSON report's fields, the trace file, and bad input (exit
// status 2, one "empc: error:" line, no output file). Runs are short (0.1-0.2 s) and never assert the
// absence of deadline misses at a tight period.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"

namespace empc::cli_test {
namespace {

void expect_stats(const nlohmann::json& s, const char* what) {
  ASSERT_TRUE(s.is_object()) << what;
  for (const char* k : {"samples", "min", "median", "p99", "max", "mean"}) EXPECT_TRUE(s.contains(k)) << what << k;
  EXPECT_LE(s.value("min", 0.0), s.value("median", -1.0)) << what;
  EXPECT_LE(s.value("median", 0.0), s.value("p99", -1.0)) << what;
  EXPECT_LE(s.value("p99", 0.0), s.value("max", -1.0)) << what;
}

TEST(Run, JsonReportHasTheFields) {
  const auto csv = scratch_dir() / "run_trace.csv";
  const CliResult r = run_cli({"run", kFlexibleJoint, "--controller", "lqr", "--period", "0.02", "--duration", "0.2",
                               "--json", "--priority", "0", "-o", csv.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = parse_json(r);
  EXPECT_EQ(j.value("controller", ""), "lqr");
  EXPECT_EQ(j.value("period", 0.0), 0.02);
  EXPECT_EQ(j.value("duration", 0.0), 0.2);
  EXPECT_EQ(j.value("periods", -1), 10);
  const long ticks = j.value("ticks", -1L), skipped = j.value("skipped_periods", -1L);
  EXPECT_EQ(ticks + skipped, 10);
  EXPECT_GE(j.value("deadline_misses", -1L), 0);
  EXPECT_LE(j.value("late_wakeups", 99L), j.value("deadline_misses", -1L));
  for (const char* k : {"compute_ns", "plant_ns", "work_ns", "latency_ns", "interval_ns"}) expect_stats(j[k], k);
  EXPECT_EQ(j["compute_ns"].value("samples", -1L), ticks);
  EXPECT_GT(j.value("compute_budget", 0.0), 0.0);
  EXPECT_LT(j.value("compute_budget", 1.0), 1.0);
  const auto& s = j["scheduling"];
  EXPECT_EQ(s.value("policy", ""), "SCHED_OTHER");  // --priority 0: not asked
  for (const char* k : {"priority", "memory_locked", "cpu", "timer_slack_ns"}) EXPECT_TRUE(s.contains(k)) << k;
  ASSERT_TRUE(j["metrics"].is_object());
  EXPECT_EQ(j["metrics"].value("constraint_violations", -1), 0);
  EXPECT_TRUE(j["metrics"].contains("tracking_rms"));
  EXPECT_TRUE(j["regions"].is_null());
  EXPECT_TRUE(j["point_location"].is_null());
  // The trace: header, one row per served tick, the final state.
  const std::string text = slurp(csv);
  EXPECT_EQ(text.rfind("t,theta,alpha,dtheta,dalpha,xhat_theta", 0), 0u) << text.substr(0, 200);
  EXPECT_NE(text.find(",compute_ns,"), std::string::npos);
  EXPECT_EQ(std::count(text.begin(), text.end(), '\n'), ticks + 2);
}

TEST(Run, ExplicitFromASolutionFileAtItsPeriod) {
  // A horizon-2 solve of the spec is quick; the run's period is the spec's dt (20 ms).
  const auto sol = scratch_dir() / "run_fj2.solution";
  ASSERT_EQ(run_cli({"solve", kFlexibleJoint, "--set", "mpc.horizon=2", "-o", sol.string()}).status, 0);
  const CliResult r = run_cli({"run", kFlexibleJoint, "--set", "mpc.horizon=2", "--controller", "explicit",
                               "--solution", sol.string(), "--duration", "0.1", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = parse_json(r);
  EXPECT_EQ(j.value("controller", ""), "explicit");
  EXPECT_GT(j.value("regions", 0), 1);
  EXPECT_EQ(j.value("point_location", ""), "walk");
  EXPECT_EQ(j.value("periods", -1), 5);
  // The paper's sequential search on request (the same closed loop: ExplicitMpc tests; a real-time run
  // may skip a period on a loaded machine, so the metrics are not compared here).
  const CliResult q = run_cli({"run", kFlexibleJoint, "--set", "mpc.horizon=2", "--controller", "explicit",
                               "--solution", sol.string(), "--duration", "0.1", "--json", "--locate", "sequential"});
  ASSERT_EQ(q.status, 0) << q.err;
  const auto jq = parse_json(q);
  EXPECT_EQ(jq.value("point_location", ""), "sequential");
  EXPECT_EQ(jq.value("regions", -1), j.value("regions", -2));
  // The human-readable summary names the figures.
  const CliResult h = run_cli({"run", kFlexibleJoint, "--set", "mpc.horizon=2", "--controller", "explicit",
                               "--solution", sol.string(), "--duration", "0.1"});
  ASSERT_EQ(h.status, 0) << h.err;
  for (const char* s :
       {"deadline misses", "compute", "wake-up latency", "tick interval", "budget used", "tracking RMS"})
    EXPECT_NE(h.out.find(s), std::string::npos) << s << " in:\n" << h.out;
}

struct BadRun {
  const char* name;
  std::vector<std::string> args;  ///< after "run SPEC"
  const char* reason;             ///< substring of the message
};

std::ostream& operator<<(std::ostream& os, const BadRun& c) { return os << c.name; }

class RunBadInput : public ::testing::TestWithParam<BadRun> {};

TEST_P(RunBadInput, ExitsWithStatus2AndOneErrorLine) {
  const BadRun& c = GetParam();
  const auto out = scratch_dir() / (std::string("run_") + c.name + ".csv");
  std::filesystem::remove(out);
  std::vector<std::string> args{"run", kFlexibleJoint, "-o", out.string()};
  args.insert(args.end(), c.args.begin(), c.args.end());
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("empc: error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(c.reason), std::string::npos) << "expected '" << c.reason << "' in:\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line on stderr:\n" << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out)) << "no output file on misuse";
}

INSTANTIATE_TEST_SUITE_P(
    Cases, RunBadInput,
    ::testing::Values(
        BadRun{"period_zero", {"--period", "0"}, "--period: must be positive"},
        BadRun{"period_negative", {"--period", "-0.002"}, "--period: must be positive"},
        BadRun{"period_nan", {"--period", "nan"}, "--period: must be finite"},
        BadRun{"period_inf", {"--period", "inf"}, "--period: must be finite"},
        BadRun{"period_text", {"--period", "2ms"}, "--period: '2ms' is not a number"},
        BadRun{"duration_zero", {"--duration", "0"}, "--duration: must be positive"},
        BadRun{"duration_negative", {"--duration", "-1"}, "--duration: must be positive"},
        BadRun{"duration_nan", {"--duration", "nan"}, "--duration: must be finite"},
        BadRun{"too_many_ticks", {"--period", "0.002", "--duration", "20001"}, "at most 10^7"},
        BadRun{"too_many_ticks_tiny_period", {"--period", "1e-9", "--duration", "1"}, "at most 10^7"},
        BadRun{"shorter_than_a_period", {"--duration", "0.005"}, "shorter than one period"},
        BadRun{"unknown_controller", {"--controller", "explict"}, "did you mean 'explicit'"},
        BadRun{"unknown_plant", {"--plant", "linar"}, "--plant: 'linar' is not one of linear or nonlinear"},
        BadRun{"unknown_sensor", {"--sensor", "camera"}, "--sensor: 'camera' is not one of ideal or encoder"},
        BadRun{"priority_range", {"--priority", "100"}, "--priority: expected a SCHED_FIFO priority"},
        BadRun{"cpu_text", {"--cpu", "first"}, "--cpu: expected a CPU number"},
        BadRun{"solution_without_explicit", {"--solution", "x.solution"}, "only used with --controller explicit"},
        BadRun{"locate_without_explicit", {"--locate", "walk"}, "--locate: only used with --controller explicit"},
        BadRun{"locate_unknown", {"--controller", "explicit", "--locate", "tree"}, "--locate: 'tree' is not one of"},
        BadRun{"bad_reference", {"--reference", "stairs:1"}, "unknown kind"},
        BadRun{"missing_solution", {"--controller", "explicit", "--solution", "/nonexistent.solution"}, "cannot read"}),
    [](const ::testing::TestParamInfo<BadRun>& info) { return std::string(info.param.name); });

// `empc simulate --duration` is read as `empc run` reads it: a finite positive number of at most
// 10^7 steps, or exit status 2 with one line naming the option (no trace written).
TEST(Simulate, BadDurationIsRefused) {
  const std::pair<const char*, const char*> cases[] = {
      {"nan", "--duration: must be finite"},      {"inf", "--duration: must be finite"},
      {"0", "--duration: must be positive"},      {"-1", "--duration: must be positive"},
      {"5s", "--duration: '5s' is not a number"}, {"1e9", "more than 10^7 steps"}};
  for (const auto& [value, reason] : cases) {
    const auto out = scratch_dir() / "simulate_bad_duration.csv";
    std::filesystem::remove(out);
    const CliResult r =
        run_cli({"simulate", kFlexibleJoint, "--set", "mpc.horizon=1", "--duration", value, "-o", out.string()});
    EXPECT_EQ(r.status, 2) << value << ": " << r.err;
    EXPECT_EQ(r.err.rfind("empc: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(reason), std::string::npos) << "expected '" << reason << "' in:\n" << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(out)) << value;
  }
  const CliResult ok = run_cli({"simulate", kFlexibleJoint, "--set", "mpc.horizon=1", "--duration", "0.5", "--json"});
  EXPECT_EQ(ok.status, 0) << ok.err;
}

TEST(Run, SolutionAtAnotherSamplingTimeIsRefused) {
  const auto sol = scratch_dir() / "run_fj1.solution";
  ASSERT_EQ(run_cli({"solve", kFlexibleJoint, "--set", "mpc.horizon=1", "-o", sol.string()}).status, 0);
  const CliResult r = run_cli({"run", kFlexibleJoint, "--set", "mpc.horizon=1", "--controller", "explicit",
                               "--solution", sol.string(), "--period", "0.01", "--duration", "0.1"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("empc: error: " + sol.string() + ": dt: the solution was made at dt = 0.02 s", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
}  // namespace empc::cli_test

namespace empc::cli_test {
namespace {

// simulate (like run) refuses a law made for another plant: the double integrator's solution has 2
// states and no previous input, the flexible joint's spec 4 states and u_prev.
TEST(Simulate, SolutionForAnotherPlantIsRefused) {
  const auto sol = scratch_dir() / "simulate_di.solution";
  const std::string di = std::string(EMPC_SOURCE_DIR) + "/examples/double_integrator.toml";
  ASSERT_EQ(run_cli({"solve", di, "--set", "mpc.horizon=2", "-o", sol.string()}).status, 0);
  const CliResult r = run_cli(
      {"simulate", kFlexibleJoint, "--controller", "explicit", "--solution", sol.string(), "--duration", "0.1"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_EQ(r.err.rfind("empc: error: " + sol.string() + ": layout: the solution was made for 2 states", 0), 0u)
      << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

}  // namespace
}  // namespace empc::cli_test
