#include "empc/io/spec.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/core/system_memory.hpp"
#include "empc/core/text.hpp"
#include "empc/model/lqr.hpp"
#include "empc/sim/reference.hpp"
#include "io/toml_table.hpp"

namespace empc::io {

namespace {

using detail::apply_override;
using detail::TableReader;

constexpr double kInf = std::numeric_limits<double>::infinity();

bool symmetric(const Matrix& m) { return (m - m.transpose()).norm() <= 1e-9 * std::max(1.0, m.norm()); }
double min_eigenvalue(const Matrix& m) {
  Eigen::SelfAdjointEigenSolver<Matrix> es(0.5 * (m + m.transpose()), Eigen::EigenvaluesOnly);
  return es.eigenvalues().minCoeff();
}

const std::vector<std::string> kFjStates{"theta", "alpha", "dtheta", "dalpha"};
const std::vector<std::string> kFjOutputs{"theta", "alpha"};

struct ModelNames {
  std::vector<std::string> states, inputs, outputs;
};

// model.kind = "flexible_joint": the paper's model (eq. 7) or the physical one, and the spring.
void read_flexible_joint(const TableReader& mt, const std::string& path, Spec& spec, ModelNames& names) {
  spec.flexible_joint = true;
  for (const char* k : {"A", "B", "C", "D", "discrete"})
    if (mt.has(k)) mt.fail(k, "not used with kind = \"flexible_joint\" (use kind = \"lti\")");
  const std::string source = mt.string("source", "eq7", {"eq7", "physical"});
  const TableReader pt(
      mt.table("physical"), "model.physical", path,
      {"J_hub", "J_arm", "K_s", "B_eq", "torque_gain", "motor_model", "K_t", "K_m", "K_g", "R_m", "eta_g", "eta_m"});
  auto& p = spec.physical;
  p.J_hub = pt.positive("J_hub", p.J_hub);
  p.J_arm = pt.positive("J_arm", p.J_arm);
  p.K_s = pt.positive("K_s", p.K_s);
  p.B_eq = pt.number("B_eq", p.B_eq);
  if (p.B_eq < 0) pt.fail("B_eq", "must be non-negative");
  p.torque_gain = pt.number("torque_gain", p.torque_gain);
  p.motor_model = pt.boolean("motor_model", p.motor_model);
  p.K_t = pt.positive("K_t", p.K_t);
  p.K_m = pt.positive("K_m", p.K_m);
  p.K_g = pt.positive("K_g", p.K_g);
  p.R_m = pt.positive("R_m", p.R_m);
  p.eta_g = pt.positive("eta_g", p.eta_g);
  p.eta_m = pt.positive("eta_m", p.eta_m);
  try {
    p.validate();
  } catch (const Error& e) {
    throw InputError(path, "model.physical", e.what());
  }
  const TableReader st(mt.table("spring"), "model.spring", path, {"r", "R", "d", "L", "K_L", "F_r"});
  spec.spring = model::default_spring_geometry(p.K_s);
  auto& g = spec.spring;
  g.r = st.positive("r", g.r);
  g.R = st.positive("R", g.R);
  g.d = st.number("d", g.d);
  g.L = st.positive("L", g.L);
  g.K_L = st.positive("K_L", g.K_L);
  g.F_r = st.number("F_r", g.F_r);
  try {
    g.validate();
  } catch (const Error& e) {
    throw InputError(path, "model.spring", e.what());
  }
  spec.continuous = source == "eq7" ? model::flexible_joint_paper_eq7() : model::flexible_joint(p);
  spec.has_continuous = true;
  names.states = kFjStates;
  names.inputs = {"u"};
  names.outputs = kFjOutputs;
}

// model.kind = "lti": the matrices (C defaults to I, D to 0). True when they are discrete.
bool read_lti(const TableReader& mt, double dt, Spec& spec, ModelNames& names) {
  if (mt.has("source")) mt.fail("source", "only used with kind = \"flexible_joint\"");
  if (mt.has("physical")) mt.fail("physical", "only used with kind = \"flexible_joint\"");
  if (mt.has("spring")) mt.fail("spring", "only used with kind = \"flexible_joint\"");
  if (!mt.has("A")) mt.fail("A", "missing (the state matrix is required)");
  if (!mt.has("B")) mt.fail("B", "missing (the input matrix is required)");
  const Matrix A = mt.matrix("A", -1, -1, false);
  if (A.rows() == 0 || A.rows() != A.cols())
    mt.fail("A", fmt::format("must be square and non-empty, got {}x{}", A.rows(), A.cols()));
  const Index nx = A.rows();
  if (nx > 100) mt.fail("A", fmt::format("{} states is more than empc supports (100)", nx));
  Matrix B = mt.matrix("B", nx, -1, false);
  if (B.cols() == 0) mt.fail("B", "needs at least one column (input)");
  Matrix C = mt.has("C") ? mt.matrix("C", -1, nx, false) : Matrix::Identity(nx, nx);
  if (C.rows() == 0) mt.fail("C", "needs at least one row (output)");
  Matrix D = mt.has("D") ? mt.matrix("D", C.rows(), B.cols(), false) : Matrix::Zero(C.rows(), B.cols());
  const bool discrete = mt.boolean("discrete", false);
  if (discrete) {
    spec.discrete = model::DiscreteLti(A, B, C, D, dt);
  } else {
    spec.continuous = model::LtiSystem(A, B, C, D);
    spec.has_continuous = true;
  }
  names.states = mt.names("state_names", nx);
  names.inputs = mt.names("input_names", B.cols());
  names.outputs = mt.names("output_names", C.rows());
  return discrete;
}

// [model]: the plant, discretised at model.dt unless it is given discrete.
ModelNames read_model(const TableReader& top, const std::string& path, Spec& spec) {
  if (!top.has("model")) top.fail("model", "missing (the [model] table is required)");
  const TableReader mt(top.table("model"), "model", path,
                       {"kind", "source", "dt", "physical", "spring", "A", "B", "C", "D", "discrete", "state_names",
                        "input_names", "output_names"});
  if (!mt.has("kind")) mt.fail("kind", "missing (\"flexible_joint\" or \"lti\")");
  spec.model_kind = mt.string("kind", "", {"flexible_joint", "lti"});
  if (!mt.has("dt")) mt.fail("dt", "missing (the sampling time in seconds is required)");
  const double dt = mt.positive("dt", 0.0);
  if (dt > 1e4) mt.fail("dt", fmt::format("absurdly large: {} s", dt));
  ModelNames names;
  bool discrete_given = false;
  if (spec.model_kind == "flexible_joint")
    read_flexible_joint(mt, path, spec, names);
  else
    discrete_given = read_lti(mt, dt, spec, names);
  if (!discrete_given) {
    try {
      spec.discrete = model::discretize_zoh(spec.continuous, dt);
    } catch (const Error& e) {
      throw InputError(path, spec.flexible_joint ? "model" : "model.A",
                       fmt::format("cannot discretise at dt = {} s: {}", dt, e.what()));
    }
  }
  if (names.outputs.empty())
    for (Index i = 0; i < spec.discrete.ny(); ++i) names.outputs.push_back(fmt::format("y{}", i + 1));
  return names;
}

// Lower and upper bounds `lo` and `hi` of `size` entries (a scalar broadcasts), either may be absent.
void read_bounds(const TableReader& r, const std::string& lo, const std::string& hi, Index size, Vector& vlo,
                 Vector& vhi) {
  if (size == 0 && (r.has(lo) || r.has(hi)))  // only r can have no entries
    r.fail(r.has(lo) ? lo : hi, "no output is tracked (mpc.track is empty), so there is no reference to bound");
  vlo = r.vector(lo, size, true, true);
  vhi = r.vector(hi, size, true, true);
  for (Index i = 0; i < vlo.size(); ++i)
    if (vlo(i) == kInf) r.fail(lo, fmt::format("entry {} is +inf: a lower bound of +inf leaves nothing feasible", i));
  for (Index i = 0; i < vhi.size(); ++i)
    if (vhi(i) == -kInf) r.fail(hi, fmt::format("entry {} is -inf: an upper bound of -inf leaves nothing feasible", i));
  if (vlo.size() || vhi.size()) {
    if (!vlo.size()) vlo = Vector::Constant(size, -kInf);
    if (!vhi.size()) vhi = Vector::Constant(size, kInf);
    for (Index i = 0; i < size; ++i)
      if (vlo(i) > vhi(i)) r.fail(lo, fmt::format("entry {} ({}) is greater than {} ({})", i, vlo(i), hi, vhi(i)));
  }
}

// mpc.Q, mpc.R and mpc.terminal (a matrix, or "dare", "Q" or "none").
void read_weights(const TableReader& ct, mpc::MpcProblem& m) {
  const Index nx = m.model.nx(), nu = m.model.nu();
  if (!ct.has("Q")) ct.fail("Q", "missing (the state weight is required)");
  m.Q = ct.matrix("Q", nx, nx, true);
  if (!symmetric(m.Q)) ct.fail("Q", "must be symmetric");
  if (min_eigenvalue(m.Q) < -1e-10 * std::max(1.0, m.Q.norm()))
    ct.fail("Q", fmt::format("must be positive semidefinite (smallest eigenvalue {:.6g})", min_eigenvalue(m.Q)));
  if (!ct.has("R")) ct.fail("R", "missing (the input weight is required)");
  m.R = ct.matrix("R", nu, nu, true);
  if (!symmetric(m.R)) ct.fail("R", "must be symmetric");
  if (!(min_eigenvalue(m.R) > 1e-12 * std::max(1.0, m.R.norm())))
    ct.fail("R", fmt::format("must be positive definite (smallest eigenvalue {:.6g})", min_eigenvalue(m.R)));
  if (const toml::node* t = ct.node("terminal"); t && t->is_string()) {
    const std::string kind = ct.string("terminal", "dare", {"dare", "Q", "none"});
    if (kind == "Q") m.P = m.Q;
    if (kind == "none") m.P = Matrix::Zero(nx, nx);
  } else if (t) {
    m.P = ct.matrix("terminal", nx, nx, true);
    if (!symmetric(m.P)) ct.fail("terminal", "must be symmetric");
    if (min_eigenvalue(m.P) < -1e-10 * std::max(1.0, m.P.norm())) ct.fail("terminal", "must be positive semidefinite");
  }
}

// [mpc.observer]: the offset-free model's estimator, checked against mpc.disturbance.
void read_observer(const TableReader& ct, const std::string& path, Spec& spec) {
  const auto& m = spec.mpc;
  const TableReader ot(ct.table("observer"), "mpc.observer", path,
                       {"state_noise", "disturbance_noise", "measurement_noise", "measure"});
  auto& o = spec.observer;
  o.state_noise = ot.positive("state_noise", o.state_noise);
  o.disturbance_noise = ot.positive("disturbance_noise", o.disturbance_noise);
  o.measurement_noise = ot.positive("measurement_noise", o.measurement_noise);
  o.measure = ot.string("measure", o.measure, {"outputs", "states"});
  if (o.measure == "states" && m.disturbance == "output")
    ot.fail("measure",
            "\"states\" measures the states, not the outputs an output disturbance adds to (use it with "
            "mpc.disturbance = \"input\")");
  if (m.disturbance != "none") {
    spec.disturbance_check =
        mpc::check_disturbance_model(m.model, mpc::disturbance_model(m.model, m.disturbance), o.measure);
    if (!spec.disturbance_check.detectable)
      ct.fail("disturbance", fmt::format("\"{}\": the augmented model is not detectable, so the disturbance cannot be "
                                         "estimated: {}",
                                         m.disturbance, spec.disturbance_check.message));
  }
}

// mpc.track: the outputs that follow a reference, by name.
void read_tracked(const TableReader& ct, const std::vector<std::string>& output_names, mpc::MpcProblem& m) {
  for (const auto& t : ct.names("track", -1)) {
    auto it = std::find(output_names.begin(), output_names.end(), t);
    if (it == output_names.end()) {
      const std::string hint = closest_match(t, output_names);
      ct.fail("track", fmt::format("'{}' is not an output (outputs: {}){}", t, fmt::join(output_names, ", "),
                                   hint.empty() ? "" : fmt::format("; did you mean '{}'?", hint)));
    }
    const int idx = static_cast<int>(it - output_names.begin());
    if (std::find(m.tracked_outputs.begin(), m.tracked_outputs.end(), idx) != m.tracked_outputs.end())
      ct.fail("track", fmt::format("'{}' is listed twice", t));
    m.tracked_outputs.push_back(idx);
  }
}

// The limits: inputs, moves, states and outputs, which of them are soft, and move blocking.
void read_constraints(const TableReader& ct, mpc::MpcProblem& m) {
  const Index nx = m.model.nx(), nu = m.model.nu(), ny = m.model.ny();
  read_bounds(ct, "u_min", "u_max", nu, m.u_min, m.u_max);
  read_bounds(ct, "du_min", "du_max", nu, m.du_min, m.du_max);
  read_bounds(ct, "x_min", "x_max", nx, m.x_min, m.x_max);
  read_bounds(ct, "y_min", "y_max", ny, m.y_min, m.y_max);
  for (const auto& s : ct.names("soft", -1)) {
    if (s == "states") {
      m.soft_states = true;
    } else if (s == "outputs") {
      m.soft_outputs = true;
    } else {
      ct.fail("soft", fmt::format("'{}' is not one of states, outputs", s));
    }
  }
  m.soft_quadratic_weight = ct.positive("soft_quadratic_weight", m.soft_quadratic_weight);
  m.soft_linear_weight = ct.number("soft_linear_weight", m.soft_linear_weight);
  if (m.soft_linear_weight < 0) ct.fail("soft_linear_weight", "must be non-negative");
  if (ct.has("move_blocks")) {
    const Vector blocks = ct.vector("move_blocks", -1, false, false);
    long total = 0;
    for (Index i = 0; i < blocks.size(); ++i) {
      if (blocks(i) < 1 || std::floor(blocks(i)) != blocks(i))
        ct.fail("move_blocks", fmt::format("entry {} must be a positive integer, got {}", i, blocks(i)));
      m.move_blocks.push_back(static_cast<int>(blocks(i)));
      total += m.move_blocks.back();
    }
    if (total != m.horizon)
      ct.fail("move_blocks", fmt::format("block lengths sum to {}, but the horizon is {}", total, m.horizon));
  }
}

// [mpc.region]: the region of interest of the explicit law's parameters.
void read_region(const TableReader& ct, const std::string& path, mpc::MpcProblem& m) {
  const Index nx = m.model.nx(), nu = m.model.nu();
  const TableReader rt(ct.table("region"), "mpc.region", path,
                       {"x_min", "x_max", "u_prev_min", "u_prev_max", "r_min", "r_max", "d_min", "d_max"});
  read_bounds(rt, "x_min", "x_max", nx, m.x_lb, m.x_ub);
  read_bounds(rt, "u_prev_min", "u_prev_max", nu, m.u_prev_lb, m.u_prev_ub);
  read_bounds(rt, "r_min", "r_max", static_cast<Index>(m.tracked_outputs.size()), m.r_lb, m.r_ub);
  {
    const Index nd = mpc::disturbance_model(m.model, m.disturbance).size();
    if (nd == 0 && (rt.has("d_min") || rt.has("d_max")))
      rt.fail(rt.has("d_min") ? "d_min" : "d_max", "bounds a disturbance, but mpc.disturbance is \"none\"");
    if (nd > 0) read_bounds(rt, "d_min", "d_max", nd, m.d_lb, m.d_ub);
  }
}

// [mpc]: horizon, weights, limits, the offset-free model and the region of interest.
void read_mpc(const TableReader& top, const std::string& path, const ModelNames& names, Spec& spec) {
  if (!top.has("mpc")) top.fail("mpc", "missing (the [mpc] table is required)");
  const TableReader ct(top.table("mpc"), "mpc", path,
                       {"horizon",
                        "Q",
                        "R",
                        "terminal",
                        "track",
                        "u_min",
                        "u_max",
                        "du_min",
                        "du_max",
                        "x_min",
                        "x_max",
                        "y_min",
                        "y_max",
                        "soft",
                        "soft_quadratic_weight",
                        "soft_linear_weight",
                        "move_blocks",
                        "region",
                        "on_failure",
                        "terminal_set",
                        "disturbance",
                        "observer"});
  auto& m = spec.mpc;
  m.model = spec.discrete;
  if (!ct.has("horizon")) ct.fail("horizon", "missing (the prediction horizon N is required)");
  m.horizon = static_cast<int>(ct.integer("horizon", 0, 1, 200));
  read_weights(ct, m);
  if (ct.has("terminal_set")) m.terminal_set = ct.string("terminal_set", "none", {"none", "lqr"});
  m.disturbance = ct.string("disturbance", "none", {"none", "input", "output"});
  read_observer(ct, path, spec);
  if (m.P.size() == 0 && !model::is_stabilisable(m.model.A, m.model.B))
    ct.fail("terminal", "the DARE needs a stabilisable (A, B), and this model is not stabilisable; give a matrix");

  read_tracked(ct, names.outputs, m);
  read_constraints(ct, m);
  read_region(ct, path, m);
  m.state_names = names.states;
  m.input_names = names.inputs;
  m.output_names = names.outputs;
  {
    const std::string policy = ct.string("on_failure", "soft", {"soft", "lqr", "hold"});
    for (auto p : {sim::FailurePolicy::hold, sim::FailurePolicy::lqr, sim::FailurePolicy::soft})
      if (policy == sim::to_string(p)) spec.on_failure = p;
  }
  try {
    m.validate();
  } catch (const Error& e) {
    throw InputError(path, "mpc", e.what());
  }
}

// [simulation]: the closed loop's duration, reference, plant, sensor and the plant's differences.
void read_simulation(const TableReader& top, const std::string& path, Spec& spec) {
  const double dt = spec.discrete.dt;
  const Index nx = spec.discrete.nx(), nu = spec.discrete.nu();
  const TableReader sm(top.table("simulation"), "simulation", path,
                       {"duration", "reference", "plant", "sensor", "encoder_counts", "observer_bandwidth",
                        "integration_step", "x0", "input_disturbance", "friction", "mismatch"});
  auto& s = spec.simulation;
  s.duration = sm.positive("duration", s.duration);
  if (s.duration / dt > 1e7) sm.fail("duration", fmt::format("{} s is more than 10^7 steps of {} s", s.duration, dt));
  s.reference = sm.string("reference", s.reference);
  try {
    (void)sim::Reference::parse(s.reference);
  } catch (const Error& e) {
    sm.fail("reference", e.what());
  }
  s.plant = sm.string("plant", s.plant, {"linear", "nonlinear"});
  s.sensor = sm.string("sensor", s.sensor, {"ideal", "encoder"});
  if (!spec.flexible_joint && s.plant == "nonlinear")
    sm.fail("plant", "the nonlinear plant is the flexible joint: needs model.kind = \"flexible_joint\"");
  if (!spec.flexible_joint && s.sensor == "encoder")
    sm.fail("sensor", "the encoder sensor is the flexible joint's: needs model.kind = \"flexible_joint\"");
  s.encoder_counts = static_cast<int>(sm.integer("encoder_counts", s.encoder_counts, 4, 1L << 30));
  s.observer_bandwidth = sm.positive("observer_bandwidth", s.observer_bandwidth);
  s.integration_step = sm.positive("integration_step", s.integration_step);
  if (s.integration_step > 1e-3) sm.fail("integration_step", "must be at most 0.001 s");
  s.x0 = sm.vector("x0", nx, false, false);
  s.input_disturbance = sm.vector("input_disturbance", nu, true, false);
  {
    const TableReader ft(sm.table("friction"), "simulation.friction", path, {"coulomb", "viscous", "velocity"});
    if (sm.has("friction") && !spec.flexible_joint)
      sm.fail("friction", "acts in the nonlinear flexible joint only: needs model.kind = \"flexible_joint\"");
    auto& f = s.friction;
    f.coulomb = ft.number("coulomb", f.coulomb);
    if (f.coulomb < 0) ft.fail("coulomb", "must be non-negative");
    f.viscous = ft.number("viscous", f.viscous);
    if (f.viscous < 0) ft.fail("viscous", "must be non-negative");
    f.velocity = ft.positive("velocity", f.velocity);
    const TableReader mm(sm.table("mismatch"), "simulation.mismatch", path, {"gain", "K_s", "J_hub", "J_arm", "B_eq"});
    auto& x = s.mismatch;
    x.gain = mm.number("gain", x.gain);
    if (!(x.gain != 0.0)) mm.fail("gain", "must be non-zero");
    for (auto [key, v] : {std::pair<const char*, double*>{"K_s", &x.K_s},
                          {"J_hub", &x.J_hub},
                          {"J_arm", &x.J_arm},
                          {"B_eq", &x.B_eq}}) {
      if (mm.has(key) && !spec.flexible_joint)
        mm.fail(key, "scales a flexible-joint parameter: needs model.kind = \"flexible_joint\"");
      *v = std::string(key) == "B_eq" ? mm.number(key, *v) : mm.positive(key, *v);
      if (*v < 0) mm.fail(key, "must be non-negative");
    }
  }
}

// [explicit]: the mpQP solver's limits.
void read_explicit(const TableReader& top, const std::string& path, Spec& spec) {
  const TableReader et(top.table("explicit"), "explicit", path, {"time_limit", "region_limit", "memory_limit"});
  spec.explicit_solver.time_limit = et.number("time_limit", 0.0);
  if (spec.explicit_solver.time_limit < 0) et.fail("time_limit", "must be non-negative (0: no limit)");
  spec.explicit_solver.region_limit = et.integer("region_limit", 0, 0, 1L << 40);
  spec.explicit_solver.memory_limit = et.number("memory_limit", 0.0);
  if (!(spec.explicit_solver.memory_limit >= 0) || spec.explicit_solver.memory_limit > 1e9)
    et.fail("memory_limit", "must be between 0 and 1e9 GiB (0: half the usable memory)");
}

}  // namespace

Spec parse_spec(std::string_view text, const std::string& path, const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(text, path);
  } catch (const toml::parse_error& e) {
    const auto& src = e.source().begin;
    throw InputError(path, fmt::format("line {}, column {}", src.line, src.column),
                     fmt::format("not valid TOML: {}", e.description()));
  }
  for (const auto& o : overrides) apply_override(root, o, path);

  Spec spec;
  spec.path = path;
  const TableReader top(&root, "", path, {"name", "model", "mpc", "simulation", "explicit"});
  spec.name = top.string("name", "");

  const ModelNames names = read_model(top, path, spec);
  read_mpc(top, path, names, spec);
  read_simulation(top, path, spec);
  read_explicit(top, path, spec);
  return spec;
}

mpqp::MpqpSettings ExplicitSpec::solver_settings() const {
  mpqp::MpqpSettings s;
  s.time_limit = time_limit;
  s.region_limit = region_limit;
  s.memory_limit = gib_bytes(memory_limit);
  return s;
}

Spec load_spec(const std::string& path, const std::vector<std::string>& overrides) {
  std::string text;
  try {
    text = read_file(path);
  } catch (const Error& e) {
    throw InputError(path, "", e.what() + path.size() + 2);
  }
  return parse_spec(text, path, overrides);
}

}  // namespace empc::io
