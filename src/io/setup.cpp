#include "empc/io/setup.hpp"

#include <fmt/format.h>

#include "empc/core/error.hpp"

namespace empc::io {

namespace {

// The plant's physical parameters and spring: the spec's, times the mismatch factors.
void mismatched(const Spec& spec, model::FlexibleJointParameters& p, model::SpringGeometry& g) {
  const PlantMismatch& x = spec.simulation.mismatch;
  p = spec.physical;
  g = spec.spring;
  p.K_s *= x.K_s;
  p.J_hub *= x.J_hub;
  p.J_arm *= x.J_arm;
  p.B_eq *= x.B_eq;
  g.K_L *= x.K_s;  // the spring's torque is linear in K_L and F_r together
  g.F_r *= x.K_s;
}

}  // namespace

std::unique_ptr<sim::Plant> make_plant(const Spec& spec, const std::string& kind) {
  const SimulationSpec& sim = spec.simulation;
  std::unique_ptr<sim::Plant> plant;
  if (kind == "linear") {
    if (!sim.friction.none())
      throw InputError(spec.path, "simulation.friction",
                       "acts in the nonlinear plant only: run it with plant \"nonlinear\", or remove the friction");
    if (spec.flexible_joint && !sim.mismatch.physical_none()) {
      model::FlexibleJointParameters p;
      model::SpringGeometry g{};
      mismatched(spec, p, g);
      plant = std::make_unique<sim::LinearPlant>(model::discretize_zoh(model::flexible_joint(p), spec.discrete.dt));
    } else {
      plant = std::make_unique<sim::LinearPlant>(spec.discrete);
    }
  } else if (kind == "nonlinear") {
    if (!spec.flexible_joint)
      throw InputError(spec.path, "simulation.plant", "the nonlinear plant is the flexible joint's");
    model::FlexibleJointParameters p;
    model::SpringGeometry g{};
    mismatched(spec, p, g);
    try {
      plant = std::make_unique<sim::NonlinearFlexibleJointPlant>(p, g, sim.integration_step, sim.friction);
    } catch (const Error& e) {
      throw InputError(spec.path, "simulation", e.what());
    }
  } else {
    throw InputError(spec.path, "simulation.plant", "'" + kind + "' is not one of linear, nonlinear");
  }
  const bool disturbed = sim.input_disturbance.size() > 0 && sim.input_disturbance.cwiseAbs().maxCoeff() > 0;
  if (!disturbed && sim.mismatch.gain == 1.0) return plant;
  const Index nu = plant->nu();
  return std::make_unique<sim::InputDisturbedPlant>(
      std::move(plant), disturbed ? sim.input_disturbance : Vector(Vector::Zero(nu)), sim.mismatch.gain);
}

mpc::AugmentedObserver make_observer(const Spec& spec) {
  if (spec.mpc.disturbance == "none") return {};
  try {
    return mpc::design_observer(spec.discrete, mpc::disturbance_model(spec.discrete, spec.mpc.disturbance),
                                spec.observer);
  } catch (const Error& e) {
    throw InputError(spec.path, "mpc.observer", e.what());
  }
}

std::unique_ptr<sim::Sensor> make_sensor(const Spec& spec, const std::string& kind) {
  if (kind == "ideal") return std::make_unique<sim::IdealSensor>();
  if (kind == "encoder") {
    if (!spec.flexible_joint)
      throw InputError(spec.path, "simulation.sensor", "the encoder sensor is the flexible joint's");
    sim::EncoderSettings s;
    s.counts_per_revolution = spec.simulation.encoder_counts;
    s.observer_bandwidth = spec.simulation.observer_bandwidth;
    s.dt = spec.discrete.dt;
    return std::make_unique<sim::EncoderObserverSensor>(s);
  }
  throw InputError(spec.path, "simulation.sensor", "'" + kind + "' is not one of ideal, encoder");
}

std::unique_ptr<sim::LqrController> make_lqr(const Spec& spec) {
  const auto gain = model::dlqr(spec.discrete.A, spec.discrete.B, spec.mpc.Q, spec.mpc.R);
  Matrix Mx, Mu;
  mpc::tracking_target(spec.discrete, spec.mpc.tracked_outputs, Mx, Mu);
  return std::make_unique<sim::LqrController>(gain.K, Mx, Mu);
}

std::unique_ptr<sim::OnlineMpcController> make_online_mpc(const Spec& spec) {
  auto c = std::make_unique<sim::OnlineMpcController>(mpc::condense(spec.mpc), spec.mpc.u_min, spec.mpc.u_max);
  if (spec.mpc.disturbance != "none") c->set_observer(make_observer(spec));
  return c;
}

std::unique_ptr<sim::ExplicitMpcController> make_explicit_mpc(const explicit_::SolutionFile& f) {
  if (f.kind != "mpc")
    throw InputError(f.source, "kind",
                     "this solution was made from an mpQP file, not an MPC spec: it has no controller");
  explicit_::ExplicitController law(f.solution, f.n_output);
  auto c = std::make_unique<sim::ExplicitMpcController>(std::move(law), f.layout, f.u_min, f.u_max);
  if (f.layout.nd > 0) c->set_observer(f.observer);
  return c;
}

std::unique_ptr<sim::Controller> with_failure_policy(const Spec& spec, std::unique_ptr<sim::Controller> primary) {
  const auto& m = spec.mpc;
  std::unique_ptr<sim::Controller> backup;
  const bool bounded = m.x_min.size() > 0 || m.x_max.size() > 0 || m.y_min.size() > 0 || m.y_max.size() > 0;
  if (spec.on_failure == sim::FailurePolicy::lqr || (spec.on_failure == sim::FailurePolicy::soft && !bounded)) {
    backup = make_lqr(spec);
  } else if (spec.on_failure == sim::FailurePolicy::soft) {
    mpc::MpcProblem soft = m;
    soft.soft_states = m.x_min.size() > 0 || m.x_max.size() > 0;
    soft.soft_outputs = m.y_min.size() > 0 || m.y_max.size() > 0;
    auto mpc = std::make_unique<sim::OnlineMpcController>(mpc::condense(soft), m.u_min, m.u_max);
    if (m.disturbance != "none") mpc->set_observer(make_observer(spec));
    backup = std::move(mpc);
  }
  return std::make_unique<sim::BackupController>(std::move(primary), std::move(backup), spec.on_failure, m.u_min,
                                                 m.u_max, m.du_min, m.du_max);
}

explicit_::SolutionFile solution_file_for(const Spec& spec, const mpc::CondensedMpc& cm, mpqp::ExplicitSolution sol) {
  explicit_::SolutionFile f;
  f.solution = std::move(sol);
  f.kind = "mpc";
  f.source = spec.path;
  f.name = spec.name;
  f.n_output = cm.nu;
  f.output_names = spec.mpc.input_names;
  if (f.output_names.empty())
    for (Index i = 0; i < cm.nu; ++i)
      f.output_names.push_back(cm.nu == 1 ? std::string("u") : fmt::format("u{}", i + 1));
  f.layout = cm.layout;
  f.u_min = spec.mpc.u_min;
  f.u_max = spec.mpc.u_max;
  if (cm.layout.nu_prev > 0) {
    f.du_min = spec.mpc.du_min;
    f.du_max = spec.mpc.du_max;
  }
  f.dt = spec.discrete.dt;
  f.problem = mpc::fingerprint(spec.mpc);
  f.observer = make_observer(spec);
  return f;
}

sim::SimulationSettings simulation_settings(const Spec& spec) {
  sim::SimulationSettings s;
  s.duration = spec.simulation.duration;
  s.dt = spec.discrete.dt;
  s.x0 = spec.simulation.x0.size() ? spec.simulation.x0 : Vector::Zero(spec.discrete.nx());
  s.u0 = Vector::Zero(spec.discrete.nu());
  s.u_min = spec.mpc.u_min;
  s.u_max = spec.mpc.u_max;
  s.C = spec.discrete.C;
  return s;
}

sim::MetricSettings metric_settings(const Spec& spec) {
  sim::MetricSettings m;
  m.tracked_output = spec.mpc.tracked_outputs.empty() ? 0 : spec.mpc.tracked_outputs.front();
  m.alpha_output = spec.flexible_joint ? 1 : -1;
  m.y_min = spec.mpc.y_min;
  m.y_max = spec.mpc.y_max;
  m.u_min = spec.mpc.u_min;
  m.u_max = spec.mpc.u_max;
  m.du_min = spec.mpc.du_min;
  m.du_max = spec.mpc.du_max;
  m.x_min = spec.mpc.x_min;
  m.x_max = spec.mpc.x_max;
  m.soft_states = spec.mpc.soft_states;
  m.soft_outputs = spec.mpc.soft_outputs;
  m.state_names = spec.mpc.state_names;
  m.output_names = spec.mpc.output_names;
  m.input_names = spec.mpc.input_names;
  return m;
}

Index tracked_count(const Spec& spec) { return static_cast<Index>(spec.mpc.tracked_outputs.size()); }

}  // namespace empc::io
