#include "empc/qp/lp_solver.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <optional>

#include "empc/core/error.hpp"
#include "support/random_qp.hpp"

namespace {

using empc::Matrix;
using empc::Vector;
using empc::qp::LpResult;
using empc::qp::LpStatus;
using empc::testing::Rng;

// Brute force: the best feasible vertex over all n-subsets of rows (nullopt: no feasible vertex).
std::optional<double> brute_force(const Vector& c, const Matrix& A, const Vector& b, Vector* argmin = nullptr) {
  const int n = static_cast<int>(A.cols()), m = static_cast<int>(A.rows());
  std::optional<double> best;
  std::vector<int> idx(static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) idx[static_cast<size_t>(k)] = k;
  if (m < n) return best;
  while (true) {
    Matrix S(n, n);
    Vector r(n);
    for (int k = 0; k < n; ++k) {
      S.row(k) = A.row(idx[static_cast<size_t>(k)]);
      r(k) = b(idx[static_cast<size_t>(k)]);
    }
    Eigen::FullPivLU<Matrix> lu(S);
    if (lu.rank() == n) {
      const Vector x = lu.solve(r);
      bool feasible = true;
      for (int i = 0; i < m && feasible; ++i)
        feasible = A.row(i).dot(x) <= b(i) + 1e-9 * (1.0 + A.row(i).norm() * x.norm());
      if (feasible && (!best || c.dot(x) < *best)) {
        best = c.dot(x);
        if (argmin) *argmin = x;
      }
    }
    int k = n - 1;
    while (k >= 0 && idx[static_cast<size_t>(k)] == m - n + k) --k;
    if (k < 0) break;
    ++idx[static_cast<size_t>(k)];
    for (int j = k + 1; j < n; ++j) idx[static_cast<size_t>(j)] = idx[static_cast<size_t>(j - 1)] + 1;
  }
  return best;
}

// Optimality certificate: primal feasible, y >= 0, c + A'y = 0, complementary slackness, c'x = -b'y.
void expect_certificate(const Vector& c, const Matrix& A, const Vector& b, const LpResult& r, double tol = 1e-9) {
  ASSERT_EQ(r.status, LpStatus::optimal);
  const double scale = 1.0 + c.cwiseAbs().maxCoeff();
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    const double rs = 1.0 + A.row(i).norm() * (1.0 + r.x.norm()) + std::abs(b(i));
    EXPECT_LE(A.row(i).dot(r.x) - b(i), tol * rs) << "row " << i;
    EXPECT_GE(r.dual(i), 0.0);
    EXPECT_LE(std::abs(r.dual(i) * (A.row(i).dot(r.x) - b(i))), tol * rs * scale);
  }
  if (A.rows() > 0) {
    EXPECT_LE((c + A.transpose() * r.dual).cwiseAbs().maxCoeff(), tol * scale);
    EXPECT_NEAR(c.dot(r.x), -b.dot(r.dual), tol * scale * (1.0 + r.x.norm() + b.cwiseAbs().maxCoeff()));
  }
  EXPECT_NEAR(r.objective, c.dot(r.x), 1e-12 * (1.0 + std::abs(r.objective)));
}

TEST(LpSolver, RandomBoundedVsBruteForce) {
  Rng rng(42);
  int checked = 0;
  for (int rep = 0; rep < 600; ++rep) {
    const int n = 1 + rep % 4;
    const int m = n + 1 + static_cast<int>(rng() % 7);
    const Matrix A = empc::testing::random_gaussian(rng, m, n);
    const Vector x0 = empc::testing::random_gaussian(rng, n, 1);
    Vector b = A * x0;
    for (int i = 0; i < m; ++i) b(i) += (rng() % 4 == 0) ? 0.0 : empc::testing::uniform(rng, 0.0, 1.0);
    // Dual feasible by construction (c = -A'y, y >= 0): the LP is bounded.
    Vector y = Vector::Zero(m);
    for (int i = 0; i < m; ++i)
      if (rng() % 2) y(i) = empc::testing::uniform(rng, 0.0, 2.0);
    if (y.isZero()) y(0) = 1.0;
    const Vector c = -A.transpose() * y;
    const LpResult r = empc::qp::solve_lp(c, A, b);
    const auto best = brute_force(c, A, b);
    Eigen::FullPivLU<Matrix> lu(A);
    if (lu.rank() < n) continue;  // no vertex to compare with (the certificate is still checked below)
    ASSERT_TRUE(best.has_value());
    expect_certificate(c, A, b, r);
    EXPECT_NEAR(r.objective, *best, 1e-8 * (1.0 + std::abs(*best))) << "rep " << rep;
    ++checked;
  }
  EXPECT_GT(checked, 500);
}

