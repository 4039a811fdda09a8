// empc run: the closed loop of a spec in real time (fixed-rate loop with absolute deadlines) against
// the simulated plant; reports the controller's compute time, the period jitter and deadline misses.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <sched.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "closed_loop_setup.hpp"
#include "io/result_json.hpp"
#include "command.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/core/text.hpp"
#include "empc/io/setup.hpp"
#include "empc/io/spec.hpp"
#include "empc/sim/realtime.hpp"

namespace empc::cli {

double parse_number(const std::string& option, const std::string& text) {
  double v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data() + (!text.empty() && text[0] == '+' ? 1 : 0), end, v);
  if (text.empty() || ec != std::errc() || p != end) throw Error(fmt::format("{}: '{}' is not a number", option, text));
  if (!std::isfinite(v)) throw Error(fmt::format("{}: must be finite, got {}", option, text));
  return v;
}

double parse_positive(const std::string& option, const std::string& text, const char* unit) {
  const double v = parse_number(option, text);
  if (v <= 0) throw Error(fmt::format("{}: must be positive [{}], got {}", option, unit, text));
  return v;
}

namespace {

using json = nlohmann::ordered_json;

/// Traces of runs up to this many periods are kept by default (about 250 B per period); longer runs
/// keep one only with -o.
constexpr long kTraceByDefault = 1'000'000;

struct RunOptions {
  std::string spec, controller = "lqr", solution, reference, plant, sensor, output, locate;
  std::string period, duration, priority = "80", cpu;
  bool no_mlock = false, json = false, accept_failures = false;
  std::vector<std::string> sets;
};

int parse_int(const std::string& option, const std::string& text, int lo, int hi, const char* what) {
  int v = 0;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, v);
  if (text.empty() || ec != std::errc() || p != end || v < lo || v > hi)
    throw Error(fmt::format("{}: expected {}, got '{}'", option, what, text));
  return v;
}

void check_member(const std::string& option, const std::string& value, const std::vector<std::string>& allowed) {
  for (const auto& a : allowed)
    if (value == a) return;
  std::string list;
  for (std::size_t i = 0; i < allowed.size(); ++i)
    list.append(i == 0 ? "" : (i + 1 == allowed.size() ? " or " : ", ")).append(allowed[i]);
  const std::string hint = closest_match(value, allowed);
  throw Error(fmt::format("{}: '{}' is not one of {}{}", option, value, list,
                          hint.empty() ? "" : fmt::format(" (did you mean '{}'?)", hint)));
}

json stats_json(const sim::TickTimeReport& s, bool with_mean = true) {
  json j{{"samples", s.samples}, {"min", s.min_ns}, {"median", s.median_ns}, {"p99", s.p99_ns}, {"max", s.max_ns}};
  if (with_mean) j["mean"] = s.mean_ns;
  return j;
}

json scheduling_json(const sim::SchedulingReport& s) {
  auto text_or_null = [](const std::string& t) { return t.empty() ? json(nullptr) : json(t); };
  return json{{"policy", s.policy},
              {"priority", s.priority},
              {"priority_error", text_or_null(s.priority_error)},
              {"memory_locked", s.memory_locked},
              {"memory_lock_error", text_or_null(s.memory_lock_error)},
              {"cpu", s.cpu < 0 ? json(nullptr) : json(s.cpu)},
              {"cpu_error", text_or_null(s.cpu_error)},
              {"timer_slack_ns", s.timer_slack_ns}};
}

std::string scheduling_text(const sim::SchedulingReport& s, const RunOptions& o, int priority, int cpu) {
  std::string t = s.policy == "SCHED_FIFO" ? fmt::format("SCHED_FIFO priority {}", s.priority) : s.policy;
  if (!s.priority_error.empty()) t += fmt::format(" (SCHED_FIFO priority {} refused: {})", priority, s.priority_error);
  if (s.memory_locked) {
    t += ", memory locked";
  } else if (!s.memory_lock_error.empty()) {
    t += fmt::format(", memory not locked ({})", s.memory_lock_error);
  } else if (o.no_mlock) {
    t += ", memory not locked (--no-mlock)";
  }
  if (s.cpu >= 0) {
    t += fmt::format(", pinned to CPU {}", s.cpu);
  } else if (!s.cpu_error.empty()) {
    t += fmt::format(", not pinned to CPU {} ({})", cpu, s.cpu_error);
  }
  return t;
}

void print_progress(const sim::RealtimeProgress& p) {
  const bool tty = ::isatty(2) != 0;
  std::fprintf(stderr, "%srun: %ld of %ld periods, %ld deadline misses, %.0f s%s", tty ? "\r" : "", p.release,
               p.periods, p.deadline_misses, p.elapsed, tty ? "" : "\n");
  std::fflush(stderr);
}

std::string us(double ns) { return fmt::format("{:10.3f}", ns * 1e-3); }

