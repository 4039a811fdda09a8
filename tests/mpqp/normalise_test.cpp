// The normalised problem against the original: the same optimum at sampled parameters once mapped
// back, the parameter set and the box in scaled coordinates, and the bookkeeping of duplicated,
// antiparallel and zero rows.
#include "mpqp/normalise.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "empc/qp/qp_solver.hpp"
#include "support/random_mpqp.hpp"

namespace empc::mpqp {
namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

Vector scaled_parameter(const Normalised& N, const Vector& theta) {
  return ((theta - N.c).array() / N.r.array()).matrix();
}

bool in_parameter_set(const mpc::ParametricQp& qp, const Vector& theta, double tol) {
  for (Index j = 0; j < qp.p(); ++j)
    if (theta(j) < qp.theta_lb(j) - tol || theta(j) > qp.theta_ub(j) + tol) return false;
  return qp.theta_A.rows() == 0 || ((qp.theta_A * theta - qp.theta_b).array() <= tol).all();
}

// A problem with a box on some parameters only, a row of theta_A, and a parameter-only constraint.
mpc::ParametricQp half_boxed_problem(unsigned seed) {
  testing::RandomMpqpOptions o;
  o.n = 3;
  o.m = 12;
  o.p = 3;
  mpc::ParametricQp qp = testing::random_mpqp(seed, o);
  qp.theta_lb(1) = -kInfinity;
  qp.theta_ub(2) = kInfinity;
  qp.theta_lb(2) = -3.0;
  qp.theta_A = Matrix(1, 3);
  qp.theta_A << 1.0, 1.0, 0.5;
  qp.theta_b = Vector::Constant(1, 1.5);
  return qp;
}

// Solves the least-distance problem of the normalised data at theta and maps its optimum back to z.
qp::QpResult solve_normalised(const mpc::ParametricQp& qp, const Normalised& N, const Vector& theta) {
  const Vector t = scaled_parameter(N, theta);
  std::vector<Index> rows;
  for (Index i = 0; i < N.m; ++i)
    if (N.nu(i) > 0) rows.push_back(i);
  Matrix M(static_cast<Index>(rows.size()), N.n);
  Vector d(static_cast<Index>(rows.size()));
  for (std::size_t q = 0; q < rows.size(); ++q) {
    M.row(static_cast<Index>(q)) = N.M.row(rows[q]);
    d(static_cast<Index>(q)) = N.dc(rows[q]) + N.D.row(rows[q]).dot(t);
  }
  qp::QpResult res = qp::solve_qp(Matrix::Identity(N.n, N.n), Vector::Zero(N.n), M, d);
  if (res.status != qp::QpStatus::optimal) return res;
  Vector t1(N.p + 1);
  t1 << t, 1.0;
  const Eigen::LLT<Matrix> llt(qp.H);
  res.z = llt.matrixU().solve(Vector(res.z - N.Gy * t1));  // z = L^-T (y - g(t))
  return res;
}

TEST(Normalise, TheSameOptimumAtSampledParametersAfterMappingBack) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> unif(-1.2, 1.2);
  int compared = 0, infeasible = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    testing::RandomMpqpOptions o;
    o.n = 2 + static_cast<int>(seed % 3);
    o.m = 8 + static_cast<int>(seed % 5);
    o.p = 1 + static_cast<int>(seed % 3);
    o.degenerate = seed % 2 == 0;
    o.box = 0.5 + 0.3 * seed;
    const mpc::ParametricQp qp = seed % 3 == 0 ? half_boxed_problem(seed) : testing::random_mpqp(seed, o);
    const Normalised N = mpqp::normalise(qp);
    for (int sample = 0; sample < 40; ++sample) {
      Vector theta(qp.p());
      for (Index j = 0; j < qp.p(); ++j)
        theta(j) = std::isfinite(qp.theta_lb(j)) && std::isfinite(qp.theta_ub(j))
                       ? 0.5 * (qp.theta_lb(j) + qp.theta_ub(j)) + 0.5 * (qp.theta_ub(j) - qp.theta_lb(j)) * unif(rng)
                       : 3.0 * unif(rng);
      const qp::QpResult original = qp::solve_qp(qp.H, qp.f + qp.F * theta, qp.A, qp.b + qp.B * theta);
      // The parameter-only rows (zero rows of A) are rows of the parameter set in t.
      const Vector t = scaled_parameter(N, theta);
      const bool rows_hold = ((N.theta_rows * t - N.theta_rhs).array() <= 1e-9).all();
      if (original.status != qp::QpStatus::optimal) {
        ++infeasible;
        continue;
      }
      if (!in_parameter_set(qp, theta, 0.0)) continue;
      ASSERT_TRUE(rows_hold) << "seed " << seed << " sample " << sample;
      const qp::QpResult mapped = solve_normalised(qp, N, theta);
      ASSERT_EQ(mapped.status, qp::QpStatus::optimal) << "seed " << seed << " sample " << sample;
      EXPECT_LE((mapped.z - original.z).norm(), 1e-8 * (1.0 + original.z.norm()))
          << "seed " << seed << " sample " << sample;
      ++compared;
    }
  }
  EXPECT_GT(compared, 150);
  EXPECT_GT(infeasible, 0);
}

