// Outcomes are statuses, not crashes or misuse: solver limits, no feasible parameter, a parameter
// outside the feasible set, an unbounded region of interest.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/io/mpqp_json.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::cli_test {
namespace {

std::vector<std::vector<double>> parse_rows(const std::string& out, std::vector<bool>& infeasible) {
  std::vector<std::vector<double>> rows;
  std::istringstream in(out);
  std::string line;
  while (std::getline(in, line)) {
    infeasible.push_back(line == "infeasible");
    std::vector<double> row;
    if (line != "infeasible") {
      std::istringstream ls(line);
      std::string cell;
      while (std::getline(ls, cell, ',')) row.push_back(std::strtod(cell.c_str(), nullptr));
    }
    rows.push_back(row);
  }
  return rows;
}

TEST(Outcome, VersionIsTheProjectVersion) {
  const CliResult r = run_cli({"--version"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, std::string("empc ") + EMPC_PROJECT_VERSION + "\n");
}

TEST(Outcome, RegionLimitIsAStatusWithExitZeroAndAUsableFile) {
  const auto sol = scratch_dir() / "fj_limit.solution";
  const CliResult r = run_cli({"solve", kFlexibleJoint, "--region-limit", "25", "--json", "-o", sol.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  const auto j = parse_json(r);
  EXPECT_EQ(j.value("status", ""), "region_limit");
  EXPECT_EQ(j.value("regions", -1), 25);
  const auto file = explicit_::load_solution(sol.string());
  EXPECT_EQ(file.solution.status, mpqp::MpqpStatus::region_limit);
  EXPECT_EQ(file.solution.regions.size(), 25u);
}

TEST(Outcome, MemoryLimitIsAStatusWithExitZeroAndAUsableFile) {
  // 1e-3 GiB (about 1 MB) holds a few hundred of the flexible joint's regions.
  const auto sol = scratch_dir() / "fj_memory.solution";
  const CliResult r = run_cli({"solve", kFlexibleJoint, "--memory-limit", "0.001", "--json", "-o", sol.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("stopped at the memory limit"), std::string::npos) << r.err;
  const auto j = parse_json(r);
  EXPECT_EQ(j.value("status", ""), "memory_limit");
  const auto file = explicit_::load_solution(sol.string());
  EXPECT_EQ(file.solution.status, mpqp::MpqpStatus::memory_limit);
  EXPECT_GT(file.solution.regions.size(), 0u);
  EXPECT_EQ(static_cast<long>(file.solution.regions.size()), j.value("regions", -1L));
  EXPECT_EQ(run_cli({"solve", kFlexibleJoint, "--memory-limit", "-1"}).status, 2);
  // The spec's explicit.memory_limit, unless the option says otherwise.
  const CliResult s = run_cli({"solve", kFlexibleJoint, "--set", "explicit.memory_limit=0.001", "--json"});
  ASSERT_EQ(s.status, 0) << s.err;
  EXPECT_EQ(parse_json(s).value("status", ""), "memory_limit");
  const CliResult o =
      run_cli({"solve", kFlexibleJoint, "--set", "explicit.memory_limit=0.001", "--memory-limit", "0", "--json"});
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_EQ(parse_json(o).value("status", ""), "solved");
}

TEST(Outcome, TimeLimitIsAStatusWithExitZero) {
  // FJ-5 needs a few tenths of a second; a 20 ms limit stops it early.
  const CliResult r = run_cli({"solve", kFlexibleJoint, "--time-limit", "0.02", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("stopped at the time limit: the partition is incomplete"), std::string::npos) << r.err;
  const auto j = parse_json(r);
  EXPECT_EQ(j.value("status", ""), "time_limit");
  EXPECT_LT(j.value("regions", 1 << 30), 2995);
  EXPECT_LT(j.value("seconds", 1e9), 1.0);
}

TEST(Outcome, TimeLimitFromTheSpecApplies) {
  const CliResult r = run_cli({"solve", kFlexibleJoint, "--set", "explicit.time_limit=0.02", "--json"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(parse_json(r).value("status", ""), "time_limit");
}

TEST(Outcome, NoFeasibleParameterIsStatusWithExitOne) {
  // z1 <= -1 and -z1 <= -1 hold for no (z, theta): a well-formed problem whose solve finds nothing.
  const auto sol = scratch_dir() / "nofeas.solution";
  const CliResult r = run_cli({"solve", bad_file("qp_no_feasible_parameter.json"), "--json", "-o", sol.string()});
  EXPECT_EQ(r.status, 1) << r.err;
  const auto j = parse_json(r);
  EXPECT_EQ(j.value("status", ""), "no_feasible_parameter");
  EXPECT_EQ(j.value("regions", -1), 0);
  EXPECT_NE(r.err.find("no parameter of the region of interest admits a feasible solution"), std::string::npos)
      << r.err;
  // The file records the outcome; evaluating it reports every parameter as infeasible.
  const CliResult e = run_cli({"eval", sol.string()}, "0 0\n1 -1\n");
  EXPECT_EQ(e.status, 0) << e.err;
  EXPECT_EQ(e.out, "infeasible\ninfeasible\n");
}

TEST(Outcome, SpecWhoseConstraintsAdmitNoParameter) {
  // The region of interest x in [10, 11] x [1.9, 2] is non-empty, but x_max = 5 holds for no x0 there
  // (the first predicted state cannot get back inside): the solve's outcome, not a reader error.
  const CliResult r = run_cli({"solve", bad_file("base.toml"), "--set", "mpc.region.x_min=[10.0, 1.9]", "--set",
                               "mpc.region.x_max=[11.0, 2.0]", "--json"});
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(parse_json(r).value("status", ""), "no_feasible_parameter");
}

TEST(Outcome, EvalOutsideTheFeasibleSetPrintsInfeasible) {
  const auto sol = scratch_dir() / "di.solution";
  ASSERT_EQ(run_cli({"solve", bad_file("base.toml"), "-o", sol.string()}).status, 0);
  // Inside: the origin (u = 0 by symmetry), a point near the boundary; outside: beyond x_max, and
  // a state from which the input bound cannot stop the mass before x_max (x = 4.9, v = 2).
  const CliResult r = run_cli({"eval", sol.string()}, "0 0\n100 100\n0.5 -0.3\n4.9 2\n-7 0\n");
  ASSERT_EQ(r.status, 0) << r.err;
  std::vector<bool> inf;
  const auto rows = parse_rows(r.out, inf);
  ASSERT_EQ(rows.size(), 5u) << r.out;
  EXPECT_EQ(inf, (std::vector<bool>{false, true, false, true, true})) << r.out;
  EXPECT_EQ(rows[0], std::vector<double>{0.0});
  // The printed numbers read back to exactly what the library computes.
  const auto file = explicit_::load_solution(sol.string());
  const explicit_::ExplicitController law(file.solution, file.n_output);
  Vector theta(2), u;
  theta << 0.5, -0.3;
  ASSERT_EQ(law.evaluate(theta, u), explicit_::EvalStatus::found);
  ASSERT_EQ(rows[2].size(), 1u);
  EXPECT_EQ(rows[2][0], u(0));
}

// `empc bench --json`: the three point-location methods agree on every sample, and the figures are
// there and consistent: the costliest timed path is at most the stated worst case, every timing has
// its samples, medians are positive and below the maxima.
// empc codegen stores one half of a point-symmetric law by default (the double integrator with
// symmetric bounds is odd), the whole law with --symmetry off or when the law is not odd (an
// asymmetric input bound), and refuses --symmetry on then, writing nothing.
TEST(Outcome, CodegenUsesThePointSymmetryWhereTheLawHasIt) {
  const auto sol = scratch_dir() / "codegen_sym.solution";
  ASSERT_EQ(run_cli({"solve", bad_file("base.toml"), "-o", sol.string()}).status, 0);
  const auto read = [](const std::filesystem::path& f) {
    std::ifstream in(f);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  const auto dir = scratch_dir() / "codegen_sym";
  CliResult r = run_cli({"codegen", sol.string(), "-o", dir.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("point-symmetric half"), std::string::npos) << r.out;
  EXPECT_NE(read(dir / "empc_controller.h").find("EMPC_CONTROLLER_POINT_SYMMETRIC 1"), std::string::npos);
  const auto off = scratch_dir() / "codegen_sym_off";
  r = run_cli({"codegen", sol.string(), "-o", off.string(), "--symmetry", "off"});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out.find("point-symmetric"), std::string::npos) << r.out;
  EXPECT_NE(read(off / "empc_controller.h").find("EMPC_CONTROLLER_POINT_SYMMETRIC 0"), std::string::npos);

  const auto lop = scratch_dir() / "codegen_lopsided.solution";
  ASSERT_EQ(run_cli({"solve", bad_file("base.toml"), "--set", "mpc.u_min=-0.5", "-o", lop.string()}).status, 0);
  const auto dir2 = scratch_dir() / "codegen_lopsided";
  r = run_cli({"codegen", lop.string(), "-o", dir2.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(read(dir2 / "empc_controller.h").find("EMPC_CONTROLLER_POINT_SYMMETRIC 0"), std::string::npos);
  const auto dir3 = scratch_dir() / "codegen_lopsided_on";
  r = run_cli({"codegen", lop.string(), "-o", dir3.string(), "--symmetry", "on"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("--symmetry"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not point symmetric"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(lop.string()), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir3));
  r = run_cli({"codegen", sol.string(), "-o", dir3.string(), "--symmetry", "sideways"});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("sideways"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir3));
}

TEST(Outcome, BenchReportsAgreementCostsAndTimings) {
  const auto sol = scratch_dir() / "bench.solution";
  ASSERT_EQ(run_cli({"solve", bad_file("base.toml"), "-o", sol.string()}).status, 0);
  const CliResult r = run_cli({"bench", sol.string(), "--json", "--samples", "3000", "--symmetry", "off"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = parse_json(r);
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["samples"]["mismatches"], 0);
  EXPECT_EQ(j["samples"]["mismatches_iid"], 0);
  EXPECT_EQ(j["samples"]["mismatches_trajectory"], 0);  // the walk from the sample before's region, too
  EXPECT_EQ(j["samples"]["trajectory"], 3000);
  EXPECT_EQ(j["samples"]["iid"], 3000);
  EXPECT_GT(j["samples"]["iid_outside"].get<long>(), 0);
  const long stated = j["cost"]["tree"]["max_halfspace_tests"].get<long>();
  EXPECT_GT(j["worst_path"]["paths"].get<int>(), 0);
  EXPECT_GT(j["worst_path"]["tests"].get<long>(), 0);
  EXPECT_LE(j["worst_path"]["tests"].get<long>(), stated);
  EXPECT_LE(stated, j["cost"]["sequential"]["max_halfspace_tests"].get<long>());
  for (const char* name :
       {"sequential", "tree", "tree_trajectory", "walk_trajectory", "tree_worst_path_warm", "tree_worst_path_cold"}) {
    const auto& t = j["timing"][name];
    ASSERT_TRUE(t.is_object()) << name;
    EXPECT_GT(t["samples"].get<long>(), 0) << name;
    EXPECT_GT(t["median_ns"].get<double>(), 0.0) << name;
    EXPECT_LE(t["median_ns"].get<double>(), t["max_ns"].get<double>()) << name;
  }
  EXPECT_FALSE(j["point_symmetric"].get<bool>());
  // The point-symmetric half (as empc codegen emits it), checked against the whole law.
  const CliResult h = run_cli({"bench", sol.string(), "--json", "--samples", "3000", "--symmetry", "on"});
  ASSERT_EQ(h.status, 0) << h.err;
  const nlohmann::json k = parse_json(h);
  EXPECT_TRUE(k["point_symmetric"].get<bool>());
  EXPECT_EQ(k["regions_whole"], j["regions"]);
  EXPECT_LT(k["regions"].get<long>(), j["regions"].get<long>());
  EXPECT_EQ(k["samples"]["mismatches"], 0);
  EXPECT_EQ(k["samples"]["iid_outside"], j["samples"]["iid_outside"]);
  // By default bench times what codegen emits by default: here the half.
  const CliResult d = run_cli({"bench", sol.string(), "--json", "--samples", "300"});
  ASSERT_EQ(d.status, 0) << d.err;
  EXPECT_TRUE(parse_json(d)["point_symmetric"].get<bool>());
  const auto dir = scratch_dir() / "bench_codegen";
  std::filesystem::remove_all(dir);
  const CliResult g = run_cli({"codegen", sol.string(), "-o", dir.string()});
  ASSERT_EQ(g.status, 0) << g.err;
  EXPECT_NE(g.out.find("point-symmetric half"), std::string::npos) << g.out;
}

// --time-limit: a tree cut short keeps exact answers (its unfinished nodes are region leaves), says so,
// and codegen emits it.
TEST(Outcome, TreeTimeLimitKeepsTheAnswersExact) {
  const auto sol = scratch_dir() / "time_limit.solution";
  ASSERT_EQ(run_cli({"solve", kFlexibleJoint, "--set", "mpc.horizon=3", "-o", sol.string()}).status, 0);
  const CliResult r =
      run_cli({"bench", sol.string(), "--json", "--samples", "2000", "--symmetry", "off", "--time-limit", "1e-6"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = parse_json(r);
  EXPECT_TRUE(j["tree"]["timed_out"].get<bool>());
  EXPECT_GT(j["tree"]["region_leaves"].get<long>(), 0);
  EXPECT_EQ(j["samples"]["mismatches"], 0);  // tree, walk and sequential search agree
  EXPECT_NE(r.err.find("--time-limit"), std::string::npos) << r.err;
  const CliResult full = run_cli({"bench", sol.string(), "--json", "--samples", "2000", "--symmetry", "off"});
  ASSERT_EQ(full.status, 0) << full.err;
  EXPECT_FALSE(parse_json(full)["tree"]["timed_out"].get<bool>());
  EXPECT_GT(j["cost"]["tree"]["max_halfspace_tests"].get<long>(),
            parse_json(full)["cost"]["tree"]["max_halfspace_tests"].get<long>());
  const auto dir = scratch_dir() / "time_limit_codegen";
  std::filesystem::remove_all(dir);
  const CliResult g = run_cli({"codegen", sol.string(), "-o", dir.string(), "--time-limit", "1e-6"});
  ASSERT_EQ(g.status, 0) << g.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "empc_controller.c"));
  EXPECT_EQ(run_cli({"codegen", sol.string(), "-o", dir.string(), "--time-limit", "-1"}).status, 2);
}

// --tree-method boxes: region leaves over the regions' bounding boxes, the same answers as the sequential
// search and the hyperplane tree, emitted by codegen; an unknown method is misuse.
TEST(Outcome, BoxTreeAnswersAsTheSequentialSearch) {
  const auto sol = scratch_dir() / "box_tree.solution";
  ASSERT_EQ(run_cli({"solve", kFlexibleJoint, "--set", "mpc.horizon=3", "-o", sol.string()}).status, 0);
  const CliResult r =
      run_cli({"bench", sol.string(), "--json", "--samples", "3000", "--symmetry", "off", "--tree-method", "boxes"});
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = parse_json(r);
  EXPECT_EQ(j["tree"]["method"], "boxes");
  EXPECT_EQ(j["samples"]["mismatches"], 0);
  EXPECT_GT(j["samples"]["iid"].get<long>() - j["samples"]["iid_outside"].get<long>(), 100);
  EXPECT_EQ(j["tree"]["region_leaves"], j["tree"]["leaves"]);                 // every leaf lists regions
  EXPECT_EQ(j["tree"]["lps"].get<long>(), 2 * 6 * j["regions"].get<long>());  // 2p LPs a region
  EXPECT_LT(j["cost"]["tree"]["max_halfspace_tests"].get<long>(),
            j["cost"]["sequential"]["max_halfspace_tests"].get<long>());
  const CliResult h = run_cli({"bench", sol.string(), "--json", "--samples", "300", "--symmetry", "off"});
  ASSERT_EQ(h.status, 0) << h.err;
  EXPECT_EQ(parse_json(h)["tree"]["method"], "hyperplanes");  // the default, auto, for a small law
  const auto dir = scratch_dir() / "box_tree_codegen";
  std::filesystem::remove_all(dir);
  const CliResult g = run_cli({"codegen", sol.string(), "-o", dir.string(), "--tree-method", "boxes"});
  ASSERT_EQ(g.status, 0) << g.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "empc_controller.c"));
  const auto bad = scratch_dir() / "box_tree_bad";
  std::filesystem::remove_all(bad);
  const CliResult u = run_cli({"codegen", sol.string(), "-o", bad.string(), "--tree-method", "cubes"});
  EXPECT_EQ(u.status, 2);
  EXPECT_NE(u.err.find("--tree-method"), std::string::npos) << u.err;
  EXPECT_FALSE(std::filesystem::exists(bad));
}

TEST(Outcome, UnboundedRegionOfInterestIsAllowed) {
  // min 1/2 z^2 + theta z  s.t.  z <= 1, theta free: z* = -theta for theta >= -1, else 1. The
  // parameter set is unbounded and nothing needs it bounded: the partition has two unbounded regions.
  const auto qp_path = scratch_dir() / "unbounded.json";
  write_text(qp_path, R"({"H": [[1.0]], "f": [0.0], "F": [[1.0]], "A": [[1.0]], "b": [1.0], "B": [[0.0]],
                         "theta_lb": [null], "theta_ub": [null]})");
  const auto sol = scratch_dir() / "unbounded.solution";
  const CliResult r = run_cli({"solve", qp_path.string(), "--json", "-o", sol.string()});
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(parse_json(r).value("status", ""), "solved");
  EXPECT_EQ(parse_json(r).value("regions", -1), 2);
  const CliResult e = run_cli({"eval", sol.string()}, "-1e6\n5\n1e9\n-1\n");
  ASSERT_EQ(e.status, 0) << e.err;
  std::vector<bool> inf;
  const auto rows = parse_rows(e.out, inf);
  ASSERT_EQ(rows.size(), 4u) << e.out;
  EXPECT_EQ(inf, (std::vector<bool>{false, false, false, false}));
  EXPECT_DOUBLE_EQ(rows[0][0], 1.0);
  EXPECT_DOUBLE_EQ(rows[1][0], -5.0);
  EXPECT_DOUBLE_EQ(rows[2][0], -1e9);
  EXPECT_DOUBLE_EQ(rows[3][0], 1.0);
}

TEST(Outcome, SimulateWithAnIncompleteSolutionCountsFailuresLoudly) {
  // A region-limited law leaves holes; the closed loop falls back there, counts it, warns and exits 1
  // (0 with --accept-failures). The online MPC on the same problem never fails, so the failures come
  // from the holes.
  const std::vector<std::string> track{"--set", "mpc.track=[\"y1\"]"};
  const auto sol = scratch_dir() / "di_holes.solution";
  std::vector<std::string> solve{"solve", bad_file("base.toml"), "--region-limit", "2", "-o", sol.string()};
  solve.insert(solve.end(), track.begin(), track.end());
  ASSERT_EQ(run_cli(solve).status, 0);
  std::vector<std::string> sim{"simulate", bad_file("base.toml"), "--reference", "step:3", "--json"};
  sim.insert(sim.end(), track.begin(), track.end());
  std::vector<std::string> explicit_sim = sim;
  explicit_sim.insert(explicit_sim.end(), {"--controller", "explicit", "--solution", sol.string()});
  CliResult r = run_cli(explicit_sim);
  ASSERT_EQ(r.status, 1) << r.err;
  const nlohmann::json m = parse_json(r)["metrics"];
  EXPECT_GT(m.value("controller_failures", 0), 0) << r.out;
  EXPECT_TRUE(m.value("failed", false));
  EXPECT_TRUE(m["first_failure_time"].is_number());
  EXPECT_NE(r.err.find("empc: warning: the explicit controller failed at"), std::string::npos) << r.err;
  explicit_sim.push_back("--accept-failures");
  r = run_cli(explicit_sim);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("accepted"), std::string::npos) << r.err;
  sim.insert(sim.end(), {"--controller", "mpc"});
  r = run_cli(sim);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(parse_json(r)["metrics"].value("controller_failures", -1), 0) << r.out;
}

}  // namespace
}  // namespace empc::cli_test