TEST(LpSolver, RandomCostOptimalOrUnbounded) {
  Rng rng(4242);
  int unbounded = 0, optimal = 0;
  for (int rep = 0; rep < 400; ++rep) {
    const int n = 1 + rep % 3;
    const int m = 1 + static_cast<int>(rng() % 6);
    const Matrix A = empc::testing::random_gaussian(rng, m, n);
    const Vector b = A * empc::testing::random_gaussian(rng, n, 1) + Vector::Constant(m, 0.5);
    const Vector c = empc::testing::random_gaussian(rng, n, 1);
    const LpResult r = empc::qp::solve_lp(c, A, b);
    // Reference: add the box |x_k| <= 1e8; the LP is unbounded iff that optimum touches the box (a
    // bounded LP's vertices are far inside it: nearly parallel rows put some at ~1e4).
    Matrix Ab(m + 2 * n, n);
    Vector bb(m + 2 * n);
    Ab << A, Matrix::Identity(n, n), -Matrix::Identity(n, n);
    bb << b, Vector::Constant(2 * n, 1e8);
    Vector xbest;
    const auto best = brute_force(c, Ab, bb, &xbest);
    ASSERT_TRUE(best.has_value());
    const bool ref_unbounded = xbest.cwiseAbs().maxCoeff() > 1e7;  // the optimum sits on the far box
    if (ref_unbounded) {
      EXPECT_EQ(r.status, LpStatus::unbounded) << rep;
      ++unbounded;
    } else {
      expect_certificate(c, A, b, r, 1e-8);
      EXPECT_NEAR(r.objective, *best, 1e-7 * (1.0 + std::abs(*best)));
      ++optimal;
    }
  }
  EXPECT_GT(unbounded, 50);
  EXPECT_GT(optimal, 50);
}

TEST(LpSolver, InfeasibleStartNeedsPhaseOne) {
  // Feasible sets that exclude the origin, vs brute force.
  Rng rng(5);
  for (int rep = 0; rep < 300; ++rep) {
    const int n = 2 + rep % 3;
    const int m = n + 2 + static_cast<int>(rng() % 5);
    const Matrix A = empc::testing::random_gaussian(rng, m, n);
    const Vector x0 = 5.0 * empc::testing::random_gaussian(rng, n, 1);
    Vector b = A * x0;
    for (int i = 0; i < m; ++i) b(i) += empc::testing::uniform(rng, 0.0, 0.5);
    Vector y = Vector::Zero(m);
    for (int i = 0; i < m; ++i) y(i) = empc::testing::uniform(rng, 0.0, 1.0);
    const Vector c = -A.transpose() * y;
    const LpResult r = empc::qp::solve_lp(c, A, b);
    const auto best = brute_force(c, A, b);
    ASSERT_TRUE(best.has_value());
    expect_certificate(c, A, b, r);
    EXPECT_NEAR(r.objective, *best, 1e-8 * (1.0 + std::abs(*best)));
  }
}

TEST(LpSolver, DegenerateVertexAndDuplicates) {
  Rng rng(9);
  for (int rep = 0; rep < 200; ++rep) {
    const int n = 2 + rep % 4;
    // Many rows through one vertex (weakly and strongly active), duplicated rows, slack rows.
    empc::testing::RandomLp lp = empc::testing::random_lp(rng, n, 4 * n, 2 * n);
    Matrix A(lp.A.rows() + n, n);
    Vector b(lp.A.rows() + n);
    A.topRows(lp.A.rows()) = lp.A;
    b.head(lp.A.rows()) = lp.b;
    for (int k = 0; k < n; ++k) {
      A.row(lp.A.rows() + k) = lp.A.row(lp.active[static_cast<size_t>(k)]);
      b(lp.A.rows() + k) = lp.b(lp.active[static_cast<size_t>(k)]);
    }
    const LpResult r = empc::qp::solve_lp(lp.c, A, b);
    expect_certificate(lp.c, A, b, r);
    EXPECT_LE((r.x - lp.x).norm(), 1e-8 * (1.0 + lp.x.norm()));
    EXPECT_NEAR(r.objective, lp.c.dot(lp.x), 1e-9 * (1.0 + std::abs(r.objective)));
    EXPECT_EQ(static_cast<int>(r.basis.size()), n);
  }
  // A highly degenerate pyramid apex: 40 rows through the origin in 3-d.
  const int m = 40;
  Matrix A(m, 3);
  for (int i = 0; i < m; ++i) {
    const double phi = 2.0 * std::numbers::pi * i / m;
    A.row(i) << std::cos(phi), std::sin(phi), -1.0;  // z >= cos/sin combination: a cone with apex 0
  }
  Vector c(3);
  c << 0.1, -0.05, 1.0;  // minimise z (plus a tilt): the apex
  const LpResult r = empc::qp::solve_lp(c, A, Vector::Zero(m));
  expect_certificate(c, A, Vector::Zero(m), r);
  EXPECT_LE(r.x.norm(), 1e-10);
}

