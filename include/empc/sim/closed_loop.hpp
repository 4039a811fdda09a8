#pragma once
// The closed loop: plant, sensor, controller, reference, input saturation; traces and metrics.
#include <cmath>
#include <string>
#include <vector>

#include "empc/sim/controller.hpp"
#include "empc/sim/plant.hpp"
#include "empc/sim/reference.hpp"
#include "empc/sim/sensors.hpp"

namespace empc::sim {

struct SimulationSettings {
  double duration = 3.0;  ///< [s]
  double dt = 0.02;       ///< control period [s]
  Vector x0;              ///< initial state (empty: zeros)
  Vector u0;              ///< input applied before t = 0 (u_prev of the first step; empty: zeros)
  Vector u_min, u_max;    ///< actuator saturation (empty: none)
  Matrix C;               ///< output map y = C x for the trace (empty: identity)
  void validate(Index nx, Index nu) const;
};

struct MetricSettings;

/// One row per control step k (t_k = k dt), k = 0 .. K, the last row without input: t, x, x_hat, y
/// and r have K + 1 entries, u, status and compute_ns have K (= steps()).
struct Trace {
  Vector u0;  ///< input applied before t = 0 (u_prev of step 0: du_0 = u_0 - u0)
  std::vector<double> t;
  std::vector<Vector> x;           ///< true state at t_k
  std::vector<Vector> x_hat;       ///< estimate given to the controller
  std::vector<Vector> y;           ///< outputs C x
  std::vector<Vector> u;           ///< input applied on [t_k, t_k+1) (after saturation)
  std::vector<double> r;           ///< reference of the tracked output at t_k
  std::vector<int> status;         ///< ControlStatus of each step
  std::vector<double> compute_ns;  ///< controller compute time per step
  /// The controller's disturbance estimate per step (offset-free MPC; empty when it makes none).
  std::vector<Vector> d_hat;

  std::size_t steps() const { return u.size(); }
  /// Writes t, <state names>, xhat_<state names>, y_<output names>, u0.., r, status (and dhat0..
  /// when the trace has disturbance estimates) as CSV
  /// (atomically), the columns of RealtimeReport::write_csv. Names default to x0.. and y0.. (then
  /// without the prefix y_). The last row (t_K) leaves
  /// the u and status columns empty. With `limits`, three more columns: the row's largest excess over
  /// a hard and over a soft limit (0: none) and the names of the limits it exceeds, ';'-separated (as
  /// compute_metrics counts them).
  void write_csv(const std::string& path, const std::vector<std::string>& state_names = {},
                 const std::vector<std::string>& output_names = {}, const MetricSettings* limits = nullptr) const;
};

/// Runs the loop from t = 0 to duration. The reference is the same for every tracked output entry
/// (r has the controller's number of tracked outputs, `nr`).
Trace simulate(Plant& plant, Sensor& sensor, Controller& controller, const Reference& reference, Index nr,
               const SimulationSettings& settings);

struct MetricSettings {
  Index tracked_output = 0;                        ///< output index whose step response is measured
  Index alpha_output = 1;                          ///< output index of the deflection (peak |alpha|); -1: none
  Vector y_min, y_max;                             ///< output limits for the violation count (empty: none)
  Vector u_min, u_max, du_min, du_max;             ///< input limits (empty: none)
  Vector x_min, x_max;                             ///< state limits, on the true state (empty: none)
  bool soft_states = false, soft_outputs = false;  ///< those limits are soft: counted apart
  /// Names of the limited signals in the report (empty or short: x0.., y0.., u0..).
  std::vector<std::string> state_names, output_names, input_names;
  double tolerance = 1e-6;  ///< a violation must exceed this
};

/// The violations of one limited signal over a trace.
struct LimitViolations {
  std::string name;                            ///< "u[NAME]", "du[NAME]", "x[NAME]" or "y[NAME]"
  std::string kind;                            ///< "input", "rate", "state" or "output"
  Index index = 0;                             ///< entry of u, x or y
  double lower = -INFINITY, upper = INFINITY;  ///< the limits (infinite: that side is free)
  bool soft = false;
  int count = 0;            ///< samples at which the signal exceeds a limit by more than the tolerance
  double max_excess = 0.0;  ///< the largest excess among them
  double first_time = NAN;  ///< the time of the first of them [s] (NaN: none)
};

struct Metrics {
  /// 10 % -> 90 % of the way from y_0 to the final reference [s], crossings interpolated linearly
  /// between samples (NaN: never reaches 90 %, or r_final = y_0).
  double rise_time = NAN;
  /// Time after which |y - r_final| stays within 2 % of |r_final - y_0| (the interpolated re-entry after
  /// the last excursion outside the band; 0 if never outside) [s]. NaN: outside at the end.
  double settling_time = NAN;
  /// Largest excursion past r_final in the direction of the step, (max y - r_final) / |r_final - y_0|
  /// * 100 for a rising step (mirrored for a falling one), >= 0.
  double overshoot_percent = 0;
  double peak_abs_alpha = 0;
  double max_abs_u = 0, max_abs_du = 0;  ///< du_0 = u_0 - trace.u0 (zeros when trace.u0 is empty)
  /// Samples (rows of the trace) at which some hard limit of an input, rate, state or output is exceeded.
  int constraint_violations = 0;
  double max_violation = 0;           ///< largest excess over a hard limit among them
  double first_violation_time = NAN;  ///< [s] (NaN: none)
  int soft_violations = 0;            ///< samples at which some soft limit is exceeded
  double max_soft_violation = 0;
  /// One entry per limited signal, in the order inputs, rates, states, outputs (count 0 included).
  std::vector<LimitViolations> limits;
  double tracking_rms = 0;          ///< RMS of y_tracked - r over the trace
  int controller_failures = 0;      ///< steps whose status was not ok
  double first_failure_time = NAN;  ///< [s] (NaN: none)
  /// Whether the loop failed: a controller failure or a hard-limit violation.
  bool failed() const { return controller_failures > 0 || constraint_violations > 0; }
};

Metrics compute_metrics(const Trace& trace, const MetricSettings& settings);

}  // namespace empc::sim
