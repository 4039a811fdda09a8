// empc design end to end: the paper's design procedure on FJ-5 (examples/flexible_joint.toml), checked
// through the numbers of summary.json, the files it names and an independent look at the explicit
// laws; misuse exits with status 2; a missing Python only costs the figures.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "cli/cli_runner.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"

namespace empc::cli_test {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

json read_json(const fs::path& p) {
  try {
    return json::parse(slurp(p));
  } catch (const std::exception& e) {
    ADD_FAILURE() << p << " is not JSON: " << e.what();
    return json::object();
  }
}

const json& case_with(const json& cases, const std::string& key, const std::string& value) {
  for (const auto& c : cases)
    if (c.value(key, std::string()) == value) return c;
  ADD_FAILURE() << "no case with " << key << " = " << value;
  static const json none = json::object();
  return none;
}

int solve_regions(int horizon) {
  const CliResult r = run_cli({"solve", kFlexibleJoint, "--set", "mpc.horizon=" + std::to_string(horizon), "--json"});
  EXPECT_EQ(r.status, 0) << r.err;
  return json::parse(r.out).value("regions", -1);
}

struct Polygon {
  int active = 0;
  std::vector<std::pair<double, double>> v;
};

std::map<int, Polygon> read_slice(const fs::path& p) {
  std::map<int, Polygon> polys;
  std::ifstream in(p);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "region,active_constraints,vertex,x,y");
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string cell;
    std::vector<double> f;
    while (std::getline(ls, cell, ',')) f.push_back(std::strtod(cell.c_str(), nullptr));
    EXPECT_EQ(f.size(), 5u) << line;
    if (f.size() != 5) continue;
    auto& poly = polys[static_cast<int>(f[0])];
    poly.active = static_cast<int>(f[1]);
    EXPECT_EQ(static_cast<std::size_t>(f[2]), poly.v.size()) << line;
    poly.v.emplace_back(f[3], f[4]);
  }
  return polys;
}

double signed_area(const Polygon& P) {
  double s = 0;
  for (std::size_t i = 0; i < P.v.size(); ++i) {
    const auto& a = P.v[i];
    const auto& b = P.v[(i + 1) % P.v.size()];
    s += a.first * b.second - b.first * a.second;
  }
  return 0.5 * s;
}

// Whether (x, y) lies at least `margin` inside the counter-clockwise convex polygon P.
bool strictly_inside(const Polygon& P, double x, double y, double margin) {
  for (std::size_t i = 0; i < P.v.size(); ++i) {
    const auto& a = P.v[i];
    const auto& b = P.v[(i + 1) % P.v.size()];
    const double ex = b.first - a.first, ey = b.second - a.second, len = std::hypot(ex, ey);
    if (len > 0 && (ex * (y - a.second) - ey * (x - a.first)) / len < margin) return false;
  }
  return true;
}

// The polygons of a slice do not overlap: a seeded grid of points lies strictly inside at most one.
void expect_no_overlap(const std::map<int, Polygon>& polys, const json& box) {
  const double x0 = box[0].get<double>(), x1 = box[1].get<double>(), y0 = box[2].get<double>(),
               y1 = box[3].get<double>();
  const double margin = 1e-9 * std::max(x1 - x0, y1 - y0);
  int overlaps = 0;
  for (int a = 0; a < 61; ++a)
    for (int b = 0; b < 61; ++b) {
      const double x = x0 + (a + 0.37) * (x1 - x0) / 61, y = y0 + (b + 0.61) * (y1 - y0) / 61;
      int n = 0;
      for (const auto& [region, P] : polys) n += strictly_inside(P, x, y, margin) ? 1 : 0;
      overlaps += n > 1 ? 1 : 0;
    }
  EXPECT_EQ(overlaps, 0);
}