TEST(LpSolver, InfeasibleAndUnbounded) {
  Matrix A(2, 1);
  A << 1, -1;
  Vector b(2);
  b << -1, -1;
  EXPECT_EQ(empc::qp::solve_lp(Vector::Ones(1), A, b).status, LpStatus::infeasible);
  // Random infeasible: a1 x <= -1, a2 x <= -1, -(a1 + a2) x <= 1.9 sums to 0 <= -0.1.
  Rng rng(17);
  for (int rep = 0; rep < 50; ++rep) {
    const int n = 2 + rep % 5;
    const Matrix g = empc::testing::random_gaussian(rng, 2, n);
    Matrix Ai(3 + n, n);
    Ai.topRows(n) = empc::testing::random_gaussian(rng, n, n);
    Ai.row(n) = g.row(0);
    Ai.row(n + 1) = g.row(1);
    Ai.row(n + 2) = -(g.row(0) + g.row(1));
    // The first n rows hold slack 1 at a point where the last three are (nearly) satisfied.
    const Vector xh = g.completeOrthogonalDecomposition().solve(Vector::Constant(2, -1.05));
    Vector bi(3 + n);
    bi.head(n) = Ai.topRows(n) * xh + Vector::Ones(n);
    bi.tail(3) << -1, -1, 1.9;
    EXPECT_EQ(empc::qp::solve_lp(empc::testing::random_gaussian(rng, n, 1), Ai, bi).status, LpStatus::infeasible);
    bi(n + 2) = 2.1;  // now 0 <= 0.1: feasible, xh satisfies every row
    const LpResult r = empc::qp::solve_lp(Vector::Zero(n), Ai, bi);
    EXPECT_EQ(r.status, LpStatus::optimal);
  }
  // min x s.t. x <= 1: unbounded. No rows with c != 0: unbounded; with c = 0: optimal.
  Matrix A1(1, 1);
  A1 << 1;
  EXPECT_EQ(empc::qp::solve_lp(Vector::Ones(1), A1, Vector::Ones(1)).status, LpStatus::unbounded);
  EXPECT_EQ(empc::qp::solve_lp(Vector::Ones(2), Matrix(0, 2), Vector(0)).status, LpStatus::unbounded);
  EXPECT_EQ(empc::qp::solve_lp(Vector::Zero(2), Matrix(0, 2), Vector(0)).status, LpStatus::optimal);
  EXPECT_EQ(empc::qp::to_string(LpStatus::unbounded), "unbounded");
}

TEST(LpSolver, RankDeficientRows) {
  // Only x0 and x1 appear: x2 is free. With c2 = 0 the optimum is a line (no vertex).
  Matrix A(4, 3);
  A << 1, 0, 0, -1, 0, 0, 0, 1, 0, 0, -1, 0;
  const Vector b = Vector::Ones(4);
  Vector c(3);
  c << 1, -2, 0;
  LpResult r = empc::qp::solve_lp(c, A, b);
  expect_certificate(c, A, b, r);
  EXPECT_NEAR(r.objective, -3.0, 1e-12);
  EXPECT_EQ(r.basis, (std::vector<int>{1, 2}));
  c(2) = 1e-3;
  r = empc::qp::solve_lp(c, A, b);
  EXPECT_EQ(r.status, LpStatus::unbounded);
}

TEST(LpSolver, ZeroRows) {
  Matrix A(3, 2);
  A << 1, 0, 0, 0, 0, 1;
  Vector b(3);
  b << 1, 0.5, 2;
  Vector c(2);
  c << -1, -1;
  LpResult r = empc::qp::solve_lp(c, A, b);
  expect_certificate(c, A, b, r);
  EXPECT_NEAR(r.objective, -3.0, 1e-12);
  b(1) = -1e-6;
  r = empc::qp::solve_lp(c, A, b);
  EXPECT_EQ(r.status, LpStatus::infeasible);
}

