// empc simulate: the closed loop of a spec, with its step metrics.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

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
#include "empc/explicit/solution_file.hpp"
#include "empc/io/setup.hpp"
#include "empc/io/spec.hpp"
#include "empc/sim/closed_loop.hpp"

namespace empc::cli {
namespace {

using json = nlohmann::ordered_json;

struct SimulateOptions {
  std::string spec, controller = "lqr", reference, plant, sensor, output, solution, duration;
  bool json = false;
  bool accept_failures = false;
  std::vector<std::string> sets;
};

int run_simulate(const SimulateOptions& o) {
  io::Spec spec = io::load_spec(o.spec, o.sets);
  if (!o.reference.empty()) spec.simulation.reference = o.reference;
  if (!o.duration.empty()) {
    const double duration = parse_positive("--duration", o.duration, "s");
    if (duration / spec.discrete.dt > 1e7)
      throw Error(fmt::format("--duration: {} s is more than 10^7 steps of {} s", o.duration, spec.discrete.dt));
    spec.simulation.duration = duration;
  }
  const sim::Reference ref = sim::Reference::parse(spec.simulation.reference);
  const std::string plant_kind = o.plant.empty() ? spec.simulation.plant : o.plant;
  const std::string sensor_kind = o.sensor.empty() ? spec.simulation.sensor : o.sensor;
  auto plant = io::make_plant(spec, plant_kind);
  auto sensor = io::make_sensor(spec, sensor_kind);
  const auto controller = make_controller(spec, o.controller, o.solution);
  const auto settings = io::simulation_settings(spec);
  const sim::Trace trace = sim::simulate(*plant, *sensor, *controller, ref, io::tracked_count(spec), settings);
  const sim::MetricSettings limits = io::metric_settings(spec);
  const sim::Metrics metrics = sim::compute_metrics(trace, limits);
  if (!o.output.empty()) trace.write_csv(o.output, spec.mpc.state_names, spec.mpc.output_names, &limits);
  if (o.json) {
    json j{{"spec", o.spec},
           {"controller", controller->name()},
           {"plant", plant_kind},
           {"sensor", sensor_kind},
           {"reference", ref.to_string()},
           {"dt", spec.discrete.dt},
           {"duration", spec.simulation.duration},
           {"horizon", spec.mpc.horizon},
           {"metrics", io::to_json(metrics)}};
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("{} on the {} plant ({} sensor), reference {}, {} s at dt = {} s{}\n", controller->name(), plant_kind,
               sensor_kind, ref.to_string(), spec.simulation.duration, spec.discrete.dt,
               o.controller == "lqr" ? "" : fmt::format(", horizon {}", spec.mpc.horizon));
    fmt::print("  rise time        {}\n  settling time    {}\n  overshoot        {}\n",
               metric_text(metrics.rise_time, "s"), metric_text(metrics.settling_time, "s"),
               metric_text(metrics.overshoot_percent, "%"));
    if (spec.flexible_joint) fmt::print("  peak |alpha|     {}\n", metric_text(metrics.peak_abs_alpha, "rad"));
    fmt::print("  max |u|          {}\n  max |du|         {}\n", metric_text(metrics.max_abs_u),
               metric_text(metrics.max_abs_du));
    fmt::print("  violations       {} hard (max {:.3g}), {} soft (max {:.3g})\n", metrics.constraint_violations,
               metrics.max_violation, metrics.soft_violations, metrics.max_soft_violation);
    for (const auto& l : metrics.limits)
      fmt::print("    {:<20} {}{} samples{}\n", l.name, l.soft ? "soft, " : "", l.count,
                 l.count > 0 ? fmt::format(", max excess {:.3g}, first at {:.4g} s", l.max_excess, l.first_time) : "");
    fmt::print("  tracking RMS     {}\n  controller fails {}{}\n", metric_text(metrics.tracking_rms),
               metrics.controller_failures,
               metrics.controller_failures > 0 ? fmt::format(" (first at {:.4g} s)", metrics.first_failure_time) : "");
  }
  return closed_loop_status(metrics, controller->name(), o.accept_failures);
}

const Command simulate_command(10, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<SimulateOptions>();
  sub = app.add_subcommand("simulate", "Simulate the closed loop of a spec and print the step metrics");
  sub->add_option("spec", o->spec, "Problem spec (TOML)")->required();
  sub->add_option("--controller", o->controller, "lqr, mpc (online QP) or explicit")
      ->check(CLI::IsMember({"lqr", "mpc", "explicit"}));
  sub->add_option("--solution", o->solution, "Solution file for --controller explicit (default: solve now)");
  sub->add_option("--reference", o->reference, "step:A[:T0], ramp:SLOPE[:T0[:LIMIT]] or sine:A:FREQ[:T0]");
  sub->add_option("--plant", o->plant, "linear or nonlinear")->check(CLI::IsMember({"linear", "nonlinear"}));
  sub->add_option("--sensor", o->sensor, "ideal or encoder")->check(CLI::IsMember({"ideal", "encoder"}));
  sub->add_option("--duration", o->duration, "Simulated time [s] (default: the spec's simulation.duration)");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->add_flag("--accept-failures", o->accept_failures,
                "Exit 0 even when the controller failed or a hard limit was exceeded (default: exit 1)");
  sub->add_option("-o,--output", o->output, "Write the trace as CSV");
  sub->add_option("--set", o->sets, "Override a spec entry: KEY=VALUE (TOML dotted key and value)");
  return [o] { return run_simulate(*o); };
});

}  // namespace
}  // namespace empc::cli
