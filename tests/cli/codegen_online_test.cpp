// empc codegen --controller mpc: the online MPC of a spec, its measured iteration count (with the
// Chebyshev centres of a partition), and misuse (exit status 2, nothing written).
#include <gtest/gtest.h>

#include <filesystem>

#include "cli/cli_runner.hpp"

namespace empc::cli_test {
namespace {

namespace fs = std::filesystem;

TEST(CodegenOnline, WritesTheFolderAndStatesTheMeasuredIterations) {
  const auto dir = scratch_dir() / "online_fj3";
  const CliResult r = run_cli({"codegen", kFlexibleJoint, "--controller", "mpc", "--set", "mpc.horizon=3", "-o",
                               dir.string(), "--samples", "500", "--max-iterations", "50", "--real", "double"});
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f : {"empc_controller.h", "empc_controller.c", "CMakeLists.txt", "main.c"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_NE(r.out.find("a QP of 3 variables and 24 constraints"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("measured, not certified: at most"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("over 500 feasible parameters"), std::string::npos) << r.out;
  const std::string header = slurp(dir / "empc_controller.h");
  EXPECT_NE(header.find("#define EMPC_CONTROLLER_MAX_ITERATIONS 50"), std::string::npos);
  EXPECT_NE(header.find("typedef double empc_controller_real;"), std::string::npos);
  EXPECT_NE(header.find("measured, not certified"), std::string::npos);
  EXPECT_NE(header.find("/* param = [theta, alpha, dtheta, dalpha, u_prev, r]"), std::string::npos);
  EXPECT_EQ(header.find("certified:"), header.find("not certified:") + 4);  // never claimed otherwise
}

TEST(CodegenOnline, MeasuresAtThePartitionsCentres) {
  const auto sol = scratch_dir() / "online_fj2.json";
  ASSERT_EQ(run_cli({"solve", kFlexibleJoint, "--set", "mpc.horizon=2", "-o", sol.string()}).status, 0);
  const auto dir = scratch_dir() / "online_fj2";
  const CliResult r = run_cli({"codegen", kFlexibleJoint, "--controller", "mpc", "--set", "mpc.horizon=2", "-o",
                               dir.string(), "--samples", "100", "--partition", sol.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("Chebyshev centres of the regions of " + sol.string()), std::string::npos) << r.out;
  // The certificate, when asked for: printed, and its bound in the header.
  const auto cert = scratch_dir() / "online_fj2_cert";
  const CliResult c = run_cli({"codegen", kFlexibleJoint, "--controller", "mpc", "--set", "mpc.horizon=2", "-o",
                               cert.string(), "--samples", "100", "--certify", "--real", "double"});
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("certificate: certified in exact arithmetic: at most 11 iterations"), std::string::npos)
      << c.out;
  EXPECT_NE(slurp(cert / "empc_controller.h").find("#define EMPC_CONTROLLER_CERTIFIED_ITERATIONS 11 "),
            std::string::npos);
  // Of another horizon: refused, naming the file and what differs, nothing written.
  const auto other = scratch_dir() / "online_fj2_other";
  const CliResult bad = run_cli({"codegen", kFlexibleJoint, "--controller", "mpc", "--set", "mpc.horizon=3", "-o",
                                 other.string(), "--partition", sol.string()});
  EXPECT_EQ(bad.status, 2) << bad.out;
  EXPECT_NE(bad.err.find(sol.string()), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("mpc.horizon"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(other));
}

TEST(CodegenOnline, MisuseIsStatusTwoAndWritesNothing) {
  struct Case {
    std::vector<std::string> args;
    std::string says;
  };
  const std::vector<Case> cases = {
      {{"--controller", "online"}, "--controller: expected explicit or mpc, got 'online'"},
      {{"--controller", "mpc", "--max-iterations", "0"}, "--max-iterations: expected at least 1, got 0"},
      {{"--controller", "mpc", "--samples", "-3"}, "--samples: expected at least 0, got -3"},
      {{"--controller", "mpc", "--tree", "sequential"}, "--tree applies to --controller explicit"},
      {{"--controller", "mpc", "--merge"}, "--merge applies to --controller explicit"},
      {{"--controller", "mpc", "--prefix", "9lives"}, "not a C identifier"},
      {{"--controller", "mpc", "--real", "half"}, "expected float or double"},
      {{"--controller", "mpc", "--set", "mpc.horizon=0"}, "mpc.horizon"},
      {{"--max-iterations", "5"}, "--max-iterations applies to --controller mpc"},
      {{"--certify"}, "--certify applies to --controller mpc"},
      {{"--controller", "mpc", "--certify", "--certify-pieces", "0"}, "--certify-pieces: expected at least 1, got 0"},
  };
  for (const auto& c : cases) {
    const auto dir = scratch_dir() / "online_bad";
    std::vector<std::string> args = {"codegen", kFlexibleJoint, "-o", dir.string()};
    args.insert(args.end(), c.args.begin(), c.args.end());
    const CliResult r = run_cli(args);
    EXPECT_EQ(r.status, 2) << c.says << "\n" << r.out;
    EXPECT_NE(r.err.find(c.says), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir)) << c.says;
  }
}

}  // namespace
}  // namespace empc::cli_test
