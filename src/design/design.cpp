// The design procedure: the steps in order, the summary, the figures and the report.
#include "empc/design/design.hpp"

#include <fmt/format.h>

#include <chrono>
#include <system_error>

#include "design/context.hpp"
#include "design/figures.hpp"
#include "empc/core/error.hpp"
#include "empc/sim/reference.hpp"

namespace empc::design {

namespace {

using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string join_ints(const std::vector<int>& v) {
  std::vector<std::string> s;
  for (int x : v) s.push_back(std::to_string(x));
  return fmt::format("{}", fmt::join(s, ", "));
}

struct Step {
  const char* key;
  std::string title;
  void (*run)(Context&);
};

std::vector<Step> design_steps(const DesignSettings& s) {
  return {
      {"model", "model and discretisation", step_model},
      {"dlqr", "DLQR tuning", step_dlqr},
      {"horizon", "horizon choice (unconstrained MPC, N = 1..10)", step_horizon},
      {"sampling_time", "sampling time", step_sampling},
      {"constraints", "constraints (online MPC against DLQR)", step_constraints},
      {"explicit", fmt::format("explicit MPC (N = {})", join_ints(s.horizons)), step_explicit},
      {"closed_loop", "closed loop with the explicit MPC (step, ramp, sine)", step_closed_loop},
      {"slice", "partition slice", step_slice},
      {"offset_free", "offset-free tracking (friction, mismatch and a load on the plant)", step_offset_free},
  };
}

void open_folder(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir))
    throw Error(fmt::format("{}: cannot create the output folder ({})", dir.string(),
                            ec ? ec.message() : "a file of that name exists"));
}

void start_summary(Context& ctx) {
  const DesignSettings& o = ctx.settings;
  ctx.summary["spec"] = o.spec;
  ctx.summary["name"] = ctx.spec.name;
  ctx.summary["overrides"] = o.sets;
  ctx.summary["dt"] = ctx.spec.discrete.dt;
  ctx.summary["horizon_spec"] = ctx.spec.mpc.horizon;
  ctx.summary["horizons"] = o.horizons;
  ctx.summary["trace_columns"] = {
      {"states", ctx.spec.mpc.state_names},
      {"outputs", ctx.spec.mpc.output_names},
      {"output_prefix", "y_"},
      {"inputs", ctx.spec.discrete.nu()},
      {"tracked_output", ctx.spec.mpc.tracked_outputs.empty() ? 0 : ctx.spec.mpc.tracked_outputs.front()},
      {"alpha_output", ctx.spec.flexible_joint ? 1 : -1}};
}

}  // namespace

void DesignSettings::validate() const {
  if (spec.empty()) throw Error("design: expected a spec file");
  if (output.empty()) throw Error("design: expected an output folder");
  if (horizons.empty()) throw Error("horizons: expected at least one horizon");
  for (int N : horizons)
    if (N < 1 || N > 10) throw Error(fmt::format("horizons: expected horizons between 1 and 10, got {}", N));
  if (timing_samples < 1) throw Error(fmt::format("timing_samples: expected a positive count, got {}", timing_samples));
  try {
    const sim::Reference ref = sim::Reference::parse(constraint_reference);
    if (ref.kind != sim::Reference::Kind::step) throw Error("expected a step (step:A[:T0])");
  } catch (const Error& e) {
    throw Error(fmt::format("constraint_reference: {}", e.what()));
  }
}

DesignResult run_design(const DesignSettings& settings) {
  const auto t_start = Clock::now();
  settings.validate();
  Context ctx;
  ctx.settings = settings;
  ctx.spec = io::load_spec(settings.spec, settings.sets);
  ctx.dir = settings.output;
  open_folder(ctx.dir);
  start_summary(ctx);

  const std::vector<Step> steps = design_steps(settings);
  json timing = json::array();
  for (std::size_t k = 0; k < steps.size(); ++k) {
    if (settings.step_progress)
      settings.step_progress(static_cast<int>(k) + 1, static_cast<int>(steps.size()), steps[k].title);
    const auto t0 = Clock::now();
    steps[k].run(ctx);
    timing.push_back({{"step", steps[k].key}, {"seconds", since(t0)}});
  }
  ctx.summary["steps"] = timing;
  ctx.summary["figures"] = {{"files", figure_files()}, {"drawn", false}, {"note", "not drawn yet"}};
  ctx.summary["seconds"] = since(t_start);
  ctx.write("summary.json", ctx.summary.dump(2) + "\n");
  ctx.write("figures.py", figures_script());

  DesignResult result;
  if (settings.draw_figures) {
    const std::string python = python_interpreter(settings.python);
    if (settings.step_progress)
      settings.step_progress(0, static_cast<int>(steps.size()), fmt::format("{} {}", python, ctx.path("figures.py")));
    result.figures = draw_figures(python, ctx.dir);
    ctx.summary["figures"]["seconds"] = result.figures.seconds;
  } else {
    result.figures.note = "not drawn (figures turned off)";
  }
  if (result.figures.drawn)
    for (const auto& f : figure_files()) ctx.files.push_back(f);
  ctx.summary["figures"]["drawn"] = result.figures.drawn;
  ctx.summary["figures"]["python"] = result.figures.python;
  ctx.summary["figures"]["note"] = result.figures.drawn ? "" : result.figures.note;
  result.seconds = since(t_start);
  ctx.summary["seconds"] = result.seconds;
  result.summary_json = ctx.summary.dump(2) + "\n";
  ctx.write("summary.json", result.summary_json);
  ctx.write("report.md", report_markdown(ctx));
  result.folder = ctx.dir;
  result.files = ctx.files;
  return result;
}

}  // namespace empc::design
