#pragma once
// Shared declarations of the pybind11 module `empc._empc`. Each bind_<stage>() adds the classes and
// functions of one pipeline stage to the module; they are called in pipeline order by module.cpp.
#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl_bind.h>

#include <vector>

#include "empc/mpqp/mpqp_solver.hpp"

// The regions of a solution are exposed as a list-like view (no copy on every access).
PYBIND11_MAKE_OPAQUE(std::vector<empc::mpqp::CriticalRegion>)

namespace empc::python {

namespace py = pybind11;

void bind_core(py::module_& m);
void bind_model(py::module_& m);
void bind_qp(py::module_& m);
void bind_mpc(py::module_& m);
void bind_mpqp(py::module_& m);
void bind_explicit(py::module_& m);
void bind_partition_slice(py::module_& m);
void bind_verify(py::module_& m);
void bind_codegen(py::module_& m);
void bind_sim(py::module_& m);
void bind_io(py::module_& m);
void bind_design(py::module_& m);

/// A matrix argument: a 2-D array, or a scalar (a Python number or a 0-d array) as a 1 x 1 matrix, as
/// python-control accepts R = 1.0 for a single input.
Matrix matrix_arg(const py::object& value);

/// A Matrix member of T as a property: reads as a numpy view into the object (as def_readwrite),
/// assigned from anything matrix_arg accepts.
template <typename T, typename C>
void def_matrix(C& cls, const char* name, Matrix T::*member) {
  cls.def_property(
      name, [member](T& self) -> Matrix& { return self.*member; },
      [member](T& self, const py::object& v) { self.*member = matrix_arg(v); }, py::return_value_policy::reference_internal);
}

/// Rows of a (rows x cols) matrix from a list of equally long vectors (empty list: 0 x cols).
Matrix stack_rows(const std::vector<Vector>& rows, Index cols);

}  // namespace empc::python
