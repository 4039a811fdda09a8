#include "empc/sim/closed_loop.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "sim/applied_input.hpp"

namespace empc::sim {

namespace {

void check_optional(const Vector& v, Index n, const std::string& what) {
  if (v.size() == 0) return;
  check_size(v, n, what);
}

void check_no_nan(const Vector& v, const std::string& what) {
  for (Index i = 0; i < v.size(); ++i)
    if (std::isnan(v[i])) throw Error(fmt::format("{}: entry {} is NaN", what, i));
}

void check_bounds(const Vector& lo, const Vector& hi, Index n, const std::string& what) {
  check_optional(lo, n, what + "_min");
  check_optional(hi, n, what + "_max");
  check_no_nan(lo, what + "_min");
  check_no_nan(hi, what + "_max");
  if (lo.size() > 0 && hi.size() > 0)
    for (Index i = 0; i < n; ++i)
      if (lo[i] > hi[i])
        throw Error(fmt::format("{}_min[{}] = {} exceeds {}_max[{}] = {}", what, i, lo[i], what, i, hi[i]));
}

// Every limited signal of the settings, by name: inputs, rates, states (the true state), outputs,
// and how far a trace's row exceeds each.
struct Limited {
  std::vector<LimitViolations> limits;        // counts zero
  std::vector<std::pair<int, Index>> signal;  // (0 input, 1 rate, 2 state, 3 output; entry)

