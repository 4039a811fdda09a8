// The tables of the online MPC (make_online_tables): the least-distance form and the folded
// parametric parts, checked by the identities they must satisfy at random (z, theta) rather than by
// recomputing them.
#include "codegen/online_tables.hpp"

#include <gtest/gtest.h>

#include <random>

#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::codegen {
namespace online_tables_test {

Vector row_vector(const std::vector<double>& r, Index cols) {
  Vector v(cols);
  for (Index j = 0; j < cols; ++j) v(j) = r[static_cast<std::size_t>(j)];
  return v;
}

// For u = R z + R^{-T} (f + F theta) (H = R'R): each row's M_i u - d_i is A_i z - b_i - B_i theta over
// the row's norm |A_i R^{-1}|, and out_u u - (G theta + g0) is z.head(q).
TEST(OnlineTables, LeastDistanceFormAndFoldedParameters) {
  const auto cm = mpc::condense(mpc::flexible_joint_benchmark(4));
  const auto& qp = cm.qp;
  const OnlineTables t = make_online_tables(qp, cm.nu, {});
  ASSERT_EQ(t.n, qp.n());
  ASSERT_EQ(t.m + static_cast<Index>(t.zero_row_b.size()), qp.m());
  const Matrix R = Eigen::LLT<Matrix>(qp.H).matrixU();
  const Matrix Rinv = R.inverse();
  std::mt19937_64 gen(3);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 20; ++trial) {
    Vector z(qp.n()), theta(qp.p());
    for (Index j = 0; j < z.size(); ++j) z(j) = normal(gen);
    for (Index j = 0; j < theta.size(); ++j) theta(j) = normal(gen);
    const Vector u = R * z + Rinv.transpose() * (qp.f + qp.F * theta);
    for (Index k = 0; k < t.m; ++k) {
      const Index i = t.rows[static_cast<std::size_t>(k)];
      const Vector mi = row_vector(t.M[static_cast<std::size_t>(k)], t.n);
      const Vector di = row_vector(t.d[static_cast<std::size_t>(k)], t.p + 1);
      EXPECT_NEAR(mi.norm(), 1.0, 1e-14);
      const double norm = (qp.A.row(i) * Rinv).norm();
      const double ld = mi.dot(u) - (di.head(t.p).dot(theta) + di(t.p));
      const double orig = qp.A.row(i).dot(z) - qp.b(i) - qp.B.row(i).dot(theta);
      EXPECT_NEAR(ld * norm, orig, 1e-9 * (1.0 + std::abs(orig))) << "row " << i;
    }
    for (Index i = 0; i < t.q; ++i) {
      const Vector ou = row_vector(t.out_u[static_cast<std::size_t>(i)], t.n);
      const Vector op = row_vector(t.out_p[static_cast<std::size_t>(i)], t.p + 1);
      EXPECT_NEAR(ou.dot(u) - (op.head(t.p).dot(theta) + op(t.p)), z(i), 1e-9 * (1.0 + std::abs(z(i))));
    }
  }
  EXPECT_EQ(t.report.n_constraint, t.m);
  EXPECT_EQ(t.report.table_bytes, 8u * static_cast<std::size_t>(t.m * (t.n + t.p + 1) + t.q * (t.n + t.p + 1)));
}

// Rows without variables leave M and keep their [B b]; the others keep their order.
TEST(OnlineTables, RowsWithoutVariables) {
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(2, 2);
  qp.f = Vector::Zero(2);
  qp.F = Matrix::Identity(2, 1);
  qp.A.resize(3, 2);
  qp.A << 1, 0, 0, 0, 0, 2;
  qp.b = Vector{{1.0, 3.0, 4.0}};
  qp.B = Matrix{{0.0}, {1.0}, {0.0}};
  qp.theta_lb = Vector::Constant(1, -1.0);
  qp.theta_ub = Vector::Constant(1, 1.0);
  qp.theta_A.resize(0, 1);
  qp.theta_b.resize(0);
  const OnlineTables t = make_online_tables(qp, 2, {});
  ASSERT_EQ(t.rows, (std::vector<Index>{0, 2}));
  ASSERT_EQ(t.zero_row_b.size(), 1u);
  EXPECT_EQ(t.zero_row_b[0], (std::vector<double>{1.0, 3.0}));
  EXPECT_EQ(t.M[1], (std::vector<double>{0.0, 1.0}));
  EXPECT_EQ(t.report.n_zero_rows, 1);
  EXPECT_EQ(t.example_param, std::vector<double>{0.0});
}

TEST(OnlineTables, FloatTolerancesAreLargerAndDoubleTheLibrarys) {
  const OnlineTolerances d = online_tolerances(RealType::float64), f = online_tolerances(RealType::float32);
  const qp::QpSettings lib;
  EXPECT_EQ(d.primal, lib.primal_tolerance);
  EXPECT_EQ(d.dual, lib.dual_tolerance);
  EXPECT_EQ(d.pivot, lib.pivot_tolerance);
  EXPECT_GT(f.primal, d.primal);
  EXPECT_GT(f.pivot, d.pivot);
  EXPECT_GT(f.accuracy, d.accuracy);
}

}  // namespace online_tables_test
}  // namespace empc::codegen
