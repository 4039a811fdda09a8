// ParametricQp::validate(): one test per rule, each checking that the message names the field.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include "empc/core/error.hpp"
#include "support/numbers.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpc {
namespace {

using empc::testing::kInf;
using empc::testing::kNaN;

// n = 5 decision variables, m = 3 constraints, p = 6 parameters, k = 2 parameter constraints.
ParametricQp valid_qp() {
  ParametricQp qp;
  Matrix g = Matrix::Identity(5, 5);
  g(0, 1) = 0.3;
  g(2, 4) = -0.7;
  qp.H = g * g.transpose() + 0.1 * Matrix::Identity(5, 5);
  qp.f = Vector::LinSpaced(5, -1, 1);
  qp.F = Matrix::Ones(5, 6);
  qp.A = Matrix::Ones(3, 5);
  qp.b = Vector::Ones(3);
  qp.B = Matrix::Ones(3, 6);
  qp.theta_lb = Vector::Constant(6, -1.0);
  qp.theta_ub = Vector::Constant(6, 1.0);
  qp.theta_lb(4) = -kInf;
  qp.theta_ub(5) = kInf;
  qp.theta_A = Matrix::Ones(2, 6);
  qp.theta_b = Vector::Ones(2);
  qp.parameter_names = {"a", "b", "c", "d", "e", "f"};
  return qp;
}

std::string message_of(const ParametricQp& qp) {
  try {
    qp.validate();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_error(const std::function<void(ParametricQp&)>& mutate, const std::string& expected) {
  ParametricQp qp = valid_qp();
  mutate(qp);
  EXPECT_NE(message_of(qp).find(expected), std::string::npos) << "got: " << message_of(qp) << "\nwanted: " << expected;
}

TEST(ParametricQpValidate, AcceptsAValidQp) {
  EXPECT_NO_THROW(valid_qp().validate());
  ParametricQp qp = valid_qp();
  qp.parameter_names.clear();  // names are optional
  qp.theta_A.resize(0, 0);     // so are parameter constraints
  qp.theta_b.resize(0);
  EXPECT_NO_THROW(qp.validate());
  qp.A.resize(0, 5);  // and constraints
  qp.b.resize(0);
  qp.B.resize(0, 6);
  EXPECT_NO_THROW(qp.validate());
}

TEST(ParametricQpValidate, HMustBeSquareAndNonEmpty) {
  expect_error([](ParametricQp& q) { q.H = Matrix::Identity(5, 4); }, "H: expected a square matrix, got 5x4");
  expect_error([](ParametricQp& q) { q.H.resize(0, 0); }, "H: empty");
}

TEST(ParametricQpValidate, Sizes) {
  expect_error([](ParametricQp& q) { q.f = Vector::Ones(4); }, "f: expected 5 entries, got 4");
  expect_error([](ParametricQp& q) { q.F = Matrix::Ones(5, 5); }, "F: expected a 5x6 matrix, got 5x5");
  expect_error([](ParametricQp& q) { q.F = Matrix::Ones(4, 6); }, "F: expected a 5x6 matrix, got 4x6");
  expect_error([](ParametricQp& q) { q.A = Matrix::Ones(3, 4); }, "A: expected a 3x5 matrix, got 3x4");
  expect_error([](ParametricQp& q) { q.b = Vector::Ones(2); }, "b: expected 3 entries, got 2");
  expect_error([](ParametricQp& q) { q.B = Matrix::Ones(2, 6); }, "B: expected a 3x6 matrix, got 2x6");
  expect_error([](ParametricQp& q) { q.B = Matrix::Ones(3, 7); }, "B: expected a 3x6 matrix, got 3x7");
  expect_error([](ParametricQp& q) { q.theta_lb = Vector::Zero(5); }, "theta_lb: expected 6 entries, got 5");
  expect_error([](ParametricQp& q) { q.theta_ub = Vector::Zero(7); }, "theta_ub: expected 6 entries, got 7");
  expect_error([](ParametricQp& q) { q.theta_A = Matrix::Ones(2, 5); }, "theta_A: expected a 2x6 matrix, got 2x5");
  expect_error([](ParametricQp& q) { q.theta_b = Vector::Ones(3); }, "theta_b: expected 2 entries, got 3");
}

TEST(ParametricQpValidate, ParameterNamesEmptyOrOnePerParameter) {
  expect_error([](ParametricQp& q) { q.parameter_names.pop_back(); }, "parameter_names: expected 6 names");
}

TEST(ParametricQpValidate, Finiteness) {
  expect_error([](ParametricQp& q) { q.H(1, 1) = kNaN; }, "H: entry (1, 1) is not finite");
  expect_error([](ParametricQp& q) { q.f(2) = kInf; }, "f: entry (2, 0) is not finite");
  expect_error([](ParametricQp& q) { q.F(0, 3) = kNaN; }, "F: entry (0, 3) is not finite");
  expect_error([](ParametricQp& q) { q.A(2, 0) = -kInf; }, "A: entry (2, 0) is not finite");
  expect_error([](ParametricQp& q) { q.b(1) = kInf; }, "b: entry (1, 0) is not finite");
  expect_error([](ParametricQp& q) { q.B(1, 1) = kNaN; }, "B: entry (1, 1) is not finite");
  expect_error([](ParametricQp& q) { q.theta_A(0, 0) = kInf; }, "theta_A: entry (0, 0) is not finite");
  expect_error([](ParametricQp& q) { q.theta_b(1) = kNaN; }, "theta_b: entry (1, 0) is not finite");
}

TEST(ParametricQpValidate, BoundsMayBeInfiniteButNotNan) {
  ParametricQp qp = valid_qp();
  qp.theta_lb.setConstant(-kInf);
  qp.theta_ub.setConstant(kInf);
  EXPECT_NO_THROW(qp.validate());
  expect_error([](ParametricQp& q) { q.theta_lb(3) = kNaN; }, "theta_lb(3) is NaN");
  expect_error([](ParametricQp& q) { q.theta_ub(0) = kNaN; }, "theta_ub(0) is NaN");
  expect_error([](ParametricQp& q) { q.theta_lb(1) = kInf; }, "theta_lb(1) is +inf");
  expect_error([](ParametricQp& q) { q.theta_ub(1) = -kInf; }, "theta_ub(1) is -inf");
}

TEST(ParametricQpValidate, LowerBoundAboveUpperBound) {
  expect_error([](ParametricQp& q) { q.theta_lb(2) = 1.5; }, "theta_lb(2) > theta_ub(2)");
  ParametricQp qp = valid_qp();
  qp.theta_lb(2) = qp.theta_ub(2);  // a single point is allowed
  EXPECT_NO_THROW(qp.validate());
}

TEST(ParametricQpValidate, HSymmetric) {
  expect_error([](ParametricQp& q) { q.H(0, 3) += 1e-6; }, "H: not symmetric");
  ParametricQp qp = valid_qp();
  qp.H(0, 3) += 1e-12;  // within the relative tolerance 1e-9
  EXPECT_NO_THROW(qp.validate());
}

TEST(ParametricQpValidate, HPositiveDefinite) {
  expect_error([](ParametricQp& q) { q.H(4, 4) = -1.0; }, "H: not positive definite");
  // Positive semidefinite (singular) is not enough.
  expect_error(
      [](ParametricQp& q) {
        const Vector v = Vector::LinSpaced(5, 1, 5);
        q.H = v * v.transpose();
      },
      "H: not positive definite");
  // Indefinite with a positive diagonal.
  expect_error(
      [](ParametricQp& q) {
        q.H = Matrix::Identity(5, 5);
        q.H(0, 1) = q.H(1, 0) = 2.0;
      },
      "H: not positive definite");
}

TEST(ParametricQpUnitRows, EveryRowHasUnitNormInZOrItsOwnScale) {
  ParametricQp q;
  q.H = Matrix::Identity(2, 2);
  q.f = Vector::Zero(2);
  q.F = Matrix::Zero(2, 1);
  q.A.resize(4, 2);
  q.A << 3e-13, 4e-13, 0.0, 0.0, 1e-20, 0.0, 0.0, 0.0;
  q.b.resize(4);
  q.b << 1e-13, 2.0, 1.0, 0.0;
  q.B.resize(4, 1);
  q.B << 0.0, -4.0, 0.0, 0.0;
  q.theta_lb = Vector::Constant(1, -1.0);
  q.theta_ub = Vector::Constant(1, 1.0);
  Vector scale;
  const ParametricQp u = with_unit_rows(q, &scale);
  EXPECT_NEAR(u.A.row(0).norm(), 1.0, 1e-15);  // 5e-13 of z: a real row
  EXPECT_NEAR(u.b(0), 0.2, 1e-15);
  EXPECT_DOUBLE_EQ(scale(0), 5e-13);
  EXPECT_DOUBLE_EQ(scale(1), 4.0);  // no z part: by its largest entry
  EXPECT_DOUBLE_EQ(u.b(1), 0.5);
  EXPECT_DOUBLE_EQ(u.B(1, 0), -1.0);
  EXPECT_DOUBLE_EQ(scale(2), 1.0);  // z part 1e-20 of the row: by the row's largest entry
  EXPECT_DOUBLE_EQ(scale(3), 1.0);  // all zero: as it is
  EXPECT_EQ(u.A.row(3).norm(), 0.0);
}

}  // namespace
}  // namespace empc::mpc