  // The excess of signal s at row k over its limits (-inf where the row has no such value: the
  // last row has no input).
  double excess(const Trace& trace, std::size_t s, std::size_t k) const {
    const auto [kind, i] = signal[s];
    double v;
    if (kind <= 1) {
      if (k >= trace.u.size()) return -INFINITY;
      v = trace.u[k][i];
      if (kind == 1) v -= k > 0 ? trace.u[k - 1][i] : (trace.u0.size() > 0 ? trace.u0[i] : 0.0);
    } else if (kind == 2) {
      if (k >= trace.x.size()) return -INFINITY;
      v = trace.x[k][i];
    } else {
      v = trace.y[k][i];
    }
    return std::max(limits[s].lower - v, v - limits[s].upper);
  }
};

Limited limited_signals(const MetricSettings& settings, Index nu, Index nx, Index ny) {
  check_bounds(settings.x_min, settings.x_max, nx, "compute_metrics: x");
  auto name_of = [](const std::vector<std::string>& names, const char* fallback, Index i) {
    return i < static_cast<Index>(names.size()) && !names[static_cast<std::size_t>(i)].empty()
               ? names[static_cast<std::size_t>(i)]
               : fmt::format("{}{}", fallback, i);
  };
  Limited out;
  auto add = [&](int kind, const Vector& lo, const Vector& hi, Index count, const std::vector<std::string>& names,
                 const char* fallback, bool soft) {
    static const char* prefix[] = {"u", "du", "x", "y"};
    static const char* kinds[] = {"input", "rate", "state", "output"};
    for (Index i = 0; i < count; ++i) {
      const double l = lo.size() > 0 ? lo[i] : -INFINITY, h = hi.size() > 0 ? hi[i] : INFINITY;
      if (!std::isfinite(l) && !std::isfinite(h)) continue;
      LimitViolations v;
      v.name = fmt::format("{}[{}]", prefix[kind], name_of(names, fallback, i));
      v.kind = kinds[kind];
      v.index = i;
      v.lower = l;
      v.upper = h;
      v.soft = soft;
      out.limits.push_back(v);
      out.signal.emplace_back(kind, i);
    }
  };
  add(0, settings.u_min, settings.u_max, nu, settings.input_names, "u", false);
  add(1, settings.du_min, settings.du_max, nu, settings.input_names, "u", false);
  add(2, settings.x_min, settings.x_max, nx, settings.state_names, "x", settings.soft_states);
  add(3, settings.y_min, settings.y_max, ny, settings.output_names, "y", settings.soft_outputs);
  return out;
}

}  // namespace

void SimulationSettings::validate(Index nx, Index nu) const {
  require(std::isfinite(duration) && duration >= 0.0,
          fmt::format("simulation: duration must be >= 0 and finite, got {}", duration));
  require(std::isfinite(dt) && dt > 0.0, fmt::format("simulation: dt must be positive and finite, got {}", dt));
  require(duration / dt < 1e9, fmt::format("simulation: duration / dt = {} steps is too many", duration / dt));
  check_optional(x0, nx, "simulation: x0");
  check_finite(x0, "simulation: x0");
  check_optional(u0, nu, "simulation: u0");
  check_finite(u0, "simulation: u0");
  check_bounds(u_min, u_max, nu, "simulation: u");
  if (C.size() > 0) {
    require(C.cols() == nx, fmt::format("simulation: C: expected {} columns, got {}x{}", nx, C.rows(), C.cols()));
    check_finite(C, "simulation: C");
  }
}

Trace simulate(Plant& plant, Sensor& sensor, Controller& controller, const Reference& reference, Index nr,
               const SimulationSettings& settings) {
  const Index nx = plant.nx();
  const Index nu = plant.nu();
  require(controller.nu() == nu,
          fmt::format("simulate: controller '{}' has {} inputs, the plant {}", controller.name(), controller.nu(), nu));
  require(nr >= 1, fmt::format("simulate: nr (tracked outputs) must be at least 1, got {}", nr));
  settings.validate(nx, nu);

  const Vector x0 = settings.x0.size() > 0 ? settings.x0 : Vector::Zero(nx);
  Vector u_prev = settings.u0.size() > 0 ? settings.u0 : Vector::Zero(nu);
  const Matrix C = settings.C.size() > 0 ? settings.C : Matrix::Identity(nx, nx);
  const auto steps = static_cast<std::size_t>(std::llround(settings.duration / settings.dt));

  plant.reset(x0);
  sensor.reset(x0);
  controller.reset();

  Trace tr;
  tr.u0 = u_prev;
  tr.t.reserve(steps + 1);
  tr.x.reserve(steps + 1);
  tr.x_hat.reserve(steps + 1);
  tr.y.reserve(steps + 1);
  tr.r.reserve(steps + 1);
  tr.u.reserve(steps);
  tr.status.reserve(steps);
  tr.compute_ns.reserve(steps);

  Vector x_hat = Vector::Zero(nx);
  Vector r(nr);
  Vector u = Vector::Zero(nu);
  for (std::size_t k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * settings.dt;
    const Vector& x = plant.state();
    const double rk = reference.value(t);
    r.setConstant(rk);
    sensor.measure(x, x_hat);
    tr.t.push_back(t);
    tr.x.push_back(x);
    tr.x_hat.push_back(x_hat);
    tr.y.push_back(C * x);
    tr.r.push_back(rk);
    if (k == steps) break;  // the final row records the state reached, without an input

    const auto start = std::chrono::steady_clock::now();
    ControlStatus status = controller.compute(x_hat, u_prev, r, u);
    const auto stop = std::chrono::steady_clock::now();
    status = applied_input(status, controller, u_prev, settings, "simulate", u);
    tr.u.push_back(u);
    tr.status.push_back(static_cast<int>(status));
    tr.compute_ns.push_back(
        static_cast<double>(std::chrono::duration_cast<std::chrono::nanoseconds>(stop - start).count()));
    if (const Vector* d = controller.disturbance_estimate()) tr.d_hat.push_back(*d);
    plant.step(u, settings.dt);
    u_prev = u;
  }
  return tr;
}

// ---------------------------------------------------------------------------------------------
// CSV

namespace {

std::vector<std::string> column_names(const std::vector<std::string>& given, Index n, const std::string& prefix,
                                      const std::string& what) {
  if (given.empty()) {
    std::vector<std::string> names;
    for (Index i = 0; i < n; ++i) names.push_back(prefix + std::to_string(i));
    return names;
  }
  if (static_cast<Index>(given.size()) != n)
    throw Error(fmt::format("Trace::write_csv: {} names: expected {}, got {}", what, n, given.size()));
  for (const std::string& name : given)
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos)
      throw Error(fmt::format("Trace::write_csv: {} name '{}' must be non-empty, without commas, quotes or line breaks",
                              what, name));
  return given;
}

}  // namespace