TEST(Design, FlexibleJointProcedureEndToEnd) {
  const fs::path dir = scratch_dir() / "design_fj";
  const CliResult r = run_cli({"design", kFlexibleJoint, "-o", dir.string(), "--no-figures"});
  ASSERT_EQ(r.status, 0) << r.err;
  // Progress: every step announced on stderr, in order.
  std::size_t at = 0;
  for (const char* step : {"[1/9] model", "[2/9] DLQR", "[3/9] horizon", "[4/9] sampling", "[5/9] constraints",
                           "[6/9] explicit", "[7/9] closed loop", "[8/9] partition", "[9/9] offset-free"}) {
    const std::size_t pos = r.err.find(step, at);
    ASSERT_NE(pos, std::string::npos) << step << " missing or out of order in:\n" << r.err;
    at = pos;
  }
  const json s = read_json(dir / "summary.json");
  ASSERT_TRUE(s.is_object() && s.contains("explicit")) << s.dump().substr(0, 500);
  EXPECT_TRUE(fs::exists(dir / "report.md"));
  EXPECT_TRUE(fs::exists(dir / "figures.py"));
  EXPECT_GT(s["seconds"].get<double>(), 0.0);  // (how long it takes is a benchmark: docs/design.md)
  // Step 9: on the plant with friction, a stiffer spring and a load, the standard explicit MPC keeps an
  // offset, the offset-free one ends the step within 1e-3 rad, within the limits, with the online QP's inputs.
  const json& of = s["offset_free"];
  EXPECT_EQ(of["status"], "solved");
  EXPECT_EQ(of["rank"], of["rank_required"]);
  EXPECT_EQ(of["parameters"], 7);
  EXPECT_GT(of["regions"].get<long>(), of["regions_standard"].get<long>());
  ASSERT_EQ(of["cases"].size(), 3u);
  for (const auto& c : of["cases"]) {
    for (const auto& run : c["runs"]) {
      if (run["controller"] != "offset_free") continue;
      EXPECT_EQ(run["metrics"]["constraint_violations"], 0) << c["name"];
      EXPECT_EQ(run["metrics"]["controller_failures"], 0) << c["name"];
      EXPECT_LT(run["online_mpc_max_input_difference"].get<double>(), 1e-8) << c["name"];
      if (c["name"] == "step") {
        EXPECT_LT(run["end_error"].get<double>(), 1e-3);
      }
    }
    if (c["name"] == "step")
      for (const auto& run : c["runs"])
        if (run["controller"] == "explicit") {
          EXPECT_GT(run["end_error"].get<double>(), 0.05);
        }
  }
  EXPECT_TRUE(fs::exists(dir / of["solution"].get<std::string>()));

  // 1. Model: the integrator and the lightly damped flexible mode (46.5 rad/s); ZOH keeps the integrator.
  {
    SCOPED_TRACE("model");
    const json& m = s["model"];
    bool integrator = false, flexible = false;
    for (const auto& ev : m["continuous"]["eigenvalues"]) {
      integrator = integrator || (std::abs(ev[0].get<double>()) < 1e-9 && ev[1].get<double>() == 0);
      flexible = flexible || std::abs(std::abs(ev[1].get<double>()) - 46.5) < 0.1;
    }
    EXPECT_TRUE(integrator);
    EXPECT_TRUE(flexible);
    EXPECT_NEAR(m["discrete"]["spectral_radius"].get<double>(), 1.0, 1e-9);
    EXPECT_EQ(m["discrete"]["controllability_rank"].get<int>(), 4);
    EXPECT_EQ(m["discrete"]["dt"].get<double>(), 0.02);
  }

  // 2. DLQR tuning: Q = C'C overshoots more than the chosen diag(10, 1, 1, 1) (Fig. 3 and 4), and weighting
  // theta more makes it faster (and, without velocity weights, overshoot more).
  {
    SCOPED_TRACE("dlqr");
    const json& cases = s["dlqr"]["cases"];
    const json& ctc = case_with(cases, "role", "CtC");
    const json& spec = case_with(cases, "role", "spec");
    const json& ctqc = case_with(cases, "role", "CtQC");
    const json& heavier = case_with(cases, "role", "heavier");
    EXPECT_GT(ctc["metrics"]["overshoot_percent"].get<double>(),
              spec["metrics"]["overshoot_percent"].get<double>() + 3);
    EXPECT_NEAR(ctc["metrics"]["overshoot_percent"].get<double>(), 6.95, 0.05);  // docs/simulation.md
    EXPECT_GT(ctqc["metrics"]["overshoot_percent"].get<double>(), ctc["metrics"]["overshoot_percent"].get<double>());
    EXPECT_LT(heavier["metrics"]["rise_time"].get<double>(), spec["metrics"]["rise_time"].get<double>());
    EXPECT_NEAR(spec["metrics"]["rise_time"].get<double>(), 0.693, 0.002);
    for (const auto& c : cases) EXPECT_LT(c["closed_loop_spectral_radius"].get<double>(), 1.0);
    ASSERT_FALSE(s["dlqr"]["paper_dt"].is_null());
    EXPECT_NEAR(s["dlqr"]["paper_dt"]["metrics"]["overshoot_percent"].get<double>(), 6.82, 0.05);
  }

  // 3. Horizon: with the DARE's terminal weight the unconstrained MPC is the DLQR; with P = Q it approaches
  // the DLQR as N grows.
  {
    SCOPED_TRACE("horizon");
    const json& h = s["horizon"];
    EXPECT_LT(h["dare_terminal_max_gain_distance"].get<double>(), 1e-9);
    const json& cases = h["cases"];
    ASSERT_EQ(cases.size(), 10u);
    EXPECT_LT(cases[9]["gain_distance"].get<double>(), 0.25 * cases[0]["gain_distance"].get<double>());
    for (std::size_t k = 1; k < cases.size(); ++k) {
      EXPECT_LT(cases[k]["response_distance_max"].get<double>(), cases[k - 1]["response_distance_max"].get<double>())
          << "N = " << k + 1;
      EXPECT_LE(cases[k]["gain_distance"].get<double>(), cases[k - 1]["gain_distance"].get<double>() + 1e-9)
          << "N = " << k + 1;
    }
  }

  // 4. Sampling time: at the same prediction time the shorter sampling time responds earlier (Fig. 6).
  {
    SCOPED_TRACE("sampling time");
    const json& cases = s["sampling_time"]["cases"];
    ASSERT_EQ(cases.size(), 4u);
    for (std::size_t k = 0; k < 4; k += 2) {
      EXPECT_NEAR(cases[k]["prediction_time"].get<double>(), cases[k + 1]["prediction_time"].get<double>(), 1e-12);
      EXPECT_LT(cases[k + 1]["dt"].get<double>(), cases[k]["dt"].get<double>());
      EXPECT_LT(cases[k + 1]["t50"].get<double>(), cases[k]["t50"].get<double>());
    }
  }

  // 5. Constraints: on the 0.85 rad step the DLQR of some tuning exceeds a limit and the MPC does not; with
  // the spec's weights the limits stay inactive and the MPC is the DLQR.
  {
    SCOPED_TRACE("constraints");
    const json& c5 = s["constraints"];
    EXPECT_EQ(c5["reference"], "step:0.85");
    ASSERT_FALSE(c5["selected"].is_null());
    const json& sel = c5["cases"][c5["selected"].get<std::size_t>()];
    EXPECT_GT(sel["dlqr"]["metrics"]["constraint_violations"].get<int>(), 0);
    EXPECT_GT(sel["dlqr"]["violations"]["theta"].get<int>(), 0);
    EXPECT_EQ(sel["mpc"]["metrics"]["constraint_violations"].get<int>(), 0);
    EXPECT_EQ(sel["mpc"]["metrics"]["controller_failures"].get<int>(), 0);
    EXPECT_LT(sel["mpc"]["metrics"]["overshoot_percent"].get<double>(),
              sel["dlqr"]["metrics"]["overshoot_percent"].get<double>());
    const json& spec = case_with(c5["cases"], "role", "spec");
    EXPECT_EQ(spec["dlqr"]["metrics"]["constraint_violations"].get<int>(), 0);
    EXPECT_NEAR(spec["mpc"]["metrics"]["rise_time"].get<double>(), spec["dlqr"]["metrics"]["rise_time"].get<double>(),
                1e-9);
    ASSERT_EQ(c5["horizon_sweep"].size(), 10u);
    for (const auto& x : c5["horizon_sweep"]) {
      EXPECT_EQ(x["metrics"]["constraint_violations"].get<int>(), 0) << "N = " << x["N"];
      EXPECT_LE(x["peak_tracked_output"].get<double>(), 0.87 + 1e-6) << "N = " << x["N"];
    }
  }

  // 6. Explicit MPC: the region counts of `empc solve`, complete, merged to fewer, the saved solutions
  // reload with the same regions, and the sequential search's worst case fits in 20 ms here.
  const json& e = s["explicit"]["cases"];
  {
    SCOPED_TRACE("explicit");
    ASSERT_EQ(e.size(), 2u);
    const std::map<int, int> paper{{4, 1283}, {5, 4766}};
    for (const auto& c : e) {
      const int N = c["N"].get<int>();
      EXPECT_EQ(c["status"], "solved");
      EXPECT_EQ(c["regions"].get<int>(), solve_regions(N)) << "N = " << N;
      EXPECT_EQ(c["paper_regions"].get<int>(), paper.at(N));
      EXPECT_LE(c["merge"]["regions_after"].get<int>(), c["regions"].get<int>());
      EXPECT_GT(c["merge"]["regions_after"].get<int>(), 0);
      EXPECT_EQ(c["samples"]["merged_mismatches"].get<int>(), 0);
      EXPECT_GT(c["cost"]["sequential"]["max_halfspace_tests"].get<long>(), c["regions"].get<long>());
      EXPECT_GT(c["footprint"]["regions"]["bytes_double"].get<long>(), 0);
      const json& rt = c["real_time"];
      EXPECT_GT(rt["sequential_worst_case_ns"].get<double>(), 0);
      // The bound is the costliest paths' time per test times the most tests: never below them.
      EXPECT_GE(rt["sequential_worst_case_ns"].get<double>(), rt["sequential_costliest_ns"].get<double>());
      EXPECT_TRUE(rt["sequential_fits_in_dt"].get<bool>());
      const auto file = explicit_::load_solution((dir / c["solution"].get<std::string>()).string());
      EXPECT_EQ(static_cast<int>(file.solution.regions.size()), c["regions"].get<int>());
    }
    // The documented counts of this formulation (docs/benchmarks.md).
    EXPECT_EQ(e[0]["regions"].get<int>(), 1175);
    EXPECT_EQ(e[1]["regions"].get<int>(), 2953);
  }

  // 7. Closed loop on the nonlinear plant with encoder and observer: the explicit laws never exceed a limit,
  // never fail, and give the online QP's inputs; where the limits matter the DLQR exceeds one.
  {
    SCOPED_TRACE("closed loop");
    const json& cl = s["closed_loop"];
    EXPECT_EQ(cl["plant"], "nonlinear");
    EXPECT_EQ(cl["sensor"], "encoder");
    ASSERT_EQ(cl["cases"].size(), 3u);
    int explicit_runs = 0;
    auto check_explicit = [&](const json& run) {
      ++explicit_runs;
      EXPECT_EQ(run["metrics"]["constraint_violations"].get<int>(), 0) << run["label"];
      EXPECT_EQ(run["metrics"]["controller_failures"].get<int>(), 0) << run["label"];
      EXPECT_LT(run["online_mpc_max_input_difference"].get<double>(), 1e-8) << run["label"];
      EXPECT_TRUE(fs::exists(dir / run["trace"].get<std::string>()));
    };
    for (const auto& c : cl["cases"])
      for (const auto& run : c["runs"])
        if (run["controller"] == "explicit") check_explicit(run);
    EXPECT_EQ(explicit_runs, 6);
    const json& step = case_with(cl["cases"], "name", "step");
    EXPECT_EQ(step["reference"], "step:0.5");
    EXPECT_LT(step["runs"][1]["metrics"]["overshoot_percent"].get<double>(), 1.0);
    const json& con = cl["constrained"];
    ASSERT_FALSE(con.is_null());
    EXPECT_EQ(con["status"], "solved");
    EXPECT_GT(con["runs"][0]["metrics"]["constraint_violations"].get<int>(), 0);
    check_explicit(con["runs"][1]);
  }

  // 8. Slices: exact polygons, consistent with point location (the design's grid check and ours: the
  // centroid of each polygon lies in its region), non-overlapping (the areas add up to at most the box).
  {
    SCOPED_TRACE("slice");
    const json& cases = s["slice"]["cases"];
    ASSERT_EQ(cases.size(), 4u);
    for (const auto& c : cases) {
      const int N = c["N"].get<int>();
      SCOPED_TRACE(c["file"].get<std::string>());
      EXPECT_GT(c["polygons"].get<int>(), 5);
      EXPECT_EQ(c["grid"]["mismatches"].get<int>(), 0);
      const double fraction = c["area_fraction"].get<double>();
      EXPECT_NEAR(fraction, c["grid"]["found"].get<double>() / c["grid"]["points"].get<double>(), 0.02);
      const auto polys = read_slice(dir / c["file"].get<std::string>());
      EXPECT_EQ(static_cast<int>(polys.size()), c["polygons"].get<int>());
      const json& ec = e[N == 4 ? 0 : 1];
      const auto file = explicit_::load_solution((dir / ec["solution"].get<std::string>()).string());
      const explicit_::ExplicitController law(file.solution, file.n_output);
      const auto& names = file.solution.parameter_names;
      std::vector<double> theta(names.size(), 0.0);
      for (std::size_t k = 0; k < names.size(); ++k)
        if (c["fixed"].contains(names[k])) theta[k] = c["fixed"][names[k]].get<double>();
      const std::size_t ix =
          static_cast<std::size_t>(std::find(names.begin(), names.end(), c["x"].get<std::string>()) - names.begin());
      const std::size_t iy =
          static_cast<std::size_t>(std::find(names.begin(), names.end(), c["y"].get<std::string>()) - names.begin());
      double total = 0;
      for (const auto& [region, P] : polys) {
        ASSERT_GE(P.v.size(), 3u);
        const double a = signed_area(P);
        EXPECT_GT(a, 0) << "region " << region << ": polygons are counter-clockwise";
        total += a;
        EXPECT_EQ(P.active,
                  static_cast<int>(file.solution.regions[static_cast<std::size_t>(region)].active_set.size()));
        double cx = 0, cy = 0;
        for (const auto& [x, y] : P.v) {
          cx += x;
          cy += y;
        }
        theta[ix] = cx / static_cast<double>(P.v.size());
        theta[iy] = cy / static_cast<double>(P.v.size());
        EXPECT_TRUE(law.contains(region, theta.data())) << "region " << region;
      }
      expect_no_overlap(polys, c["box"]);
      EXPECT_NEAR(total, c["area"].get<double>(), 1e-9 * c["box_area"].get<double>());
      EXPECT_LE(total, c["box_area"].get<double>() * (1 + 1e-9));
    }
    // With zero velocities and the reference held, theta-alpha is almost all feasible.
    EXPECT_GT(cases[0]["area_fraction"].get<double>(), 0.99);
  }

  // The report links every figure (relative paths) and says they were not drawn.
  const std::string report = slurp(dir / "report.md");
  for (const auto& f : s["figures"]["files"])
    EXPECT_NE(report.find("](" + f.get<std::string>() + ")"), std::string::npos) << f;
  EXPECT_NE(report.find("not drawn"), std::string::npos);
  EXPECT_FALSE(s["figures"]["drawn"].get<bool>());
  EXPECT_FALSE(fs::exists(dir / "dlqr_tuning.png"));
}

