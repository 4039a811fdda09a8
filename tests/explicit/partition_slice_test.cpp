// The slices of a partition: clipping against closed forms, the shared-facet rule, and the slice of
// an mpQP's partition against point location (each grid point of the slice in exactly the polygon of
// the region that contains it).
#include "empc/explicit/partition_slice.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "controller_cases.hpp"
#include "empc/core/error.hpp"

namespace empc::explicit_ {
namespace {

const Polygon2 kUnitSquare{{0, 0}, {1, 0}, {1, 1}, {0, 1}};

TEST(ClipPolygon, ClosedForms) {
  EXPECT_DOUBLE_EQ(polygon_area(kUnitSquare), 1.0);
  EXPECT_DOUBLE_EQ(polygon_area(clip_polygon(kUnitSquare, 1, 1, 1)), 0.5);      // x + y <= 1
  EXPECT_DOUBLE_EQ(polygon_area(clip_polygon(kUnitSquare, 1, 0, 0.25)), 0.25);  // x <= 1/4
  EXPECT_DOUBLE_EQ(polygon_area(clip_polygon(kUnitSquare, 1, 0, 5)), 1.0);      // inactive
  EXPECT_TRUE(clip_polygon(kUnitSquare, 1, 0, -1).empty());                     // empties it
  // [-1, 1]^2 cut by the four diagonals at distance 1 from the centre: four corners of legs 2 - sqrt 2 go.
  Polygon2 P{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  const double s = 1 / std::sqrt(2.0);
  for (const auto& a : std::vector<Point2>{{s, s}, {s, -s}, {-s, s}, {-s, -s}}) P = clip_polygon(P, a[0], a[1], 1.0);
  const double leg = 2 - std::sqrt(2.0);
  EXPECT_NEAR(polygon_area(P), 4 - 2 * leg * leg, 1e-14);
  EXPECT_EQ(P.size(), 8u);
}

TEST(PolygonContains, MarginsInsideAndOutside) {
  EXPECT_TRUE(polygon_contains(kUnitSquare, 0.5, 0.5, 0));
  EXPECT_FALSE(polygon_contains(kUnitSquare, 1.1, 0.5, 0));
  EXPECT_TRUE(polygon_contains(kUnitSquare, 1.05, 0.5, 0.1));    // within the margin
  EXPECT_FALSE(polygon_contains(kUnitSquare, 0.95, 0.5, -0.1));  // not 0.1 inside
}

// Two boxes in 3-D that share the facet theta_2 = 0: a slice at theta_2 = 0 lies in both; exactly one
// keeps it. Off the facet, only the box that holds the plane does.
TEST(SlicePolytope, ASharedFacetIsKeptOnOneSideOnly) {
  auto box = [](double lo, double hi) {
    Matrix E(6, 3);
    E << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1;
    Vector e(6);
    e << 1, 1, 1, 1, hi, -lo;
    return std::pair{E, e};
  };
  const auto [E0, e0] = box(-1, 0);
  const auto [E1, e1] = box(0, 1);
  const SliceBox b{-2, 2, -2, 2};
  for (double t : {0.0, 0.5, -0.5}) {
    const Vector fixed = Vector::Constant(3, t);
    const double a0 = polygon_area(slice_polytope(E0, e0, 0, 1, fixed, b));
    const double a1 = polygon_area(slice_polytope(E1, e1, 0, 1, fixed, b));
    EXPECT_DOUBLE_EQ(a0 + a1, 4.0) << t;  // the slice [-1, 1]^2, drawn once
    EXPECT_TRUE(a0 == 0.0 || a1 == 0.0) << t;
    if (t > 0) {
      EXPECT_EQ(a0, 0.0);
    }
    if (t < 0) {
      EXPECT_EQ(a1, 0.0);
    }
  }
}

TEST(SlicePolytope, RefusesBadArguments) {
  const Matrix E = Matrix::Identity(3, 3);
  const Vector e = Vector::Ones(3), fixed = Vector::Zero(3);
  const SliceBox b{-1, 1, -1, 1};
  EXPECT_THROW(slice_polytope(E, e, 0, 0, fixed, b), Error);
  EXPECT_THROW(slice_polytope(E, e, 0, 3, fixed, b), Error);
  EXPECT_THROW(slice_polytope(E, Vector::Ones(2), 0, 1, fixed, b), Error);
  EXPECT_THROW(slice_polytope(E, e, 0, 1, Vector::Zero(2), b), Error);
  EXPECT_THROW(slice_polytope(E, e, 0, 1, fixed, SliceBox{1, -1, -1, 1}), Error);
}

// FJ-3 through (theta, dtheta) at a fixed reference: every grid point that the sequential search
// locates lies in the polygon of its region (or on a facet, in one of a region that contains it), and
// every point it does not locate lies in no polygon.
TEST(SlicePartition, AgreesWithPointLocation) {
  const auto& c = cases::fj3();
  const auto& sol = c.solution;
  Vector fixed = Vector::Zero(sol.p);
  fixed(sol.p - 1) = 0.3;  // the reference
  const Index i = 0, j = 2;
  const SliceBox box = sampling_slice_box(sol, i, j);
  const auto polys = slice_partition(sol, i, j, fixed, box);
  ASSERT_GT(polys.size(), 10u);
  std::vector<const Polygon2*> of(sol.regions.size(), nullptr);
  for (const auto& sp : polys) of[static_cast<std::size_t>(sp.region)] = &sp.vertices;
  const double scale = std::max(box.x_max - box.x_min, box.y_max - box.y_min);
  const int G = 60;
  long found = 0;
  Vector th = fixed;
  for (int a = 0; a < G; ++a)
    for (int b = 0; b < G; ++b) {
      th(i) = box.x_min + (a + 0.5) * (box.x_max - box.x_min) / G;
      th(j) = box.y_min + (b + 0.5) * (box.y_max - box.y_min) / G;
      const int r = c.law.locate_sequential(th.data());
      if (r >= 0) {
        ++found;
        bool ok = false;
        for (const auto& sp : polys)
          ok =
              ok || (polygon_contains(sp.vertices, th(i), th(j), 1e-7 * scale) && c.law.contains(sp.region, th.data()));
        EXPECT_TRUE(ok) << th.transpose();
      } else {
        for (const auto& sp : polys) EXPECT_FALSE(polygon_contains(sp.vertices, th(i), th(j), -1e-7 * scale));
      }
    }
  EXPECT_GT(found, G * G / 4);
  // The polygons tile the feasible part of the slice: their areas add up to the located fraction.
  double area = 0;
  for (const auto& sp : polys) area += polygon_area(sp.vertices);
  const double box_area = (box.x_max - box.x_min) * (box.y_max - box.y_min);
  EXPECT_NEAR(area / box_area, static_cast<double>(found) / (G * G), 0.05);
}

}  // namespace
}  // namespace empc::explicit_
