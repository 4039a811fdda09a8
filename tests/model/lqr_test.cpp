#include "empc/model/lqr.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <random>
#include <string>

#include "empc/core/error.hpp"
#include "support/error_of.hpp"
#include "empc/model/flexible_joint.hpp"
#include "empc/model/lti.hpp"

namespace empc::model {
namespace {

using empc::testing::error_of;

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

// Relative DARE residual, computed independently of the library.
double dare_residual(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R, const Matrix& P) {
  const Matrix S = R + B.transpose() * P * B;
  const Matrix rhs = A.transpose() * P * A + Q - A.transpose() * P * B * S.fullPivLu().solve(B.transpose() * P * A);
  return (rhs - P).norm() / std::max(1.0, P.norm());
}

void expect_valid_solution(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R, const LqrGain& g,
                           double tol = 1e-9) {
  EXPECT_LT(dare_residual(A, B, Q, R, g.P), tol);
  EXPECT_LT(g.residual, tol);
  EXPECT_LT((g.P - g.P.transpose()).norm(), 1e-12 * std::max(1.0, g.P.norm()));
  const double p_min = Eigen::SelfAdjointEigenSolver<Matrix>(g.P).eigenvalues()(0);
  EXPECT_GE(p_min, -1e-10 * std::max(1.0, g.P.norm()));
  const Matrix S = R + B.transpose() * g.P * B;
  const Matrix K = S.fullPivLu().solve(B.transpose() * g.P * A);
  EXPECT_LT((K - g.K).norm(), 1e-8 * std::max(1.0, K.norm()));
  const Eigen::VectorXcd ev = Eigen::EigenSolver<Matrix>(A - B * K).eigenvalues();
  EXPECT_LT(ev.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_LT(g.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), 1.0);
  EXPECT_NEAR(g.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), ev.cwiseAbs().maxCoeff(), 1e-9);
}

// Riccati difference equation (value iteration) from P = Q until it settles: an independent reference
// for the stabilising solution when (A, B) is stabilisable and (A, Q) detectable.
Matrix value_iteration(const Matrix& A, const Matrix& B, const Matrix& Q, const Matrix& R) {
  Matrix P = Q;
  for (int it = 0; it < 400000; ++it) {
    const Matrix S = R + B.transpose() * P * B;
    Matrix next = A.transpose() * P * A + Q - A.transpose() * P * B * S.ldlt().solve(B.transpose() * P * A);
    next = 0.5 * (next + next.transpose());
    const double change = (next - P).norm();
    P = next;
    if (change <= 1e-15 * P.norm()) break;
  }
  return P;
}

}  // namespace

TEST(Dare, ScalarClosedForm) {
  // p = a^2 p - a^2 b^2 p^2 / (b^2 p + r) + q  <=>  b^2 p^2 + (r (1 - a^2) - q b^2) p - q r = 0.
  for (auto [a, b, q, r] :
       {std::array{0.5, 1.0, 1.0, 1.0}, std::array{2.0, 1.0, 1.0, 1.0}, std::array{2.0, 1.0, 0.0, 1.0},
        std::array{-3.0, 0.2, 5.0, 0.1}, std::array{0.0, 1.0, 2.0, 3.0}, std::array{1.0, 1.0, 1.0, 1.0}}) {
    const double c1 = r * (1 - a * a) - q * b * b;
    const double p = (-c1 + std::sqrt(c1 * c1 + 4 * b * b * q * r)) / (2 * b * b);
    const Matrix A = Matrix::Constant(1, 1, a), B = Matrix::Constant(1, 1, b);
    const Matrix Q = Matrix::Constant(1, 1, q), R = Matrix::Constant(1, 1, r);
    const LqrGain g = dlqr(A, B, Q, R);
    EXPECT_NEAR(g.P(0, 0), p, 1e-12 * std::max(1.0, p)) << "a " << a << " q " << q;
    EXPECT_NEAR(g.K(0, 0), a * b * p / (b * b * p + r), 1e-12 * std::max(1.0, std::abs(g.K(0, 0))));
    expect_valid_solution(A, B, Q, R, g);
  }
}

TEST(Dare, FlexibleJoint) {
  const LtiSystem sys = flexible_joint_paper_eq7();
  Matrix Q1 = Matrix::Identity(4, 4);
  Q1(0, 0) = 10;
  const Matrix Q2 = sys.C.transpose() * sys.C;  // only PSD; (A, C'C) is detectable
  const Matrix R = Matrix::Identity(1, 1);
  for (double dt : {0.02, 0.002}) {
    const DiscreteLti d = discretize_zoh(sys, dt);
    for (const Matrix& Q : {Q1, Q2}) {
      const LqrGain g = dlqr(d.A, d.B, Q, R);
      expect_valid_solution(d.A, d.B, Q, R, g);
      EXPECT_GT(Eigen::SelfAdjointEigenSolver<Matrix>(g.P).eigenvalues()(0), 0.0);  // observable: P > 0
      const Matrix P_ref = value_iteration(d.A, d.B, Q, R);
      EXPECT_LT((g.P - P_ref).norm(), 1e-8 * P_ref.norm()) << "dt " << dt;
      std::printf("dt %.3f  Q %s: residual %.2e, rho(A-BK) %.6f, |P| %.4g\n", dt, Q(0, 0) == 10 ? "diag" : "C'C",
                  g.residual, g.closed_loop_eigenvalues.cwiseAbs().maxCoeff(), g.P.norm());
    }
  }
}

