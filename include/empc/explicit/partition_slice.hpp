#pragma once
// A 2-D slice through a partition: each region's intersection with the plane through `fixed` spanned
// by two parameters, as a convex polygon. The geometry of the partition figures (empc design, empc.plot).
#include <array>
#include <vector>

#include "empc/core/types.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {

using Point2 = std::array<double, 2>;
using Polygon2 = std::vector<Point2>;  ///< vertices in counter-clockwise order

/// The rectangle [x_min, x_max] x [y_min, y_max] of a slice.
struct SliceBox {
  double x_min = 0, x_max = 0, y_min = 0, y_max = 0;
};

struct SlicePolygon {
  int region = -1;    ///< index of the region in the solution
  Polygon2 vertices;  ///< its intersection with the slice (at least three vertices)
};

/// The part of the convex polygon P where a0 x + a1 y <= b + tol (Sutherland-Hodgman for one
/// half-plane; the order of the vertices is kept).
Polygon2 clip_polygon(const Polygon2& P, double a0, double a1, double b, double tol = 0.0);

/// Area of a simple polygon (shoelace formula).
double polygon_area(const Polygon2& P);

/// Whether (x, y) lies in the counter-clockwise convex polygon P or within `margin` of it (a negative
/// margin: at least -margin inside every edge).
bool polygon_contains(const Polygon2& P, double x, double y, double margin);

/// The slice of the polytope {theta : E theta <= e} through `fixed` (its entries x and y are ignored)
/// in the coordinates (theta_x, theta_y), clipped to `box`: empty when the slice misses it or is
/// degenerate. A row without a component along the plane whose facet contains the plane (a facet shared
/// by two regions) keeps the plane on one side only: the plane is perturbed symbolically along a fixed
/// direction of the other coordinates, so exactly one of two regions with opposite facet rows keeps it.
/// Throws empc::Error when x or y is out of range, x == y, sizes disagree or the box is empty.
Polygon2 slice_polytope(const Matrix& E, const Vector& e, Index x, Index y, const Vector& fixed, const SliceBox& box);

/// The slices of every region of `solution` (slice_polytope), without those of area at most
/// `min_area_fraction` of the box.
std::vector<SlicePolygon> slice_partition(const mpqp::ExplicitSolution& solution, Index x, Index y, const Vector& fixed,
                                          const SliceBox& box, double min_area_fraction = 1e-12);

/// The box of the sampling region (sampling_box) on parameters x and y.
SliceBox sampling_slice_box(const mpqp::ExplicitSolution& solution, Index x, Index y);

}  // namespace empc::explicit_
