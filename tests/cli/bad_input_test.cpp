// Bad input through the real CLI: every case must exit with status 2 and print
// "empc: error: FILE: KEY: REASON" on stderr, naming the file, the dotted key and the reason, and
// must write no output file. The inputs are the files of tests/data/bad/ (one mistake each) and
// --set overrides of the valid tests/data/bad/base.toml.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"

namespace empc::cli_test {
namespace {

enum class Cmd { export_qp, simulate, solve, eval };

struct BadCase {
  const char* name;  ///< test name
  Cmd cmd;
  const char* file;                 ///< in tests/data/bad/
  std::vector<std::string> sets;    ///< --set overrides
  const char* key;                  ///< dotted key expected after the file name ("" when the message names no key)
  std::vector<const char*> reason;  ///< substrings of the reason
};

std::ostream& operator<<(std::ostream& os, const BadCase& c) { return os << c.name; }

const std::vector<BadCase>& cases() {
  static const std::vector<BadCase> all{
      // missing keys
      {"missing_model", Cmd::export_qp, "missing_model.toml", {}, "model", {"missing", "[model] table is required"}},
      {"missing_dt", Cmd::simulate, "missing_dt.toml", {}, "model.dt", {"missing", "sampling time"}},
      {"missing_horizon", Cmd::solve, "missing_horizon.toml", {}, "mpc.horizon", {"missing"}},
      {"missing_A", Cmd::export_qp, "missing_A.toml", {}, "model.A", {"missing"}},
      {"missing_R", Cmd::export_qp, "missing_R.toml", {}, "mpc.R", {"missing"}},
      {"qp_missing_F", Cmd::solve, "qp_missing_F.json", {}, "F", {"missing"}},
      {"qp_theta_b_missing", Cmd::solve, "qp_theta_b_missing.json", {}, "theta_b", {"missing"}},
      // unknown keys, with a suggestion
      {"unknown_top_key",
       Cmd::simulate,
       "unknown_top_key.toml",
       {},
       "simulaton",
       {"unknown key", "did you mean 'simulation'"}},
      {"unknown_mpc_key",
       Cmd::export_qp,
       "unknown_mpc_key.toml",
       {},
       "mpc.horizn",
       {"unknown key", "did you mean 'horizon'"}},
      {"unknown_model_kind",
       Cmd::export_qp,
       "unknown_model_kind.toml",
       {},
       "model.kind",
       {"'ltii' is not one of", "did you mean 'lti'"}},
      {"qp_unknown_key", Cmd::solve, "qp_unknown_key.json", {}, "thetalb", {"unknown key", "did you mean 'theta_lb'"}},
      {"track_unknown_output",
       Cmd::export_qp,
       "track_unknown_output.toml",
       {},
       "mpc.track",
       {"'y3' is not an output", "did you mean"}},
      // wrong dimensions
      {"wrong_dim_B", Cmd::export_qp, "wrong_dim_B.toml", {}, "model.B", {"expected 2 rows, got 3"}},
      {"wrong_dim_Q", Cmd::solve, "wrong_dim_Q.toml", {}, "mpc.Q", {"expected 2 entries, got 3"}},
      {"wrong_dim_x_min", Cmd::export_qp, "wrong_dim_x_min.toml", {}, "mpc.x_min", {"expected 2 entries, got 3"}},
      {"A_not_square", Cmd::export_qp, "A_not_square.toml", {}, "model.A", {"must be square", "2x3"}},
      {"ragged_A", Cmd::export_qp, "ragged_A.toml", {}, "model.A[1]", {"expected 2 columns, got 1"}},
      {"qp_wrong_dim_f", Cmd::solve, "qp_wrong_dim_f.json", {}, "f", {"expected 2 entries, got 3"}},
      {"qp_wrong_dim_B", Cmd::solve, "qp_wrong_dim_B.json", {}, "B", {"expected 4 rows, got 3"}},
      {"qp_H_not_square", Cmd::solve, "qp_H_not_square.json", {}, "H", {"must be square", "2x3"}},
      // non-numeric and non-finite values
      {"non_numeric_R", Cmd::export_qp, "non_numeric_R.toml", {}, "mpc.R", {"expected a number, got a string"}},
      {"non_numeric_A_entry", Cmd::export_qp, "non_numeric_A_entry.toml", {}, "model.A[0][1]", {"expected a number"}},
      {"nan_Q", Cmd::export_qp, "nan_Q.toml", {}, "mpc.Q[1]", {"must be finite", "nan"}},
      {"inf_A", Cmd::simulate, "inf_A.toml", {}, "model.A[0][0]", {"must be finite", "inf"}},
      {"inf_dt", Cmd::export_qp, "inf_dt.toml", {}, "model.dt", {"must be finite"}},
      {"nan_u_max", Cmd::export_qp, "nan_u_max.toml", {}, "mpc.u_max", {"must be finite", "nan"}},
      {"negative_dt", Cmd::export_qp, "negative_dt.toml", {}, "model.dt", {"must be positive"}},
      {"qp_non_numeric_b", Cmd::solve, "qp_non_numeric_b.json", {}, "b[1]", {"expected a number"}},
      {"qp_overflow", Cmd::solve, "qp_overflow.json", {}, "", {"not valid JSON", "1e999"}},
      {"discretisation_overflow",
       Cmd::export_qp,
       "discretisation_overflow.toml",
       {},
       "model.A",
       {"cannot discretise", "not finite"}},
      // weights
      {"Q_not_psd", Cmd::export_qp, "Q_not_psd.toml", {}, "mpc.Q", {"positive semidefinite", "-1"}},
      {"Q_not_symmetric", Cmd::export_qp, "Q_not_symmetric.toml", {}, "mpc.Q", {"symmetric"}},
      {"R_zero", Cmd::simulate, "R_zero.toml", {}, "mpc.R", {"positive definite"}},
      {"R_negative", Cmd::export_qp, "R_negative.toml", {}, "mpc.R", {"positive definite", "-2"}},
      {"qp_H_not_pd", Cmd::solve, "qp_H_not_pd.json", {}, "H", {"positive definite"}},
      {"qp_H_singular", Cmd::solve, "qp_H_singular.json", {}, "H", {"positive definite"}},
      {"qp_H_not_symmetric", Cmd::solve, "qp_H_not_symmetric.json", {}, "H", {"symmetric"}},
      {"unstabilisable", Cmd::solve, "unstabilisable.toml", {}, "mpc.terminal", {"DARE", "not stabilisable"}},
      // horizon
      {"horizon_zero", Cmd::export_qp, "horizon_zero.toml", {}, "mpc.horizon", {"between 1 and 200", "got 0"}},
      {"horizon_huge", Cmd::solve, "horizon_huge.toml", {}, "mpc.horizon", {"between 1 and 200", "got 1000000000"}},
      {"horizon_fraction", Cmd::export_qp, "horizon_fraction.toml", {}, "mpc.horizon", {"expected an integer"}},
      {"move_blocks_sum", Cmd::export_qp, "move_blocks_sum.toml", {}, "mpc.move_blocks", {"sum to 2", "horizon is 3"}},
      {"duration_huge", Cmd::simulate, "duration_huge.toml", {}, "simulation.duration", {"10^7 steps"}},
      // bounds and sets
      {"u_min_gt_u_max", Cmd::export_qp, "u_min_gt_u_max.toml", {}, "mpc.u_min", {"greater than u_max"}},
      {"x_min_gt_x_max", Cmd::simulate, "x_min_gt_x_max.toml", {}, "mpc.x_min", {"entry 1", "greater than x_max"}},
      {"du_max_minus_inf", Cmd::export_qp, "du_max_minus_inf.toml", {}, "mpc.du_max", {"-inf", "nothing feasible"}},
      {"region_empty", Cmd::solve, "region_empty.toml", {}, "mpc.region.x_min", {"greater than x_max"}},
      {"region_lower_plus_inf",
       Cmd::solve,
       "region_lower_plus_inf.toml",
       {},
       "mpc.region.x_min",
       {"+inf", "nothing feasible"}},
      {"region_r_without_track",
       Cmd::solve,
       "region_r_without_track.toml",
       {},
       "mpc.region.r_min",
       {"no output is tracked"}},
      {"qp_theta_lb_gt_ub", Cmd::solve, "qp_theta_lb_gt_ub.json", {}, "theta_lb", {"greater than theta_ub"}},
      {"qp_region_empty", Cmd::solve, "qp_region_empty.json", {}, "theta_A", {"region of interest", "is empty"}},
      // malformed files, wrong types
      {"malformed_toml", Cmd::export_qp, "malformed.toml", {}, "line 14, column 1", {"not valid TOML"}},
      {"duplicate_key", Cmd::export_qp, "duplicate_key.toml", {}, "line 15, column 5", {"not valid TOML", "redefine"}},
      {"qp_malformed", Cmd::solve, "qp_malformed.json", {}, "byte 28", {"not valid JSON"}},
      {"qp_not_object", Cmd::solve, "qp_not_object.json", {}, "", {"expected a JSON object"}},
      {"qp_H_not_array", Cmd::solve, "qp_H_not_array.json", {}, "H", {"expected an array of rows"}},
      {"mpc_not_table", Cmd::export_qp, "mpc_not_table.toml", {}, "mpc", {"expected a table, got an integer"}},
      {"track_not_array", Cmd::export_qp, "track_not_array.toml", {}, "mpc.track", {"expected an array of strings"}},
      {"bad_reference", Cmd::simulate, "bad_reference.toml", {}, "simulation.reference", {"stairs", "unknown kind"}},
      {"fj_negative_inertia",
       Cmd::simulate,
       "fj_negative_inertia.toml",
       {},
       "model.physical.J_hub",
       {"must be positive"}},
      {"fj_with_A", Cmd::export_qp, "fj_with_A.toml", {}, "model.A", {"not used with kind = \"flexible_joint\""}},
      // --set with a bad key or value
      {"set_unknown_key",
       Cmd::export_qp,
       "base.toml",
       {"mpc.horizn=4"},
       "mpc.horizn",
       {"unknown key", "did you mean 'horizon'"}},
      {"set_bad_value",
       Cmd::simulate,
       "base.toml",
       {"mpc.horizon=abc"},
       "mpc.horizon",
       {"expected an integer, got a string"}},
      {"set_wrong_type", Cmd::export_qp, "base.toml", {"mpc.Q=true"}, "mpc.Q", {"expected a number, got a boolean"}},
      {"set_no_equals", Cmd::export_qp, "base.toml", {"mpc.horizon"}, "mpc.horizon", {"--set expects KEY=VALUE"}},
      {"set_empty_part", Cmd::solve, "base.toml", {"mpc..horizon=3"}, "mpc..horizon", {"empty part"}},
      {"set_into_value", Cmd::export_qp, "base.toml", {"name.first=1"}, "name.first", {"'name' is not a table"}},
      {"set_nan", Cmd::export_qp, "base.toml", {"model.dt=nan"}, "model.dt", {"must be finite"}},
      {"set_horizon_huge", Cmd::export_qp, "base.toml", {"mpc.horizon=100000"}, "mpc.horizon", {"between 1 and 200"}},
      // solution files
      {"sol_wrong_version", Cmd::eval, "sol_wrong_version.solution", {}, "version", {"version 99 is not supported"}},
      {"sol_truncated", Cmd::eval, "sol_truncated.solution", {}, "", {"truncated"}},
      {"sol_checksum", Cmd::eval, "sol_checksum.solution", {}, "checksum", {"mismatch", "corrupted"}},
      {"sol_not_a_solution", Cmd::eval, "sol_not_a_solution.solution", {}, "", {"not an empc solution file"}},
      {"sol_format_number", Cmd::eval, "sol_format_number.solution", {}, "format", {"not an empc solution file"}},
      {"sol_missing_keys", Cmd::eval, "sol_missing_keys.solution", {}, "status", {"unknown status"}},
      {"sol_bin_version", Cmd::eval, "sol_bin_version.solution", {}, "version", {"binary format version 9"}},
      {"sol_bin_truncated", Cmd::eval, "sol_bin_truncated.solution", {}, "", {"truncated: 8596 of 8696 bytes"}},
      {"sol_bin_checksum", Cmd::eval, "sol_bin_checksum.solution", {}, "checksum", {"block 0", "corrupted"}},
      {"missing_file", Cmd::simulate, "does_not_exist.toml", {}, "", {"cannot read"}},
  };
  return all;
}

class BadInput : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadInput, ExitsWithStatus2AndNamesFileKeyAndReason) {
  const BadCase& c = GetParam();
  const std::string file = bad_file(c.file);
  const auto out = scratch_dir() / (std::string(c.name) + ".out");
  std::filesystem::remove(out);
  std::vector<std::string> args;
  switch (c.cmd) {
    case Cmd::export_qp: args = {"export-qp", file, "-o", out.string()}; break;
    case Cmd::simulate: args = {"simulate", file, "--duration", "0.5", "-o", out.string()}; break;
    case Cmd::solve: args = {"solve", file, "-o", out.string()}; break;
    case Cmd::eval: args = {"eval", file}; break;
  }
  for (const auto& s : c.sets) {
    args.push_back("--set");
    args.push_back(s);
  }
  const CliResult r = run_cli(args, "0 0\n");
  EXPECT_EQ(r.status, 2) << r.err;
  std::string head("empc: error: ");
  head.append(file).append(": ");
  if (*c.key) head.append(c.key).append(": ");
  EXPECT_NE(r.err.find(head), std::string::npos) << "expected '" << head << "' in:\n" << r.err;
  for (const char* s : c.reason) EXPECT_NE(r.err.find(s), std::string::npos) << "expected '" << s << "' in:\n" << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line on stderr:\n" << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(std::filesystem::exists(out)) << "no output file on misuse";
}

INSTANTIATE_TEST_SUITE_P(Table, BadInput, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadCase>& info) { return std::string(info.param.name); });