// A plain LTI spec (the double integrator): linear plant and ideal sensor in step 7, no paper counts, and a
// slice plane (u_prev = 0, r = 2) that lies in facets shared by two regions: each part of it is shown once.
TEST(Design, LtiSpecWithSliceOnSharedFacets) {
  const fs::path dir = scratch_dir() / "design_di";
  const std::string spec = std::string(EMPC_SOURCE_DIR) + "/examples/double_integrator.toml";
  const CliResult r = run_cli({"design", spec, "-o", dir.string(), "--no-figures", "--horizons", "3,4"});
  ASSERT_EQ(r.status, 0) << r.err;
  const json s = read_json(dir / "summary.json");
  EXPECT_EQ(s["closed_loop"]["plant"], "linear");
  EXPECT_EQ(s["closed_loop"]["sensor"], "ideal");
  ASSERT_EQ(s["explicit"]["cases"].size(), 2u);
  for (const auto& c : s["explicit"]["cases"]) {
    EXPECT_TRUE(c["paper_regions"].is_null());
    EXPECT_EQ(c["regions"].get<int>(), c["N"].get<int>() == 3 ? 61 : 115);  // docs/tutorial.md
  }
  for (const auto& c : s["closed_loop"]["cases"])
    for (const auto& run : c["runs"])
      if (run["controller"] == "explicit") {
        EXPECT_EQ(run["metrics"]["constraint_violations"].get<int>(), 0);
      }
  ASSERT_EQ(s["slice"]["cases"].size(), 2u);
  for (const auto& c : s["slice"]["cases"]) {
    EXPECT_EQ(c["grid"]["mismatches"].get<int>(), 0);
    EXPECT_NEAR(c["area_fraction"].get<double>(), c["grid"]["found"].get<double>() / 1e4, 0.02);
    EXPECT_LE(c["area_fraction"].get<double>(), 1.0 + 1e-9);
    expect_no_overlap(read_slice(dir / c["file"].get<std::string>()), c["box"]);
  }
}

