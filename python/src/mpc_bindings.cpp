// Python bindings of the mpc stage: MpcProblem, its condensing and the parametric QP.
#include "bindings.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::python {

void bind_mpc(py::module_& m) {
  using namespace empc::mpc;
  py::class_<ParametricQp>(m, "ParametricQp",
                           "min 1/2 z'Hz + (f + F theta)'z  s.t.  A z <= b + B theta, theta in the region of interest.")
      .def(py::init<>())
      .def_readwrite("H", &ParametricQp::H)
      .def_readwrite("f", &ParametricQp::f)
      .def_readwrite("F", &ParametricQp::F)
      .def_readwrite("A", &ParametricQp::A)
      .def_readwrite("b", &ParametricQp::b)
      .def_readwrite("B", &ParametricQp::B)
      .def_readwrite("theta_lb", &ParametricQp::theta_lb)
      .def_readwrite("theta_ub", &ParametricQp::theta_ub)
      .def_readwrite("theta_A", &ParametricQp::theta_A)
      .def_readwrite("theta_b", &ParametricQp::theta_b)
      .def_readwrite("parameter_names", &ParametricQp::parameter_names)
      .def_readwrite("name", &ParametricQp::name)
      .def_property_readonly("n", &ParametricQp::n)
      .def_property_readonly("m", &ParametricQp::m)
      .def_property_readonly("p", &ParametricQp::p)
      .def("validate", &ParametricQp::validate)
      .def("__repr__", [](const ParametricQp& q) {
        return "<empc.ParametricQp n=" + std::to_string(q.n()) + " m=" + std::to_string(q.m()) +
               " p=" + std::to_string(q.p()) + ">";
      });

  auto problem = py::class_<MpcProblem>(m, "MpcProblem", "The MPC specification (see include/empc/mpc/mpc_problem.hpp).")
      .def(py::init<>())
      .def_readwrite("model", &MpcProblem::model)
      .def_readwrite("horizon", &MpcProblem::horizon)
      .def_readwrite("tracked_outputs", &MpcProblem::tracked_outputs)
      .def_readwrite("u_min", &MpcProblem::u_min)
      .def_readwrite("u_max", &MpcProblem::u_max)
      .def_readwrite("du_min", &MpcProblem::du_min)
      .def_readwrite("du_max", &MpcProblem::du_max)
      .def_readwrite("x_min", &MpcProblem::x_min)
      .def_readwrite("x_max", &MpcProblem::x_max)
      .def_readwrite("y_min", &MpcProblem::y_min)
      .def_readwrite("y_max", &MpcProblem::y_max)
      .def_readwrite("soft_states", &MpcProblem::soft_states)
      .def_readwrite("soft_outputs", &MpcProblem::soft_outputs)
      .def_readwrite("soft_quadratic_weight", &MpcProblem::soft_quadratic_weight)
      .def_readwrite("soft_linear_weight", &MpcProblem::soft_linear_weight)
      .def_readwrite("move_blocks", &MpcProblem::move_blocks)
      .def_readwrite("terminal_set", &MpcProblem::terminal_set,
                     "\"none\" or \"lqr\" (x_N in the LQR's maximal output-admissible set)")
      .def_readwrite("x_lb", &MpcProblem::x_lb)
      .def_readwrite("x_ub", &MpcProblem::x_ub)
      .def_readwrite("u_prev_lb", &MpcProblem::u_prev_lb)
      .def_readwrite("u_prev_ub", &MpcProblem::u_prev_ub)
      .def_readwrite("r_lb", &MpcProblem::r_lb)
      .def_readwrite("r_ub", &MpcProblem::r_ub)
      .def_readwrite("disturbance", &MpcProblem::disturbance,
                     "\"none\", \"input\" or \"output\": the disturbance model of offset-free tracking")
      .def_readwrite("d_lb", &MpcProblem::d_lb)
      .def_readwrite("d_ub", &MpcProblem::d_ub)
      .def_readwrite("state_names", &MpcProblem::state_names)
      .def_readwrite("input_names", &MpcProblem::input_names)
      .def_readwrite("output_names", &MpcProblem::output_names)
      .def_property_readonly("nx", &MpcProblem::nx)
      .def_property_readonly("nu", &MpcProblem::nu)
      .def_property_readonly("ny", &MpcProblem::ny)
      .def("validate", &MpcProblem::validate);
  // Weights assigned from scalars too: mp.R = 0.1 for a single input.
  def_matrix<MpcProblem>(problem, "Q", &MpcProblem::Q);
  def_matrix<MpcProblem>(problem, "R", &MpcProblem::R);
  def_matrix<MpcProblem>(problem, "P", &MpcProblem::P);

  py::class_<ParameterLayout>(m, "ParameterLayout", "Where x, u_prev, r and d live in theta (offset -1: absent).")
      .def(py::init<>())
      .def_readwrite("x_offset", &ParameterLayout::x_offset)
      .def_readwrite("nx", &ParameterLayout::nx)
      .def_readwrite("u_prev_offset", &ParameterLayout::u_prev_offset)
      .def_readwrite("nu_prev", &ParameterLayout::nu_prev)
      .def_readwrite("r_offset", &ParameterLayout::r_offset)
      .def_readwrite("nr", &ParameterLayout::nr)
      .def_readwrite("d_offset", &ParameterLayout::d_offset)
      .def_readwrite("nd", &ParameterLayout::nd)
      .def_property_readonly("size", &ParameterLayout::size);

  py::class_<CondensedMpc>(m, "CondensedMpc", "An MPC problem condensed into a parametric QP.")
      .def_readonly("qp", &CondensedMpc::qp)
      .def_readonly("layout", &CondensedMpc::layout)
      .def_readonly("nu", &CondensedMpc::nu)
      .def_readonly("n_blocks", &CondensedMpc::n_blocks)
      .def_readonly("has_slack", &CondensedMpc::has_slack)
      .def_readonly("Mx", &CondensedMpc::Mx)
      .def_readonly("Mu", &CondensedMpc::Mu)
      .def_readonly("P", &CondensedMpc::P)
      .def_readonly("Mxd", &CondensedMpc::Mxd)
      .def_readonly("Mud", &CondensedMpc::Mud)
      .def_readonly("terminal_set_rows", &CondensedMpc::terminal_set_rows)
      .def_readonly("terminal_set_steps", &CondensedMpc::terminal_set_steps)
      .def("parameter", &CondensedMpc::parameter, py::arg("x"), py::arg("u_prev") = Vector{}, py::arg("r") = Vector{},
           py::arg("d") = Vector{}, "theta from its parts (parts that are no parameter may be empty).");

  m.def(
      "tracking_target",
      [](const model::DiscreteLti& sys, const std::vector<int>& tracked) {
        Matrix Mx, Mu;
        tracking_target(sys, tracked, Mx, Mu);
        return py::make_tuple(Mx, Mu);
      },
      py::arg("sys"), py::arg("tracked"), "(Mx, Mu): the steady state x_ref = Mx r, u_ref = Mu r.");
  py::class_<DisturbanceModel>(m, "DisturbanceModel", "Bd, Cd of a constant disturbance (docs/mpc.md).")
      .def_readonly("kind", &DisturbanceModel::kind)
      .def_readonly("Bd", &DisturbanceModel::Bd)
      .def_readonly("Cd", &DisturbanceModel::Cd)
      .def_property_readonly("size", &DisturbanceModel::size);
  py::class_<DisturbanceCheck>(m, "DisturbanceCheck", "Detectability of the augmented model (rank condition).")
      .def_readonly("rank", &DisturbanceCheck::rank)
      .def_readonly("required", &DisturbanceCheck::required)
      .def_readonly("pair_detectable", &DisturbanceCheck::pair_detectable)
      .def_readonly("detectable", &DisturbanceCheck::detectable)
      .def_readonly("message", &DisturbanceCheck::message);
  py::class_<ObserverSettings>(m, "ObserverSettings", "Kalman covariances of the offset-free observer.")
      .def(py::init<>())
      .def_readwrite("state_noise", &ObserverSettings::state_noise)
      .def_readwrite("disturbance_noise", &ObserverSettings::disturbance_noise)
      .def_readwrite("measurement_noise", &ObserverSettings::measurement_noise)
      .def_readwrite("measure", &ObserverSettings::measure, "\"outputs\" (y = C x + Cd d) or \"states\" (y = x)");
  py::class_<AugmentedObserver>(m, "AugmentedObserver", "z = [x; d], z+ = A z + B u, y = C z, correction gain L.")
      .def_readonly("A", &AugmentedObserver::A)
      .def_readonly("B", &AugmentedObserver::B)
      .def_readonly("C", &AugmentedObserver::C)
      .def_readonly("L", &AugmentedObserver::L)
      .def_readonly("nx", &AugmentedObserver::nx)
      .def_readonly("nd", &AugmentedObserver::nd)
      .def("error_radius", &AugmentedObserver::error_radius);
  m.def("disturbance_model", &disturbance_model, py::arg("sys"), py::arg("kind"),
        "The disturbance model \"none\", \"input\" or \"output\" of a discrete model.");
  m.def("check_disturbance_model", &check_disturbance_model, py::arg("sys"), py::arg("model"),
        py::arg("measure") = "outputs",
        "rank [A - I, Bd; C, Cd] and (A, C) detectability.");
  m.def("design_observer", &design_observer, py::arg("sys"), py::arg("model"), py::arg("settings") = ObserverSettings{},
        "The steady-state Kalman observer of [x; d].");
  m.def("condense", &condense, py::arg("problem"), "Condenses an MpcProblem into a parametric QP.");
  m.def("flexible_joint_benchmark", &flexible_joint_benchmark, py::arg("horizon"), py::arg("dt") = 0.02,
        "Benchmark FJ-N (shared/benchmarks/flexible-joint.md).");
}

}  // namespace empc::python