TEST(BadInputTable, HasAtLeastThirtyCasesOverEveryReader) {
  EXPECT_GE(cases().size(), 30u);
  int toml = 0, json = 0, solution = 0;
  for (const auto& c : cases()) {
    const std::string f = c.file;
    toml += f.ends_with(".toml");
    json += f.ends_with(".json");
    solution += f.ends_with(".solution");
  }
  EXPECT_GE(toml, 30);
  EXPECT_GE(json, 10);
  EXPECT_GE(solution, 5);
}

TEST(BadInputTable, TheBaseSpecIsValid) {
  // The --set cases would prove nothing if base.toml itself were rejected.
  const auto out = scratch_dir() / "base_qp.json";
  const CliResult r = run_cli({"export-qp", bad_file("base.toml"), "-o", out.string()});
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(out));
}

TEST(BadInputTable, EveryBadFileIsInTheTable) {
  std::vector<std::string> listed;
  for (const auto& c : cases()) listed.push_back(c.file);
  for (const auto& entry : std::filesystem::directory_iterator(std::string(EMPC_SOURCE_DIR) + "/tests/data/bad")) {
    const std::string name = entry.path().filename().string();
    if (name == "base.toml" || name == "qp_no_feasible_parameter.json") continue;  // valid; used elsewhere
    EXPECT_NE(std::find(listed.begin(), listed.end(), name), listed.end()) << name << " is not in the table";
  }
}