TEST(LpSolver, RedundantListOf200Rows) {
  Rng rng(123);
  for (int n : {2, 5, 10}) {
    // The box |x_k| <= 1 among 200 - 2n random redundant rows a'x <= |a|_1 + slack.
    const int m = 200;
    Matrix A(m, n);
    Vector b(m);
    A.topRows(n) = Matrix::Identity(n, n);
    A.middleRows(n, n) = -Matrix::Identity(n, n);
    b.head(2 * n).setOnes();
    for (int i = 2 * n; i < m; ++i) {
      A.row(i) = empc::testing::random_gaussian(rng, 1, n);
      b(i) = A.row(i).cwiseAbs().sum() + (i % 3 == 0 ? 0.0 : 0.2);  // some touch a corner
    }
    for (int rep = 0; rep < 20; ++rep) {
      const Vector c = empc::testing::random_gaussian(rng, n, 1);
      const LpResult r = empc::qp::solve_lp(c, A, b);
      expect_certificate(c, A, b, r);
      EXPECT_NEAR(r.objective, -c.cwiseAbs().sum(), 1e-9 * (1.0 + c.cwiseAbs().sum()));
      // Shifted so that the origin is infeasible (Phase I on 200 rows).
      const Vector shift = 3.0 * Vector::Ones(n);
      const Vector bs = b + A * shift;
      const LpResult rs = empc::qp::solve_lp(c, A, bs);
      expect_certificate(c, A, bs, rs);
      EXPECT_NEAR(rs.objective, -c.cwiseAbs().sum() + c.dot(shift), 1e-9 * (1.0 + c.cwiseAbs().sum() * 4));
    }
    const auto ball = empc::qp::chebyshev_ball(A, b);
    ASSERT_EQ(ball.status, LpStatus::optimal);
    EXPECT_NEAR(ball.radius, 1.0, 1e-9);
  }
}

TEST(LpSolver, IterationLimit) {
  Rng rng(3);
  const empc::testing::RandomLp lp = empc::testing::random_lp(rng, 6, 40);
  empc::qp::LpSettings s;
  s.max_iterations = 1;
  EXPECT_EQ(empc::qp::solve_lp(lp.c, lp.A, lp.b, s).status, LpStatus::iteration_limit);
  EXPECT_THROW(empc::qp::solve_lp(Vector::Ones(2), Matrix::Ones(3, 3), Vector::Ones(3)), empc::Error);
  EXPECT_THROW(empc::qp::solve_lp(Vector::Ones(3), Matrix::Ones(3, 3), Vector::Ones(2)), empc::Error);
  Vector bad = Vector::Ones(3);
  bad(1) = std::numeric_limits<double>::infinity();
  EXPECT_THROW(empc::qp::solve_lp(Vector::Ones(3), Matrix::Ones(3, 3), bad), empc::Error);
}

TEST(ChebyshevBall, BoxAndSimplex) {
  // Box [0, 2] x [-1, 1] x [3, 7]: radius 1, center coordinates 1 and 0, third in [4, 6].
  Matrix A(6, 3);
  A << Matrix::Identity(3, 3), -Matrix::Identity(3, 3);
  Vector b(6);
  b << 2, 1, 7, 0, 1, -3;
  auto ball = empc::qp::chebyshev_ball(A, b);
  ASSERT_EQ(ball.status, LpStatus::optimal);
  EXPECT_NEAR(ball.radius, 1.0, 1e-12);
  EXPECT_NEAR(ball.center(0), 1.0, 1e-12);
  EXPECT_NEAR(ball.center(1), 0.0, 1e-12);
  EXPECT_GE(ball.center(2), 4.0 - 1e-12);
  EXPECT_LE(ball.center(2), 6.0 + 1e-12);
  // Scaled rows do not matter.
  A.row(0) *= 10;
  b(0) *= 10;
  EXPECT_NEAR(empc::qp::chebyshev_ball(A, b).radius, 1.0, 1e-12);
  // Standard simplex {x >= 0, sum x <= 1}: r = 1 / (n + sqrt(n)), center r 1.
  for (int n = 1; n <= 8; ++n) {
    Matrix S(n + 1, n);
    S.topRows(n) = -Matrix::Identity(n, n);
    S.row(n).setOnes();
    Vector sb = Vector::Zero(n + 1);
    sb(n) = 1.0;
    ball = empc::qp::chebyshev_ball(S, sb);
    ASSERT_EQ(ball.status, LpStatus::optimal);
    const double r = 1.0 / (n + std::sqrt(static_cast<double>(n)));
    EXPECT_NEAR(ball.radius, r, 1e-12);
    EXPECT_LE((ball.center - Vector::Constant(n, r)).norm(), 1e-12);
  }
  // Unbounded set: the cap.
  Matrix H(1, 2);
  H << 1, 1;
  ball = empc::qp::chebyshev_ball(H, Vector::Ones(1), 50.0);
  ASSERT_EQ(ball.status, LpStatus::optimal);
  EXPECT_NEAR(ball.radius, 50.0, 1e-12);
}

