// empc solve: the explicit solution (mpQP) of a spec or of an mpQP file.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/core/system_memory.hpp"
#include <unistd.h>

#include "empc/explicit/solution_file.hpp"
#include "empc/mpc/fingerprint.hpp"
#include "empc/io/mpqp_json.hpp"
#include "empc/io/setup.hpp"
#include "empc/io/spec.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::cli {
namespace {

using json = nlohmann::ordered_json;

struct SolveOptions {
  std::string input, output, format;
  bool json = false;
  double time_limit = -1;
  long region_limit = -1;
  double memory_limit = -1;  // GiB (-1: the spec's, or the default)
  int threads = 0;
  std::vector<std::string> sets;
};

bool stopped_at_limit(mpqp::MpqpStatus s) {
  return s == mpqp::MpqpStatus::time_limit || s == mpqp::MpqpStatus::region_limit ||
         s == mpqp::MpqpStatus::memory_limit;
}

int run_solve(const SolveOptions& o) {
  // The format is checked before the solve, which may take long.
  const auto format = solution_format_option(o.format, o.output);
  explicit_::SolutionFile file;
  Index terminal_rows = 0;
  int terminal_steps = -1;
  json disturbance = nullptr;  // the offset-free model of a spec, when it has one
  mpqp::MpqpSettings settings;
  settings.threads = o.threads;
  // Progress on stderr for long solves: one line, rewritten in place on a terminal.
  bool progress_shown = false;
  settings.progress = [&](long r, long p, double s) {
    progress_shown = true;
    progress_line(r, p, s);
  };
  const bool is_json = o.input.ends_with(".json");
  if (is_json && !o.sets.empty()) throw Error("--set applies to TOML specs, not to mpQP files");
  if (is_json) {
    const mpc::ParametricQp qp = io::read_mpqp_json(o.input);
    if (o.time_limit >= 0) settings.time_limit = o.time_limit;
    if (o.region_limit >= 0) settings.region_limit = o.region_limit;
    if (o.memory_limit >= 0) settings.memory_limit = gib_bytes(o.memory_limit);
    file.solution = mpqp::solve_mpqp(qp, settings);
    file.kind = "mpqp";
    file.source = o.input;
    file.name = qp.name;
    file.problem = mpc::fingerprint(qp);
    file.n_output = qp.n();
    for (Index i = 0; i < qp.n(); ++i) file.output_names.push_back(fmt::format("z{}", i + 1));
  } else {
    const io::Spec spec = io::load_spec(o.input, o.sets);
    settings.time_limit = o.time_limit >= 0 ? o.time_limit : spec.explicit_solver.time_limit;
    settings.region_limit = o.region_limit >= 0 ? o.region_limit : spec.explicit_solver.region_limit;
    settings.memory_limit = gib_bytes(o.memory_limit >= 0 ? o.memory_limit : spec.explicit_solver.memory_limit);
    const auto cm = mpc::condense(spec.mpc);
    file = io::solution_file_for(spec, cm, mpqp::solve_mpqp(cm.qp, settings));
    terminal_rows = cm.terminal_set_rows;
    terminal_steps = cm.terminal_set_steps;
    if (!file.observer.empty()) {
      const auto& c = spec.disturbance_check;
      disturbance = json{{"kind", spec.mpc.disturbance},
                         {"nd", cm.layout.nd},
                         {"rank", c.rank},
                         {"rank_required", c.required},
                         {"observer_error_radius", file.observer.error_radius()}};
    }
  }
  if (progress_shown && ::isatty(2)) std::fputc('\n', stderr);
  const json terminal_set =
      terminal_rows > 0 ? json{{"rows", terminal_rows}, {"steps", terminal_steps}} : json(nullptr);
  const auto& s = file.solution;
  if (!o.output.empty()) explicit_::save_solution(o.output, file, format);
  const auto& d = s.diagnostics;
  if (o.json) {
    json j{{"status", std::string(mpqp::to_string(s.status))},
           {"regions", d.regions},
           {"seconds", d.seconds},
           {"regions_per_second", d.seconds > 0 ? static_cast<double>(d.regions) / d.seconds : 0.0},
           {"parameter_names", s.parameter_names},
           {"n", s.n},
           {"m", s.m},
           {"p", s.p}};
    for (const auto& c : mpqp::kReportCounters)
      if (c.member != &mpqp::MpqpReport::regions) j[c.name] = d.*c.member;
    j["terminal_set"] = terminal_set;
    j["disturbance"] = disturbance;
    j["output"] = o.output;
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("{}: {} regions in {:.3f} s ({:.0f} regions/s), n = {}, m = {}, p = {}\n", mpqp::to_string(s.status),
               d.regions, d.seconds, d.seconds > 0 ? static_cast<double>(d.regions) / d.seconds : 0.0, s.n, s.m, s.p);
    fmt::print(
        "  active sets tried {}, accepted {}, lower-dimensional {}, LICQ violations {}, weakly active {}, "
        "equivalent bases {}, LPs {}, LDPs {}\n",
        d.active_sets_tried, d.active_sets_accepted, d.lower_dimensional, d.licq_violations, d.weakly_active,
        d.equivalent_bases, d.lps_solved, d.ldps_solved);
    if (terminal_rows > 0)
      fmt::print("  terminal set: the LQR's admissible set, {} rows (determined after {} steps)\n", terminal_rows,
                 terminal_steps);
    if (!disturbance.is_null())
      fmt::print(
          "  offset-free: {} disturbance, {} entr{} of the parameter (d), rank [A - I, Bd; C, Cd] = {} of {}, the "
          "observer's error radius {:.3g}\n",
          disturbance["kind"].get<std::string>(), disturbance["nd"].get<long>(),
          disturbance["nd"].get<long>() == 1 ? "y" : "ies", disturbance["rank"].get<long>(),
          disturbance["rank_required"].get<long>(), disturbance["observer_error_radius"].get<double>());
    if (!o.output.empty()) fmt::print("  written to {}\n", o.output);
  }
  if (s.status == mpqp::MpqpStatus::no_feasible_parameter)
    fmt::print(stderr, "empc: {}: no parameter of the region of interest admits a feasible solution (status {})\n",
               o.input, mpqp::to_string(s.status));
  else if (s.status == mpqp::MpqpStatus::numerical_error && d.non_finite_laws == 0)
    fmt::print(stderr,
               "empc: {}: no region was found although parameters of the region of interest are feasible: the "
               "exploration failed numerically (status {})\n",
               o.input, mpqp::to_string(s.status));
  else if (s.status == mpqp::MpqpStatus::numerical_error)
    fmt::print(stderr,
               "empc: {}: {} region(s) had a law or description that is not finite and were not stored: the "
               "partition may be incomplete (status {})\n",
               o.input, d.non_finite_laws, mpqp::to_string(s.status));
  else if (stopped_at_limit(s.status))
    fmt::print(stderr, "empc: {}: stopped at the {}: the partition is incomplete ({} regions)\n", o.input,
               s.status == mpqp::MpqpStatus::time_limit     ? "time limit"
               : s.status == mpqp::MpqpStatus::region_limit ? "region limit"
                                                            : "memory limit (--memory-limit, explicit.memory_limit)",
               d.regions);
  return mpqp::complete(s.status) || stopped_at_limit(s.status) ? 0 : 1;
}

const Command solve_command(30, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<SolveOptions>();
  sub = app.add_subcommand("solve", "Solve the explicit MPC (mpQP) of a spec or of an mpQP JSON file");
  sub->add_option("input", o->input, "Problem spec (TOML) or mpQP file (JSON)")->required();
  sub->add_option("-o,--output", o->output, "Solution file to write");
  sub->add_option("--format", o->format,
                  "Solution file format: binary or json (default: json for a name ending in .json, binary otherwise)");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->add_option("--time-limit", o->time_limit, "Seconds (0: none)")->check(CLI::NonNegativeNumber);
  sub->add_option("--region-limit", o->region_limit, "Regions (0: none)")->check(CLI::NonNegativeNumber);
  sub->add_option("--memory-limit", o->memory_limit,
                  "GiB the exploration may hold (default: the spec's explicit.memory_limit; 0: half the memory "
                  "usable by the process)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--threads", o->threads, "Worker threads (0: one per hardware thread); the result is the same")
      ->check(CLI::Range(0, 64));
  sub->add_option("--set", o->sets, "Override a spec entry: KEY=VALUE");
  return [o] { return run_solve(*o); };
});

}  // namespace
}  // namespace empc::cli