TEST(Design, MissingPythonCostsOnlyTheFigures) {
  const fs::path dir = scratch_dir() / "design_nopython";
  ::setenv("EMPC_PYTHON", "/nonexistent/python3", 1);
  const CliResult r = run_cli({"design", kFlexibleJoint, "-o", dir.string(), "--horizons", "4"});
  ::unsetenv("EMPC_PYTHON");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.err.find("empc: warning: figures not drawn"), std::string::npos) << r.err;
  const json s = read_json(dir / "summary.json");
  EXPECT_FALSE(s["figures"]["drawn"].get<bool>());
  EXPECT_NE(s["figures"]["note"].get<std::string>().find("/nonexistent/python3"), std::string::npos);
  ASSERT_EQ(s["explicit"]["cases"].size(), 1u);
  EXPECT_EQ(s["explicit"]["cases"][0]["N"].get<int>(), 4);
  EXPECT_NE(slurp(dir / "report.md").find("figures were not drawn"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "figures.py"));
}

struct MisuseCase {
  const char* name;
  std::vector<std::string> args;  ///< after "design"; "@DIR" is replaced by a fresh folder
  const char* message;            ///< substring of stderr
};

std::ostream& operator<<(std::ostream& os, const MisuseCase& c) { return os << c.name; }

class DesignMisuse : public ::testing::TestWithParam<MisuseCase> {};

