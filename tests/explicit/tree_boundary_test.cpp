// The rows that the search tree's law leaves check: only those on the boundary of the feasible set. A
// region row without a neighbour whose facet is thin and ends at a sliver that the partition lacks
// (as the mpQP leaves out slivers it finds lower-dimensional) looks like the boundary just beyond its
// facet, yet other regions lie beyond its plane: a law leaf that checked it would turn away their
// parameters. On such a law the tree answers as the sequential search does, a check of the row is
// nowhere in the tree, and the true boundary is still checked. Conversely a region that crosses the
// boundary's plane by a thin sliver only does not take the check off the whole plane.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"

namespace empc::explicit_ {
namespace {

constexpr double kCut = 1e-7;  // the corner that region A lacks: theta_1 + theta_2 > 1 - kCut

// On [-1, 1]^2, one law u = theta_1 + 0.5 theta_2 on two regions: A, the left half less the corner
// theta_1 + theta_2 > 1 - kCut next to (0, 1), and B, the right half. The corner is a hole of area
// kCut^2 / 2; A's row that cuts it has a facet of length kCut sqrt 2 and no neighbour, and B lies
// beyond its plane (at (1, 1) by 1 + kCut).
ExplicitController cut_corner_law() {
  PwaRegion a;
  a.E = Matrix(5, 2);
  a.E << 1, 0, -1, 0, 0, 1, 0, -1, 1, 1;
  a.e = Vector(5);
  a.e << 0, 1, 1, 1, 1 - kCut;
  a.neighbours = {1, -1, -1, -1, -1};
  PwaRegion b;
  b.E = Matrix(4, 2);
  b.E << -1, 0, 1, 0, 0, 1, 0, -1;
  b.e = Vector(4);
  b.e << 0, 1, 1, 1;
  b.neighbours = {0, -1, -1, -1};
  for (PwaRegion* r : {&a, &b}) {
    r->K = Matrix(1, 2);
    r->K << 1.0, 0.5;
    r->k = Vector::Zero(1);
  }
  ExplicitController law({a, b}, 2, 1);
  law.set_complete(true);
  return law;
}

// Whether some leaf of `t` checks the half-space a'theta <= b (within 1e-9, either way of writing it).
bool checks_half_space(const SearchTree& t, const Vector& a, double b) {
  for (const auto& checks : t.leaf_checks)
    for (int code : checks) {
      const double sg = (code & 1) ? -1.0 : 1.0;
      const Vector ha = sg * t.hyperplanes.row(code >> 1).transpose();
      const double hb = sg * t.offsets(code >> 1);
      const double scale = ha.norm() / a.norm();
      if ((ha - scale * a).norm() <= 1e-9 * scale && std::abs(hb - scale * b) <= 1e-9 * scale) return true;
    }
  return false;
}

TEST(TreeBoundary, AThinFacetBesideAHoleIsNoCheck) {
  ExplicitController law = cut_corner_law();
  TreeReport rep;
  law.set_search_tree(build_search_tree(law, {}, &rep));
  const SearchTree& t = law.search_tree();
  Vector cut(2);
  cut << 1, 1;
  EXPECT_FALSE(checks_half_space(t, cut, 1 - kCut));
  Vector right(2);
  right << 1, 0;
  EXPECT_TRUE(checks_half_space(t, right, 1));  // theta_1 <= 1, the boundary, is checked

  // On a grid over [-1.5, 1.5]^2, the points of B beyond the cut's plane among them: the tree answers
  // as the sequential search, with the same value.
  long beyond_cut = 0, outside = 0;
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 60; ++j) {
      const double th[2] = {-1.5 + 0.05 * i, -1.5 + 0.05 * j};
      double u_seq = NAN, u_tree = NAN;
      const EvalStatus s_seq = law.evaluate(th, &u_seq), s_tree = law.evaluate_tree(th, &u_tree);
      ASSERT_EQ(s_seq, s_tree) << th[0] << ", " << th[1];
      if (s_seq == EvalStatus::found) {
        EXPECT_NEAR(u_seq, u_tree, 1e-12);
        beyond_cut += th[0] + th[1] > 1 - kCut + 1e-6 ? 1 : 0;
      } else {
        ++outside;
      }
    }
  EXPECT_GT(beyond_cut, 100);
  EXPECT_GT(outside, 1000);
}

// On [-1, 1]^2, one law u = theta_1 + 0.5 theta_2 on three regions: L = {theta_1 <= 0.5}, a wedge W
// between theta_1 = 0.5 and the line theta_1 = 0.5 + kWedge (kTip - theta_2), narrowing to its tip at
// theta_2 = kTip, past the top theta_2 <= 1 (as a region whose row theta_2 <= 1 the mpQP found
// redundant within its tolerances would), and R, the rest of the square right of W.
constexpr double kWedge = 1e-6, kTip = 1.05;

ExplicitController wedge_law() {
  const double n = std::sqrt(1 + kWedge * kWedge);
  PwaRegion l;
  l.E = Matrix(4, 2);
  l.E << 1, 0, -1, 0, 0, 1, 0, -1;
  l.e = Vector(4);
  l.e << 0.5, 1, 1, 1;
  l.neighbours = {1, -1, -1, -1};
  PwaRegion w;  // theta_1 >= 0.5, theta_1 + kWedge theta_2 <= 0.5 + kWedge kTip, theta_2 >= -1
  w.E = Matrix(3, 2);
  w.E << -1, 0, 1 / n, kWedge / n, 0, -1;
  w.e = Vector(3);
  w.e << -0.5, (0.5 + kWedge * kTip) / n, 1;
  w.neighbours = {0, 2, -1};
  PwaRegion r;
  r.E = Matrix(4, 2);
  r.E << -1 / n, -kWedge / n, 1, 0, 0, 1, 0, -1;
  r.e = Vector(4);
  r.e << -(0.5 + kWedge * kTip) / n, 1, 1, 1;
  r.neighbours = {1, -1, -1, -1};
  for (PwaRegion* x : {&l, &w, &r}) {
    x->K = Matrix(1, 2);
    x->K << 1.0, 0.5;
    x->k = Vector::Zero(1);
  }
  ExplicitController law({l, w, r}, 2, 1);
  law.set_complete(true);
  return law;
}

// W's witnesses (the top of its tip among them) lie beyond theta_2 <= 1, but W crosses that plane only
// by a sliver far thinner than itself: the boundary stays checked, and the tree turns away the
// parameters above the square as the sequential search does, all but those in W's tip.
TEST(TreeBoundary, ASliverPastTheBoundaryLeavesItChecked) {
  ExplicitController law = wedge_law();
  law.set_search_tree(build_search_tree(law));
  Vector top(2);
  top << 0, 1;
  EXPECT_TRUE(checks_half_space(law.search_tree(), top, 1));
  long above = 0;
  for (int i = 0; i <= 60; ++i)
    for (int j = 0; j <= 60; ++j) {
      const double th[2] = {-1.5 + 0.05 * i, -1.5 + 0.05 * j};
      if (i == 40 && th[1] > 1) continue;  // theta_1 = 0.5: in W's tip up to kTip
      double u_seq = NAN, u_tree = NAN;
      const EvalStatus s_seq = law.evaluate(th, &u_seq), s_tree = law.evaluate_tree(th, &u_tree);
      ASSERT_EQ(s_seq, s_tree) << th[0] << ", " << th[1];
      if (s_seq == EvalStatus::found) {
        EXPECT_NEAR(u_seq, u_tree, 1e-12);
      }
      above += th[1] > 1 && s_seq == EvalStatus::outside ? 1 : 0;
    }
  EXPECT_GT(above, 400);
}

}  // namespace
}  // namespace empc::explicit_