void Trace::write_csv(const std::string& path, const std::vector<std::string>& state_names,
                      const std::vector<std::string>& output_names, const MetricSettings* limits) const {
  const std::size_t rows = t.size();
  require(rows > 0, fmt::format("{}: cannot write an empty trace", path));
  require(x.size() == rows && x_hat.size() == rows && y.size() == rows && r.size() == rows,
          fmt::format("{}: inconsistent trace: {} times, {} states, {} estimates, {} outputs, {} references", path,
                      rows, x.size(), x_hat.size(), y.size(), r.size()));
  require(u.size() + 1 == rows && status.size() == u.size(),
          fmt::format("{}: inconsistent trace: {} rows need {} inputs and statuses, got {} and {}", path, rows,
                      rows - 1, u.size(), status.size()));
  const Index nx = x[0].size(), ny = y[0].size();
  const Index nu = u.empty() ? u0.size() : u[0].size();
  const std::vector<std::string> xs = column_names(state_names, nx, "x", "state");
  const std::vector<std::string> ys = column_names(output_names, ny, "y", "output");

  // Appends piecewise (GCC 12 reports a false -Wrestrict on `"," + std::string`).
  std::string out = "t";
  auto column = [&out](std::string_view prefix, const std::string& name) {
    out += ',';
    out += prefix;
    out += name;
  };
  for (const auto& n : xs) column("", n);
  for (const auto& n : xs) column("xhat_", n);
  for (const auto& n : ys) column(output_names.empty() ? "" : "y_", n);
  for (Index i = 0; i < nu; ++i) column("u", std::to_string(i));
  out += ",r,status";
  require(d_hat.empty() || d_hat.size() == u.size(),
          fmt::format("{}: inconsistent trace: {} disturbance estimates for {} inputs", path, d_hat.size(), u.size()));
  const Index nd = d_hat.empty() ? 0 : d_hat.front().size();
  for (Index i = 0; i < nd; ++i) column("dhat", std::to_string(i));
  Limited lim;
  if (limits != nullptr) {
    lim = limited_signals(*limits, nu, nx, ny);
    out += ",hard_excess,soft_excess,violated";
  }
  out += '\n';

  auto append = [&out](const Vector& v, Index n, std::size_t row, const char* what) {
    if (v.size() != n)
      throw Error(fmt::format("inconsistent trace: row {}: {} has {} entries, expected {}", row, what, v.size(), n));
    for (Index i = 0; i < n; ++i) {
      out += ',';
      out += format_double(v[i]);
    }
  };
  for (std::size_t k = 0; k < rows; ++k) {
    out += format_double(t[k]);
    append(x[k], nx, k, "x");
    append(x_hat[k], nx, k, "x_hat");
    append(y[k], ny, k, "y");
    if (k < u.size()) {
      append(u[k], nu, k, "u");
    } else {
      for (Index i = 0; i < nu; ++i) out += ",";
    }
    out += ',';
    out += format_double(r[k]);
    out += ',';
    if (k < status.size()) out += std::to_string(status[k]);
    if (k < d_hat.size()) {
      append(d_hat[k], nd, k, "d_hat");
    } else {
      for (Index i = 0; i < nd; ++i) out += ",";
    }
    if (limits != nullptr) {
      // the largest excess over a hard and a soft limit (0: none) and the limits exceeded
      double hard = 0.0, soft = 0.0;
      std::string names;
      for (std::size_t s = 0; s < lim.limits.size(); ++s) {
        const double e = lim.excess(*this, s, k);
        if (!(e > limits->tolerance)) continue;
        double& worst = lim.limits[s].soft ? soft : hard;
        worst = std::max(worst, e);
        if (!names.empty()) names += ';';
        names += lim.limits[s].name;
      }
      out += ',';
      out += format_double(hard);
      out += ',';
      out += format_double(soft);
      out += ',';
      out += names;
    }
    out += '\n';
  }
  write_file_atomic(path, out);
}

// ---------------------------------------------------------------------------------------------
// Metrics

