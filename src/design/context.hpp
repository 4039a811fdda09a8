#pragma once
// What the steps of the design procedure share (internal to src/design): the settings, the spec, the
// output folder and the summary being built, and the helpers of several steps. The steps live in
// steps.cpp (1-5), explicit_law.cpp (6), closed_loop.cpp (7), slice.cpp (8) and offset_free.cpp (9);
// report.cpp writes the report and design.cpp runs them.
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "empc/design/design.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/io/spec.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/sim/closed_loop.hpp"
#include "io/result_json.hpp"

namespace empc::design {

using json = nlohmann::ordered_json;

/// One explicit law of step 6, used again by steps 7 and 8.
struct ExplicitLaw {
  int horizon = 0;
  io::Spec spec;                 ///< the spec at this horizon
  explicit_::SolutionFile file;  ///< the mpQP solution
  explicit_::ExplicitController law;
};

/// What the steps share: the spec, the output folder, the summary being built.
struct Context {
  DesignSettings settings;
  io::Spec spec;
  std::filesystem::path dir;
  json summary = json::object();
  std::vector<ExplicitLaw> laws;
  /// The first tuning of step 5 whose DLQR violates a limit (empty Q: none); step 7 uses it.
  Matrix violating_Q;
  std::string violating_label, violating_role;
  std::vector<std::string> files;  ///< every file written, relative to dir

  std::string path(const std::string& name) const { return (dir / name).string(); }
  /// Writes `text` to DIR/name atomically and records it (once).
  void write(const std::string& name, std::string_view text);
  /// Writes a trace as CSV to DIR/name atomically and records it.
  void write_trace(const std::string& name, const sim::Trace& trace);
};

/// A closed-loop run: its trace and metrics.
struct Run {
  sim::Trace trace;
  sim::Metrics metrics;
};

/// Runs the loop of `spec` (its discrete model and dt) with the given plant/sensor kinds.
/// `saturate`: clamp the input to the spec's [u_min, u_max]. Metrics count the violations of the
/// limits of `limits` (the original spec). The plant is the nominal one (the paper's steps): the
/// spec's friction, mismatch and input disturbance act only with `plant_effects` (step 9).
Run run_loop(const io::Spec& spec, const io::Spec& limits, sim::Controller& controller, const std::string& reference,
             double duration, const std::string& plant, const std::string& sensor, bool saturate,
             bool plant_effects = false);

/// The closed-loop metrics as JSON (io::to_json).
inline json metrics_json(const sim::Metrics& m) { return io::to_json(m); }
/// Samples of `trace` beyond each limit of `limits` (per output name, "u" and "du").
json violation_breakdown(const io::Spec& limits, const sim::Trace& trace);
/// Median and maximum controller compute time of a trace [ns].
json compute_times(const sim::Trace& trace);
/// JSON number, or null when not finite.
json number(double x);
json complex_json(const Eigen::VectorXcd& v);
/// Label of a weight matrix: "diag(10, 1, 1, 1)" when diagonal.
std::string matrix_label(const Matrix& m);
/// The spec with its model resampled at dt (needs the continuous model).
io::Spec resampled(const io::Spec& spec, double dt);
/// The spec's MPC without any constraint (unconstrained MPC), terminal weight `P` (empty: DARE).
io::Spec unconstrained(const io::Spec& spec, int horizon, const Matrix& P);

// The steps, in order. Each adds its section to ctx.summary.
void step_model(Context& ctx);
void step_dlqr(Context& ctx);
void step_horizon(Context& ctx);
void step_sampling(Context& ctx);
void step_constraints(Context& ctx);
void step_explicit(Context& ctx);
/// The flash a 128 KiB target has for a controller's tables (step 6 compares both laws' against it).
inline constexpr std::size_t kTargetBytes = 128 * 1024;
/// Step 6: the float tables that codegen emits for the explicit law of L (clamps, the point-symmetric
/// half when odd, its search tree) and for the online MPC of cm, against kTargetBytes (target_size.cpp).
json target_size_json(const ExplicitLaw& L, const mpc::CondensedMpc& cm);
void step_closed_loop(Context& ctx);
void step_slice(Context& ctx);
void step_offset_free(Context& ctx);

/// The report (Markdown) from the summary.
std::string report_markdown(const Context& ctx);

}  // namespace empc::design