TEST(Normalise, LeastDistanceDataMatchTheirDefinitions) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    testing::RandomMpqpOptions o;
    o.degenerate = true;
    o.p = 3;
    const mpc::ParametricQp qp = seed % 2 ? half_boxed_problem(seed) : testing::random_mpqp(seed, o);
    const Normalised N = mpqp::normalise(qp);
    const Eigen::LLT<Matrix> llt(qp.H);
    const Matrix AL = llt.matrixL().solve(qp.A.transpose()).transpose();  // A L^-T
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unif(-1.0, 1.0);
    for (int sample = 0; sample < 5; ++sample) {
      Vector t(N.p);
      for (Index j = 0; j < N.p; ++j) t(j) = unif(rng);
      const Vector theta = N.c + N.r.cwiseProduct(t);
      Vector t1(N.p + 1);
      t1 << t, 1.0;
      const Vector d = qp.b + qp.B * theta + qp.A * llt.solve(Vector(qp.f + qp.F * theta));
      EXPECT_LE((N.Gy * t1 - llt.matrixL().solve(Vector(qp.f + qp.F * theta))).norm(), 1e-10);
      for (Index i = 0; i < N.m; ++i) {
        if (N.nu(i) == 0) continue;
        EXPECT_NEAR(N.nu(i), AL.row(i).norm(), 1e-12 * N.nu(i));
        EXPECT_LE((N.nu(i) * N.M.row(i) - AL.row(i)).norm(), 1e-10 * N.nu(i));
        EXPECT_NEAR(N.nu(i) * (N.dc(i) + N.D.row(i).dot(t)), d(i), 1e-9 * (1.0 + std::abs(d(i))));
        EXPECT_NEAR(N.nu(i) * N.Bh.row(i).dot(t1), qp.b(i) + qp.B.row(i).dot(theta), 1e-9);
      }
    }
    EXPECT_LE((N.G - N.M * N.M.transpose()).norm(), 1e-12);
    for (Index i = 0; i < N.theta_rows.rows(); ++i) EXPECT_NEAR(N.theta_rows.row(i).norm(), 1.0, 1e-12);
  }
}

TEST(Normalise, TheBoxBecomesTheUnitBox) {
  testing::RandomMpqpOptions o;
  o.p = 3;
  mpc::ParametricQp qp = testing::random_mpqp(5, o);
  qp.theta_lb << -2.0, 0.5, -1.0;
  qp.theta_ub << 4.0, 1.5, 1.0;
  const Normalised N = mpqp::normalise(qp);
  for (Index j = 0; j < 3; ++j) {
    EXPECT_DOUBLE_EQ(N.c(j), 0.5 * (qp.theta_lb(j) + qp.theta_ub(j)));
    EXPECT_DOUBLE_EQ(N.r(j), 0.5 * (qp.theta_ub(j) - qp.theta_lb(j)));
    EXPECT_GE(N.t_lo(j), -1.0);
    EXPECT_LE(N.t_hi(j), 1.0);
    EXPECT_LT(N.t_lo(j), N.t_hi(j));
  }
  // The parameter rows are the unit box: +-e_j t <= 1.
  ASSERT_EQ(N.theta_rows.rows(), 6);
  const Vector corner = scaled_parameter(N, qp.theta_ub);
  const Vector outside = scaled_parameter(N, Vector(qp.theta_ub + Vector::Constant(3, 0.01)));
  EXPECT_LE((N.theta_rows * corner - N.theta_rhs).maxCoeff(), 1e-12);
  EXPECT_GT((N.theta_rows * outside - N.theta_rhs).maxCoeff(), 0.0);
}

