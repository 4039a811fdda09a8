#pragma once
// Builds the runtime objects a spec describes: the plant, the sensor, the controllers, the
// closed-loop and metric settings. The CLI and the Python module share these.
#include <memory>
#include <string>

#include "empc/explicit/solution_file.hpp"
#include "empc/io/spec.hpp"
#include "empc/model/lqr.hpp"
#include "empc/sim/backup_controller.hpp"
#include "empc/sim/closed_loop.hpp"
#include "empc/sim/mpc_controllers.hpp"

namespace empc::io {

/// The plant `kind` (linear or nonlinear) with the spec's mismatch, friction and input disturbance
/// (simulation.mismatch, .friction, .input_disturbance).
std::unique_ptr<sim::Plant> make_plant(const Spec& spec, const std::string& kind);
/// The observer of the spec's offset-free MPC (empty when mpc.disturbance is "none").
mpc::AugmentedObserver make_observer(const Spec& spec);
std::unique_ptr<sim::Sensor> make_sensor(const Spec& spec, const std::string& kind);
/// DLQR with the MPC's Q and R (as in the paper), tracking the MPC's tracked outputs.
std::unique_ptr<sim::LqrController> make_lqr(const Spec& spec);
std::unique_ptr<sim::OnlineMpcController> make_online_mpc(const Spec& spec);
std::unique_ptr<sim::ExplicitMpcController> make_explicit_mpc(const explicit_::SolutionFile& solution);
/// `primary` (an MPC controller of the spec) with the spec's policy on failure (`mpc.on_failure`,
/// sim/backup_controller.hpp): hold, the saturated DLQR, or the online MPC of the spec's problem with
/// every state and output bound softened (a problem without such bounds falls back to the DLQR).
std::unique_ptr<sim::Controller> with_failure_policy(const Spec& spec, std::unique_ptr<sim::Controller> primary);
/// The solution-file record of an explicit solution of the spec's MPC problem.
explicit_::SolutionFile solution_file_for(const Spec& spec, const mpc::CondensedMpc& cm, mpqp::ExplicitSolution sol);

sim::SimulationSettings simulation_settings(const Spec& spec);
sim::MetricSettings metric_settings(const Spec& spec);
/// Number of tracked outputs (entries of r).
Index tracked_count(const Spec& spec);

}  // namespace empc::io