TEST(Dare, CostOfTheClosedLoopIsXPX) {
  // Simulated infinite-horizon cost of u = -K x equals x0' P x0 (an independent check of optimal cost).
  const DiscreteLti d = discretize_zoh(flexible_joint_paper_eq7(), 0.02);
  Matrix Q = Matrix::Identity(4, 4);
  Q(0, 0) = 10;
  const Matrix R = Matrix::Identity(1, 1);
  const LqrGain g = dlqr(d.A, d.B, Q, R);
  Vector x = (Vector(4) << 0.5, -0.1, 1.0, 2.0).finished();
  const double expected = x.dot(g.P * x);
  double cost = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const Vector u = -g.K * x;
    cost += x.dot(Q * x) + u.dot(R * u);
    x = d.A * x + d.B * u;
  }
  EXPECT_NEAR(cost, expected, 1e-9 * expected);
  // Any other gain costs more (optimality).
  Matrix K2 = g.K * 1.05;
  x = (Vector(4) << 0.5, -0.1, 1.0, 2.0).finished();
  double cost2 = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const Vector u = -K2 * x;
    cost2 += x.dot(Q * x) + u.dot(R * u);
    x = d.A * x + d.B * u;
  }
  EXPECT_GT(cost2, cost);
}

TEST(Dare, RandomStabilisableSystems) {
  std::mt19937 rng(20240611);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_int_distribution<int> nx_dist(1, 8), nu_dist(1, 3);
  int unstable = 0, singular = 0, semidefinite = 0, uncontrollable_stable = 0;
  for (int trial = 0; trial < 50; ++trial) {
    const int nx = nx_dist(rng), nu = nu_dist(rng);
    Matrix A(nx, nx), B(nx, nu);
    for (Index i = 0; i < A.size(); ++i) A.data()[i] = normal(rng);
    for (Index i = 0; i < B.size(); ++i) B.data()[i] = normal(rng);
    A *= (0.4 + 0.06 * (trial % 20)) / std::sqrt(static_cast<double>(nx));  // spectral radius ~0.4 .. 1.5
    if (trial % 4 == 1) A.col(0) = A.col(nx - 1) * (nx > 1 ? 2.0 : 0.0);    // singular A
    if (trial % 7 == 3 && nx > 1) {
      // A stable uncontrollable mode: the last state decays on its own and B cannot reach it.
      A.row(nx - 1).setZero();
      A(nx - 1, nx - 1) = 0.5;
      B.row(nx - 1).setZero();
      ++uncontrollable_stable;
    }
    Matrix Q;
    const int q_kind = trial % 3;
    if (q_kind == 0) {
      Matrix M(nx, nx);
      for (Index i = 0; i < M.size(); ++i) M.data()[i] = normal(rng);
      Q = M * M.transpose() + 0.1 * Matrix::Identity(nx, nx);
    } else if (q_kind == 1) {
      Matrix M(1, nx);  // rank one
      for (Index i = 0; i < M.size(); ++i) M.data()[i] = normal(rng);
      Q = M.transpose() * M;
    } else {
      Q = Matrix::Zero(nx, nx);  // Q = 0: the stabilising solution only penalises the unstable modes
    }
    Matrix Mr(nu, nu);
    for (Index i = 0; i < Mr.size(); ++i) Mr.data()[i] = normal(rng);
    const Matrix R = Mr * Mr.transpose() + 0.5 * Matrix::Identity(nu, nu);

    const Eigen::VectorXcd ev = Eigen::EigenSolver<Matrix>(A).eigenvalues();
    if (ev.cwiseAbs().maxCoeff() > 1.0) ++unstable;
    if (std::abs(A.determinant()) < 1e-12) ++singular;
    if (q_kind != 0) ++semidefinite;
    ASSERT_TRUE(is_stabilisable(A, B)) << "trial " << trial;
    SCOPED_TRACE("trial " + std::to_string(trial) + " nx " + std::to_string(nx) + " nu " + std::to_string(nu));
    const LqrGain g = dlqr(A, B, Q, R);
    expect_valid_solution(A, B, Q, R, g);
    if (q_kind == 2 && ev.cwiseAbs().maxCoeff() < 1.0) {
      EXPECT_LT(g.P.norm(), 1e-12);  // stable A and Q = 0: P = 0
    }
  }
  EXPECT_GE(unstable, 15);
  EXPECT_GE(singular, 10);
  EXPECT_GE(semidefinite, 30);
  EXPECT_GE(uncontrollable_stable, 5);
}

