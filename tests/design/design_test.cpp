// The design stage called as a library: every step's section and file, the explicit laws against an
// independent mpQP solve, the closed loop against the online QP, the settings' validation, and a
// failure that writes nothing.
#include "empc/design/design.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <unistd.h>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/io/spec.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::design {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

const std::string kDoubleIntegrator = std::string(EMPC_SOURCE_DIR) + "/examples/double_integrator.toml";

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("empc_design_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(d);
  return d;
}

// The folders the tests write are removed when they end.
class RemoveFolders : public ::testing::Environment {
public:
  void TearDown() override {
    for (const char* name : {"di", "invalid", "missing", "nopython"}) fs::remove_all(fresh_dir(name));
  }
};
[[maybe_unused]] const auto* const kRemoveFolders = ::testing::AddGlobalTestEnvironment(new RemoveFolders);

struct DoubleIntegratorRun {
  DesignSettings settings;
  DesignResult result;
  json summary;
  std::vector<std::string> steps;  // titles passed to step_progress, in order
};

const DoubleIntegratorRun& double_integrator() {
  static const DoubleIntegratorRun run = [] {
    DoubleIntegratorRun r;
    r.settings.spec = kDoubleIntegrator;
    r.settings.output = fresh_dir("di");
    r.settings.horizons = {2, 3};
    r.settings.timing_samples = 500;
    r.settings.draw_figures = false;
    r.settings.step_progress = [&r](int k, int n, const std::string& title) {
      EXPECT_EQ(n, 9);
      EXPECT_EQ(k, static_cast<int>(r.steps.size()) + 1);
      r.steps.push_back(title);
    };
    r.result = run_design(r.settings);
    r.summary = json::parse(r.result.summary_json);
    return r;
  }();
  return run;
}

TEST(DesignStage, EveryStepWritesItsSectionAndFiles) {
  const auto& r = double_integrator();
  EXPECT_EQ(r.steps.size(), 9u);
  for (const char* key : {"model", "dlqr", "horizon", "sampling_time", "constraints", "explicit", "closed_loop",
                          "slice", "offset_free", "steps", "figures"})
    EXPECT_TRUE(r.summary.contains(key)) << key;
  // summary.json on disk is the result's summary; every recorded file exists; figures.py is the script.
  EXPECT_EQ(slurp(r.result.folder / "summary.json"), r.result.summary_json);
  EXPECT_GT(r.result.files.size(), 40u);
  for (const auto& f : r.result.files) EXPECT_TRUE(fs::is_regular_file(r.result.folder / f)) << f;
  EXPECT_EQ(slurp(r.result.folder / "figures.py"), std::string(figures_script()));
  EXPECT_FALSE(r.result.figures.drawn);
  EXPECT_FALSE(r.result.figures.failed);
  EXPECT_FALSE(r.summary["figures"]["drawn"].get<bool>());
  EXPECT_EQ(r.summary["figures"]["files"].get<std::vector<std::string>>(), figure_files());
  EXPECT_NE(slurp(r.result.folder / "report.md").find("figures were not drawn"), std::string::npos);
}

// Step 6's region counts are those of an independent solve of the spec at each horizon, and the stored
// solution files read back with them.
TEST(DesignStage, ExplicitLawsEqualAnIndependentSolve) {
  const auto& r = double_integrator();
  const auto& cases = r.summary["explicit"]["cases"];
  ASSERT_EQ(cases.size(), 2u);
  for (const auto& c : cases) {
    const int N = c["N"].get<int>();
    const io::Spec spec = io::load_spec(kDoubleIntegrator, {"mpc.horizon=" + std::to_string(N)});
    const mpqp::ExplicitSolution sol = mpqp::solve_mpqp(mpc::condense(spec.mpc).qp);
    EXPECT_EQ(c["regions"].get<long>(), static_cast<long>(sol.regions.size())) << N;
    const auto file = explicit_::load_solution((r.result.folder / c["solution"].get<std::string>()).string());
    EXPECT_EQ(file.solution.regions.size(), sol.regions.size()) << N;
    EXPECT_EQ(c["status"], "solved");
  }
}