namespace {

/// Time at which the linear interpolant between (t0, p0) and (t1, p1) reaches `level`.
double crossing(double t0, double p0, double t1, double p1, double level) {
  if (p1 == p0) return t1;
  return t0 + (level - p0) / (p1 - p0) * (t1 - t0);
}

/// First time at which the interpolated progress p(t) reaches `level` (p_0 < level), NaN if never.
double first_reach(const std::vector<double>& t, const std::vector<double>& p, double level) {
  if (p[0] >= level) return t[0];
  for (std::size_t k = 1; k < p.size(); ++k)
    if (p[k] >= level) return crossing(t[k - 1], p[k - 1], t[k], p[k], level);
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

Metrics compute_metrics(const Trace& trace, const MetricSettings& settings) {
  const std::size_t rows = trace.t.size();
  require(rows > 0, "compute_metrics: the trace is empty");
  require(trace.y.size() == rows && trace.r.size() == rows,
          fmt::format("compute_metrics: inconsistent trace: {} times, {} outputs, {} references", rows, trace.y.size(),
                      trace.r.size()));
  require(trace.u.size() + 1 == rows && trace.status.size() == trace.u.size(),
          fmt::format("compute_metrics: inconsistent trace: {} rows need {} inputs and statuses, got {} and {}", rows,
                      rows - 1, trace.u.size(), trace.status.size()));
  const Index ny = trace.y[0].size();
  for (std::size_t k = 0; k < rows; ++k)
    if (trace.y[k].size() != ny)
      throw Error(fmt::format("compute_metrics: row {}: y has {} entries, expected {}", k, trace.y[k].size(), ny));
  const Index nu = trace.u.empty() ? trace.u0.size() : trace.u[0].size();
  for (std::size_t k = 0; k < trace.u.size(); ++k)
    if (trace.u[k].size() != nu)
      throw Error(fmt::format("compute_metrics: step {}: u has {} entries, expected {}", k, trace.u[k].size(), nu));
  if (trace.u0.size() > 0) check_size(trace.u0, nu, "compute_metrics: trace.u0");
  const Index io = settings.tracked_output, ia = settings.alpha_output;
  require(io >= 0 && io < ny, fmt::format("compute_metrics: tracked_output {} out of range for {} outputs", io, ny));
  require(ia >= -1 && ia < ny,
          fmt::format("compute_metrics: alpha_output {} out of range for {} outputs (-1: none)", ia, ny));
  require(std::isfinite(settings.tolerance) && settings.tolerance >= 0.0,
          fmt::format("compute_metrics: tolerance must be >= 0 and finite, got {}", settings.tolerance));
  check_bounds(settings.y_min, settings.y_max, ny, "compute_metrics: y");
  check_bounds(settings.u_min, settings.u_max, nu, "compute_metrics: u");
  check_bounds(settings.du_min, settings.du_max, nu, "compute_metrics: du");

  Metrics m;
  const std::vector<double>& t = trace.t;
  const double y0 = trace.y[0][io];
  const double r_final = trace.r.back();
  const double span = r_final - y0;

  // Step-response figures on the progress p = (y - y0) / (r_final - y0), which rises 0 -> 1.
  if (span != 0.0) {
    std::vector<double> p(rows);
    for (std::size_t k = 0; k < rows; ++k) p[k] = (trace.y[k][io] - y0) / span;
    const double t10 = first_reach(t, p, 0.1), t90 = first_reach(t, p, 0.9);
    m.rise_time = t90 - t10;  // NaN when either never happens
    double peak = 0.0;
    for (double pk : p) peak = std::max(peak, pk - 1.0);
    m.overshoot_percent = 100.0 * peak;
    // Settling: leave the last excursion outside |p - 1| <= 0.02.
    const double band = 0.02;
    std::size_t last_out = rows;  // none
    for (std::size_t k = rows; k-- > 0;)
      if (std::abs(p[k] - 1.0) > band) {
        last_out = k;
        break;
      }
    if (last_out == rows) {
      m.settling_time = t[0];
    } else if (last_out + 1 < rows) {
      const std::size_t k = last_out;
      const double level = p[k] > 1.0 ? 1.0 + band : 1.0 - band;
      m.settling_time = crossing(t[k], p[k], t[k + 1], p[k + 1], level);
    }  // else: outside at the end, NaN
  }

  double sq = 0.0;
  for (std::size_t k = 0; k < rows; ++k) {
    const double e = trace.y[k][io] - trace.r[k];
    sq += e * e;
    if (ia >= 0) m.peak_abs_alpha = std::max(m.peak_abs_alpha, std::abs(trace.y[k][ia]));
  }
  m.tracking_rms = std::sqrt(sq / static_cast<double>(rows));

  const Index nx = trace.x.empty() ? 0 : trace.x[0].size();
  const Limited lim = limited_signals(settings, nu, nx, ny);
  m.limits = lim.limits;
  for (std::size_t k = 0; k < rows; ++k) {
    if (k < trace.u.size()) {
      for (Index i = 0; i < nu; ++i) {
        const double u = trace.u[k][i];
        const double u_prev = k > 0 ? trace.u[k - 1][i] : (trace.u0.size() > 0 ? trace.u0[i] : 0.0);
        m.max_abs_u = std::max(m.max_abs_u, std::abs(u));
        m.max_abs_du = std::max(m.max_abs_du, std::abs(u - u_prev));
      }
      if (trace.status[k] != static_cast<int>(ControlStatus::ok)) {
        if (m.controller_failures == 0) m.first_failure_time = t[k];
        ++m.controller_failures;
      }
    }
    double hard = 0.0, soft = 0.0;
    for (std::size_t s = 0; s < m.limits.size(); ++s) {
      const double excess = lim.excess(trace, s, k);
      if (!(excess > settings.tolerance)) continue;
      LimitViolations& l = m.limits[s];
      if (l.count == 0) l.first_time = t[k];
      ++l.count;
      l.max_excess = std::max(l.max_excess, excess);
      double& worst = l.soft ? soft : hard;
      worst = std::max(worst, excess);
    }
    if (hard > 0.0) {
      if (m.constraint_violations == 0) m.first_violation_time = t[k];
      ++m.constraint_violations;
      m.max_violation = std::max(m.max_violation, hard);
    }
    if (soft > 0.0) {
      ++m.soft_violations;
      m.max_soft_violation = std::max(m.max_soft_violation, soft);
    }
  }
  return m;
}

}  // namespace empc::sim
