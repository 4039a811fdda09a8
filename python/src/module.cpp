// The Python module `empc._empc`: the C++ library with numpy arrays (Eigen <-> numpy).
#include <string>

#include "bindings.hpp"
#include "empc/core/error.hpp"
#include "empc/core/version.hpp"
#include "empc/model/flexible_joint.hpp"
#include "empc/model/lqr.hpp"
#include "empc/model/lti.hpp"
#include "empc/qp/lp_solver.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::python {

Matrix stack_rows(const std::vector<Vector>& rows, Index cols) {
  if (!rows.empty()) cols = rows.front().size();
  Matrix out(static_cast<Index>(rows.size()), cols);
  for (std::size_t i = 0; i < rows.size(); ++i) {
    require(rows[i].size() == cols, "stack_rows: rows of different lengths");
    out.row(static_cast<Index>(i)) = rows[i].transpose();
  }
  return out;
}

Matrix matrix_arg(const py::object& value) {
  if (!py::isinstance<py::bool_>(value) && (py::isinstance<py::float_>(value) || py::isinstance<py::int_>(value)))
    return Matrix::Constant(1, 1, value.cast<double>());
  if (py::isinstance<py::array>(value) && py::reinterpret_borrow<py::array>(value).ndim() == 0)
    return Matrix::Constant(1, 1, value.attr("item")().cast<double>());
  try {
    return value.cast<Matrix>();
  } catch (const py::cast_error&) {
    throw Error("expected a matrix (a 2-D array of numbers) or a number, got " +
                py::str(py::type::of(value).attr("__name__")).cast<std::string>());
  }
}

void bind_core(py::module_& m) {
  // empc::Error -> empc.Error (a ValueError); empc::InputError -> empc.InputError (an empc.Error)
  // with the attributes file, key and reason. Translators run last-registered first.
  static py::exception<Error> error(m, "Error", PyExc_ValueError);
  static py::exception<InputError> input_error(m, "InputError", error.ptr());
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      py::object exc = py::reinterpret_borrow<py::object>(input_error.ptr())(e.what());
      exc.attr("file") = e.file();
      exc.attr("key") = e.key();
      exc.attr("reason") = e.reason();
      PyErr_SetObject(input_error.ptr(), exc.ptr());
    } catch (const Error& e) {
      error(e.what());
    }
  });
}

