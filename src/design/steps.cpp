// empc design, steps 1-5: model, DLQR tuning, horizon choice, sampling time, constraints (the
// paper's Section 3.2, Fig. 3-7). Shared helpers of all steps are here too.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "core/json_util.hpp"
#include "design/context.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/io/setup.hpp"
#include "empc/model/lqr.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/sim/mpc_controllers.hpp"

namespace empc::design {

// ---- Shared helpers --------------------------------------------------------------------------------

void Context::write(const std::string& name, std::string_view text) {
  write_file_atomic(path(name), text);
  if (std::find(files.begin(), files.end(), name) == files.end()) files.push_back(name);
}

void Context::write_trace(const std::string& name, const sim::Trace& trace) {
  const sim::MetricSettings limits = io::metric_settings(spec);
  trace.write_csv(path(name), spec.mpc.state_names, spec.mpc.output_names, &limits);
  files.push_back(name);
}

json number(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json complex_json(const Eigen::VectorXcd& v) {
  std::vector<std::complex<double>> e(v.data(), v.data() + v.size());
  std::sort(e.begin(), e.end(), [](const auto& a, const auto& b) {
    return a.real() != b.real() ? a.real() < b.real() : a.imag() < b.imag();
  });
  json a = json::array();
  for (const auto& z : e) a.push_back(json::array({z.real(), z.imag()}));
  return a;
}

std::string matrix_label(const Matrix& m) {
  const bool diagonal = m.rows() == m.cols() && (m - Matrix(m.diagonal().asDiagonal())).cwiseAbs().maxCoeff() == 0.0;
  if (!diagonal) return fmt::format("{}x{} matrix", m.rows(), m.cols());
  std::vector<std::string> d;
  for (Index i = 0; i < m.rows(); ++i) d.push_back(fmt::format("{:g}", m(i, i)));
  return fmt::format("diag({})", fmt::join(d, ", "));
}

io::Spec resampled(const io::Spec& spec, double dt) {
  require(spec.has_continuous, "the spec's model is discrete: it cannot be resampled");
  io::Spec s = spec;
  s.discrete = model::discretize_zoh(spec.continuous, dt);
  s.mpc.model = s.discrete;
  return s;
}

io::Spec unconstrained(const io::Spec& spec, int horizon, const Matrix& P) {
  io::Spec s = spec;
  auto& m = s.mpc;
  m.horizon = horizon;
  m.move_blocks.clear();
  m.P = P;
  for (Vector* v :
       {&m.u_min, &m.u_max, &m.du_min, &m.du_max, &m.x_min, &m.x_max, &m.y_min, &m.y_max, &m.u_prev_lb, &m.u_prev_ub})
    v->resize(0);
  m.soft_states = m.soft_outputs = false;
  m.terminal_set = "none";  // (no bound for it to keep)
  return s;
}

Run run_loop(const io::Spec& spec, const io::Spec& limits, sim::Controller& controller, const std::string& reference,
             double duration, const std::string& plant_kind, const std::string& sensor_kind, bool saturate,
             bool plant_effects) {
  io::Spec nominal;
  if (!plant_effects) {
    nominal = spec;
    nominal.simulation.friction = {};
    nominal.simulation.mismatch = {};
    nominal.simulation.input_disturbance.resize(0);
  }
  auto plant = io::make_plant(plant_effects ? spec : nominal, plant_kind);
  auto sensor = io::make_sensor(spec, sensor_kind);
  sim::SimulationSettings s = io::simulation_settings(spec);
  s.duration = duration;
  s.u_min = saturate ? limits.mpc.u_min : Vector();
  s.u_max = saturate ? limits.mpc.u_max : Vector();
  Run r;
  r.trace = sim::simulate(*plant, *sensor, controller, sim::Reference::parse(reference), io::tracked_count(spec), s);
  r.metrics = sim::compute_metrics(r.trace, io::metric_settings(limits));
  return r;
}

namespace {

json matrix_json(const Matrix& m) { return to_json(m); }

Index tracked_output(const io::Spec& s) { return s.mpc.tracked_outputs.empty() ? 0 : s.mpc.tracked_outputs.front(); }

// First time at which the tracked output covers `fraction` of the way to the final reference
// (interpolated), NaN if never.
double time_to_fraction(const sim::Trace& tr, Index out, double fraction) {
  const double y0 = tr.y.front()(out), target = tr.r.back();
  if (target == y0) return NAN;
  for (std::size_t k = 1; k < tr.t.size(); ++k) {
    const double p0 = (tr.y[k - 1](out) - y0) / (target - y0), p1 = (tr.y[k](out) - y0) / (target - y0);
    if (p1 >= fraction && p0 < fraction) return tr.t[k - 1] + (fraction - p0) / (p1 - p0) * (tr.t[k] - tr.t[k - 1]);
  }
  return NAN;
}

// Largest |y_a(t) - y_b(t)| of the tracked output over the common samples, and its RMS.
void response_distance(const sim::Trace& a, const sim::Trace& b, Index out, double& max_abs, double& rms) {
  const std::size_t n = std::min(a.t.size(), b.t.size());
  max_abs = 0;
  double sum = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const double d = a.y[k](out) - b.y[k](out);
    max_abs = std::max(max_abs, std::abs(d));
    sum += d * d;
  }
  rms = n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

// u0 = G theta + g of the unconstrained condensed MPC; returns the state part of -G (so that u = -K x
// near the origin, comparable with the DLQR gain).
Matrix unconstrained_gain(const mpc::CondensedMpc& cm) {
  const Eigen::LLT<Matrix> llt(cm.qp.H);
  const Matrix G = -llt.solve(cm.qp.F).topRows(cm.nu);
  return -G.middleCols(cm.layout.x_offset, cm.layout.nx);
}

double spectral_radius(const Matrix& A) { return A.eigenvalues().cwiseAbs().maxCoeff(); }

struct Weight {
  std::string role, label;
  Matrix Q;
};

// The DLQR tunings of step 2: Q = C'C (the paper's start, Fig. 3), Q = C'Q*C with the tracked output
// weighted ten times more (Fig. 4's trend), the spec's Q (the paper's choice, Eq. 13) and the spec's Q
// with the tracked output weighted ten times more.
std::vector<Weight> weights(const io::Spec& s) {
  const Matrix& C = s.discrete.C;
  const Index t = tracked_output(s);
  const Matrix Ct = C.row(t);
  const Matrix CtC = C.transpose() * C;
  Matrix Qstar = Matrix::Identity(C.rows(), C.rows());
  Qstar(t, t) = 10.0;
  const Matrix CtQC = C.transpose() * Qstar * C;
  double w = (Ct * s.mpc.Q * Ct.transpose())(0, 0) / std::max(1e-300, Ct.squaredNorm());
  if (!(w > 0)) w = 1.0;
  const Matrix heavier = s.mpc.Q + 9.0 * w * Ct.transpose() * Ct / Ct.squaredNorm();
  return {{"CtC", "Q = C'C = " + matrix_label(CtC), CtC},
          {"CtQC", "Q = " + matrix_label(CtQC), CtQC},
          {"spec", "Q = " + matrix_label(s.mpc.Q) + " (spec)", s.mpc.Q},
          {"heavier", "Q = " + matrix_label(heavier), heavier}};
}

io::Spec with_weight(const io::Spec& spec, const Weight& w) {
  io::Spec s = spec;
  if (w.role != "spec") {
    s.mpc.Q = w.Q;
    s.mpc.P.resize(0, 0);  // the DARE of the new Q (Eq. 14)
  }
  return s;
}

}  // namespace

json compute_times(const sim::Trace& tr) {
  std::vector<double> ns(tr.compute_ns.begin(), tr.compute_ns.end());
  if (ns.empty()) return json{{"median_ns", 0}, {"max_ns", 0}};
  std::sort(ns.begin(), ns.end());
  return json{{"median_ns", ns[ns.size() / 2]}, {"max_ns", ns.back()}};
}

// Per-limit violation counts of a trace (samples beyond each output, input and rate limit).
json violation_breakdown(const io::Spec& limits, const sim::Trace& tr) {
  const auto& m = limits.mpc;
  const double tol = 1e-6;
  json j = json::object();
  for (Index i = 0; i < static_cast<Index>(m.output_names.size()); ++i) {
    long n = 0;
    for (const auto& y : tr.y)
      if ((m.y_max.size() && y(i) > m.y_max(i) + tol) || (m.y_min.size() && y(i) < m.y_min(i) - tol)) ++n;
    j[m.output_names[static_cast<std::size_t>(i)]] = n;
  }
  long nu = 0, ndu = 0;
  Vector prev = tr.u0.size() ? tr.u0 : Vector::Zero(limits.discrete.nu());
  for (const auto& u : tr.u) {
    if ((m.u_max.size() && (u - m.u_max).maxCoeff() > tol) || (m.u_min.size() && (m.u_min - u).maxCoeff() > tol)) ++nu;
    const Vector du = u - prev;
    if ((m.du_max.size() && (du - m.du_max).maxCoeff() > tol) || (m.du_min.size() && (m.du_min - du).maxCoeff() > tol))
      ++ndu;
    prev = u;
  }
  j["u"] = nu;
  j["du"] = ndu;
  return j;
}

// ---- Step 1: model ---------------------------------------------------------------------------------

void step_model(Context& ctx) {
  const io::Spec& s = ctx.spec;
  json j{{"kind", s.model_kind},          {"states", s.mpc.state_names},         {"inputs", s.mpc.input_names},
         {"outputs", s.mpc.output_names}, {"tracked_output", tracked_output(s)}, {"flexible_joint", s.flexible_joint}};
  if (s.has_continuous) {
    const auto ev = s.continuous.eigenvalues();
    json modes = json::array();
    for (Index i = 0; i < ev.size(); ++i) {
      if (ev(i).imag() <= 0) continue;
      const double wn = std::abs(ev(i));
      modes.push_back({{"natural_frequency_rad_s", wn},
                       {"frequency_hz", wn / (2 * M_PI)},
                       {"damping", -ev(i).real() / wn},
                       {"samples_per_period", 2 * M_PI / wn / s.discrete.dt}});
    }
    j["continuous"] = {{"A", matrix_json(s.continuous.A)}, {"B", matrix_json(s.continuous.B)},
                       {"C", matrix_json(s.continuous.C)}, {"D", matrix_json(s.continuous.D)},
                       {"eigenvalues", complex_json(ev)},  {"oscillatory_modes", modes}};
  } else {
    j["continuous"] = nullptr;
  }
  const auto& d = s.discrete;
  Matrix ctrb(d.nx(), d.nx() * d.nu());
  Matrix AkB = d.B;
  for (Index k = 0; k < d.nx(); ++k) {
    ctrb.middleCols(k * d.nu(), d.nu()) = AkB;
    AkB = d.A * AkB;
  }
  const auto devs = d.eigenvalues();
  j["discrete"] = {{"dt", d.dt},
                   {"A", matrix_json(d.A)},
                   {"B", matrix_json(d.B)},
                   {"C", matrix_json(d.C)},
                   {"D", matrix_json(d.D)},
                   {"eigenvalues", complex_json(devs)},
                   {"spectral_radius", devs.cwiseAbs().maxCoeff()},
                   {"controllability_rank", Eigen::FullPivLU<Matrix>(ctrb).rank()}};
  ctx.summary["model"] = j;
}

// ---- Step 2: DLQR tuning (Fig. 3 and 4) -------------------------------------------------------------

void step_dlqr(Context& ctx) {
  const io::Spec& s = ctx.spec;
  const std::string ref = s.simulation.reference;
  const double T = s.simulation.duration;
  json cases = json::array();
  for (const Weight& w : weights(s)) {
    const io::Spec sw = with_weight(s, w);
    const auto gain = model::dlqr(sw.discrete.A, sw.discrete.B, w.Q, sw.mpc.R);
    auto lqr = io::make_lqr(sw);
    const Run run = run_loop(sw, s, *lqr, ref, T, "linear", "ideal", false);
    const std::string file = "dlqr_" + w.role + ".csv";
    ctx.write_trace(file, run.trace);
    cases.push_back({{"role", w.role},
                     {"label", w.label},
                     {"Q", matrix_json(w.Q)},
                     {"R", matrix_json(sw.mpc.R)},
                     {"K", matrix_json(gain.K)},
                     {"closed_loop_eigenvalues", complex_json(gain.closed_loop_eigenvalues)},
                     {"closed_loop_spectral_radius", gain.closed_loop_eigenvalues.cwiseAbs().maxCoeff()},
                     {"metrics", metrics_json(run.metrics)},
                     {"violations", violation_breakdown(s, run.trace)},
                     {"trace", file}});
  }
  json j{{"reference", ref}, {"duration", T}, {"dt", s.discrete.dt}, {"plant", "linear"}, {"saturation", false}};
  j["cases"] = cases;
  // The paper tuned at its 2 ms acquisition rate (Fig. 3: about 10 % overshoot with Q = C'C).
  const double paper_dt = 0.002;
  if (s.has_continuous && std::abs(s.discrete.dt - paper_dt) > 1e-12) {
    const Weight w = weights(s).front();
    const io::Spec sf = with_weight(resampled(s, paper_dt), w);
    auto lqr = io::make_lqr(sf);
    const Run run = run_loop(sf, s, *lqr, ref, T, "linear", "ideal", false);
    const std::string file = "dlqr_CtC_dt0.002.csv";
    ctx.write_trace(file, run.trace);
    j["paper_dt"] = {{"dt", paper_dt},
                     {"role", w.role},
                     {"label", w.label + ", dt = 2 ms"},
                     {"metrics", metrics_json(run.metrics)},
                     {"trace", file}};
  } else {
    j["paper_dt"] = nullptr;
  }
  ctx.summary["dlqr"] = j;
}

// ---- Step 3: horizon choice (Fig. 5) ----------------------------------------------------------------

void step_horizon(Context& ctx) {
  const io::Spec& s = ctx.spec;
  const std::string ref = s.simulation.reference;
  const double T = s.simulation.duration;
  const Index out = tracked_output(s);
  const auto gain = model::dlqr(s.discrete.A, s.discrete.B, s.mpc.Q, s.mpc.R);
  auto lqr = io::make_lqr(s);
  const Run base = run_loop(s, s, *lqr, ref, T, "linear", "ideal", false);
  const std::string base_file = "horizon_dlqr.csv";
  ctx.write_trace(base_file, base.trace);
  const double k_norm = gain.K.norm();
  json rows = json::array();
  double dare_max = 0;
  for (int N = 1; N <= 10; ++N) {
    // Terminal weight P = Q: the horizon matters (with the DARE's P the unconstrained MPC is the DLQR).
    const io::Spec su = unconstrained(s, N, s.mpc.Q);
    const mpc::CondensedMpc cm = mpc::condense(su.mpc);
    const Matrix K = unconstrained_gain(cm);
    const Matrix K_dare = unconstrained_gain(mpc::condense(unconstrained(s, N, Matrix()).mpc));
    dare_max = std::max(dare_max, (K_dare - gain.K).norm() / k_norm);
    sim::OnlineMpcController c(cm);
    const Run run = run_loop(su, s, c, ref, T, "linear", "ideal", false);
    const std::string file = fmt::format("horizon_N{}.csv", N);
    ctx.write_trace(file, run.trace);
    double dmax = 0, drms = 0;
    response_distance(run.trace, base.trace, out, dmax, drms);
    rows.push_back({{"N", N},
                    {"prediction_time", N * s.discrete.dt},
                    {"K", matrix_json(K)},
                    {"gain_distance", (K - gain.K).norm() / k_norm},
                    {"closed_loop_spectral_radius", spectral_radius(s.discrete.A - s.discrete.B * K)},
                    {"response_distance_max", dmax},
                    {"response_distance_rms", drms},
                    {"metrics", metrics_json(run.metrics)},
                    {"trace", file}});
  }
  ctx.summary["horizon"] = {{"reference", ref},
                            {"duration", T},
                            {"dt", s.discrete.dt},
                            {"Q", matrix_json(s.mpc.Q)},
                            {"terminal", "Q"},
                            {"dlqr", {{"K", matrix_json(gain.K)}, {"metrics", metrics_json(base.metrics)}}},
                            {"dlqr_trace", base_file},
                            {"dare_terminal_max_gain_distance", dare_max},
                            {"cases", rows}};
}

// ---- Step 4: sampling time (Fig. 6) -----------------------------------------------------------------

void step_sampling(Context& ctx) {
  const io::Spec& s = ctx.spec;
  if (!s.has_continuous) {
    ctx.summary["sampling_time"] = {{"skipped", "the spec's model is discrete: it cannot be resampled"}};
    return;
  }
  const std::string ref = s.simulation.reference;
  const double T = s.simulation.duration;
  const double dt0 = s.discrete.dt, dt1 = dt0 / 10;
  const Index out = tracked_output(s);
  json cases = json::array(), dlqr = json::array();
  for (double dt : {dt0, dt1}) {
    const io::Spec sd = resampled(s, dt);
    auto lqr = io::make_lqr(sd);
    const Run run = run_loop(sd, s, *lqr, ref, T, "linear", "ideal", false);
    const std::string file = fmt::format("sampling_dlqr_dt{}.csv", dt);
    ctx.write_trace(file, run.trace);
    dlqr.push_back({{"dt", dt},
                    {"t10", number(time_to_fraction(run.trace, out, 0.1))},
                    {"t50", number(time_to_fraction(run.trace, out, 0.5))},
                    {"metrics", metrics_json(run.metrics)},
                    {"trace", file}});
  }
  for (int N0 : {3, 5}) {
    for (int scale : {1, 10}) {
      const double dt = scale == 1 ? dt0 : dt1;
      const int N = N0 * scale;
      const io::Spec sd = resampled(s, dt);
      const io::Spec su = unconstrained(sd, N, sd.mpc.Q);
      sim::OnlineMpcController c(mpc::condense(su.mpc));
      const Run run = run_loop(su, s, c, ref, T, "linear", "ideal", false);
      const std::string file = fmt::format("sampling_dt{}_N{}.csv", dt, N);
      ctx.write_trace(file, run.trace);
      cases.push_back({{"dt", dt},
                       {"N", N},
                       {"prediction_time", N * dt},
                       {"t10", number(time_to_fraction(run.trace, out, 0.1))},
                       {"t50", number(time_to_fraction(run.trace, out, 0.5))},
                       {"metrics", metrics_json(run.metrics)},
                       {"trace", file}});
    }
  }
  ctx.summary["sampling_time"] = {
      {"reference", ref}, {"duration", T}, {"terminal", "Q"}, {"cases", cases}, {"dlqr", dlqr}};
}

// ---- Step 5: constraints (Fig. 7) -------------------------------------------------------------------

void step_constraints(Context& ctx) {
  const io::Spec& s = ctx.spec;
  const std::string ref = ctx.settings.constraint_reference;
  const double T = s.simulation.duration;
  json cases = json::array();
  int selected = -1;
  std::vector<Weight> ws = weights(s);
  std::stable_partition(ws.begin(), ws.end(), [](const Weight& w) { return w.role == "spec"; });
  for (const Weight& w : ws) {
    const io::Spec sw = with_weight(s, w);
    auto lqr = io::make_lqr(sw);
    const Run rl = run_loop(sw, s, *lqr, ref, T, "linear", "ideal", true);
    auto mpc = io::with_failure_policy(sw, io::make_online_mpc(sw));
    const Run rm = run_loop(sw, s, *mpc, ref, T, "linear", "ideal", true);
    const std::string fl = "constraints_dlqr_" + w.role + ".csv", fm = "constraints_mpc_" + w.role + ".csv";
    ctx.write_trace(fl, rl.trace);
    ctx.write_trace(fm, rm.trace);
    const bool violates = rl.metrics.constraint_violations > 0;
    if (violates && selected < 0) {
      selected = static_cast<int>(cases.size());
      ctx.violating_Q = w.Q;
      ctx.violating_label = w.label;
      ctx.violating_role = w.role;
    }
    cases.push_back(
        {{"role", w.role},
         {"label", w.label},
         {"horizon", sw.mpc.horizon},
         {"dlqr",
          {{"metrics", metrics_json(rl.metrics)}, {"violations", violation_breakdown(s, rl.trace)}, {"trace", fl}}},
         {"mpc",
          {{"metrics", metrics_json(rm.metrics)},
           {"violations", violation_breakdown(s, rm.trace)},
           {"compute", compute_times(rm.trace)},
           {"trace", fm}}},
         {"dlqr_violates", violates},
         {"mpc_violations", rm.metrics.constraint_violations}});
  }
  // The horizon once the constraints are imposed (the paper: "we impose the constraints ... and tune once
  // more"): the violating tuning's constrained MPC for N = 1..10 on the same step.
  json sweep = json::array();
  if (selected >= 0) {
    for (int N = 1; N <= 10; ++N) {
      io::Spec sn = s;
      sn.mpc.horizon = N;
      sn.mpc.move_blocks.clear();
      sn.mpc.Q = ctx.violating_Q;
      if (ctx.violating_role != "spec") sn.mpc.P.resize(0, 0);
      auto mpc = io::with_failure_policy(sn, io::make_online_mpc(sn));
      const Run rm = run_loop(sn, s, *mpc, ref, T, "linear", "ideal", true);
      double peak = -INFINITY;
      for (const auto& y : rm.trace.y) peak = std::max(peak, y(tracked_output(s)));
      sweep.push_back({{"N", N},
                       {"peak_tracked_output", peak},
                       {"metrics", metrics_json(rm.metrics)},
                       {"violations", violation_breakdown(s, rm.trace)}});
    }
  }
  ctx.summary["constraints"] = {{"reference", ref},
                                {"duration", T},
                                {"plant", "linear"},
                                {"saturation", true},
                                {"limits",
                                 {{"u_min", to_json(s.mpc.u_min)},
                                  {"u_max", to_json(s.mpc.u_max)},
                                  {"du_min", to_json(s.mpc.du_min)},
                                  {"du_max", to_json(s.mpc.du_max)},
                                  {"y_min", to_json(s.mpc.y_min)},
                                  {"y_max", to_json(s.mpc.y_max)}}},
                                {"selected", selected >= 0 ? json(selected) : json(nullptr)},
                                {"cases", cases},
                                {"horizon_sweep", sweep}};
}

}  // namespace empc::design