int run_run(const RunOptions& o) {
  // Options first, so that a bad option is reported before the spec is read or solved.
  check_member("--controller", o.controller, {"lqr", "mpc", "explicit"});
  if (!o.plant.empty()) check_member("--plant", o.plant, {"linear", "nonlinear"});
  if (!o.sensor.empty()) check_member("--sensor", o.sensor, {"ideal", "encoder"});
  if (!o.solution.empty() && o.controller != "explicit")
    throw Error(fmt::format("--solution: only used with --controller explicit (got --controller {})", o.controller));
  if (!o.locate.empty()) {
    check_member("--locate", o.locate, {"walk", "sequential"});
    if (o.controller != "explicit")
      throw Error(fmt::format("--locate: only used with --controller explicit (got --controller {})", o.controller));
  }
  const std::string locate = o.locate.empty() ? "walk" : o.locate;
  const double period_option = o.period.empty() ? 0.0 : parse_positive("--period", o.period, "s");
  const double duration_option = o.duration.empty() ? 0.0 : parse_positive("--duration", o.duration, "s");
  const int priority = parse_int("--priority", o.priority, 0, 99, "a SCHED_FIFO priority between 0 (none) and 99");
  const int cpu = o.cpu.empty() ? -1 : parse_int("--cpu", o.cpu, 0, CPU_SETSIZE - 1, "a CPU number");

  // The spec at the period: --period resamples the model (and so every controller designed from it).
  io::Spec spec = io::load_spec(o.spec, o.sets);
  const double period = period_option > 0 ? period_option : spec.discrete.dt;
  const double duration = duration_option > 0 ? duration_option : spec.simulation.duration;
  const double ratio = duration / period;
  if (ratio > static_cast<double>(sim::kMaxRealtimePeriods))
    throw Error(fmt::format("--duration / --period = {} / {} = {:.0f} periods; at most 10^7 are accepted",
                            format_double(duration), format_double(period), ratio));
  if (std::lround(ratio) < 1)
    throw Error(fmt::format("--duration {} s is shorter than one period ({} s)", format_double(duration),
                            format_double(period)));
  if (std::abs(period - spec.discrete.dt) > 1e-12 * period) {
    if (!spec.has_continuous)
      throw Error(
          fmt::format("--period {} s differs from the sampling time {} s of {}, whose model is given "
                      "discrete: it cannot be resampled",
                      o.period, spec.discrete.dt, o.spec));
    auto sets = o.sets;
    sets.push_back("model.dt=" + format_double(period));
    spec = io::load_spec(o.spec, sets);
  }
  spec.simulation.duration = duration;
  if (!o.reference.empty()) spec.simulation.reference = o.reference;
  const sim::Reference ref = sim::Reference::parse(spec.simulation.reference);
  const std::string plant_kind = o.plant.empty() ? spec.simulation.plant : o.plant;
  const std::string sensor_kind = o.sensor.empty() ? spec.simulation.sensor : o.sensor;
  auto plant = io::make_plant(spec, plant_kind);
  auto sensor = io::make_sensor(spec, sensor_kind);

  std::unique_ptr<sim::Controller> controller;
  long regions = -1;
  if (o.controller == "explicit") {
    const explicit_::SolutionFile file = explicit_solution(spec, o.solution);
    regions = static_cast<long>(file.solution.regions.size());
    auto explicit_mpc = io::make_explicit_mpc(file);
    if (locate == "sequential") explicit_mpc->set_point_location(sim::ExplicitMpcController::PointLocation::sequential);
    controller = io::with_failure_policy(spec, std::move(explicit_mpc));
  } else {
    controller = make_controller(spec, o.controller, "");
  }

  sim::SimulationSettings settings = io::simulation_settings(spec);
  sim::RealtimeSettings rt;
  rt.priority = priority;
  rt.lock_memory = !o.no_mlock;
  rt.cpu = cpu;
  rt.record_trace = !o.output.empty() || std::lround(ratio) <= kTraceByDefault;
  const bool show_progress = duration > 1.0;
  if (show_progress) rt.progress = print_progress;
  const sim::RealtimeReport rep =
      sim::run_realtime(*plant, *sensor, *controller, ref, io::tracked_count(spec), settings, rt);
  if (show_progress && ::isatty(2)) std::fputc('\n', stderr);

  if (!o.output.empty()) rep.write_csv(o.output, spec.mpc.state_names, spec.mpc.output_names);
  const bool has_metrics = rep.trace_recorded;
  sim::Metrics metrics;
  if (has_metrics) metrics = sim::compute_metrics(rep.trace, io::metric_settings(spec));

  if (o.json) {
    json j{{"spec", o.spec},
           {"controller", controller->name()},
           {"regions", regions >= 0 ? json(regions) : json(nullptr)},
           {"point_location", regions >= 0 ? json(locate) : json(nullptr)},
           {"plant", plant_kind},
           {"sensor", sensor_kind},
           {"reference", ref.to_string()},
           {"period", rep.period},
           {"duration", rep.duration},
           {"horizon", spec.mpc.horizon},
           {"periods", rep.periods},
           {"ticks", rep.ticks},
           {"deadline_misses", rep.deadline_misses},
           {"late_wakeups", rep.late_wakeups},
           {"skipped_periods", rep.skipped_periods},
           {"compute_ns", stats_json(rep.compute)},
           {"plant_ns", stats_json(rep.plant)},
           {"work_ns", stats_json(rep.work)},
           {"latency_ns", stats_json(rep.latency)},
           {"interval_ns", stats_json(rep.interval)},
           {"compute_budget", rep.compute_budget},
           {"work_budget", rep.work_budget},
           {"scheduling", scheduling_json(rep.scheduling)},
           {"metrics", has_metrics ? io::to_json(metrics) : json(nullptr)}};
    std::cout << j.dump(2) << "\n";
    return has_metrics ? closed_loop_status(metrics, controller->name(), o.accept_failures) : 0;
  }
  const std::string name = regions >= 0 ? fmt::format("explicit ({} regions, {})", regions,
                                                      locate == "walk" ? "neighbour walk" : "sequential search")
                                        : controller->name();
  fmt::print("{} on the {} plant ({} sensor), reference {}{}\n", name, plant_kind, sensor_kind, ref.to_string(),
             o.controller == "lqr" ? "" : fmt::format(", horizon {}", spec.mpc.horizon));
  fmt::print(
      "  period {} s for {} s: {} of {} periods served, {} deadline misses ({} late wake-ups), {} periods "
      "skipped\n",
      format_double(rep.period), format_double(rep.duration), rep.ticks, rep.periods, rep.deadline_misses,
      rep.late_wakeups, rep.skipped_periods);
  fmt::print("  scheduling       {}\n", scheduling_text(rep.scheduling, o, priority, cpu));
  fmt::print("  [us]                 median        p99        max       mean\n");
  const auto row = [](const char* what, const sim::TickTimeReport& s) {
    fmt::print("  {:<17}{}{}{}{}\n", what, us(s.median_ns), us(s.p99_ns), us(s.max_ns), us(s.mean_ns));
  };
  row("compute", rep.compute);
  row("plant step", rep.plant);
  row("tick work", rep.work);
  row("wake-up latency", rep.latency);
  fmt::print("  tick interval    min {:.3f} us, max {:.3f} us (period {:.3f} us)\n", rep.interval.min_ns * 1e-3,
             rep.interval.max_ns * 1e-3, rep.period * 1e6);
  fmt::print("  budget used      max compute {:.3g} % of the period, max tick work {:.3g} %\n",
             100 * rep.compute_budget, 100 * rep.work_budget);
  if (has_metrics) {
    fmt::print("  closed loop      tracking RMS {}, violations {} hard (max {:.3g}), {} soft, controller fails {}\n",
               metric_text(metrics.tracking_rms), metrics.constraint_violations, metrics.max_violation,
               metrics.soft_violations, metrics.controller_failures);
    fmt::print("                   rise {}, settling {}, overshoot {}, max |u| {}\n",
               metric_text(metrics.rise_time, "s"), metric_text(metrics.settling_time, "s"),
               metric_text(metrics.overshoot_percent, "%"), metric_text(metrics.max_abs_u));
  } else {
    fmt::print("  closed loop      not recorded (more than {} periods; -o keeps the trace)\n", kTraceByDefault);
  }
  return has_metrics ? closed_loop_status(metrics, controller->name(), o.accept_failures) : 0;
}