void bind_model(py::module_& m) {
  using namespace empc::model;
  auto lti = py::class_<LtiSystem>(m, "LtiSystem", "Continuous-time LTI system dx/dt = A x + B u, y = C x + D u.")
      .def(py::init([](const py::object& a, const py::object& b, const py::object& C, const py::object& D) {
             const Matrix A = matrix_arg(a), B = matrix_arg(b);
             const Matrix Cm = C.is_none() ? Matrix(Matrix::Identity(A.rows(), A.cols())) : matrix_arg(C);
             const Matrix Dm = D.is_none() ? Matrix(Matrix::Zero(Cm.rows(), B.cols())) : matrix_arg(D);
             return LtiSystem(A, B, Cm, Dm);
           }),
           py::arg("A"), py::arg("B"), py::arg("C") = py::none(), py::arg("D") = py::none(),
           "C defaults to the identity (all states measured), D to zero.")
      .def_property_readonly("nx", &LtiSystem::nx)
      .def_property_readonly("nu", &LtiSystem::nu)
      .def_property_readonly("ny", &LtiSystem::ny)
      .def("eigenvalues", &LtiSystem::eigenvalues)
      .def("__repr__", [](const LtiSystem& s) {
        return "<empc.LtiSystem nx=" + std::to_string(s.nx()) + " nu=" + std::to_string(s.nu()) +
               " ny=" + std::to_string(s.ny()) + ">";
      });

  auto dlti = py::class_<DiscreteLti>(m, "DiscreteLti", "Discrete-time LTI system x+ = A x + B u, y = C x + D u, period dt.")
      .def(py::init([](const py::object& a, const py::object& b, const py::object& C, const py::object& D, double dt) {
             const Matrix A = matrix_arg(a), B = matrix_arg(b);
             const Matrix Cm = C.is_none() ? Matrix(Matrix::Identity(A.rows(), A.cols())) : matrix_arg(C);
             const Matrix Dm = D.is_none() ? Matrix(Matrix::Zero(Cm.rows(), B.cols())) : matrix_arg(D);
             return DiscreteLti(A, B, Cm, Dm, dt);
           }),
           py::arg("A"), py::arg("B"), py::arg("C") = py::none(), py::arg("D") = py::none(), py::arg("dt"))
      .def_readwrite("dt", &DiscreteLti::dt)
      .def_property_readonly("nx", &DiscreteLti::nx)
      .def_property_readonly("nu", &DiscreteLti::nu)
      .def_property_readonly("ny", &DiscreteLti::ny)
      .def("eigenvalues", &DiscreteLti::eigenvalues)
      .def("__repr__", [](const DiscreteLti& s) {
        return "<empc.DiscreteLti nx=" + std::to_string(s.nx()) + " nu=" + std::to_string(s.nu()) +
               " ny=" + std::to_string(s.ny()) + " dt=" + std::to_string(s.dt) + ">";
      });

  for (const auto& [name, member] : {std::pair{"A", &LtiSystem::A}, std::pair{"B", &LtiSystem::B},
                                     std::pair{"C", &LtiSystem::C}, std::pair{"D", &LtiSystem::D}})
    def_matrix<LtiSystem>(lti, name, member);
  for (const auto& [name, member] : {std::pair{"A", &DiscreteLti::A}, std::pair{"B", &DiscreteLti::B},
                                     std::pair{"C", &DiscreteLti::C}, std::pair{"D", &DiscreteLti::D}})
    def_matrix<DiscreteLti>(dlti, name, member);

  m.def("discretize_zoh", &discretize_zoh, py::arg("sys"), py::arg("dt"),
        "Zero-order-hold discretisation: exp([A B; 0 0] dt) = [Ad Bd; 0 I].");

  py::class_<FlexibleJointParameters>(m, "FlexibleJointParameters",
                                      "Physical parameters of Eq. 5 and Eq. 6 (defaults reproduce Eq. 7).")
      .def(py::init<>())
      .def_readwrite("J_hub", &FlexibleJointParameters::J_hub)
      .def_readwrite("J_arm", &FlexibleJointParameters::J_arm)
      .def_readwrite("K_s", &FlexibleJointParameters::K_s)
      .def_readwrite("B_eq", &FlexibleJointParameters::B_eq)
      .def_readwrite("torque_gain", &FlexibleJointParameters::torque_gain)
      .def_readwrite("motor_model", &FlexibleJointParameters::motor_model)
      .def_readwrite("K_t", &FlexibleJointParameters::K_t)
      .def_readwrite("K_m", &FlexibleJointParameters::K_m)
      .def_readwrite("K_g", &FlexibleJointParameters::K_g)
      .def_readwrite("R_m", &FlexibleJointParameters::R_m)
      .def_readwrite("eta_g", &FlexibleJointParameters::eta_g)
      .def_readwrite("eta_m", &FlexibleJointParameters::eta_m)
      .def("validate", &FlexibleJointParameters::validate);

  py::class_<SpringGeometry>(m, "SpringGeometry", "Spring geometry of Eq. 1-3 (lengths in m, K_L in N/m, F_r in N).")
      .def(py::init([](double r, double R, double d, double L, double K_L, double F_r) {
             return SpringGeometry{r, R, d, L, K_L, F_r};
           }),
           py::arg("r"), py::arg("R"), py::arg("d"), py::arg("L"), py::arg("K_L"), py::arg("F_r"))
      .def_readwrite("r", &SpringGeometry::r)
      .def_readwrite("R", &SpringGeometry::R)
      .def_readwrite("d", &SpringGeometry::d)
      .def_readwrite("L", &SpringGeometry::L)
      .def_readwrite("K_L", &SpringGeometry::K_L)
      .def_readwrite("F_r", &SpringGeometry::F_r)
      .def("validate", &SpringGeometry::validate);

  m.def("flexible_joint", &flexible_joint, py::arg("params") = FlexibleJointParameters{},
        "Linearised flexible joint (Eq. 5, and Eq. 6 when motor_model), y = [theta, alpha].");
  m.def("flexible_joint_paper_eq7", &flexible_joint_paper_eq7, "The matrices of the paper's Eq. 7 as printed.");
  m.def("default_spring_geometry", &default_spring_geometry, py::arg("K_s") = FlexibleJointParameters{}.K_s);
  m.def("spring_torque", &spring_torque, py::arg("geometry"), py::arg("alpha"));
  m.def("spring_stiffness_eq4", &spring_stiffness_eq4, py::arg("geometry"));

  py::class_<LqrGain>(m, "LqrGain", "DLQR gain u = -K x with the DARE solution P.")
      .def_readonly("K", &LqrGain::K)
      .def_readonly("P", &LqrGain::P)
      .def_readonly("closed_loop_eigenvalues", &LqrGain::closed_loop_eigenvalues)
      .def_readonly("residual", &LqrGain::residual);
  // Scalars are 1 x 1 matrices (matrix_arg), e.g. R = 1.0 for a single input.
  m.def(
      "solve_dare",
      [](const py::object& A, const py::object& B, const py::object& Q, const py::object& R) {
        return solve_dare(matrix_arg(A), matrix_arg(B), matrix_arg(Q), matrix_arg(R));
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"),
      "Stabilising solution P of the discrete algebraic Riccati equation.");
  m.def(
      "dlqr",
      [](const py::object& A, const py::object& B, const py::object& Q, const py::object& R) {
        return dlqr(matrix_arg(A), matrix_arg(B), matrix_arg(Q), matrix_arg(R));
      },
      py::arg("A"), py::arg("B"), py::arg("Q"), py::arg("R"), "Discrete LQR gain.");
  m.def("is_stabilisable", &is_stabilisable, py::arg("A"), py::arg("B"), py::arg("tol") = 1e-9);
}

void bind_qp(py::module_& m) {
  using namespace empc::qp;
  py::class_<QpSettings>(m, "QpSettings")
      .def(py::init([](int max_iterations, double primal_tolerance, double dual_tolerance, double pivot_tolerance) {
             return QpSettings{max_iterations, primal_tolerance, dual_tolerance, pivot_tolerance};
           }),
           py::arg("max_iterations") = 1000, py::arg("primal_tolerance") = 1e-10, py::arg("dual_tolerance") = 1e-14,
           py::arg("pivot_tolerance") = 1e-12)
      .def_readwrite("max_iterations", &QpSettings::max_iterations)
      .def_readwrite("primal_tolerance", &QpSettings::primal_tolerance)
      .def_readwrite("dual_tolerance", &QpSettings::dual_tolerance)
      .def_readwrite("pivot_tolerance", &QpSettings::pivot_tolerance);

  py::class_<QpResult>(m, "QpResult", "Result of a QP solve; status is a string (\"optimal\", \"infeasible\", ...).")
      .def_property_readonly("status", [](const QpResult& r) { return std::string(to_string(r.status)); })
      .def_property_readonly("optimal", [](const QpResult& r) { return r.status == QpStatus::optimal; })
      .def_readonly("z", &QpResult::z)
      .def_readonly("lam", &QpResult::lambda, "multipliers of A z <= b")
      .def_readonly("active_set", &QpResult::active_set)
      .def_readonly("iterations", &QpResult::iterations)
      .def_readonly("objective", &QpResult::objective)
      .def("__repr__", [](const QpResult& r) {
        return "<empc.QpResult status=" + std::string(to_string(r.status)) + " iterations=" +
               std::to_string(r.iterations) + ">";
      });

  m.def("solve_qp", &solve_qp, py::arg("H"), py::arg("f"), py::arg("A"), py::arg("b"),
        py::arg("settings") = QpSettings{}, "Solves min 1/2 z'Hz + f'z s.t. A z <= b (dual active set).");

  py::class_<DualActiveSetSolver>(m, "DualActiveSetSolver",
                                  "QP solver with the factorisation of (H, A) kept between solves of new (f, b).")
      .def(py::init<const Matrix&, const Matrix&, const QpSettings&>(), py::arg("H"), py::arg("A"),
           py::arg("settings") = QpSettings{})
      .def(
          "solve",
          [](DualActiveSetSolver& s, const Vector& f, const Vector& b, const std::vector<int>& warm_start) {
            QpResult r;
            s.solve(f, b, r, warm_start);
            return r;
          },
          py::arg("f"), py::arg("b"), py::arg("warm_start") = std::vector<int>{})
      .def_property_readonly("n", &DualActiveSetSolver::n)
      .def_property_readonly("m", &DualActiveSetSolver::m);

  py::class_<LpResult>(m, "LpResult")
      .def_property_readonly("status", [](const LpResult& r) { return std::string(to_string(r.status)); })
      .def_readonly("x", &LpResult::x)
      .def_readonly("objective", &LpResult::objective)
      .def_readonly("dual", &LpResult::dual)
      .def_readonly("basis", &LpResult::basis)
      .def_readonly("iterations", &LpResult::iterations);
  m.def(
      "solve_lp", [](const Vector& c, const Matrix& A, const Vector& b) { return solve_lp(c, A, b); }, py::arg("c"),
      py::arg("A"), py::arg("b"), "Solves min c'x s.t. A x <= b (x free).");

  py::class_<ChebyshevBall>(m, "ChebyshevBall")
      .def_property_readonly("status", [](const ChebyshevBall& r) { return std::string(to_string(r.status)); })
      .def_readonly("center", &ChebyshevBall::center)
      .def_readonly("radius", &ChebyshevBall::radius);
  m.def(
      "chebyshev_ball", [](const Matrix& A, const Vector& b, double cap) { return chebyshev_ball(A, b, cap); },
      py::arg("A"), py::arg("b"), py::arg("radius_cap") = 1e6, "Largest ball inside {x : A x <= b}.");
}

}  // namespace empc::python

PYBIND11_MODULE(_empc, m) {
  m.doc() = "empc: explicit model predictive control (C++ core)";
  m.attr("__version__") = std::string(empc::kVersion);
  empc::python::bind_core(m);
  empc::python::bind_model(m);
  empc::python::bind_qp(m);
  empc::python::bind_mpc(m);
  empc::python::bind_mpqp(m);
  empc::python::bind_explicit(m);
  empc::python::bind_partition_slice(m);
  empc::python::bind_verify(m);
  empc::python::bind_codegen(m);
  empc::python::bind_sim(m);
  empc::python::bind_io(m);
  empc::python::bind_design(m);
}
