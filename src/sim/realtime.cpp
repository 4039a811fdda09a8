#include "empc/sim/realtime.hpp"

#include <fmt/format.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <ctime>
#include <string>
#include <system_error>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "sim/applied_input.hpp"
#include "empc/explicit/timing.hpp"

namespace empc::sim {

namespace {

constexpr std::int64_t kNsPerSecond = 1'000'000'000;

std::int64_t now_ns() {
  timespec ts{};
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSecond + ts.tv_nsec;
}

void sleep_until_ns(std::int64_t t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t / kNsPerSecond);
  ts.tv_nsec = static_cast<long>(t % kNsPerSecond);
  while (::clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::string error_text(int code) { return std::error_code(code, std::generic_category()).message(); }

std::string policy_name(int policy) {
  switch (policy) {
    case SCHED_OTHER: return "SCHED_OTHER";
    case SCHED_FIFO: return "SCHED_FIFO";
    case SCHED_RR: return "SCHED_RR";
    case SCHED_BATCH: return "SCHED_BATCH";
    case SCHED_IDLE: return "SCHED_IDLE";
    default: return fmt::format("policy {}", policy);
  }
}

/// Applies the scheduling requests of the options for its lifetime and restores the thread's previous
/// policy, affinity and memory locking afterwards (also when the loop throws).
class ScopedScheduling {
public:
  ScopedScheduling(const RealtimeSettings& o, SchedulingReport& report) {
    const pthread_t self = ::pthread_self();
    if (o.cpu >= 0) {
      if (o.cpu >= CPU_SETSIZE) {
        report.cpu_error = fmt::format("CPU {} is beyond CPU_SETSIZE ({})", o.cpu, CPU_SETSIZE);
      } else if (const int rc = ::pthread_getaffinity_np(self, sizeof(old_cpus_), &old_cpus_); rc != 0) {
        report.cpu_error = error_text(rc);
      } else {
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(o.cpu, &set);
        if (const int rc2 = ::pthread_setaffinity_np(self, sizeof(set), &set); rc2 != 0) {
          report.cpu_error = error_text(rc2);
        } else {
          restore_cpus_ = true;
          report.cpu = o.cpu;
        }
      }
    }
    if (o.lock_memory) {
      if (::mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
        report.memory_lock_error = error_text(errno);
      } else {
        unlock_ = true;
        report.memory_locked = true;
      }
    }
    // The sleep's timer slack (50 us by default for SCHED_OTHER threads) would add to every wake-up.
    old_slack_ = ::prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
    if (old_slack_ >= 0 && ::prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0) == 0) {
      restore_slack_ = true;
      report.timer_slack_ns = 1;
    } else if (old_slack_ >= 0) {
      report.timer_slack_ns = old_slack_;
    }
    if (::pthread_getschedparam(self, &old_policy_, &old_param_) == 0) {
      report.policy = policy_name(old_policy_);
      report.priority = old_param_.sched_priority;
      if (o.priority > 0) {
        sched_param p{};
        p.sched_priority = o.priority;
        if (const int rc = ::pthread_setschedparam(self, SCHED_FIFO, &p); rc != 0) {
          report.priority_error = error_text(rc);
        } else {
          restore_policy_ = true;
          report.policy = "SCHED_FIFO";
          report.priority = o.priority;
        }
      }
    } else if (o.priority > 0) {
      report.priority_error = "cannot read the thread's scheduling policy";
    }
  }
  ~ScopedScheduling() {
    const pthread_t self = ::pthread_self();
    if (restore_policy_) ::pthread_setschedparam(self, old_policy_, &old_param_);
    if (restore_slack_) ::prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(old_slack_), 0, 0, 0);
    if (unlock_) ::munlockall();
    if (restore_cpus_) ::pthread_setaffinity_np(self, sizeof(old_cpus_), &old_cpus_);
  }
  ScopedScheduling(const ScopedScheduling&) = delete;
  ScopedScheduling& operator=(const ScopedScheduling&) = delete;

private:
  cpu_set_t old_cpus_{};
  bool restore_cpus_ = false, unlock_ = false, restore_policy_ = false, restore_slack_ = false;
  int old_slack_ = -1;
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
};

TickTimeReport summarize(std::vector<double>& ns) {
  const explicit_::TimingReport s = explicit_::summarize_ns(ns);  // sorts ns
  TickTimeReport t;
  t.samples = s.samples;
  if (ns.empty()) return t;
  t.min_ns = ns.front();
  t.median_ns = s.median_ns;
  t.p99_ns = s.p99_ns;
  t.max_ns = s.max_ns;
  t.mean_ns = s.mean_ns;
  return t;
}

template <class Field>
TickTimeReport stats_of(const std::vector<TickRecord>& ticks, std::size_t first, Field field) {
  std::vector<double> v;
  v.reserve(ticks.size());
  for (std::size_t i = first; i < ticks.size(); ++i) v.push_back(static_cast<double>(field(ticks[i])));
  return summarize(v);
}

void presize(std::vector<Vector>& rows, std::size_t n, Index size) { rows.assign(n, Vector::Zero(size)); }

}  // namespace

