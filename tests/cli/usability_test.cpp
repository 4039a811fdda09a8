// The CLI without surprises: bad option values fail in one line with status 2, eval states its
// input order, traces name outputs the same way in every command, undefined metrics print as "-".
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"

namespace empc::cli_test {
namespace {

const std::string kCartSpec = std::string(EMPC_SOURCE_DIR) + "/examples/double_integrator.toml";

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

TEST(Usability, ABadOptionValueFailsInOneLineWithStatus2) {
  for (const std::vector<std::string>& args : {std::vector<std::string>{"simulate", kCartSpec, "--controller", "bogus"},
                                               std::vector<std::string>{"simulate", kCartSpec, "--plant", "rigid"},
                                               std::vector<std::string>{"simulate", kCartSpec, "--duration", "nan"},
                                               std::vector<std::string>{"run", kCartSpec, "--priority", "high"},
                                               std::vector<std::string>{"solve", kCartSpec, "--no-such-option"}}) {
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 2) << args[2] << ": " << r.err;
    EXPECT_EQ(r.err.rfind("empc: error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  const CliResult r = run_cli({"simulate", kCartSpec, "--controller", "bogus"});
  EXPECT_NE(r.err.find("--controller"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("bogus"), std::string::npos) << r.err;
}

TEST(Usability, EvalStatesItsInputFormatAndParameterOrder) {
  const CliResult help = run_cli({"eval", "--help"});
  EXPECT_EQ(help.status, 0);
  EXPECT_NE(help.out.find("one parameter vector per line"), std::string::npos) << help.out;
  EXPECT_NE(help.out.find("u_prev"), std::string::npos) << help.out;

  const std::string sol = (scratch_dir() / "usability_cart.json").string();
  ASSERT_EQ(run_cli({"solve", kCartSpec, "-o", sol}).status, 0);
  const CliResult names = run_cli({"eval", sol, "--parameters"});
  ASSERT_EQ(names.status, 0) << names.err;
  EXPECT_EQ(names.out, "position\nvelocity\nu_prev\nr\n");
  // The same order is what eval reads: at rest on the reference the law answers u = 0.
  const CliResult at_rest = run_cli({"eval", sol}, "0.3 0 0 0.3\n");
  ASSERT_EQ(at_rest.status, 0) << at_rest.err;
  EXPECT_NEAR(std::stod(at_rest.out), 0.0, 1e-9) << at_rest.out;
  const CliResult short_line = run_cli({"eval", sol}, "0.3 0 0\n");
  EXPECT_EQ(short_line.status, 2);
  EXPECT_NE(short_line.err.find("position, velocity, u_prev, r"), std::string::npos) << short_line.err;
}

TEST(Usability, TracesNameOutputsWithThePrefixYInEveryCommand) {
  const std::string sim = (scratch_dir() / "usability_sim.csv").string();
  const std::string rt = (scratch_dir() / "usability_run.csv").string();
  ASSERT_EQ(run_cli({"simulate", kFlexibleJoint, "--duration", "0.2", "-o", sim}).status, 0);
  ASSERT_EQ(run_cli({"run", kFlexibleJoint, "--duration", "0.1", "--priority", "0", "-o", rt}).status, 0);
  const std::string head =
      "t,theta,alpha,dtheta,dalpha,xhat_theta,xhat_alpha,xhat_dtheta,xhat_dalpha,y_theta,y_alpha,u0,r,";
  EXPECT_EQ(first_line(slurp(sim)).rfind(head, 0), 0u) << first_line(slurp(sim));
  EXPECT_EQ(first_line(slurp(rt)).rfind(head, 0), 0u) << first_line(slurp(rt));
}

TEST(Usability, UndefinedMetricsPrintAsADashAndNullInJson) {
  // 0.2 s is too short for the step to settle within 2 %.
  CliResult r = run_cli({"simulate", kFlexibleJoint, "--duration", "0.2"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("settling time    -\n"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("horizon"), std::string::npos) << r.out;  // the DLQR has none
  r = run_cli({"simulate", kFlexibleJoint, "--duration", "0.2", "--controller", "mpc"});
  EXPECT_NE(r.out.find(", horizon 5"), std::string::npos) << r.out;
  r = run_cli({"simulate", kFlexibleJoint, "--duration", "0.2", "--json"});
  EXPECT_TRUE(parse_json(r)["metrics"]["settling_time"].is_null()) << r.out;
  r = run_cli({"run", kFlexibleJoint, "--duration", "0.2", "--priority", "0"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("settling -,"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("nan"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace empc::cli_test

namespace empc::cli_test {
namespace {

// The number after `marker` in `text` (-1 when absent).
long number_after(const std::string& text, const std::string& marker) {
  const auto at = text.find(marker);
  return at == std::string::npos ? -1 : std::stol(text.substr(at + marker.size()));
}

TEST(Usability, CodegenCountsRegionsTheSameWayInItsLineAndItsHeader) {
  const std::string sol = (scratch_dir() / "usability_codegen.json").string();
  ASSERT_EQ(run_cli({"solve", bad_file("base.toml"), "-o", sol}).status, 0);
  const auto dir = scratch_dir() / "usability_codegen";
  const CliResult r = run_cli({"codegen", sol, "-o", dir.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const std::string header = slurp(dir / "empc_controller.h");
  const long law = number_after(r.out, "a law of ");
  ASSERT_GT(law, 0) << r.out;
  EXPECT_EQ(number_after(header, "a law of "), law) << header.substr(0, 300);
  const long solution = number_after(r.out, "made from a solution of ");
  EXPECT_GE(solution, law) << r.out;  // the point-symmetric half (or the whole law)
  const long tables = number_after(r.out, "in the tables ");
  EXPECT_EQ(number_after(header, "#define EMPC_CONTROLLER_N_REGIONS "), tables) << header.substr(0, 600);
  // the parameter vector is `param`; theta is only a name in it (the joint angle for the flexible joint)
  EXPECT_NE(header.find("/* param = ["), std::string::npos);
  EXPECT_EQ(header.find("theta["), std::string::npos);
}

// An offset-free law: solve writes its observer into the file, codegen writes the observer's C beside
// the law's, says so, and the folder's CMakeLists.txt builds both into one library.
TEST(Usability, CodegenOfAnOffsetFreeLawWritesItsObserver) {
  const std::string spec = std::string(EMPC_SOURCE_DIR) + "/examples/flexible_joint.toml";
  const auto dir = scratch_dir() / "offset_free_codegen";
  std::filesystem::remove_all(dir);
  const std::string sol = (scratch_dir() / "offset_free_N2.json").string();
  const CliResult s =
      run_cli({"solve", spec, "--set", "mpc.horizon=2", "--set", "mpc.disturbance=\"input\"", "-o", sol});
  ASSERT_EQ(s.status, 0) << s.err;
  const CliResult c = run_cli({"codegen", sol, "-o", dir.string(), "--tree", "sequential"});
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("empc_controller_observer.h"), std::string::npos) << c.out;
  ASSERT_TRUE(std::filesystem::exists(dir / "empc_controller_observer.c"));
  const std::string build = (scratch_dir() / "offset_free_codegen_build").string();
  std::filesystem::remove_all(build);
  ASSERT_EQ(std::system(("cmake -S " + dir.string() + " -B " + build + " > /dev/null && cmake --build " + build +
                         " > /dev/null")
                            .c_str()),
            0);
  const std::string symbols = build + "/symbols.txt";
  ASSERT_EQ(std::system(("nm " + build + "/libempc_controller.a > " + symbols).c_str()), 0);
  const std::string nm = slurp(symbols);
  EXPECT_NE(nm.find("empc_controller_observer_update"), std::string::npos) << nm;
  EXPECT_NE(nm.find("empc_controller_evaluate"), std::string::npos) << nm;
}

}  // namespace
}  // namespace empc::cli_test
