// The geometry of partition slices (explicit_/partition_slice.hpp): empc.plot draws with it.
#include "bindings.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/partition_slice.hpp"

namespace empc::python {

namespace {

using explicit_::Polygon2;

Polygon2 polygon_arg(const Eigen::Ref<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>& v) {
  if (v.size() > 0 && v.cols() != 2)
    throw Error("polygon: expected a k x 2 array of vertices, got " + std::to_string(v.rows()) + " x " +
                std::to_string(v.cols()));
  Polygon2 P(static_cast<std::size_t>(v.size() > 0 ? v.rows() : 0));
  for (std::size_t k = 0; k < P.size(); ++k) P[k] = {v(static_cast<Index>(k), 0), v(static_cast<Index>(k), 1)};
  return P;
}

Matrix polygon_array(const Polygon2& P) {
  Matrix out(static_cast<Index>(P.size()), 2);
  for (std::size_t k = 0; k < P.size(); ++k) out.row(static_cast<Index>(k)) << P[k][0], P[k][1];
  return out;
}

}  // namespace

void bind_partition_slice(py::module_& m) {
  using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  m.def(
      "clip_polygon",
      [](const Eigen::Ref<const RowMatrix>& vertices, double a0, double a1, double b, double tol) {
        return polygon_array(explicit_::clip_polygon(polygon_arg(vertices), a0, a1, b, tol));
      },
      py::arg("vertices"), py::arg("a0"), py::arg("a1"), py::arg("b"), py::arg("tol") = 0.0,
      "The part of a convex polygon (k x 2 vertices, in order) where a0 x + a1 y <= b + tol.");
  m.def(
      "polygon_area", [](const Eigen::Ref<const RowMatrix>& v) { return explicit_::polygon_area(polygon_arg(v)); },
      py::arg("vertices"), "Area of a simple polygon (k x 2 vertices, in order).");
  m.def(
      "slice_polytope",
      [](const Matrix& E, const Vector& e, Index x, Index y, const Vector& fixed, double x_min, double x_max,
         double y_min, double y_max) {
        return polygon_array(explicit_::slice_polytope(E, e, x, y, fixed, {x_min, x_max, y_min, y_max}));
      },
      py::arg("E"), py::arg("e"), py::arg("x"), py::arg("y"), py::arg("fixed"), py::arg("x_min"), py::arg("x_max"),
      py::arg("y_min"), py::arg("y_max"),
      "The slice of {theta : E theta <= e} through `fixed` in (theta_x, theta_y), clipped to the box: a k x 2\n"
      "array of counter-clockwise vertices (0 x 2 when empty). A facet that contains the plane keeps it on\n"
      "one side only.");
}

}  // namespace empc::python
