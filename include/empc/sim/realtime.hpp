#pragma once
// The real-time loop: the closed loop of closed_loop.hpp run at a fixed rate against the wall clock.
// Every period the thread sleeps to the next absolute release time t0 + k period (CLOCK_MONOTONIC,
// clock_nanosleep with TIMER_ABSTIME: no drift), reads the sensor, computes the input, applies it and
// advances the simulated plant by one period. It measures per tick the wake-up latency (the period
// jitter), the sensor + controller compute time, the plant step and the deadline misses.
//
// Deadline policy ("skip and hold"): a tick misses its deadline when its work ends after the next
// release. The loop does not run the missed releases in a burst: it resumes at the first release
// still in the future, and the simulated plant is advanced over the skipped periods with the last
// input held (as an actuator's zero-order hold would), so simulated time stays equal to real time and
// ticks + skipped_periods = periods. Everything is allocated before the loop; inside it nothing
// allocates as long as the controller, sensor and plant do not (the library's do not).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "empc/sim/closed_loop.hpp"

namespace empc::sim {

/// The most releases one run accepts (duration / period, rounded).
inline constexpr long kMaxRealtimePeriods = 10'000'000;

/// Handed to RealtimeSettings::progress between ticks.
struct RealtimeProgress {
  long ticks = 0;            ///< ticks served so far
  long periods = 0;          ///< releases in the whole run
  long release = 0;          ///< index of the next release
  long deadline_misses = 0;  ///< so far
  double elapsed = 0;        ///< [s] since the first release
};

struct RealtimeSettings {
  int priority = 0;          ///< SCHED_FIFO priority to request for the run (1..99); 0: keep the policy
  bool lock_memory = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) for the run (munlockall after)
  int cpu = -1;              ///< pin the calling thread to this CPU for the run; -1: no pinning
  /// Keep the closed-loop Trace (about 250 bytes per tick for the flexible joint, allocated up front).
  bool record_trace = true;
  /// Called in the loop thread between ticks (after a tick's work, before the sleep, outside every
  /// measurement) once `progress_interval` seconds of the run have passed since the last call
  /// (<= 0: after every tick). It must be short and should not allocate. Empty: never.
  std::function<void(const RealtimeProgress&)> progress;
  double progress_interval = 1.0;  ///< [s]
  void validate() const;
};

/// Statistics of per-tick times [ns]: median and p99 as in explicit_::summarize_ns (sorted sample at
/// n/2 and at floor(0.99 n)).
struct TickTimeReport {
  long samples = 0;
  double min_ns = 0, median_ns = 0, p99_ns = 0, max_ns = 0, mean_ns = 0;
};

/// One served release.
struct TickRecord {
  std::int64_t release = 0;      ///< index k of the release served (simulated time t_k = k period)
  std::int64_t latency_ns = 0;   ///< wake-up time - release time (the jitter, >= 0)
  std::int64_t compute_ns = 0;   ///< sensor + controller + saturation
  std::int64_t plant_ns = 0;     ///< plant step (and the steps over skipped periods)
  std::int64_t work_ns = 0;      ///< wake-up -> end of the tick's work (compute, trace row, plant)
  std::int64_t interval_ns = 0;  ///< wake-up - the previous tick's wake-up (0 on the first tick)
  bool missed = false;           ///< the work ended after the next release
};

/// What the run obtained from the operating system (each request is tried and, when refused,
/// reported here; the run goes on without it).
struct SchedulingReport {
  std::string policy = "SCHED_OTHER";  ///< policy of the loop thread during the run
  int priority = 0;                    ///< its priority (SCHED_FIFO: 1..99)
  std::string priority_error;          ///< why SCHED_FIFO was refused ("" when obtained or not asked)
  bool memory_locked = false;
  std::string memory_lock_error;  ///< why mlockall failed ("" when obtained or not asked)
  int cpu = -1;                   ///< CPU the thread was pinned to (-1: none)
  std::string cpu_error;          ///< why pinning failed ("" when obtained or not asked)
  /// Timer slack of the loop thread during the run [ns] (set to 1 for the run, the previous value
  /// restored after it; -1: unknown).
  long timer_slack_ns = -1;
};

struct RealtimeReport {
  double period = 0;          ///< [s]
  double duration = 0;        ///< [s]
  long periods = 0;           ///< releases in the run: round(duration / period)
  long ticks = 0;             ///< releases served
  long deadline_misses = 0;   ///< ticks whose work ended after the next release
  long late_wakeups = 0;      ///< of those, ticks that woke up after the next release (not the work's fault)
  long skipped_periods = 0;   ///< releases not served; ticks + skipped_periods = periods
  TickTimeReport compute;     ///< sensor + controller per tick
  TickTimeReport plant;       ///< plant step per tick
  TickTimeReport work;        ///< whole tick (wake-up -> end of work)
  TickTimeReport latency;     ///< wake-up latency (period jitter)
  TickTimeReport interval;    ///< tick-to-tick period (ticks - 1 samples)
  double compute_budget = 0;  ///< compute.max_ns / period: share of the sampling time used
  double work_budget = 0;     ///< work.max_ns / period
  SchedulingReport scheduling;
  std::vector<TickRecord> tick;  ///< per served release
  /// The closed loop (when recorded): rows at the served releases and a final row at t = periods
  /// period without input, as simulate() writes them (then identical to simulate() without misses).
  Trace trace;
  bool trace_recorded = false;

  /// Writes the trace with the per-tick timings as CSV (atomically): t, <x names>, xhat_<x names>,
  /// y_<y names>, u0.., r, status, release, latency_ns, compute_ns, plant_ns, work_ns, interval_ns,
  /// missed. Names default to x0.., y0..; the final row leaves the input, status and timing fields
  /// empty. Throws empc::Error when no trace was recorded.
  void write_csv(const std::string& path, const std::vector<std::string>& state_names = {},
                 const std::vector<std::string>& output_names = {}) const;
};

/// Runs the loop for settings.duration at the period settings.dt (the other settings as in
/// simulate(): x0, u0, saturation, C). Throws empc::Error on misuse (sizes, invalid settings or
/// options, fewer than 1 or more than kMaxRealtimePeriods releases) before the loop starts.
RealtimeReport run_realtime(Plant& plant, Sensor& sensor, Controller& controller, const Reference& reference, Index nr,
                            const SimulationSettings& settings, const RealtimeSettings& options = {});

}  // namespace empc::sim