TEST(Normalise, TheBoxInScaledParametersHoldsEveryFeasibleParameter) {
  for (unsigned seed = 1; seed <= 8; ++seed) {
    const mpc::ParametricQp qp = half_boxed_problem(seed);
    const Normalised N = mpqp::normalise(qp);
    // (t_lo, t_hi: the box of the unit-box parameters, the feasible extent of the others, infinite
    // where that is unbounded)
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> unif(-1.0, 1.0);
    int feasible = 0;
    for (int sample = 0; sample < 400; ++sample) {
      Vector theta(qp.p());
      for (Index j = 0; j < qp.p(); ++j) {
        // (around the box in t, 30 % beyond it on either side)
        const bool finite = std::isfinite(N.t_lo(j)) && std::isfinite(N.t_hi(j));
        const double mid = finite ? 0.5 * (N.t_lo(j) + N.t_hi(j)) : 0.0;
        const double half = finite ? 0.5 * (N.t_hi(j) - N.t_lo(j)) : 6.0;
        theta(j) = N.c(j) + N.r(j) * (mid + 1.3 * half * unif(rng));
      }
      if (!in_parameter_set(qp, theta, 0.0)) continue;
      const qp::QpResult res = qp::solve_qp(qp.H, qp.f + qp.F * theta, qp.A, qp.b + qp.B * theta);
      if (res.status != qp::QpStatus::optimal) continue;
      ++feasible;
      const Vector t = scaled_parameter(N, theta);
      for (Index j = 0; j < qp.p(); ++j) {
        EXPECT_GE(t(j), N.t_lo(j)) << "seed " << seed << " parameter " << j;
        EXPECT_LE(t(j), N.t_hi(j)) << "seed " << seed << " parameter " << j;
      }
      EXPECT_LE((N.theta_rows * t - N.theta_rhs).maxCoeff(), 1e-9);
    }
    EXPECT_GT(feasible, 20) << "seed " << seed;
  }
}

TEST(Normalise, DuplicatedScaledAndZeroRowsAreNoCandidates) {
  testing::RandomMpqpOptions o;
  o.degenerate = true;
  o.m = 12;
  const mpc::ParametricQp qp = testing::random_mpqp(3, o);
  const Normalised N = mpqp::normalise(qp);
  auto is_candidate = [&](int i) {
    return std::find(N.candidates.begin(), N.candidates.end(), i) != N.candidates.end();
  };
  // Row 1 repeats row 0, row 3 is 2.5 times row 2, row 4 of A is zero (see random_mpqp).
  EXPECT_FALSE(is_candidate(1));
  EXPECT_EQ(N.representative[1], 0);
  EXPECT_FALSE(is_candidate(3));
  EXPECT_EQ(N.representative[3], 2);
  EXPECT_EQ(N.nu(4), 0.0);
  EXPECT_FALSE(is_candidate(4));
  for (int i : {0, 2, 5, 6, 7, 8, 9, 10, 11}) {
    EXPECT_TRUE(is_candidate(i)) << i;
    EXPECT_EQ(N.representative[static_cast<std::size_t>(i)], i);
  }
  // The zero row's constraint 0 <= b_4 + B_4 theta is a parameter row: 2 p box rows and it.
  EXPECT_EQ(N.theta_rows.rows(), 2 * qp.p() + 1);
}

TEST(Normalise, AntiparallelRowsAreOpposite) {
  testing::RandomMpqpOptions o;
  o.m = 6;
  mpc::ParametricQp qp = testing::random_mpqp(9, o);
  qp.A.row(4) = -3.0 * qp.A.row(1);  // a lower bound to row 1's upper bound
  const Normalised N = mpqp::normalise(qp);
  for (int i = 0; i < 6; ++i) {
    const auto& opp = N.opposite[static_cast<std::size_t>(i)];
    if (i == 1 || i == 4) {
      ASSERT_EQ(opp.size(), 1u) << i;
      EXPECT_EQ(opp[0], 5 - i);
    } else {
      EXPECT_TRUE(opp.empty()) << i;
    }
  }
}

TEST(Normalise, AnEmptyParameterSetIsFlagged) {
  testing::RandomMpqpOptions o;
  mpc::ParametricQp qp = testing::random_mpqp(2, o);
  EXPECT_FALSE(mpqp::normalise(qp).empty_parameter_set);
  qp.theta_A = Matrix::Zero(1, qp.p());  // 0 <= -1
  qp.theta_b = Vector::Constant(1, -1.0);
  EXPECT_TRUE(mpqp::normalise(qp).empty_parameter_set);
}

}  // namespace
}  // namespace empc::mpqp
