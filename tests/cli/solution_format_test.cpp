// Solution files on the command line: binary by default, JSON for .json names or --format json,
// convert between them without a change, eval answers the same from either.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <nlohmann/json.hpp>

#include "cli/cli_runner.hpp"

namespace empc::cli_test {
namespace {

namespace fs = std::filesystem;

const std::string kFormatCaseSpec = std::string(EMPC_SOURCE_DIR) + "/examples/double_integrator.toml";

std::string file_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(SolutionFormat, ConvertRoundTripsAndEvalAgrees) {
  const fs::path dir = scratch_dir() / "solution_format";
  fs::create_directories(dir);
  const fs::path bin = dir / "cart.solution", json = dir / "cart.json", back = dir / "back.solution",
                 forced = dir / "forced.json";
  ASSERT_EQ(run_cli({"solve", kFormatCaseSpec, "-o", bin.string()}).status, 0);
  EXPECT_EQ(file_bytes(bin).substr(0, 8), "EMPC-SOL");
  const CliResult c = run_cli({"convert", bin.string(), json.string()});
  ASSERT_EQ(c.status, 0) << c.err;
  EXPECT_NE(c.out.find("written as json"), std::string::npos) << c.out;
  EXPECT_EQ(file_bytes(json).substr(0, 25), R"({"format":"empc-solution")");
  ASSERT_EQ(run_cli({"convert", json.string(), back.string()}).status, 0);
  EXPECT_EQ(file_bytes(back), file_bytes(bin));  // the same content, byte for byte
  ASSERT_EQ(run_cli({"convert", bin.string(), forced.string(), "--format", "binary"}).status, 0);
  EXPECT_EQ(file_bytes(forced), file_bytes(bin));
  // eval: the same answers from either file, also outside the feasible set.
  const std::string input = "0 0 0 0\n0.5 -0.2 0.1 0.3\n-1 0.4 0 -0.5\n100 0 0 0\n3 1 -0.5 2\n";
  const CliResult a = run_cli({"eval", bin.string()}, input), b = run_cli({"eval", json.string()}, input);
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  EXPECT_EQ(a.out, b.out);
  EXPECT_NE(a.out.find("infeasible"), std::string::npos) << a.out;
  EXPECT_EQ(run_cli({"eval", bin.string(), "--parameters"}).out, "position\nvelocity\nu_prev\nr\n");
}

TEST(SolutionFormat, MisuseIsStatus2AndWritesNothing) {
  const fs::path dir = scratch_dir() / "solution_format_bad";
  fs::create_directories(dir);
  const fs::path out = dir / "never.solution";
  fs::remove(out);
  CliResult r = run_cli({"solve", kFormatCaseSpec, "-o", out.string(), "--format", "text"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--format: expected binary or json, got 'text'"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out));
  r = run_cli({"convert", (dir / "missing.solution").string(), out.string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("missing.solution: cannot read"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
  const fs::path bin = dir / "cart.solution";
  ASSERT_EQ(run_cli({"solve", kFormatCaseSpec, "-o", bin.string()}).status, 0);
  r = run_cli({"convert", bin.string(), (dir / "no" / "folder.json").string()});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  r = run_cli({"convert", bin.string(), out.string(), "--format", "xml"});
  EXPECT_EQ(r.status, 2);
  EXPECT_FALSE(fs::exists(out));
}

TEST(SolutionFormat, AnMpqpSolutionRecordsItsProblemAndVerifyChecksIt) {
  const fs::path dir = scratch_dir() / "solution_format_problem";
  fs::create_directories(dir);
  const fs::path qp = dir / "small.json", other = dir / "other.json", sol = dir / "small.solution";
  fs::copy_file(std::string(EMPC_SOURCE_DIR) + "/fuzz/corpus/mpqp_json/small.json", qp,
                fs::copy_options::overwrite_existing);
  ASSERT_EQ(run_cli({"solve", qp.string(), "-o", sol.string()}).status, 0);
  CliResult r = run_cli({"verify", sol.string(), qp.string(), "--samples", "200"});
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  auto j = nlohmann::json::parse(file_bytes(qp));
  j["b"][0] = j["b"][0].get<double>() + 0.5;
  std::ofstream(other) << j.dump();
  r = run_cli({"verify", sol.string(), other.string(), "--samples", "200"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find(other.string() + ": qp.b: differs from the problem the solution"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace empc::cli_test
