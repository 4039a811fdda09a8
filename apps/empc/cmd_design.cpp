// empc design: the paper's design procedure on one spec (model, DLQR tuning, horizon, sampling time,
// constraints, explicit MPC, closed loop, partition slice), written to a folder: summary.json with every
// number, report.md, CSV traces, solution files and PNG figures (drawn by the embedded figures.py).
// See docs/design.md.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "command.hpp"
#include "design.hpp"
#include "design_figures_py.hpp"
#include "empc/core/error.hpp"
#include "empc/sim/reference.hpp"

extern char** environ;

namespace empc::cli::design {

std::string_view figures_script() { return kDesignFiguresPy; }

namespace {

// The figures figures.py draws (report.md links them; the Python test checks them).
const std::vector<std::string> kFigures{"model_poles.png",      "dlqr_tuning.png",
                                        "horizon.png",          "sampling_time.png",
                                        "constraints.png",      "explicit.png",
                                        "closed_loop_step.png", "closed_loop_ramp.png",
                                        "closed_loop_sine.png", "closed_loop_constrained_step.png",
                                        "partition_slice.png",  "offset_free.png"};

struct FigureOutcome {
  bool drawn = false;
  bool failed = false;  ///< the script ran and failed (not a missing interpreter or matplotlib)
  std::string python, note;
};

// $EMPC_PYTHON, else Debian's /usr/bin/python3 (where python3-matplotlib lives), else python3 on the PATH.
std::string python_interpreter() {
  const char* env = std::getenv("EMPC_PYTHON");
  if (env && *env) return env;
  return std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
}

// Runs `python DIR/figures.py DIR`. Exit status 3 from the script: matplotlib (or numpy) is missing.
FigureOutcome draw_figures(const Context& ctx) {
  FigureOutcome f;
  f.python = python_interpreter();
  const std::string script = ctx.path("figures.py"), dir = ctx.dir.string();
  std::vector<char*> argv{const_cast<char*>(f.python.c_str()), const_cast<char*>(script.c_str()),
                          const_cast<char*>(dir.c_str()), nullptr};
  pid_t pid = 0;
  const int err = ::posix_spawnp(&pid, f.python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    f.note = fmt::format("{} could not be run ({}); set EMPC_PYTHON to a Python 3 with matplotlib", f.python,
                         std::generic_category().message(err));
    return f;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    f.drawn = true;
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 3) {
    f.note = fmt::format("{} has no matplotlib/numpy (Debian: apt-get install python3-matplotlib)", f.python);
  } else if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    f.note = fmt::format("{} could not be run; set EMPC_PYTHON to a Python 3 with matplotlib", f.python);
  } else {
    f.failed = true;
    f.note = WIFEXITED(status) ? fmt::format("figures.py failed with exit status {}", WEXITSTATUS(status))
                               : fmt::format("figures.py was killed by signal {}", WTERMSIG(status));
  }
  return f;
}

std::string join_ints(const std::vector<int>& v) {
  std::vector<std::string> s;
  for (int x : v) s.push_back(std::to_string(x));
  return fmt::format("{}", fmt::join(s, ", "));
}

void print_summary(const Context& ctx, double seconds) {
  const json& s = ctx.summary;
  fmt::print("design of {} ({}), dt = {} s, written to {}\n", ctx.spec.name.empty() ? "(unnamed)" : ctx.spec.name,
             ctx.options.spec, ctx.spec.discrete.dt, ctx.dir.string());
  for (const auto& c : s["dlqr"]["cases"]) {
    const json& rise = c["metrics"]["rise_time"];
    fmt::print("  DLQR {}: overshoot {:.2f} %, rise {} s\n", c["label"].get<std::string>(),
               c["metrics"]["overshoot_percent"].get<double>(),
               rise.is_null() ? std::string("-") : fmt::format("{:.3g}", rise.get<double>()));
  }
  const auto& h = s["horizon"]["cases"];
  if (!h.empty())
    fmt::print("  unconstrained MPC (P = Q) gain distance to DLQR: N = 1 {:.3g}, N = 10 {:.3g}\n",
               h.front()["gain_distance"].get<double>(), h.back()["gain_distance"].get<double>());
  const auto& con = s["constraints"];
  if (!con["selected"].is_null()) {
    const auto& c = con["cases"][con["selected"].get<std::size_t>()];
    fmt::print("  constraints ({}, {}): DLQR {} violating samples, MPC {}\n", con["reference"].get<std::string>(),
               c["label"].get<std::string>(), c["dlqr"]["metrics"]["constraint_violations"].get<int>(),
               c["mpc_violations"].get<int>());
  } else {
    fmt::print("  constraints ({}): DLQR violates no limit with any of the tunings\n",
               con["reference"].get<std::string>());
  }
  for (const auto& c : s["explicit"]["cases"])
    fmt::print(
        "  explicit N = {}: {} regions (paper {}) in {:.2f} s, merged {}, sequential search worst case {:.0f} us for "
        "dt = {} ms\n",
        c["N"].get<int>(), c["regions"].get<long>(),
        c["paper_regions"].is_null() ? std::string("-") : c["paper_regions"].dump(), c["solve_seconds"].get<double>(),
        c["merge"]["regions_after"].get<long>(), c["real_time"]["sequential_worst_case_ns"].get<double>() * 1e-3,
        c["real_time"]["dt"].get<double>() * 1e3);
  long violations = 0, failures = 0;
  for (const auto& c : s["closed_loop"]["cases"])
    for (const auto& r : c["runs"])
      if (r["controller"] == "explicit") {
        violations += r["metrics"]["constraint_violations"].get<long>();
        failures += r["metrics"]["controller_failures"].get<long>();
      }
  fmt::print("  explicit closed loops ({} plant, {} sensor): {} violating samples, {} controller failures\n",
             s["closed_loop"]["plant"].get<std::string>(), s["closed_loop"]["sensor"].get<std::string>(), violations,
             failures);
  if (s.contains("offset_free")) {
    const auto& of = s["offset_free"];
    for (const auto& c : of["cases"]) {
      if (c["name"] != "step") continue;
      double standard = NAN, offset_free = NAN;
      long violations = 0;
      for (const auto& r : c["runs"]) {
        if (r["controller"] == "explicit") standard = r["final_error"].get<double>();
        if (r["controller"] == "offset_free") {
          offset_free = r["final_error"].get<double>();
          violations = r["metrics"]["constraint_violations"].get<long>();
        }
      }
      fmt::print(
          "  offset-free (N = {}, {} regions; {} plant with the model's errors of step 9): step error {:.3g} "
          "(explicit MPC {:.3g}), {} violating samples\n",
          of["N"].get<int>(), of["regions"].get<long>(), of["plant"]["kind"].get<std::string>(), offset_free, standard,
          violations);
    }
  }
  fmt::print("  {} files in {:.1f} s; report: {}\n", ctx.files.size(), seconds, ctx.path("report.md"));
}

int run_design(const Options& o) {
  const auto t_start = std::chrono::steady_clock::now();
  for (int N : o.horizons)
    if (N < 1 || N > 10) throw Error(fmt::format("--horizons: expected horizons between 1 and 10, got {}", N));
  if (o.horizons.empty()) throw Error("--horizons: expected at least one horizon");
  if (o.timing_samples < 1)
    throw Error(fmt::format("--timing-samples: expected a positive count, got {}", o.timing_samples));
  try {
    const sim::Reference ref = sim::Reference::parse(o.constraint_reference);
    if (ref.kind != sim::Reference::Kind::step) throw Error("expected a step (step:A[:T0])");
  } catch (const Error& e) {
    throw Error(fmt::format("--constraint-reference: {}", e.what()));
  }
  Context ctx;
  ctx.options = o;
  ctx.spec = io::load_spec(o.spec, o.sets);
  ctx.dir = o.output;
  std::error_code ec;
  std::filesystem::create_directories(ctx.dir, ec);
  if (ec || !std::filesystem::is_directory(ctx.dir))
    throw Error(fmt::format("{}: cannot create the output folder ({})", o.output,
                            ec ? ec.message() : "a file of that name exists"));

  struct Step {
    const char* key;
    std::string title;
    void (*run)(Context&);
  };
  const std::vector<Step> steps{
      {"model", "model and discretisation", step_model},
      {"dlqr", "DLQR tuning", step_dlqr},
      {"horizon", "horizon choice (unconstrained MPC, N = 1..10)", step_horizon},
      {"sampling_time", "sampling time", step_sampling},
      {"constraints", "constraints (online MPC against DLQR)", step_constraints},
      {"explicit", fmt::format("explicit MPC (N = {})", join_ints(o.horizons)), step_explicit},
      {"closed_loop", "closed loop with the explicit MPC (step, ramp, sine)", step_closed_loop},
      {"slice", "partition slice", step_slice},
      {"offset_free", "offset-free tracking (friction, mismatch and a load on the plant)", step_offset_free},
  };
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
  json timing = json::array();
  for (std::size_t k = 0; k < steps.size(); ++k) {
    std::fprintf(stderr, "[%zu/%zu] %s ...\n", k + 1, steps.size(), steps[k].title.c_str());
    std::fflush(stderr);
    const auto t0 = std::chrono::steady_clock::now();
    steps[k].run(ctx);
    timing.push_back({{"step", steps[k].key},
                      {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()}});
  }
  ctx.summary["steps"] = timing;
  ctx.summary["figures"] = {{"files", kFigures}, {"drawn", false}, {"note", "not drawn yet"}};
  ctx.summary["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  ctx.write("summary.json", ctx.summary.dump(2) + "\n");
  ctx.write("figures.py", figures_script());

  FigureOutcome fig;
  if (!o.no_figures) {
    std::fprintf(stderr, "[figures] %s %s ...\n", python_interpreter().c_str(), ctx.path("figures.py").c_str());
    std::fflush(stderr);
    const auto t0 = std::chrono::steady_clock::now();
    fig = draw_figures(ctx);
    ctx.summary["figures"]["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (!fig.drawn) std::fprintf(stderr, "empc: warning: figures not drawn: %s\n", fig.note.c_str());
  } else {
    fig.note = "not drawn (--no-figures)";
  }
  if (fig.drawn)
    for (const auto& f : kFigures) ctx.files.push_back(f);
  ctx.summary["figures"]["drawn"] = fig.drawn;
  ctx.summary["figures"]["python"] = fig.python;
  ctx.summary["figures"]["note"] = fig.drawn ? "" : fig.note;
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  ctx.summary["seconds"] = seconds;
  ctx.write("summary.json", ctx.summary.dump(2) + "\n");
  ctx.write("report.md", report_markdown(ctx));
  print_summary(ctx, seconds);
  return fig.failed ? 1 : 0;
}

const Command design_command(5, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<Options>();
  sub = app.add_subcommand("design", "Run the paper's design procedure on a spec and write a report to a folder");
  sub->add_option("spec", o->spec, "Problem spec (TOML)")->required();
  sub->add_option("-o,--output", o->output, "Folder to write (created when missing)")->required();
  sub->add_option("--horizons", o->horizons, "Explicit MPC horizons of step 6 (default: 4 5)")->delimiter(',');
  sub->add_option("--constraint-reference", o->constraint_reference,
                  "Step of step 5, large enough for the DLQR to violate a limit")
      ->capture_default_str();
  sub->add_option("--timing-samples", o->timing_samples, "Random parameters per evaluation timing (step 6)")
      ->capture_default_str();
  sub->add_flag("--no-figures", o->no_figures, "Skip drawing the PNG figures (figures.py is still written)");
  sub->add_option("--set", o->sets, "Override a spec entry: KEY=VALUE (TOML dotted key and value)");
  return [o] { return run_design(*o); };
});

}  // namespace
}  // namespace empc::cli::design