TEST_P(DesignMisuse, ExitsWithStatusTwoAndWritesNothing) {
  const MisuseCase& c = GetParam();
  const fs::path dir = scratch_dir() / (std::string("design_misuse_") + c.name);
  std::vector<std::string> args{"design"};
  for (const auto& a : c.args) args.push_back(a == "@DIR" ? dir.string() : a);
  const CliResult r = run_cli(args);
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "summary.json"));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, DesignMisuse,
    ::testing::Values(
        MisuseCase{"missing_output", {kFlexibleJoint}, "--output"}, MisuseCase{"missing_spec", {"-o", "@DIR"}, "spec"},
        MisuseCase{"spec_not_found", {"/nonexistent/spec.toml", "-o", "@DIR"}, "empc: error: /nonexistent/spec.toml"},
        MisuseCase{"malformed_spec", {bad_file("malformed.toml"), "-o", "@DIR"}, "empc: error: "},
        MisuseCase{"bad_horizon_in_spec", {bad_file("horizon_zero.toml"), "-o", "@DIR"}, "mpc.horizon"},
        MisuseCase{"bad_set", {kFlexibleJoint, "-o", "@DIR", "--set", "mpc.R=-1"}, "mpc.R"},
        MisuseCase{"bad_horizons", {kFlexibleJoint, "-o", "@DIR", "--horizons", "0"}, "--horizons"},
        MisuseCase{"bad_constraint_reference",
                   {kFlexibleJoint, "-o", "@DIR", "--constraint-reference", "ramp:1"},
                   "--constraint-reference"},
        MisuseCase{"bad_timing_samples", {kFlexibleJoint, "-o", "@DIR", "--timing-samples", "0"}, "--timing-samples"}),
    [](const ::testing::TestParamInfo<MisuseCase>& info) { return std::string(info.param.name); });

TEST(Design, OutputThatIsAFileIsMisuse) {
  const fs::path file = scratch_dir() / "design_output_is_a_file";
  write_text(file, "not a folder\n");
  const CliResult r = run_cli({"design", kFlexibleJoint, "-o", file.string()});
  EXPECT_EQ(r.status, 2) << r.err;
  EXPECT_NE(r.err.find("empc: error: " + file.string()), std::string::npos) << r.err;
}

}  // namespace
}  // namespace empc::cli_test