TEST(BadStdin, EvalNamesTheLineAndTheReason) {
  const auto sol = scratch_dir() / "stdin_case.solution";
  ASSERT_EQ(run_cli({"solve", bad_file("base.toml"), "-o", sol.string()}).status, 0);
  struct Line {
    const char* input;
    const char* key;
    const char* reason;
  };
  for (const Line& l : {Line{"0 0\nfoo 1\n", "line 2", "not a number"}, Line{"0 0 0\n", "line 1", "expected 2 values"},
                        Line{"\n1 inf\n", "line 2", "must be finite"}, Line{"nan 0\n", "line 1", "must be finite"}}) {
    const CliResult r = run_cli({"eval", sol.string()}, l.input);
    EXPECT_EQ(r.status, 2) << l.input;
    EXPECT_NE(r.err.find(std::string("empc: error: <stdin>: ") + l.key + ": "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(l.reason), std::string::npos) << r.err;
  }
}

TEST(BadOptions, SetOnAnMpqpFileAndUnknownOptionsAreMisuse) {
  CliResult r = run_cli({"solve", bad_file("qp_no_feasible_parameter.json"), "--set", "mpc.horizon=3"});
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("--set applies to TOML specs"), std::string::npos) << r.err;
  r = run_cli({"solve", bad_file("base.toml"), "--region-limit", "-3"});
  EXPECT_EQ(r.status, 2) << r.err;
  r = run_cli({"simulate", bad_file("base.toml"), "--controller", "pid"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("pid"), std::string::npos) << r.err;
  r = run_cli({"frobnicate"});
  EXPECT_EQ(r.status, 2) << r.err;
  // A negative path budget of the tree (codegen and bench), before any file is written.
  const auto sol = scratch_dir() / "options.solution";
  ASSERT_EQ(run_cli({"solve", bad_file("base.toml"), "-o", sol.string()}).status, 0);
  const auto dir = scratch_dir() / "options_codegen";
  for (const std::string cmd : {"codegen", "bench"}) {
    for (const auto& [option, value] : std::vector<std::pair<std::string, std::string>>{
             {"--max-path-tests", "-1"}, {"--lattice-laws", "0"}, {"--lattice-laws", "17"}}) {
      std::vector<std::string> args{cmd, sol.string(), option, value};
      if (cmd == "codegen") args.insert(args.end(), {"-o", dir.string()});
      r = run_cli(args);
      EXPECT_EQ(r.status, 2) << cmd << " " << option << " " << value << ": " << r.err;
      EXPECT_NE(r.err.find(option), std::string::npos) << cmd << ": " << r.err;
    }
  }
  EXPECT_FALSE(std::filesystem::exists(dir));
}

}  // namespace
}  // namespace empc::cli_test