void RealtimeSettings::validate() const {
  require(priority >= 0 && priority <= 99,
          fmt::format("realtime: priority must be between 0 (none) and 99 (SCHED_FIFO), got {}", priority));
  require(cpu >= -1, fmt::format("realtime: cpu must be >= 0 (or -1: no pinning), got {}", cpu));
  require(std::isfinite(progress_interval),
          fmt::format("realtime: progress_interval must be finite, got {}", progress_interval));
}

RealtimeReport run_realtime(Plant& plant, Sensor& sensor, Controller& controller, const Reference& reference, Index nr,
                            const SimulationSettings& settings, const RealtimeSettings& options) {
  const Index nx = plant.nx();
  const Index nu = plant.nu();
  require(controller.nu() == nu, fmt::format("run_realtime: controller '{}' has {} inputs, the plant {}",
                                             controller.name(), controller.nu(), nu));
  require(nr >= 1, fmt::format("run_realtime: nr (tracked outputs) must be at least 1, got {}", nr));
  settings.validate(nx, nu);
  options.validate();
  const double period = settings.dt;
  const double ratio = settings.duration / period;
  require(ratio <= static_cast<double>(kMaxRealtimePeriods),
          fmt::format("run_realtime: duration / period = {:.6g} periods, at most {} are accepted", ratio,
                      kMaxRealtimePeriods));
  const long periods = std::lround(ratio);
  require(periods >= 1,
          fmt::format("run_realtime: the duration {} s is shorter than one period ({} s)", settings.duration, period));
  const auto period_ns = static_cast<std::int64_t>(std::llround(period * 1e9));
  require(period_ns >= 1, fmt::format("run_realtime: the period {} s is shorter than 1 ns", period));

  // Everything the loop touches is allocated (and written once, so that its pages are mapped) here.
  const Vector x0 = settings.x0.size() > 0 ? settings.x0 : Vector::Zero(nx);
  Vector u_prev = settings.u0.size() > 0 ? settings.u0 : Vector::Zero(nu);
  const Matrix C = settings.C.size() > 0 ? settings.C : Matrix::Identity(nx, nx);
  Vector x_hat = Vector::Zero(nx);
  Vector r(nr);
  Vector u = Vector::Zero(nu);

  RealtimeReport rep;
  rep.period = period;
  rep.duration = settings.duration;
  rep.periods = periods;
  rep.tick.assign(static_cast<std::size_t>(periods), TickRecord{});
  Trace& tr = rep.trace;
  rep.trace_recorded = options.record_trace;
  const auto rows = static_cast<std::size_t>(periods) + 1;
  if (options.record_trace) {
    tr.u0 = u_prev;
    tr.t.assign(rows, 0.0);
    presize(tr.x, rows, nx);
    presize(tr.x_hat, rows, nx);
    presize(tr.y, rows, C.rows());
    tr.r.assign(rows, 0.0);
    presize(tr.u, rows - 1, nu);
    tr.status.assign(rows - 1, 0);
    tr.compute_ns.assign(rows - 1, 0.0);
    if (const Vector* d = controller.disturbance_estimate()) presize(tr.d_hat, rows - 1, d->size());
  }
  RealtimeProgress progress;
  progress.periods = periods;
  const bool report_progress = static_cast<bool>(options.progress);
  const std::int64_t progress_ns =
      options.progress_interval > 0 ? static_cast<std::int64_t>(std::llround(options.progress_interval * 1e9)) : 0;

  plant.reset(x0);
  sensor.reset(x0);
  controller.reset();

  std::size_t n = 0;  // ticks served
  {
    const ScopedScheduling scheduling(options, rep.scheduling);
    const std::int64_t t0 = now_ns() + period_ns;  // the first release, one period after the set-up
    std::int64_t next_progress = t0 + progress_ns, previous_wake = 0;
    long k = 0;  // release index
    while (k < periods) {
      const std::int64_t release = t0 + static_cast<std::int64_t>(k) * period_ns;
      sleep_until_ns(release);
      const std::int64_t wake = now_ns();

      const double t = static_cast<double>(k) * period;
      const Vector& x = plant.state();
      const double rk = reference.value(t);
      r.setConstant(rk);
      sensor.measure(x, x_hat);
      ControlStatus status = controller.compute(x_hat, u_prev, r, u);
      status = applied_input(status, controller, u_prev, settings, "run_realtime", u);
      const std::int64_t computed = now_ns();

      if (options.record_trace) {
        tr.t[n] = t;
        tr.x[n] = x;
        tr.x_hat[n] = x_hat;
        tr.y[n].noalias() = C * x;
        tr.r[n] = rk;
        tr.u[n] = u;
        tr.status[n] = static_cast<int>(status);
        tr.compute_ns[n] = static_cast<double>(computed - wake);
        if (!tr.d_hat.empty()) tr.d_hat[n] = *controller.disturbance_estimate();
      }

      const std::int64_t plant_start = now_ns();
      plant.step(u, period);
      const std::int64_t finished = now_ns();
      const bool missed = finished > release + period_ns;
      if (missed && wake > release + period_ns) ++rep.late_wakeups;
      long next = k + 1;
      if (missed) {  // skip the releases already past, holding u over them
        next = std::min(periods, static_cast<long>((finished - t0) / period_ns) + 1);
        for (long j = k + 1; j < next; ++j) plant.step(u, period);
        rep.skipped_periods += next - k - 1;
        ++rep.deadline_misses;
      }
      const std::int64_t end = missed ? now_ns() : finished;

      TickRecord& rec = rep.tick[n];
      rec.release = k;
      rec.latency_ns = wake - release;
      rec.compute_ns = computed - wake;
      rec.plant_ns = end - plant_start;
      rec.work_ns = end - wake;
      rec.interval_ns = n > 0 ? wake - previous_wake : 0;
      rec.missed = missed;
      previous_wake = wake;
      u_prev = u;
      ++n;
      k = next;

      if (report_progress && end >= next_progress) {
        progress.ticks = static_cast<long>(n);
        progress.release = k;
        progress.deadline_misses = rep.deadline_misses;
        progress.elapsed = static_cast<double>(end - t0) * 1e-9;
        options.progress(progress);
        while (next_progress <= end) next_progress += std::max<std::int64_t>(progress_ns, 1);
      }
    }
  }

  rep.ticks = static_cast<long>(n);
  rep.tick.resize(n);
  if (options.record_trace) {  // the final row: the state reached, without an input
    const double t = static_cast<double>(periods) * period;
    const Vector& x = plant.state();
    sensor.measure(x, x_hat);
    tr.t[n] = t;
    tr.x[n] = x;
    tr.x_hat[n] = x_hat;
    tr.y[n].noalias() = C * x;
    tr.r[n] = reference.value(t);
    for (auto* v : {&tr.t, &tr.r}) v->resize(n + 1);
    for (auto* v : {&tr.x, &tr.x_hat, &tr.y}) v->resize(n + 1);
    tr.u.resize(n);
    tr.status.resize(n);
    tr.compute_ns.resize(n);
    if (!tr.d_hat.empty()) tr.d_hat.resize(n);
  }

  rep.compute = stats_of(rep.tick, 0, [](const TickRecord& t) { return t.compute_ns; });
  rep.plant = stats_of(rep.tick, 0, [](const TickRecord& t) { return t.plant_ns; });
  rep.work = stats_of(rep.tick, 0, [](const TickRecord& t) { return t.work_ns; });
  rep.latency = stats_of(rep.tick, 0, [](const TickRecord& t) { return t.latency_ns; });
  rep.interval = stats_of(rep.tick, 1, [](const TickRecord& t) { return t.interval_ns; });
  rep.compute_budget = rep.compute.max_ns * 1e-9 / period;
  rep.work_budget = rep.work.max_ns * 1e-9 / period;
  return rep;
}

