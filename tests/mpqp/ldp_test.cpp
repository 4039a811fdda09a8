// The least-distance feasibility test against an LP, on a long thin wedge, and its behaviour on data
// that overflows.
#include "mpqp/ldp.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "empc/qp/lp_solver.hpp"

namespace empc::mpqp {
namespace {

// Unit rows, as the solver passes them.
void normalise(Matrix& G, Vector& h) {
  for (Index i = 0; i < G.rows(); ++i) {
    const double n = G.row(i).norm();
    G.row(i) /= n;
    h(i) /= n;
  }
}

TEST(LeastDistance, AgreesWithAnLpOnRandomPolytopes) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss;
  LeastDistance ldp;
  int feasible = 0, empty = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int p = 1 + trial % 7;
    const Index m = p + 1 + trial % 13;
    Matrix G(m, p);
    Vector h(m);
    for (Index i = 0; i < m; ++i) {
      for (int j = 0; j < p; ++j) G(i, j) = gauss(rng);
      h(i) = gauss(rng);  // about half of the polytopes are empty
    }
    normalise(G, h);
    const bool got = ldp.feasible(G, h, 1e-12);
    ASSERT_FALSE(ldp.undecided()) << "trial " << trial;
    // Reference: min s s.t. G t - s <= h; feasible iff s* <= 0 (bounded by s >= -1).
    Matrix A(m + 1, p + 1);
    Vector b(m + 1);
    A.topLeftCorner(m, p) = G;
    A.topRightCorner(m, 1).setConstant(-1.0);
    b.head(m) = h;
    A.bottomRows(1).setZero();
    A(m, p) = -1.0;
    b(m) = 1.0;
    Vector c = Vector::Zero(p + 1);
    c(p) = 1.0;
    const qp::LpResult lp = qp::solve_lp(c, A, b);
    ASSERT_EQ(lp.status, qp::LpStatus::optimal);
    if (std::abs(lp.objective) < 1e-9) continue;  // touching: either answer is right
    EXPECT_EQ(got, lp.objective < 0) << "trial " << trial << ", LP margin " << lp.objective;
    if (got) {
      EXPECT_LE(((G * ldp.t()) - h).maxCoeff(), 1e-9) << "trial " << trial;  // t is a point of the set
      ++feasible;
    } else {
      ++empty;
    }
  }
  EXPECT_GT(feasible, 50);
  EXPECT_GT(empty, 50);
}

TEST(LeastDistance, DataThatOverflowsLeavesTheQuestionOpenInsteadOfStepping) {
  // Right-hand sides near the largest double: the first step puts t near 1e308, the next products
  // overflow. The solver must report undecided (the caller then asks an LP), never index a working
  // row that does not exist (it used to write before its multipliers' buffer).
  LeastDistance ldp;
  const double big = std::numeric_limits<double>::max() / 4;
  for (int p = 1; p <= 9; ++p) {
    Matrix G = Matrix::Zero(p + 2, p);
    Vector h(p + 2);
    for (int j = 0; j < p; ++j) {
      G(j, j) = 1.0;
      h(j) = -big;  // t_j <= -big
    }
    G.row(p).setConstant(-1.0 / std::sqrt(static_cast<double>(p)));
    h(p) = -big;  // sum t >= big sqrt(p): against the rows above
    G.row(p + 1).setConstant(1.0 / std::sqrt(static_cast<double>(p)));
    h(p + 1) = big;
    const bool got = ldp.feasible(G, h, 1e-12);
    EXPECT_TRUE(!got || ldp.undecided() || ((G * ldp.t()) - h).maxCoeff() <= 1e-9 * big) << "p = " << p;
  }
  Matrix G(2, 2);
  G << 1.0, 0.0, 0.0, 1.0;
  Vector h(2);
  h << std::numeric_limits<double>::quiet_NaN(), -1.0;
  const bool got = ldp.feasible(G, h, 1e-12);
  EXPECT_TRUE(got && ldp.undecided());  // a NaN bound: no decision, on the safe side
}

// A long thin wedge: rows 1 and 2 bound |theta_2| <= 1 - theta_1 nearly (row 2 tilted by kTilt into
// theta_3), and theta_1 >= 1 + kPast asks for the part past the wedge's edge in the theta_1-theta_2 plane,
// which only points far along theta_3 (at theta_3 about -2 kPast / kTilt) reach. The reversed row is then
// numerically a combination of the others (|z| = kTilt), yet the set is not empty: not empty, or no
// decision, never "empty". Farther past the edge, where no point within reach is left, it is empty.
TEST(LeastDistance, ALongThinWedgeIsNotCalledEmpty) {
  constexpr double kTilt = 1e-8;
  LeastDistance ldp;
  for (const double past : {1e-10, 1e-12}) {
    Matrix G(3, 3);
    G << 1, 1, 0, 1, -1, kTilt, -1, 0, 0;
    Vector h(3);
    h << 1, 1, -(1 + past);
    normalise(G, h);
    Vector x(3);  // a point of the set
    x << 1 + past, -past, -2.5 * past / kTilt;
    ASSERT_LE((G * x - h).maxCoeff(), 1e-15) << past;
    EXPECT_TRUE(ldp.feasible(G, h, 1e-12)) << past;
  }
  Matrix G(3, 3);
  G << 1, 1, 0, 1, -1, kTilt, -1, 0, 0;
  Vector h(3);
  h << 1, 1, -1.5;  // theta_3 below -5e7 at least
  normalise(G, h);
  EXPECT_FALSE(ldp.feasible(G, h, 1e-12));
}

}  // namespace
}  // namespace empc::mpqp