const Command run_command(15, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<RunOptions>();
  sub = app.add_subcommand("run", "Run the closed loop in real time and report compute time, jitter, misses");
  sub->add_option("spec", o->spec, "Problem spec (TOML)")->required();
  sub->add_option("--controller", o->controller, "lqr, mpc (online QP) or explicit (default lqr)");
  sub->add_option("--solution", o->solution, "Solution file for --controller explicit (default: solve now)");
  sub->add_option("--locate", o->locate,
                  "Point location of --controller explicit: walk (from the previous region, default) or sequential");
  sub->add_option("--period", o->period, "Control period [s] (default: the spec's model.dt; resamples the model)");
  sub->add_option("--duration", o->duration, "Run time [s] (default: the spec's simulation.duration)");
  sub->add_option("--reference", o->reference, "step:A[:T0], ramp:SLOPE[:T0[:LIMIT]] or sine:A:FREQ[:T0]");
  sub->add_option("--plant", o->plant, "linear or nonlinear");
  sub->add_option("--sensor", o->sensor, "ideal or encoder");
  sub->add_option("--priority", o->priority, "SCHED_FIFO priority to try, 1..99; 0: stay SCHED_OTHER (default 80)");
  sub->add_flag("--no-mlock", o->no_mlock, "Do not try to lock the process's memory (mlockall)");
  sub->add_option("--cpu", o->cpu, "Pin the loop to this CPU");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->add_flag("--accept-failures", o->accept_failures,
                "Exit 0 even when the controller failed or a hard limit was exceeded (default: exit 1)");
  sub->add_option("-o,--output", o->output, "Write the trace with per-tick timings as CSV");
  sub->add_option("--set", o->sets, "Override a spec entry: KEY=VALUE (TOML dotted key and value)");
  return [o] { return run_run(*o); };
});

}  // namespace
}  // namespace empc::cli