// ---------------------------------------------------------------------------------------------
// CSV

namespace {

std::vector<std::string> csv_names(const std::vector<std::string>& given, Index n, const std::string& prefix,
                                   const std::string& what) {
  std::vector<std::string> names;
  if (given.empty()) {
    for (Index i = 0; i < n; ++i) names.push_back(fmt::format("{}{}", prefix, i));
    return names;
  }
  if (static_cast<Index>(given.size()) != n)
    throw Error(fmt::format("RealtimeReport::write_csv: {} names: expected {}, got {}", what, n, given.size()));
  for (const std::string& name : given)
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos)
      throw Error(fmt::format(
          "RealtimeReport::write_csv: {} name '{}' must be non-empty, without commas, quotes or line breaks", what,
          name));
  return given;
}

void append_vector(std::string& out, const Vector& v) {
  for (Index i = 0; i < v.size(); ++i) out.append(",").append(format_double(v[i]));
}

}  // namespace

void RealtimeReport::write_csv(const std::string& path, const std::vector<std::string>& state_names,
                               const std::vector<std::string>& output_names) const {
  require(trace_recorded && !trace.t.empty(), "RealtimeReport::write_csv: the run recorded no trace");
  const Index nx = trace.x.front().size();
  const Index ny = trace.y.front().size();
  const Index nu = trace.u.empty() ? trace.u0.size() : trace.u.front().size();
  const auto xs = csv_names(state_names, nx, "x", "state");
  const auto ys = csv_names(output_names, ny, "", "output");
  std::string out = "t";
  for (const auto& s : xs) out.append(",").append(s);
  for (const auto& s : xs) out.append(",xhat_").append(s);
  for (const auto& s : ys) out.append(output_names.empty() ? ",y" : ",y_").append(s);
  for (Index i = 0; i < nu; ++i) out.append(fmt::format(",u{}", i));
  out.append(",r,status,release,latency_ns,compute_ns,plant_ns,work_ns,interval_ns,missed");
  const Index nd = trace.d_hat.empty() ? 0 : trace.d_hat.front().size();
  for (Index i = 0; i < nd; ++i) out.append(fmt::format(",dhat{}", i));
  out.append("\n");
  for (std::size_t k = 0; k < trace.t.size(); ++k) {
    out.append(format_double(trace.t[k]));
    append_vector(out, trace.x[k]);
    append_vector(out, trace.x_hat[k]);
    append_vector(out, trace.y[k]);
    if (k < trace.u.size() && k < tick.size()) {
      append_vector(out, trace.u[k]);
      const TickRecord& t = tick[k];
      out.append(fmt::format(",{},{},{},{},{},{},{},{},{}", format_double(trace.r[k]), trace.status[k], t.release,
                             t.latency_ns, t.compute_ns, t.plant_ns, t.work_ns, t.interval_ns, t.missed ? 1 : 0));
      if (k < trace.d_hat.size()) append_vector(out, trace.d_hat[k]);
      out.append("\n");
    } else {  // the final row: no input, status or timing
      out.append(std::string(static_cast<std::size_t>(nu), ','));
      out.append(",").append(format_double(trace.r[k])).append(",,,,,,,,");
      out.append(std::string(static_cast<std::size_t>(nd), ',')).append("\n");
    }
  }
  write_file_atomic(path, out);
}

}  // namespace empc::sim