TEST(Dare, UnstabilisablePairThrows) {
  Matrix A(2, 2), B(2, 1);
  A << 2, 0, 0, 0.5;
  B << 0, 1;
  EXPECT_FALSE(is_stabilisable(A, B));
  const std::string msg = error_of([&] { solve_dare(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1)); });
  EXPECT_TRUE(starts_with(msg, "(A, B) is not stabilisable: ")) << msg;
  EXPECT_THROW(dlqr(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1)), Error);
  // An uncontrollable mode on the unit circle is not stabilisable either.
  A << 1, 0, 0, 0.5;
  EXPECT_FALSE(is_stabilisable(A, B));
  EXPECT_TRUE(starts_with(error_of([&] { solve_dare(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1)); }),
                          "(A, B) is not stabilisable: "));
  // An uncontrollable complex pair outside the unit circle, coupled into a controllable part.
  Matrix A3(3, 3), B3(3, 1);
  A3 << 1.1, -0.8, 0, 0.8, 1.1, 0, 0.3, 0.2, 0.4;
  B3 << 0, 0, 1;
  EXPECT_FALSE(is_stabilisable(A3, B3));
  EXPECT_THROW(solve_dare(A3, B3, Matrix::Identity(3, 3), Matrix::Identity(1, 1)), Error);
  // The uncontrollable mode is stable: stabilisable, and the solution exists.
  A << 0.5, 0, 0, 2;
  EXPECT_TRUE(is_stabilisable(A, B));
  EXPECT_NO_THROW(solve_dare(A, B, Matrix::Identity(2, 2), Matrix::Identity(1, 1)));
}

TEST(Dare, UnobservableModeOnTheUnitCircleThrows) {
  // lambda = 1 is controllable but invisible to Q: the closed loop keeps it at 1, no stabilising P.
  Matrix A(2, 2), B(2, 1), Q(2, 2);
  A << 1, 0, 0, 0.5;
  B << 1, 1;
  Q << 0, 0, 0, 1;
  EXPECT_TRUE(is_stabilisable(A, B));
  EXPECT_THROW(solve_dare(A, B, Q, Matrix::Identity(1, 1)), Error);
}

TEST(Dare, ValidatesWeightsAndSizes) {
  const Matrix A = Matrix::Identity(4, 4) * 0.9, B = Matrix::Ones(4, 1), R = Matrix::Identity(1, 1);
  const Matrix Q = Matrix::Identity(4, 4);
  EXPECT_EQ(error_of([&] { solve_dare(A, B, Matrix::Identity(3, 4), R); }), "Q: expected a 4x4 matrix, got 3x4");
  EXPECT_EQ(error_of([&] { solve_dare(A, B, Q, Matrix::Identity(2, 2)); }), "R: expected a 1x1 matrix, got 2x2");
  EXPECT_EQ(error_of([&] { solve_dare(A, Matrix::Ones(3, 1), Q, R); }), "B: expected 4 rows, got 3");
  EXPECT_EQ(error_of([&] { solve_dare(Matrix::Ones(4, 3), B, Q, R); }), "A: expected a square matrix, got 4x3");
  Matrix q_bad = Q;
  q_bad(2, 2) = -0.5;
  EXPECT_TRUE(starts_with(error_of([&] { solve_dare(A, B, q_bad, R); }), "Q: expected a positive semidefinite"));
  q_bad = Q;
  q_bad(0, 1) = 0.3;
  EXPECT_TRUE(starts_with(error_of([&] { solve_dare(A, B, q_bad, R); }), "Q: expected a symmetric matrix"));
  EXPECT_TRUE(
      starts_with(error_of([&] { solve_dare(A, B, Q, Matrix::Zero(1, 1)); }), "R: expected a positive definite"));
  EXPECT_TRUE(starts_with(error_of([&] { solve_dare(A, B, Q, -R); }), "R: expected a positive definite"));
  Matrix r_nan = R;
  r_nan(0, 0) = std::nan("");
  EXPECT_TRUE(starts_with(error_of([&] { solve_dare(A, B, Q, r_nan); }), "R: "));
  EXPECT_THROW(is_stabilisable(A, Matrix::Ones(2, 1)), Error);
  EXPECT_THROW(is_stabilisable(A, B, -1.0), Error);
}

TEST(Dare, TenStatesConverge) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Matrix A(10, 10), B(10, 2);
  for (Index i = 0; i < A.size(); ++i) A.data()[i] = normal(rng) * 0.4;
  for (Index i = 0; i < B.size(); ++i) B.data()[i] = normal(rng);
  const Matrix Q = Matrix::Identity(10, 10), R = Matrix::Identity(2, 2);
  double best = 1e9;
  for (int rep = 0; rep < 5; ++rep) {
    const auto t0 = std::chrono::steady_clock::now();
    const LqrGain g = dlqr(A, B, Q, R);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    best = std::min(best, ms);
    EXPECT_LT(g.residual, 1e-9);
  }
  // Informational only: speed is measured by the benchmarks, not asserted by a timed test.
  std::printf("dlqr nx = 10, nu = 2: best of 5 %.3f ms\n", best);
}

}  // namespace empc::model
