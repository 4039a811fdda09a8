#include "empc/qp/primal_active_set.hpp"

#include <gtest/gtest.h>

#include <random>

#include "empc/core/error.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::qp {
namespace {

TEST(PrimalActiveSet, KnownSolutionOfABoxConstrainedQp) {
  // min 1/2 |z|^2 - (3, -0.5)'z  s.t. z <= 1 componentwise: z = (1, -0.5), lambda_0 = 2.
  const Matrix H = Matrix::Identity(2, 2);
  const Vector f = (Vector(2) << -3, 0.5).finished();
  const Matrix A = Matrix::Identity(2, 2);
  const Vector b = Vector::Ones(2);
  const auto r = solve_qp_primal(H, f, A, b);
  ASSERT_EQ(r.status, QpStatus::optimal);
  EXPECT_NEAR(r.z(0), 1.0, 1e-14);
  EXPECT_NEAR(r.z(1), -0.5, 1e-14);
  EXPECT_NEAR(r.lambda(0), 2.0, 1e-13);
  EXPECT_EQ(r.lambda(1), 0.0);
  EXPECT_EQ(r.active_set, std::vector<int>{0});
  EXPECT_LE(r.kkt_residual, 1e-14);
}

TEST(PrimalActiveSet, AgreesWithTheDualSolverOnRandomQps) {
  std::mt19937 gen(5);
  std::normal_distribution<double> normal;
  auto randn = [&](Index r, Index c) {
    Matrix x(r, c);
    for (Index j = 0; j < c; ++j)
      for (Index i = 0; i < r; ++i) x(i, j) = normal(gen);
    return x;
  };
  int optimal = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Index n = 2 + trial % 7, m = 3 + trial % 23;
    const Matrix S = randn(n, n);
    const Matrix H = S * S.transpose() + 1e-2 * Matrix::Identity(n, n);
    const Vector f = 10 * randn(n, 1);
    Matrix A = randn(m, n);
    if (trial % 3 == 0) A.row(1) = 3.0 * A.row(0);                 // parallel rows
    Vector b = randn(m, 1).cwiseAbs() + Vector::Constant(m, 0.1);  // z = 0 strictly feasible
    if (trial % 5 == 0) b(0) = 1e7;                                // a far row
    const auto p = solve_qp_primal(H, f, A, b);
    const auto d = solve_qp(H, f, A, b);
    ASSERT_EQ(p.status, QpStatus::optimal) << "trial " << trial;
    ASSERT_EQ(d.status, QpStatus::optimal) << "trial " << trial;
    EXPECT_LE((p.z - d.z).lpNorm<Eigen::Infinity>(), 1e-9 * std::max(1.0, d.z.lpNorm<Eigen::Infinity>()))
        << "trial " << trial;
    EXPECT_LE(p.kkt_residual, 1e-10) << "trial " << trial;
    ++optimal;
  }
  EXPECT_EQ(optimal, 300);
}

TEST(PrimalActiveSet, NoInteriorIsInfeasible) {
  const Matrix H = Matrix::Identity(1, 1);
  const Vector f = Vector::Zero(1);
  const Matrix A = (Matrix(2, 1) << 1, -1).finished();
  EXPECT_EQ(solve_qp_primal(H, f, A, (Vector(2) << -1, -1).finished()).status,
            QpStatus::infeasible);  // z <= -1, z >= 1
  EXPECT_EQ(solve_qp_primal(H, f, Matrix::Zero(1, 1), Vector::Constant(1, -1)).status, QpStatus::infeasible);
}

TEST(PrimalActiveSet, UsesAStrictlyFeasibleStartAndRejectsBadData) {
  const Matrix H = Matrix::Identity(2, 2);
  const Vector f = (Vector(2) << -3, -3).finished();
  const Matrix A = (Matrix(1, 2) << 1, 1).finished();
  const Vector b = Vector::Constant(1, 1.0);
  const auto r = solve_qp_primal(H, f, A, b, (Vector(2) << -5, 0).finished());
  ASSERT_EQ(r.status, QpStatus::optimal);
  EXPECT_NEAR(r.z(0), 0.5, 1e-13);
  EXPECT_NEAR(r.z(1), 0.5, 1e-13);
  EXPECT_THROW(solve_qp_primal(-H, f, A, b), Error);
  EXPECT_THROW(solve_qp_primal(H, Vector::Zero(3), A, b), Error);
}

}  // namespace
}  // namespace empc::qp
