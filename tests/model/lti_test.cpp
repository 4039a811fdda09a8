#include "empc/model/lti.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>
#include <vector>

#include "empc/core/error.hpp"
#include "support/error_of.hpp"

namespace empc::model {
namespace {

using empc::testing::error_of;

}  // namespace

TEST(LtiSystem, ValidatesDimensionsWithMessages) {
  const Matrix A = Matrix::Identity(4, 4), B = Matrix::Ones(4, 1), C = Matrix::Ones(2, 4);
  EXPECT_EQ(error_of([&] { LtiSystem(Matrix::Ones(4, 3), B, C, Matrix()); }), "A: expected a square matrix, got 4x3");
  EXPECT_EQ(error_of([&] { LtiSystem(A, Matrix::Ones(3, 1), C, Matrix()); }), "B: expected 4 rows, got 3");
  EXPECT_EQ(error_of([&] { LtiSystem(A, B, Matrix::Ones(2, 3), Matrix()); }), "C: expected 4 columns, got 3");
  EXPECT_EQ(error_of([&] { LtiSystem(A, B, C, Matrix::Zero(1, 1)); }), "D: expected a 2x1 matrix, got 1x1");
  EXPECT_EQ(error_of([&] { LtiSystem(Matrix(), Matrix(), Matrix(), Matrix()); }),
            "A: expected at least one state, got a 0x0 matrix");
  Matrix bad = A;
  bad(2, 1) = std::nan("");
  EXPECT_EQ(error_of([&] { LtiSystem(bad, B, C, Matrix()); }), "A: entry (2, 1) is not finite");
  Matrix bad_b = B;
  bad_b(0, 0) = INFINITY;
  EXPECT_THROW(LtiSystem(A, bad_b, C, Matrix()), Error);
}

TEST(LtiSystem, EmptyDMeansZeros) {
  const LtiSystem sys(Matrix::Identity(3, 3), Matrix::Ones(3, 2), Matrix::Ones(1, 3), Matrix());
  EXPECT_EQ(sys.D.rows(), 1);
  EXPECT_EQ(sys.D.cols(), 2);
  EXPECT_EQ(sys.D.norm(), 0.0);
  EXPECT_EQ(sys.nx(), 3);
  EXPECT_EQ(sys.nu(), 2);
  EXPECT_EQ(sys.ny(), 1);
}

TEST(DiscreteLti, ValidatesSamplingTime) {
  const Matrix A = Matrix::Identity(2, 2), B = Matrix::Ones(2, 1), C = Matrix::Ones(1, 2);
  EXPECT_THROW(DiscreteLti(A, B, C, Matrix(), 0.0), Error);
  EXPECT_THROW(DiscreteLti(A, B, C, Matrix(), -1.0), Error);
  EXPECT_THROW(DiscreteLti(A, B, C, Matrix(), std::nan("")), Error);
  EXPECT_EQ(error_of([&] { DiscreteLti(A, Matrix::Ones(3, 1), C, Matrix(), 0.1); }), "B: expected 2 rows, got 3");
  EXPECT_NO_THROW(DiscreteLti(A, B, C, Matrix(), 0.1));
}

TEST(LtiSystem, EigenvaluesOfAKnownMatrix) {
  // Block diagonal: a rotation generator (+-2i) and a real eigenvalue -3.
  Matrix A(3, 3);
  A << 0, 2, 0, -2, 0, 0, 0, 0, -3;
  const LtiSystem sys(A, Matrix::Ones(3, 1), Matrix::Ones(1, 3), Matrix());
  const Eigen::VectorXcd lambda = sys.eigenvalues();
  std::vector<std::complex<double>> ev(lambda.data(), lambda.data() + lambda.size());
  ASSERT_EQ(ev.size(), 3u);
  std::sort(ev.begin(), ev.end(), [](auto a, auto b) { return a.imag() < b.imag(); });
  EXPECT_NEAR(std::abs(ev[0] - std::complex<double>(0, -2)), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(ev[1] - std::complex<double>(-3, 0)), 0.0, 1e-12);
  EXPECT_NEAR(std::abs(ev[2] - std::complex<double>(0, 2)), 0.0, 1e-12);
  const DiscreteLti d(A, Matrix::Ones(3, 1), Matrix::Ones(1, 3), Matrix(), 0.1);
  EXPECT_NEAR(d.eigenvalues().cwiseAbs().maxCoeff(), 3.0, 1e-12);
}

TEST(DiscretizeZoh, DoubleIntegratorClosedForm) {
  Matrix A(2, 2), B(2, 1), C(1, 2);
  A << 0, 1, 0, 0;
  B << 0, 1;
  C << 1, 0;
  for (double dt : {0.002, 0.02, 0.5, 3.0}) {
    const DiscreteLti d = discretize_zoh(LtiSystem(A, B, C, Matrix()), dt);
    EXPECT_DOUBLE_EQ(d.dt, dt);
    EXPECT_NEAR(d.A(0, 0), 1.0, 1e-14);
    EXPECT_NEAR(d.A(0, 1), dt, 1e-14 * std::max(1.0, dt));
    EXPECT_NEAR(d.A(1, 0), 0.0, 1e-14);
    EXPECT_NEAR(d.A(1, 1), 1.0, 1e-14);
    EXPECT_NEAR(d.B(0, 0), 0.5 * dt * dt, 1e-14 * std::max(1.0, dt * dt));
    EXPECT_NEAR(d.B(1, 0), dt, 1e-14 * std::max(1.0, dt));
    EXPECT_EQ(d.C, C);
    EXPECT_EQ(d.D, Matrix::Zero(1, 1));
  }
}

TEST(DiscretizeZoh, ScalarExponential) {
  for (double a : {-3.0, -0.5, 0.7, 2.0}) {
    const double b = 1.5, dt = 0.3;
    const DiscreteLti d = discretize_zoh(
        LtiSystem(Matrix::Constant(1, 1, a), Matrix::Constant(1, 1, b), Matrix::Ones(1, 1), Matrix()), dt);
    EXPECT_NEAR(d.A(0, 0), std::exp(a * dt), 1e-14 * std::exp(std::abs(a) * dt));
    EXPECT_NEAR(d.B(0, 0), (std::exp(a * dt) - 1.0) / a * b, 1e-13);
  }
}

TEST(DiscretizeZoh, MatchesFineRungeKuttaUnderHeldInput) {
  // A lightly damped oscillator with two inputs: one ZOH step vs RK4 with 2000 substeps.
  Matrix A(3, 3), B(3, 2);
  A << 0, 1, 0, -40, -0.3, 2, 0.5, 0, -1;
  B << 0, 1, 1, 0, -2, 0.5;
  const LtiSystem sys(A, B, Matrix::Identity(3, 3), Matrix());
  const double dt = 0.05;
  const DiscreteLti d = discretize_zoh(sys, dt);
  const Vector x0 = (Vector(3) << 0.3, -1.0, 2.0).finished();
  const Vector u = (Vector(2) << 0.7, -0.2).finished();
  Vector x = x0;
  const int steps = 2000;
  const double h = dt / steps;
  auto f = [&](const Vector& s) -> Vector { return A * s + B * u; };
  for (int i = 0; i < steps; ++i) {
    const Vector k1 = f(x), k2 = f(x + 0.5 * h * k1), k3 = f(x + 0.5 * h * k2), k4 = f(x + h * k3);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  EXPECT_LT((d.A * x0 + d.B * u - x).norm(), 1e-11);
}

TEST(DiscretizeZoh, RejectsBadSamplingTime) {
  const LtiSystem sys(Matrix::Identity(1, 1), Matrix::Ones(1, 1), Matrix::Ones(1, 1), Matrix());
  EXPECT_THROW(discretize_zoh(sys, 0.0), Error);
  EXPECT_THROW(discretize_zoh(sys, -0.1), Error);
  EXPECT_THROW(discretize_zoh(sys, INFINITY), Error);
}

}  // namespace empc::model
