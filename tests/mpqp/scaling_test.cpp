// The solver against the problem's scale: a constraint row multiplied by any positive factor is the
// same constraint, a problem without constraints has one region, and an H too ill-conditioned for
// the solution's accuracy is refused.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "empc/core/error.hpp"
#include "empc/mpqp/enumerate.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/qp/qp_solver.hpp"
#include "support/random_mpqp.hpp"

namespace empc::mpqp {
namespace {

// n = p = 1: min z^2 / 2 + theta z s.t. a z <= a / 2, -c z <= c / 2: z = clip(-theta, -1/2, 1/2).
mpc::ParametricQp clip(double a, double c) {
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(1, 1);
  qp.f = Vector::Zero(1);
  qp.F = Matrix::Identity(1, 1);
  qp.A.resize(2, 1);
  qp.A << a, -c;
  qp.b.resize(2);
  qp.b << 0.5 * a, 0.5 * c;
  qp.B = Matrix::Zero(2, 1);
  qp.theta_lb = Vector::Constant(1, -1.0);
  qp.theta_ub = Vector::Constant(1, 1.0);
  qp.theta_A.resize(0, 1);
  qp.theta_b.resize(0);
  return qp;
}

TEST(Scaling, RowFactorsFarApartGiveTheExactLaw) {
  for (const auto& [a, c] : {std::pair{1.0, 1.0}, {1e6, 1e-6}, {1.0, 1e-12}, {1e-13, 1e-13}, {1e12, 1.0}}) {
    const std::string what = "a = " + std::to_string(a) + ", c = " + std::to_string(c);
    const ExplicitSolution sol = solve_mpqp(clip(a, c));
    ASSERT_EQ(sol.status, MpqpStatus::solved) << what;
    EXPECT_EQ(sol.regions.size(), 3U) << what;
    for (double theta = -0.99; theta < 1.0; theta += 0.01) {
      const Vector th = Vector::Constant(1, theta);
      const int r = find_region(sol, th);
      ASSERT_GE(r, 0) << what << ", theta " << theta;
      const double z =
          (sol.regions[static_cast<std::size_t>(r)].K * th + sol.regions[static_cast<std::size_t>(r)].k)(0);
      EXPECT_NEAR(z, std::clamp(-theta, -0.5, 0.5), 1e-12) << what << ", theta " << theta;
    }
  }
}

// Random problems with every row scaled by 10^u, u in [-12, 12]: the same regions (active sets and
// laws) as the problem itself, and the multipliers of the scaled rows.
TEST(Scaling, ScalingEveryRowByItsOwnFactorChangesNothing) {
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> u(-12.0, 12.0);
  MpqpSettings s;
  s.compute_duals = true;
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const mpc::ParametricQp qp = testing::random_mpqp(seed, {.n = 3, .m = 10, .p = 2});
    mpc::ParametricQp scaled = qp;
    Vector factor(qp.m());
    for (Index i = 0; i < qp.m(); ++i) {
      factor(i) = std::pow(10.0, u(gen));
      scaled.A.row(i) *= factor(i);
      scaled.b(i) *= factor(i);
      scaled.B.row(i) *= factor(i);
    }
    const ExplicitSolution ref = solve_mpqp(qp, s), sol = solve_mpqp(scaled, s);
    ASSERT_EQ(sol.status, MpqpStatus::solved) << "seed " << seed;
    ASSERT_EQ(sol.regions.size(), ref.regions.size()) << "seed " << seed;
    for (std::size_t r = 0; r < ref.regions.size(); ++r) {
      const CriticalRegion &a = ref.regions[r], &b = sol.regions[r];
      ASSERT_EQ(a.active_set, b.active_set) << "seed " << seed << ", region " << r;
      EXPECT_LE((a.K - b.K).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + a.K.cwiseAbs().maxCoeff()));
      EXPECT_LE((a.k - b.k).cwiseAbs().maxCoeff(), 1e-9 * (1.0 + a.k.cwiseAbs().maxCoeff()));
      // lambda of a row scaled by f is lambda / f
      for (std::size_t j = 0; j < a.active_set.size(); ++j) {
        const double f = factor(a.active_set[j]);
        const auto jj = static_cast<Index>(j);
        EXPECT_NEAR(b.k_dual(jj) * f, a.k_dual(jj), 1e-8 * (1.0 + std::abs(a.k_dual(jj))));
      }
    }
  }
}

TEST(Scaling, AProblemWithoutConstraintsIsOneRegionWithTheUnconstrainedLaw) {
  mpc::ParametricQp qp = clip(1.0, 1.0);
  qp.H = Matrix::Identity(2, 2) * 2.0;
  qp.f = Vector::Zero(2);
  qp.F = Matrix::Identity(2, 1);
  qp.A.resize(0, 2);
  qp.b.resize(0);
  qp.B.resize(0, 1);
  const ExplicitSolution sol = solve_mpqp(qp);
  ASSERT_EQ(sol.status, MpqpStatus::solved);
  ASSERT_EQ(sol.regions.size(), 1U);
  EXPECT_NEAR(sol.regions[0].K(0, 0), -0.5, 1e-15);
  EXPECT_NEAR(sol.regions[0].K(1, 0), 0.0, 1e-15);
  const Enumeration en = enumerate_regions(qp);  // the reference agrees
  EXPECT_TRUE(en.complete);
  EXPECT_EQ(en.regions.size(), 1U);
}

TEST(Scaling, AnHessianTooIllConditionedForTheAccuracyIsRefused) {
  mpc::ParametricQp qp = testing::random_mpqp(1, {.n = 2, .m = 6, .p = 2});
  qp.H << 1.0, 0.0, 0.0, 0.5 / kMaxHessianCondition;
  try {
    (void)solve_mpqp(qp);
    FAIL() << "accepted an H of condition number 2e8";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("condition number"), std::string::npos) << e.what();
  }
  qp.H << 1.0, 0.0, 0.0, 2.0 / kMaxHessianCondition;  // within the limit
  EXPECT_NO_THROW((void)solve_mpqp(qp));
}

}  // namespace
}  // namespace empc::mpqp
