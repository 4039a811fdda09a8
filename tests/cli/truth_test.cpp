// The closed loop tells the truth: failures and every exceeded limit are counted, warned about and
// make the command fail; the policy on failure is the spec's; a solution for another problem is
// refused; the certificate says where recursive feasibility is lost.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

#include "cli/cli_runner.hpp"

namespace empc::cli_test {
namespace {

const std::string kTwoMass = std::string(EMPC_SOURCE_DIR) + "/examples/two_mass.toml";
const std::string kDoubleIntegrator = std::string(EMPC_SOURCE_DIR) + "/examples/double_integrator.toml";

const nlohmann::json* limit(const nlohmann::json& metrics, const std::string& name) {
  for (const auto& l : metrics["limits"])
    if (l["name"] == name) return &l;
  return nullptr;
}

TEST(Truth, TwoMassSpringFailuresAndStateLimitsAreCountedAndTheRunFails) {
  // hold: the reported run-away (the MPC infeasible from t = 0.4 s, the load far beyond its reference)
  CliResult r = run_cli({"simulate", kTwoMass, "--controller", "mpc", "--json", "--set", "mpc.on_failure=\"hold\""});
  ASSERT_EQ(r.status, 1) << r.err;
  nlohmann::json m = parse_json(r)["metrics"];
  EXPECT_GT(m["controller_failures"].get<int>(), 80);
  EXPECT_NEAR(m["first_failure_time"].get<double>(), 0.4, 1e-9);
  const auto* v2 = limit(m, "x[v2]");
  ASSERT_NE(v2, nullptr) << m.dump();
  EXPECT_EQ((*v2)["kind"], "state");
  EXPECT_GT((*v2)["count"].get<int>(), 10);  // a state bound, counted
  EXPECT_GT(m["constraint_violations"].get<int>(), 10);
  EXPECT_GT(m["overshoot_percent"].get<double>(), 1000.0);
  EXPECT_NE(r.err.find("hard limit x[v2] exceeded"), std::string::npos) << r.err;
  // soft (the default): far fewer failures, the load settles, and the run still reports what happened
  r = run_cli({"simulate", kTwoMass, "--controller", "mpc", "--json"});
  const nlohmann::json soft = parse_json(r)["metrics"];
  EXPECT_LT(soft["controller_failures"].get<int>(), m["controller_failures"].get<int>() / 4);
  EXPECT_TRUE(soft["settling_time"].is_number());
  EXPECT_LT(soft["overshoot_percent"].get<double>(), 50.0);
  EXPECT_EQ(r.status, soft["failed"].get<bool>() ? 1 : 0);
  // accepted: exit 0, the same counts
  r = run_cli({"simulate", kTwoMass, "--controller", "mpc", "--json", "--accept-failures"});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(parse_json(r)["metrics"]["controller_failures"], soft["controller_failures"]);
  // the text output names every limit
  r = run_cli({"simulate", kTwoMass, "--controller", "mpc", "--accept-failures"});
  EXPECT_NE(r.out.find("y[deflection]"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("x[v2]"), std::string::npos) << r.out;
}

TEST(Truth, TheFailurePolicyIsTheSpecs) {
  CliResult r = run_cli({"simulate", kTwoMass, "--controller", "mpc", "--set", "mpc.on_failure=\"stop\""});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("mpc.on_failure"), std::string::npos) << r.err;
  const auto lqr = parse_json(run_cli({"simulate", kTwoMass, "--controller", "mpc", "--json", "--accept-failures",
                                       "--set", "mpc.on_failure=\"lqr\""}))["metrics"];
  const auto hold = parse_json(run_cli({"simulate", kTwoMass, "--controller", "mpc", "--json", "--accept-failures",
                                        "--set", "mpc.on_failure=\"hold\""}))["metrics"];
  EXPECT_NE(lqr["tracking_rms"], hold["tracking_rms"]);  // the backup drives the loop
}

TEST(Truth, ASolutionForAnotherProblemIsRefused) {
  const auto sol = scratch_dir() / "di_truth.solution";
  ASSERT_EQ(run_cli({"solve", kDoubleIntegrator, "-o", sol.string()}).status, 0);
  EXPECT_EQ(run_cli({"simulate", kDoubleIntegrator, "--controller", "explicit", "--solution", sol.string()}).status, 0);
  for (const auto& [set, key] : std::vector<std::pair<std::string, std::string>>{
           {"mpc.Q=[2.0, 0.1]", "mpc.Q"}, {"mpc.u_max=0.9", "mpc.u_max"}, {"mpc.y_max=[5.0, 0.7]", "mpc.y_max"}}) {
    const CliResult r =
        run_cli({"simulate", kDoubleIntegrator, "--controller", "explicit", "--solution", sol.string(), "--set", set});
    EXPECT_EQ(r.status, 2) << set;
    std::string want = "another ";
    want.append(key).append(" than");
    EXPECT_NE(r.err.find(want), std::string::npos) << r.err;
  }
}

// verify --enumerate says how the solution's active sets compare with the enumeration's. Horizon 4 (115
// regions) keeps the enumeration well inside its time limit under the sanitizers too.
TEST(Truth, VerifyWithTheEnumerationComparesTheActiveSets) {
  const auto sol = scratch_dir() / "di_enum.solution";
  const std::string horizon = "mpc.horizon=4";
  ASSERT_EQ(run_cli({"solve", kDoubleIntegrator, "--set", horizon, "-o", sol.string()}).status, 0);
  CliResult r = run_cli({"verify", sol.string(), "--set", horizon, "--enumerate", "--samples", "200", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = parse_json(r);
  const auto& en = j["enumeration"];
  EXPECT_TRUE(en["complete"].get<bool>());
  EXPECT_EQ(en["active_sets_in_both"].get<long>(), j["regions"].get<long>());
  EXPECT_EQ(en["active_sets_only_in_solution"].get<long>(), 0);
  EXPECT_EQ(en["active_sets_only_in_enumeration"].get<long>(), 0);
  r = run_cli({"verify", sol.string(), "--set", horizon, "--enumerate", "--samples", "200"});
  EXPECT_NE(r.out.find("only in the enumeration\n"), std::string::npos) << r.out;
}

TEST(Truth, CertifyLocatesWhereFeasibilityIsLost) {
  CliResult r = run_cli({"certify", kDoubleIntegrator, "--json"});
  ASSERT_EQ(r.status, 1) << r.err;
  const auto j = parse_json(r);
  EXPECT_FALSE(j["certified"].get<bool>());
  EXPECT_GT(j["leaving_regions"].get<int>(), 0);
  ASSERT_FALSE(j["listed"].empty());
  EXPECT_EQ(j["listed"][0]["witness"].size(), 4u);
  EXPECT_FALSE(j["listed"][0]["region_of_interest"].get<bool>());
  // the witness's successor is outside the law: eval says so
  const auto sol = scratch_dir() / "di_cert.solution";
  ASSERT_EQ(run_cli({"solve", kDoubleIntegrator, "-o", sol.string()}).status, 0);
  std::string line;
  for (const auto& v : j["listed"][0]["successor"]) {
    if (!line.empty()) line.push_back(',');
    line.append(nlohmann::json(v).dump());
  }
  EXPECT_EQ(run_cli({"eval", sol.string()}, line + "\n").out, "infeasible\n");
  // a solution file names its spec
  r = run_cli({"certify", sol.string()});
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.out.find("NOT certified"), std::string::npos) << r.out;
}

TEST(Truth, TheLqrTerminalSetMakesTheTwoMassSpringRecursivelyFeasible) {
  // N = 2 without a terminal set: the next step can leave the feasible set; with mpc.terminal_set =
  // "lqr" it never does (it can still leave the region of interest's box, through unbounded states).
  CliResult r = run_cli({"certify", kTwoMass, "--set", "mpc.horizon=2", "--json"});
  ASSERT_EQ(r.status, 1) << r.err;
  nlohmann::json j = parse_json(r);
  EXPECT_FALSE(j["feasible_set_invariant"].get<bool>());
  EXPECT_GT(j["leaving_regions"].get<long>(), j["leaving_region_of_interest_only"].get<long>());
  r = run_cli({"certify", kTwoMass, "--set", "mpc.horizon=2", "--set", "mpc.terminal_set=\"lqr\"", "--json"});
  j = parse_json(r);
  EXPECT_TRUE(j["feasible_set_invariant"].get<bool>()) << r.out.substr(0, 2000);
  EXPECT_EQ(j["leaving_regions"], j["leaving_region_of_interest_only"]);
  r = run_cli({"certify", kTwoMass, "--set", "mpc.horizon=2", "--set", "mpc.terminal_set=\"lqr\""});
  EXPECT_NE(r.out.find("only through the region of interest's bounds"), std::string::npos) << r.out;
  // With the mass's velocity v1 (unbounded in the problem) given room in the region of interest, the
  // terminal set bounds the domain inside the box: certified.
  r = run_cli({"certify", kTwoMass, "--set", "mpc.horizon=2", "--set", "mpc.terminal_set=\"lqr\"", "--set",
               "mpc.region.x_min=[-3.0, -3.0, -3.0, -1.0]", "--set", "mpc.region.x_max=[3.0, 3.0, 3.0, 1.0]"});
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out.rfind("certified: from every one of the", 0), 0u) << r.out;
  // the set's size is reported
  r = run_cli({"solve", kTwoMass, "--set", "mpc.horizon=2", "--set", "mpc.terminal_set=\"lqr\"", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  j = parse_json(r);
  EXPECT_GT(j["terminal_set"]["rows"].get<long>(), 8);
  EXPECT_GT(j["terminal_set"]["steps"].get<int>(), 1);
  r = run_cli({"solve", kTwoMass, "--set", "mpc.terminal_set=\"box\""});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("mpc.terminal_set"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace empc::cli_test
