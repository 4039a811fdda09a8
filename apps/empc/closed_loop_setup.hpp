#pragma once
// Helpers shared by the commands that close the loop (`empc simulate`, `empc run`): the controller
// named on the command line and the metrics as JSON.
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "empc/explicit/solution_file.hpp"
#include "empc/io/spec.hpp"
#include "empc/sim/closed_loop.hpp"
#include "empc/sim/controller.hpp"

namespace empc::cli {

/// A metric for the text report: "{:.4g}" and the unit, or "-" when it is undefined (not finite, e.g.
/// the settling time of a run that never settles).
std::string metric_text(double value, const std::string& unit = "");

/// Exit status of a closed-loop command whose run failed (a controller failure or a hard-limit
/// violation) and was not accepted with --accept-failures.
inline constexpr int kLoopFailed = 1;

/// Warns on stderr about the run's controller failures and hard-limit violations (the count, the first
/// time and the worst limits by name; soft-limit excesses as a note) and returns its exit status:
/// kLoopFailed when the loop failed and `accept` is false, else 0.
int closed_loop_status(const sim::Metrics& m, const std::string& controller, bool accept);

/// The explicit solution of the spec for `--controller explicit`: read from `solution_path`, or (empty
/// path) solved now with the spec's time and region limits; an incomplete solve prints a warning on
/// stderr.
explicit_::SolutionFile explicit_solution(const io::Spec& spec, const std::string& solution_path);

/// The controller `kind` (lqr, mpc or explicit) of the spec; explicit uses explicit_solution().
std::unique_ptr<sim::Controller> make_controller(const io::Spec& spec, const std::string& kind,
                                                 const std::string& solution_path);

}  // namespace empc::cli