// Step 7: the explicit law gives the online QP's inputs along every closed loop, and respects the limits.
TEST(DesignStage, ExplicitClosedLoopsMatchTheOnlineQp) {
  const auto& r = double_integrator();
  int explicit_runs = 0;
  for (const auto& c : r.summary["closed_loop"]["cases"])
    for (const auto& run : c["runs"])
      if (run["controller"] == "explicit") {
        ++explicit_runs;
        EXPECT_LT(run["online_mpc_max_input_difference"].get<double>(), 1e-8) << c["name"];
        EXPECT_EQ(run["metrics"]["constraint_violations"].get<long>(), 0) << c["name"];
        EXPECT_EQ(run["metrics"]["controller_failures"].get<long>(), 0) << c["name"];
      }
  EXPECT_EQ(explicit_runs, 6);  // step, ramp, sine at N = 2 and 3
}

// Step 8: the slice's polygons agree with point location on its grid, and cover the located points.
TEST(DesignStage, SliceAgreesWithPointLocation) {
  const auto& r = double_integrator();
  const auto& cases = r.summary["slice"]["cases"];
  ASSERT_EQ(cases.size(), 2u);
  for (const auto& c : cases) {
    EXPECT_EQ(c["grid"]["mismatches"].get<long>(), 0);
    const double found = c["grid"]["found"].get<double>() / c["grid"]["points"].get<double>();
    EXPECT_NEAR(c["area_fraction"].get<double>(), found, 0.02);
    EXPECT_TRUE(fs::is_regular_file(r.result.folder / c["file"].get<std::string>()));
  }
}

TEST(DesignStage, SummaryTextIsGeneratedFromTheNumbers) {
  const auto& r = double_integrator();
  const std::string text = r.result.summary_text();
  const auto& c = r.summary["explicit"]["cases"][0];
  EXPECT_NE(text.find("explicit N = 2: " + std::to_string(c["regions"].get<long>()) + " regions"), std::string::npos)
      << text;
  EXPECT_NE(text.find(std::to_string(r.result.files.size()) + " files"), std::string::npos) << text;
}

TEST(DesignStage, SettingsAreValidatedBeforeAnythingIsWritten) {
  const fs::path dir = fresh_dir("invalid");
  auto expect_error = [&](DesignSettings s, const std::string& names) {
    s.spec = kDoubleIntegrator;
    s.output = dir;
    try {
      run_design(s);
      ADD_FAILURE() << "no error for " << names;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(names), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(dir)) << names;
  };
  DesignSettings s;
  s.horizons = {0};
  expect_error(s, "horizons");
  s.horizons = {11};
  expect_error(s, "horizons");
  s.horizons = {};
  expect_error(s, "horizons");
  s = DesignSettings{};
  s.timing_samples = 0;
  expect_error(s, "timing_samples");
  s = DesignSettings{};
  s.constraint_reference = "ramp:1";
  expect_error(s, "constraint_reference");
  s = DesignSettings{};
  s.sets = {"mpc.horizon=-1"};
  expect_error(s, "mpc.horizon");
}

TEST(DesignStage, AMissingSpecIsAnInputErrorAndWritesNothing) {
  DesignSettings s;
  s.spec = std::string(EMPC_SOURCE_DIR) + "/examples/no_such_spec.toml";
  s.output = fresh_dir("missing");
  EXPECT_THROW(run_design(s), InputError);
  EXPECT_FALSE(fs::exists(s.output));
}

// An interpreter that cannot run leaves the figures undrawn with a note; it is not a failure of the run.
TEST(DesignStage, AMissingInterpreterIsANoteNotAFailure) {
  DesignSettings s;
  s.spec = kDoubleIntegrator;
  s.output = fresh_dir("nopython");
  s.horizons = {2};
  s.timing_samples = 100;
  s.python = "/nonexistent/python3";
  const DesignResult r = run_design(s);
  EXPECT_FALSE(r.figures.drawn);
  EXPECT_FALSE(r.figures.failed);
  EXPECT_NE(r.figures.note.find("/nonexistent/python3"), std::string::npos) << r.figures.note;
  const json summary = json::parse(slurp(r.folder / "summary.json"));
  EXPECT_FALSE(summary["figures"]["drawn"].get<bool>());
  EXPECT_EQ(summary["figures"]["note"].get<std::string>(), r.figures.note);
  fs::remove_all(s.output);
}

}  // namespace
}  // namespace empc::design