TEST(ChebyshevBall, AStartPointChangesThePivotsNotTheBall) {
  // Random polytopes around a random centre (every row at distance 0.1 .. 1.1 from it, so the set
  // is bounded with high probability and the optimum unique): the ball started from a point inside,
  // from a point outside and from the origin agree; an inside start needs no more pivots.
  Rng rng(41);
  int fewer = 0;
  for (int rep = 0; rep < 40; ++rep) {
    const int n = 2 + rep % 6, m = 4 * n + 10;
    const Vector centre = empc::testing::random_gaussian(rng, n, 1);
    Matrix A = empc::testing::random_gaussian(rng, m, n);
    Vector b(m);
    for (int i = 0; i < m; ++i)
      b(i) = A.row(i).dot(centre) + A.row(i).norm() * (0.1 + std::abs(std::sin(1.7 * i + rep)));
    const auto ball = empc::qp::chebyshev_ball(A, b, 1e3);
    ASSERT_EQ(ball.status, LpStatus::optimal);
    for (const Vector& start : {Vector(centre), Vector(centre + 5.0 * Vector::Ones(n)), Vector(Vector::Zero(n))}) {
      const auto from = empc::qp::chebyshev_ball(A, b, start, 1e3);
      ASSERT_EQ(from.status, LpStatus::optimal);
      EXPECT_NEAR(from.radius, ball.radius, 1e-10 * (1.0 + ball.radius));
      EXPECT_LE((from.center - ball.center).norm(), 1e-8 * (1.0 + ball.center.norm()));
    }
    if (empc::qp::chebyshev_ball(A, b, centre, 1e3).iterations < ball.iterations) ++fewer;
  }
  EXPECT_GT(fewer, 20);
  // A start of the wrong size or not finite is refused.
  Matrix A = Matrix::Identity(2, 2);
  EXPECT_THROW(empc::qp::chebyshev_ball(A, Vector::Ones(2), Vector::Zero(3), 1.0), empc::Error);
  EXPECT_THROW(empc::qp::chebyshev_ball(A, Vector::Ones(2), Vector::Constant(2, std::nan("")), 1.0), empc::Error);
}

TEST(ChebyshevBall, EmptyFlatAndZeroRows) {
  // Empty: x <= -1 and -x <= -1 (x <= -1, x >= 1): r = -1.
  Matrix A(2, 1);
  A << 1, -1;
  Vector b(2);
  b << -1, -1;
  auto ball = empc::qp::chebyshev_ball(A, b);
  ASSERT_EQ(ball.status, LpStatus::optimal);
  EXPECT_NEAR(ball.radius, -1.0, 1e-12);
  // Flat: x = 1 within a 2-d box.
  Matrix F(4, 2);
  F << 1, 0, -1, 0, 0, 1, 0, -1;
  Vector fb(4);
  fb << 1, -1, 3, 3;
  ball = empc::qp::chebyshev_ball(F, fb);
  ASSERT_EQ(ball.status, LpStatus::optimal);
  EXPECT_NEAR(ball.radius, 0.0, 1e-12);
  EXPECT_NEAR(ball.center(0), 1.0, 1e-12);
  // Zero rows: 0 <= 1 is ignored; 0 <= -1 makes the set empty.
  Matrix Z(5, 2);
  Z << F, Eigen::RowVector2d::Zero();
  Vector zb(5);
  zb << 2, 0, 1, 1, 1;
  ball = empc::qp::chebyshev_ball(Z, zb);
  ASSERT_EQ(ball.status, LpStatus::optimal);
  EXPECT_NEAR(ball.radius, 1.0, 1e-12);
  zb(4) = -1;
  ball = empc::qp::chebyshev_ball(Z, zb);
  EXPECT_EQ(ball.status, LpStatus::infeasible);
  EXPECT_LT(ball.radius, 0.0);
}

}  // namespace

