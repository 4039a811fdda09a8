// The minimal description of random polytopes against an LP per row (a row is a facet when the
// others leave room beyond it), and of polytopes whose facets, duplicates and touching rows are
// known by construction.
#include "mpqp/minimal_rows.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "empc/qp/lp_solver.hpp"

namespace empc::mpqp {
namespace {

constexpr double kUnbounded = std::numeric_limits<double>::infinity();

struct TestPolytope {
  Matrix g;
  Vector h;
  Vector center;
  double radius = 0;
};

void unit_rows(TestPolytope& P) {
  for (Index i = 0; i < P.g.rows(); ++i) {
    const double s = P.g.row(i).norm();
    P.g.row(i) /= s;
    P.h(i) /= s;
  }
}

void add_chebyshev_ball(TestPolytope& P) {
  const qp::ChebyshevBall ball = qp::chebyshev_ball(P.g, P.h);
  ASSERT_EQ(ball.status, qp::LpStatus::optimal);
  ASSERT_GT(ball.radius, 0.0);
  P.center = ball.center;
  P.radius = ball.radius;
}

// Random rows around a point inside, within the box |t_j| <= 3 (its 2 p rows come first).
TestPolytope random_polytope(std::mt19937_64& rng, int p, int m) {
  std::normal_distribution<double> gauss;
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  TestPolytope P;
  P.g = Matrix::Zero(2 * p + m, p);
  P.h = Vector::Constant(2 * p + m, 3.0);
  for (int j = 0; j < p; ++j) {
    P.g(2 * j, j) = 1.0;
    P.g(2 * j + 1, j) = -1.0;
  }
  Vector inside(p);
  for (int j = 0; j < p; ++j) inside(j) = unif(rng) - 0.5;
  for (int i = 2 * p; i < 2 * p + m; ++i) {
    for (int j = 0; j < p; ++j) P.g(i, j) = gauss(rng);
    P.g.row(i).normalize();
    P.h(i) = P.g.row(i).dot(inside) + 0.2 + 2.0 * unif(rng);
  }
  unit_rows(P);
  return P;
}

// max g_i t over the other rows (and g_i t <= h_i + 1, which bounds it), minus h_i: positive for a facet.
double room_beyond(const TestPolytope& P, Index i) {
  Vector b = P.h;
  b(i) += 1.0;
  const qp::LpResult lp = qp::solve_lp(-P.g.row(i).transpose(), P.g, b);
  EXPECT_EQ(lp.status, qp::LpStatus::optimal);
  return -lp.objective - P.h(i);
}

std::vector<int> found(const MinimalRows& rows, bool adjacent) { return adjacent ? rows.adjacent() : rows.keep(); }

TEST(MinimalRows, TheFacetsOfRandomPolytopesAreTheRowsAnLpFindsRoomBeyond) {
  std::mt19937_64 rng(17);
  MinimalRows rows;
  MpqpReport diag;
  int facets = 0, redundant = 0, unclear = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int p = 1 + trial % 6;
    const int m = 2 + trial % 29;
    TestPolytope P = random_polytope(rng, p, m);
    add_chebyshev_ball(P);
    // Every other trial with a box that holds the polytope (it decides some rows without a test).
    const bool boxed = trial % 2 == 1;
    const Vector lo = Vector::Constant(p, boxed ? -3.0 : -kUnbounded);
    const Vector hi = Vector::Constant(p, boxed ? 3.0 : kUnbounded);
    rows.find(P.g, P.h, P.center, P.radius, lo, hi, true, diag);
    const std::vector<int>& keep = rows.keep();
    bool generic = true;
    ASSERT_TRUE(std::is_sorted(keep.begin(), keep.end()));
    for (Index i = 0; i < P.g.rows(); ++i) {
      const double room = room_beyond(P, i);
      const bool kept = std::binary_search(keep.begin(), keep.end(), static_cast<int>(i));
      if (std::abs(room) <= 1e-6) {
        ++unclear;  // (a row through a vertex or nearly so: either answer is right)
        generic = false;
        continue;
      }
      EXPECT_EQ(kept, room > 0) << "trial " << trial << " row " << i << " room " << room;
      (room > 0 ? facets : redundant) += 1;
    }
    // Generic rows touch the polytope only in facets.
    if (generic) {
      EXPECT_EQ(rows.adjacent(), keep) << "trial " << trial;
    }
  }
  EXPECT_GT(facets, 1000);
  EXPECT_GT(redundant, 1000);
  EXPECT_LT(unclear, 10);
  EXPECT_GT(diag.ldps_solved, 0);
}

// The square |t_j| <= 1 with rows added whose fate is known.
TestPolytope square_with_extras() {
  TestPolytope P;
  P.g = Matrix(8, 2);
  P.h = Vector(8);
  P.g << 1, 0,  //
      -1, 0,    //
      0, 1,     //
      0, -1,    //
      1, 1,     // through the corner (1, 1) only: touching, redundant
      1, 0,     // row 0 again: a duplicate
      1, 0,     // parallel to row 0, outside: redundant
      1, -1;    // clear of the square: redundant
  P.h << 1, 1, 1, 1, 2, 1, 2, 3;
  unit_rows(P);
  add_chebyshev_ball(P);
  return P;
}

TEST(MinimalRows, DuplicatesAndATouchingRowOfASquare) {
  const TestPolytope P = square_with_extras();
  MinimalRows rows;
  MpqpReport diag;
  const Vector unbounded = Vector::Constant(2, kUnbounded);
  rows.find(P.g, P.h, P.center, P.radius, -unbounded, unbounded, true, diag);
  EXPECT_EQ(rows.keep(), (std::vector<int>{0, 1, 2, 3}));
  // The corner row touches the square, the duplicate coincides with facet 0: the exploration
  // looks across both.
  EXPECT_EQ(rows.adjacent(), (std::vector<int>{0, 1, 2, 3, 4, 5}));
}

TEST(MinimalRows, WithoutRedundancyRemovalOnlyRowsOfARepeatedNormalGo) {
  const TestPolytope P = square_with_extras();
  MinimalRows rows;
  MpqpReport diag;
  const Vector unbounded = Vector::Constant(2, kUnbounded);
  rows.find(P.g, P.h, P.center, P.radius, -unbounded, unbounded, false, diag);
  // Rows 5 and 6 share row 0's normal with an h no smaller: dropped; nothing is solved.
  EXPECT_EQ(rows.keep(), (std::vector<int>{0, 1, 2, 3, 4, 7}));
  EXPECT_TRUE(rows.adjacent().empty());
  EXPECT_EQ(diag.ldps_solved + diag.lps_solved, 0);
}

TEST(MinimalRows, RepeatedCallsReuseTheirWorkspaces) {
  // The same answers whatever was decided before.
  std::mt19937_64 rng(5);
  std::vector<TestPolytope> polytopes;
  for (int k = 0; k < 20; ++k) {
    polytopes.push_back(random_polytope(rng, 1 + k % 5, 4 + 3 * k));
    add_chebyshev_ball(polytopes.back());
  }
  MinimalRows shared;
  MpqpReport diag;
  for (std::size_t k = 0; k < polytopes.size(); ++k) {
    const TestPolytope& P = polytopes[k];
    const Vector unbounded = Vector::Constant(P.g.cols(), kUnbounded);
    MinimalRows fresh;
    fresh.find(P.g, P.h, P.center, P.radius, -unbounded, unbounded, true, diag);
    shared.find(P.g, P.h, P.center, P.radius, -unbounded, unbounded, true, diag);
    EXPECT_EQ(found(shared, false), found(fresh, false)) << k;
    EXPECT_EQ(found(shared, true), found(fresh, true)) << k;
  }
}

}  // namespace
}  // namespace empc::mpqp