namespace {

// The x_start overload: same optimum as a cold solve (brute force reference), Phase I skipped when
// the start is feasible, and a wrong (infeasible) start falls back to the cold path.
TEST(LpSolver, FeasibleStartPointSkipsPhaseOne) {
  Rng rng(7);
  int checked = 0;
  for (int rep = 0; rep < 300; ++rep) {
    const int n = 1 + rep % 4;
    const int m = n + 2 + static_cast<int>(rng() % 6);
    const Matrix A = empc::testing::random_gaussian(rng, m, n);
    const Vector x0 = empc::testing::random_gaussian(rng, n, 1) + Vector::Constant(n, 4.0);  // origin infeasible
    Vector b = A * x0;
    for (int i = 0; i < m; ++i) b(i) += empc::testing::uniform(rng, 0.1, 1.0);
    Vector y = Vector::Zero(m);
    for (int i = 0; i < m; ++i)
      if (rng() % 2) y(i) = empc::testing::uniform(rng, 0.0, 2.0);
    if (y.isZero()) y(0) = 1.0;
    const Vector c = -A.transpose() * y;
    Eigen::FullPivLU<Matrix> lu(A);
    if (lu.rank() < n) continue;
    const auto best = brute_force(c, A, b);
    ASSERT_TRUE(best.has_value());
    const LpResult warm = empc::qp::solve_lp(c, A, b, x0);
    expect_certificate(c, A, b, warm);
    EXPECT_NEAR(warm.objective, *best, 1e-8 * (1.0 + std::abs(*best))) << "rep " << rep;
    const LpResult bad = empc::qp::solve_lp(c, A, b, Vector(-x0));  // infeasible start: ignored
    expect_certificate(c, A, b, bad);
    EXPECT_NEAR(bad.objective, *best, 1e-8 * (1.0 + std::abs(*best))) << "rep " << rep;
    ++checked;
  }
  EXPECT_GT(checked, 250);
  EXPECT_THROW(empc::qp::solve_lp(Vector::Ones(2), Matrix::Identity(2, 2), Vector::Ones(2), Vector::Ones(3)),
               empc::Error);
  Vector bad = Vector::Zero(2);
  bad(1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(empc::qp::solve_lp(Vector::Ones(2), Matrix::Identity(2, 2), Vector::Ones(2), bad), empc::Error);
}

// An objective limit stops the simplex at the first feasible point at or below it; a limit below the
// optimum changes nothing. Checked against the brute-force optimum on random bounded LPs.
TEST(LpSolver, AnObjectiveLimitStopsAtAFeasiblePointBelowIt) {
  Rng rng(11);
  int stopped = 0, optimal = 0;
  for (int rep = 0; rep < 300; ++rep) {
    const int n = 2 + rep % 4;
    const int m = 2 * n + static_cast<int>(rng() % 6);
    const Matrix A = empc::testing::random_gaussian(rng, m, n);
    Vector b = Vector::Constant(m, 1.0);  // the origin is interior
    Vector y = Vector::Zero(m);
    for (int i = 0; i < m; ++i) y(i) = empc::testing::uniform(rng, 0.1, 1.0);
    const Vector c = -A.transpose() * y;  // bounded below on the set
    const auto best = brute_force(c, A, b);
    ASSERT_TRUE(best.has_value());
    const Vector start = Vector::Zero(n);
    // Halfway between the start's cost (0) and the optimum: reachable, so the solve stops there.
    empc::qp::LpSettings s;
    s.objective_limit = 0.5 * *best;
    const LpResult r = empc::qp::solve_lp(c, A, b, start, s);
    if (r.status == LpStatus::objective_limit) {
      ++stopped;
      EXPECT_LE(r.objective, s.objective_limit);
      EXPECT_GE(r.objective, *best - 1e-9 * (1.0 + std::abs(*best)));
      EXPECT_NEAR(r.objective, c.dot(r.x), 1e-12 * (1.0 + std::abs(r.objective)));
      EXPECT_LE((A * r.x - b).maxCoeff(), 1e-9 * (1.0 + r.x.norm())) << "rep " << rep;
    } else {
      ++optimal;  // the optimum itself was the first point below the limit
      expect_certificate(c, A, b, r);
      EXPECT_NEAR(r.objective, *best, 1e-8 * (1.0 + std::abs(*best)));
    }
    // Below the optimum: never reached, the usual optimum.
    s.objective_limit = *best - 1.0;
    const LpResult full = empc::qp::solve_lp(c, A, b, start, s);
    expect_certificate(c, A, b, full);
    EXPECT_NEAR(full.objective, *best, 1e-8 * (1.0 + std::abs(*best))) << "rep " << rep;
  }
  EXPECT_GT(stopped, 100);
  EXPECT_EQ(empc::qp::to_string(LpStatus::objective_limit), "objective limit reached");
  empc::qp::LpSettings nan;
  nan.objective_limit = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(empc::qp::solve_lp(Vector::Ones(2), Matrix::Identity(2, 2), Vector::Ones(2), nan), empc::Error);
}

// A table scaled once answers every cost and start as the one-off solve of its A and b does, bit
// for bit, into one reused result (whose sizes change between tables); zero rows and infeasible
// tables included. Bad sizes and an empty table are errors.
TEST(LpTable, ManySolvesOfOneTableEqualTheOneOffSolves) {
  Rng rng(23);
  LpResult out;
  int optimal = 0, infeasible = 0;
  for (int rep = 0; rep < 200; ++rep) {
    const int n = 1 + rep % 6;
    const int m = n + 1 + static_cast<int>(rng() % 12);
    Matrix A = empc::testing::random_gaussian(rng, m, n);
    if (rep % 7 == 3) A.row(m / 2).setZero();
    Vector b = Vector::Constant(m, 1.0) + 0.5 * empc::testing::random_gaussian(rng, m, 1);
    if (rep % 11 == 5) b(0) = -50.0 * A.row(0).norm();  // usually infeasible with its opposite row
    if (rep % 11 == 5 && m > 1) {
      A.row(1) = -A.row(0);
      b(1) = -50.0 * A.row(0).norm();
    }
    const empc::qp::LpTable table(A, b);
    ASSERT_EQ(table.rows(), m);
    ASSERT_EQ(table.cols(), n);
    for (int k = 0; k < 5; ++k) {
      const Vector c = empc::testing::random_gaussian(rng, n, 1);
      const Vector start = 0.1 * empc::testing::random_gaussian(rng, n, 1);
      empc::qp::LpSettings s;
      if (k == 4) s.objective_limit = -0.1;
      const LpResult ref = empc::qp::solve_lp(c, A, b, start, s);
      ASSERT_EQ(empc::qp::solve_lp(table, c, start, out, s), ref.status) << "rep " << rep << " k " << k;
      EXPECT_EQ(out.status, ref.status);
      EXPECT_EQ(out.x, ref.x) << "rep " << rep << " k " << k;
      EXPECT_EQ(out.dual, ref.dual);
      EXPECT_EQ(out.basis, ref.basis);
      EXPECT_EQ(out.iterations, ref.iterations);
      // Without the multipliers: the same solve, no dual.
      LpResult bare;
      empc::qp::LpSettings no_duals = s;
      no_duals.duals = false;
      ASSERT_EQ(empc::qp::solve_lp(table, c, start, bare, no_duals), ref.status);
      EXPECT_EQ(bare.x, ref.x);
      EXPECT_EQ(bare.basis, ref.basis);
      EXPECT_EQ(bare.dual.size(), 0);
      if (ref.status == LpStatus::optimal || ref.status == LpStatus::objective_limit) {
        EXPECT_EQ(out.objective, ref.objective);
      }
      optimal += ref.status == LpStatus::optimal;
      infeasible += ref.status == LpStatus::infeasible;
    }
  }
  EXPECT_GT(optimal, 300);
  EXPECT_GT(infeasible, 10);
  const empc::qp::LpTable box(Matrix::Identity(2, 2), Vector::Ones(2));
  EXPECT_THROW(empc::qp::solve_lp(box, Vector::Ones(3), Vector::Zero(2), out), empc::Error);
  EXPECT_THROW(empc::qp::solve_lp(box, Vector::Ones(2), Vector::Zero(3), out), empc::Error);
  Vector nan = Vector::Ones(2);
  nan(0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(empc::qp::solve_lp(box, nan, Vector::Zero(2), out), empc::Error);
  EXPECT_THROW(empc::qp::solve_lp(empc::qp::LpTable(), Vector::Ones(2), Vector::Zero(2), out), empc::Error);
  EXPECT_THROW(empc::qp::LpTable(Matrix::Identity(2, 2), Vector::Ones(3)), empc::Error);
  EXPECT_THROW(empc::qp::LpTable(Matrix(2, 0), Vector::Ones(2)), empc::Error);
  EXPECT_THROW(empc::qp::LpTable(Matrix::Identity(2, 2), nan), empc::Error);
}

// Started at the optimal vertex of an earlier cost over the same polytope, a solve reaches the same
// optimum as from the interior point, in fewer pivots. A basis that cannot start it (too many rows,
// repeated or unknown rows, singular, or a vertex outside the polytope: here a vertex of a larger
// polytope that the new row cuts off) leaves the solve as it is without one, bit for bit.
TEST(LpTable, StartsAtTheVertexOfAnEarlierSolve) {
  Rng rng(29);
  LpResult first, warm, cold;
  long warm_pivots = 0, cold_pivots = 0;
  int compared = 0, cut_off = 0;
  for (int rep = 0; rep < 200; ++rep) {
    const int n = 2 + rep % 6;
    const int m = 2 * n + static_cast<int>(rng() % 10);
    Matrix A(m + 1, n);
    A.topRows(2 * n) << Matrix::Identity(n, n), -Matrix::Identity(n, n);  // a box keeps it bounded
    A.middleRows(2 * n, m - 2 * n) = empc::testing::random_gaussian(rng, m - 2 * n, n);
    Vector b = Vector::Ones(m + 1);
    b.tail(m - 2 * n).array() += 0.5 * empc::testing::random_gaussian(rng, m - 2 * n, 1).array().abs();
    const Matrix Am = A.topRows(m);
    const Vector bm = b.head(m);
    const empc::qp::LpTable table(Am, bm);
    const Vector start = Vector::Zero(n);
    const Vector c1 = empc::testing::random_gaussian(rng, n, 1), c2 = empc::testing::random_gaussian(rng, n, 1);
    ASSERT_EQ(empc::qp::solve_lp(table, c1, start, first), LpStatus::optimal);
    ASSERT_EQ(static_cast<int>(first.basis.size()), n);
    ASSERT_EQ(empc::qp::solve_lp(table, c2, start, cold), LpStatus::optimal);
    ASSERT_EQ(empc::qp::solve_lp(table, c2, start, first.basis, warm), LpStatus::optimal);
    EXPECT_NEAR(warm.objective, cold.objective, 1e-9 * (1.0 + std::abs(cold.objective))) << "rep " << rep;
    EXPECT_LE((Am * warm.x - bm).maxCoeff(), 1e-9);
    warm_pivots += warm.iterations;
    cold_pivots += cold.iterations;
    ++compared;
    // Bases that cannot start the solve: it runs as without one.
    std::vector<int> repeated = first.basis;
    repeated[1] = repeated[0];
    std::vector<int> unknown = first.basis;
    unknown[0] = m + 5;
    std::vector<int> singular(static_cast<std::size_t>(n));
    for (int k = 0; k < n; ++k) singular[static_cast<std::size_t>(k)] = k % 2 == 0 ? 0 : n;  // e_0 and -e_0
    std::vector<int> too_many = first.basis;
    too_many.push_back(m - 1);
    for (const std::vector<int>& bad : {too_many, repeated, unknown, singular}) {
      ASSERT_EQ(empc::qp::solve_lp(table, c2, start, bad, warm), cold.status);
      EXPECT_EQ(warm.x, cold.x) << "rep " << rep;
      EXPECT_EQ(warm.iterations, cold.iterations);
    }
    // The row c1'x >= c1'v / 2 cuts off the first vertex v (c1'v < 0: the origin is inside) and keeps
    // the origin.
    ASSERT_LT(first.objective, -1e-3);
    A.row(m) = -c1.transpose();
    b(m) = -0.5 * first.objective;
    const empc::qp::LpTable cut(A, b);
    LpResult cut_cold;
    ASSERT_EQ(empc::qp::solve_lp(cut, c2, start, cut_cold), LpStatus::optimal);
    ASSERT_EQ(empc::qp::solve_lp(cut, c2, start, first.basis, warm), LpStatus::optimal);
    EXPECT_EQ(warm.x, cut_cold.x);
    EXPECT_EQ(warm.iterations, cut_cold.iterations);
    ++cut_off;
  }
  EXPECT_EQ(compared, 200);
  EXPECT_EQ(cut_off, 200);
  EXPECT_LT(warm_pivots, cold_pivots * 3 / 4);
}

// An earlier optimum that is not a vertex (a face of the box: fewer rows than columns in its basis)
// starts a solve from its point and rows: the same optimum as from the interior, in fewer pivots. A
// start point off the polytope (the rows' face at coordinates outside it) leaves the solve as it is
// without a basis, bit for bit.
TEST(LpTable, StartsOnTheFaceOfAnEarlierSolve) {
  Rng rng(31);
  LpResult face, warm, cold;
  long warm_pivots = 0, cold_pivots = 0;
  int faces = 0;
  for (int rep = 0; rep < 200; ++rep) {
    const int n = 2 + rep % 6;
    const int m = 2 * n + static_cast<int>(rng() % 10);
    Matrix A(m, n);
    A.topRows(2 * n) << Matrix::Identity(n, n), -Matrix::Identity(n, n);
    A.bottomRows(m - 2 * n) = empc::testing::random_gaussian(rng, m - 2 * n, n);
    Vector b = Vector::Ones(m);
    for (int i = 2 * n; i < m; ++i) b(i) = 1.5 * A.row(i).lpNorm<1>();  // outside the box: the box's faces stay
    const empc::qp::LpTable table(A, b);
    const Vector start = Vector::Zero(n);
    const int axis = static_cast<int>(rng() % static_cast<unsigned>(n));
    ASSERT_EQ(empc::qp::solve_lp(table, -Vector::Unit(n, axis), start, face), LpStatus::optimal);
    ASSERT_LT(static_cast<int>(face.basis.size()), n) << "rep " << rep;  // x_axis = 1: a face
    ++faces;
    const Vector c = empc::testing::random_gaussian(rng, n, 1);
    ASSERT_EQ(empc::qp::solve_lp(table, c, start, cold), LpStatus::optimal);
    ASSERT_EQ(empc::qp::solve_lp(table, c, face.x, face.basis, warm), LpStatus::optimal);
    EXPECT_NEAR(warm.objective, cold.objective, 1e-9 * (1.0 + std::abs(cold.objective))) << "rep " << rep;
    EXPECT_LE((A * warm.x - b).maxCoeff(), 1e-9);
    warm_pivots += warm.iterations;
    cold_pivots += cold.iterations;
    // The face's rows at coordinates beyond the box: off the polytope.
    const Vector outside = Vector::Constant(n, 3.0);
    LpResult outside_cold;
    ASSERT_EQ(empc::qp::solve_lp(table, c, outside, outside_cold), LpStatus::optimal);
    ASSERT_EQ(empc::qp::solve_lp(table, c, outside, face.basis, warm), LpStatus::optimal);
    EXPECT_EQ(warm.x, outside_cold.x) << "rep " << rep;
    EXPECT_EQ(warm.iterations, outside_cold.iterations);
  }
  EXPECT_EQ(faces, 200);
  EXPECT_LT(warm_pivots, cold_pivots);
}

}  // namespace
