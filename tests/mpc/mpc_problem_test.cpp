// MpcProblem::validate() (one test per rule) and tracking_target().
#include <gtest/gtest.h>

#include <functional>
#include <limits>
#include <string>

#include "empc/core/error.hpp"
#include "support/numbers.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "mpc/mpc_reference.hpp"

namespace empc::mpc {
namespace {

using empc::testing::kInf;
using empc::testing::kNaN;

// nx = 3, nu = 2, ny = 2, N = 4, every feature used.
MpcProblem valid_problem() {
  testing::Random rnd(7);
  MpcProblem p;
  p.model = testing::random_system(rnd, 3, 2, 2, true);
  p.horizon = 4;
  p.Q = rnd.psd(3, 2);
  p.R = rnd.spd(2);
  p.P = rnd.spd(3);
  p.tracked_outputs = {1};
  p.u_min = Vector::Constant(2, -1.0);
  p.u_max = Vector::Constant(2, 1.0);
  p.du_min = Vector::Constant(2, -0.5);
  p.du_max = Vector::Constant(2, 0.5);
  p.x_min = Vector::Constant(3, -2.0);
  p.x_max = Vector::Constant(3, 2.0);
  p.y_min = Vector::Constant(2, -1.0);
  p.y_max = Vector::Constant(2, kInf);
  p.soft_outputs = true;
  p.move_blocks = {1, 3};
  p.x_lb = Vector::Constant(3, -1.0);
  p.x_ub = Vector::Constant(3, 1.0);
  p.u_prev_lb = Vector::Constant(2, -1.0);
  p.u_prev_ub = Vector::Constant(2, 1.0);
  p.r_lb = Vector::Constant(1, -0.5);
  p.r_ub = Vector::Constant(1, 0.5);
  p.state_names = {"a", "b", "c"};
  p.input_names = {"u", "v"};
  p.output_names = {"y", "w"};
  return p;
}

std::string message_of(const MpcProblem& p) {
  try {
    p.validate();
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

void expect_error(const std::function<void(MpcProblem&)>& mutate, const std::string& expected) {
  MpcProblem p = valid_problem();
  mutate(p);
  EXPECT_NE(message_of(p).find(expected), std::string::npos) << "got: " << message_of(p) << "\nwanted: " << expected;
}

TEST(MpcProblemValidate, AcceptsAValidProblem) {
  EXPECT_NO_THROW(valid_problem().validate());
  EXPECT_NO_THROW(condense(valid_problem()));
  MpcProblem p = valid_problem();  // everything optional removed
  p.P.resize(0, 0);
  p.tracked_outputs.clear();
  for (Vector* v : {&p.u_min, &p.u_max, &p.du_min, &p.du_max, &p.x_min, &p.x_max, &p.y_min, &p.y_max, &p.x_lb, &p.x_ub,
                    &p.u_prev_lb, &p.u_prev_ub, &p.r_lb, &p.r_ub})
    v->resize(0);
  p.move_blocks.clear();
  p.state_names.clear();
  p.input_names.clear();
  p.output_names.clear();
  EXPECT_NO_THROW(p.validate());
}

TEST(MpcProblemValidate, ModelConsistent) {
  expect_error([](MpcProblem& p) { p.model.A = Matrix::Identity(3, 2); }, "model.A: expected a square matrix");
  expect_error([](MpcProblem& p) { p.model.B = Matrix::Ones(2, 2); }, "model.B: expected a 3x2 matrix, got 2x2");
  expect_error([](MpcProblem& p) { p.model.C = Matrix::Ones(2, 4); }, "model.C: expected a 2x3 matrix, got 2x4");
  expect_error([](MpcProblem& p) { p.model.D = Matrix::Ones(2, 1); }, "model.D: expected a 2x2 matrix, got 2x1");
  expect_error([](MpcProblem& p) { p.model.A(0, 0) = kNaN; }, "model.A: entry (0, 0) is not finite");
}

TEST(MpcProblemValidate, HorizonRange) {
  expect_error([](MpcProblem& p) { p.horizon = 0; }, "horizon: must be between 1 and 1000, got 0");
  expect_error([](MpcProblem& p) { p.horizon = 1001; }, "horizon: must be between 1 and 1000, got 1001");
  MpcProblem p = valid_problem();
  p.move_blocks.clear();
  p.horizon = 1000;
  EXPECT_NO_THROW(p.validate());
}

TEST(MpcProblemValidate, QSymmetricPositiveSemidefinite) {
  expect_error([](MpcProblem& p) { p.Q = Matrix::Identity(2, 2); }, "Q: expected a 3x3 matrix, got 2x2");
  expect_error([](MpcProblem& p) { p.Q(0, 1) += 0.1; }, "Q: not symmetric");
  expect_error([](MpcProblem& p) { p.Q = -Matrix::Identity(3, 3); }, "Q: not positive semidefinite");
  MpcProblem p = valid_problem();
  p.Q.setZero();  // semidefinite is enough
  EXPECT_NO_THROW(p.validate());
}

TEST(MpcProblemValidate, RSymmetricPositiveDefinite) {
  expect_error([](MpcProblem& p) { p.R = Matrix::Identity(1, 1); }, "R: expected a 2x2 matrix, got 1x1");
  expect_error([](MpcProblem& p) { p.R(1, 0) += 0.1; }, "R: not symmetric");
  expect_error([](MpcProblem& p) { p.R = Matrix::Zero(2, 2); }, "R: not positive definite");
  expect_error([](MpcProblem& p) { p.R = (Matrix(2, 2) << 1, 2, 2, 1).finished(); }, "R: not positive definite");
}

TEST(MpcProblemValidate, PSymmetricPositiveSemidefiniteWhenGiven) {
  expect_error([](MpcProblem& p) { p.P = Matrix::Identity(2, 3); }, "P: expected a 3x3 matrix, got 2x3");
  expect_error([](MpcProblem& p) { p.P(2, 0) += 1.0; }, "P: not symmetric");
  expect_error([](MpcProblem& p) { p.P = -Matrix::Identity(3, 3); }, "P: not positive semidefinite");
}

TEST(MpcProblemValidate, TrackedOutputsValidAndUnique) {
  expect_error([](MpcProblem& p) { p.tracked_outputs = {2}; }, "tracked_outputs[0]: output 2 does not exist");
  expect_error([](MpcProblem& p) { p.tracked_outputs = {-1}; }, "tracked_outputs[0]: output -1 does not exist");
  expect_error(
      [](MpcProblem& p) {
        p.tracked_outputs = {1, 1};
        p.r_lb.resize(0);
        p.r_ub.resize(0);
      },
      "tracked_outputs[1]: output 1 is tracked twice");
}

TEST(MpcProblemValidate, BoundSizes) {
  expect_error([](MpcProblem& p) { p.u_min = Vector::Zero(3); }, "u_min: expected 2 entries, got 3");
  expect_error([](MpcProblem& p) { p.du_max = Vector::Zero(1); }, "du_max: expected 2 entries, got 1");
  expect_error([](MpcProblem& p) { p.x_min = Vector::Zero(2); }, "x_min: expected 3 entries, got 2");
  expect_error([](MpcProblem& p) { p.y_max = Vector::Zero(3); }, "y_max: expected 2 entries, got 3");
}

TEST(MpcProblemValidate, BoundsNotNan) {
  expect_error([](MpcProblem& p) { p.u_max(1) = kNaN; }, "u_max(1) is NaN");
  expect_error([](MpcProblem& p) { p.du_min(0) = kNaN; }, "du_min(0) is NaN");
  expect_error([](MpcProblem& p) { p.x_max(2) = kNaN; }, "x_max(2) is NaN");
  expect_error([](MpcProblem& p) { p.y_min(1) = kNaN; }, "y_min(1) is NaN");
  expect_error([](MpcProblem& p) { p.u_min(0) = kInf; }, "u_min(0) is +inf");
  expect_error([](MpcProblem& p) { p.u_max(0) = -kInf; }, "u_max(0) is -inf");
}

TEST(MpcProblemValidate, MinNotAboveMax) {
  expect_error([](MpcProblem& p) { p.u_min(1) = 2.0; }, "u_min(1) > u_max(1)");
  expect_error([](MpcProblem& p) { p.du_max(0) = -0.6; }, "du_min(0) > du_max(0)");
  expect_error([](MpcProblem& p) { p.x_min(2) = 3.0; }, "x_min(2) > x_max(2)");
  expect_error(
      [](MpcProblem& p) {
        p.y_max = Vector::Constant(2, 1.0);
        p.y_min(0) = 1.5;
      },
      "y_min(0) > y_max(0)");
}

TEST(MpcProblemValidate, SoftWeights) {
  expect_error([](MpcProblem& p) { p.soft_quadratic_weight = 0.0; }, "soft_quadratic_weight: must be positive");
  expect_error([](MpcProblem& p) { p.soft_quadratic_weight = kInf; }, "soft_quadratic_weight: must be positive");
  expect_error([](MpcProblem& p) { p.soft_linear_weight = -1.0; }, "soft_linear_weight: must be nonnegative");
  MpcProblem p = valid_problem();
  p.soft_linear_weight = 0.0;
  EXPECT_NO_THROW(p.validate());
}

TEST(MpcProblemValidate, MoveBlocksPositiveSummingToHorizon) {
  expect_error([](MpcProblem& p) { p.move_blocks = {0, 4}; }, "move_blocks[0]: must be positive, got 0");
  expect_error([](MpcProblem& p) { p.move_blocks = {2, -1, 3}; }, "move_blocks[1]: must be positive, got -1");
  expect_error([](MpcProblem& p) { p.move_blocks = {1, 2}; }, "move_blocks: lengths must sum to the horizon 4, got 3");
}

TEST(MpcProblemValidate, RegionOfInterestVectors) {
  expect_error([](MpcProblem& p) { p.x_lb = Vector::Zero(4); }, "x_lb: expected 3 entries, got 4");
  expect_error([](MpcProblem& p) { p.u_prev_ub = Vector::Zero(1); }, "u_prev_ub: expected 2 entries, got 1");
  expect_error([](MpcProblem& p) { p.r_lb = Vector::Zero(2); }, "r_lb: expected 1 entries, got 2");
  expect_error([](MpcProblem& p) { p.x_ub(0) = kNaN; }, "x_ub(0) is NaN");
  expect_error([](MpcProblem& p) { p.r_lb(0) = 0.6; }, "r_lb(0) > r_ub(0)");
}

TEST(MpcProblemValidate, Names) {
  expect_error([](MpcProblem& p) { p.state_names = {"a"}; }, "state_names: expected 3 names (or none), got 1");
  expect_error([](MpcProblem& p) { p.input_names = {"u"}; }, "input_names: expected 2 names (or none), got 1");
  expect_error([](MpcProblem& p) { p.output_names = {"y", "w", "z"}; }, "output_names: expected 2 names");
  expect_error([](MpcProblem& p) { p.state_names[1] = ""; }, "state_names[1]: empty name");
}

TEST(MpcProblemValidate, CondenseValidatesFirst) {
  MpcProblem p = valid_problem();
  p.horizon = 0;
  EXPECT_THROW(condense(p), Error);
}

// --- tracking_target --------------------------------------------------------------------------

model::DiscreteLti system(Matrix A, Matrix B, Matrix C, Matrix D) {
  model::DiscreteLti s;
  s.A = std::move(A);
  s.B = std::move(B);
  s.C = std::move(C);
  s.D = std::move(D);
  s.dt = 1.0;
  return s;
}

TEST(TrackingTarget, RandomSystemsReachTheReference) {
  testing::Random rnd(31);
  for (int inst = 0; inst < 10; ++inst) {
    const Index nu = 1 + inst % 3;
    const model::DiscreteLti s = testing::random_system(rnd, 4, nu, 3, inst % 2 == 0, 0.9);
    std::vector<int> tracked;
    for (Index j = 0; j < nu; ++j) tracked.push_back(static_cast<int>((j + inst) % 3));
    Matrix Mx, Mu;
    tracking_target(s, tracked, Mx, Mu);
    ASSERT_EQ(Mx.rows(), 4);
    ASSERT_EQ(Mx.cols(), nu);
    ASSERT_EQ(Mu.rows(), nu);
    EXPECT_LT(((s.A - Matrix::Identity(4, 4)) * Mx + s.B * Mu).norm(), 1e-10);
    for (Index j = 0; j < nu; ++j) {
      const Index row = tracked[static_cast<std::size_t>(j)];
      for (Index k = 0; k < nu; ++k)
        EXPECT_NEAR(s.C.row(row).dot(Mx.col(k)) + s.D.row(row).dot(Mu.col(k)), j == k ? 1.0 : 0.0, 1e-10);
    }
  }
}

TEST(TrackingTarget, NothingTracked) {
  const model::DiscreteLti s =
      system(Matrix::Identity(2, 2), Matrix::Ones(2, 1), Matrix::Ones(1, 2), Matrix::Zero(1, 1));
  Matrix Mx, Mu;
  tracking_target(s, {}, Mx, Mu);
  EXPECT_EQ(Mx.rows(), 2);
  EXPECT_EQ(Mx.cols(), 0);
  EXPECT_EQ(Mu.rows(), 1);
  EXPECT_EQ(Mu.cols(), 0);
}

TEST(TrackingTarget, LeastNormAmongManySteadyStates) {
  // Two integrators, two inputs, track x1: steady states have u = 0, x1 = r, x2 free; least norm x2 = 0.
  const model::DiscreteLti s =
      system(Matrix::Identity(2, 2), Matrix::Identity(2, 2), (Matrix(1, 2) << 1, 0).finished(), Matrix::Zero(1, 2));
  Matrix Mx, Mu;
  tracking_target(s, {0}, Mx, Mu);
  EXPECT_NEAR(Mx(0, 0), 1.0, 1e-12);
  EXPECT_NEAR(Mx(1, 0), 0.0, 1e-12);
  EXPECT_NEAR(Mu.norm(), 0.0, 1e-12);
}

TEST(TrackingTarget, ThrowsWithoutSteadyState) {
  // No input authority: the only steady state is x = 0, so y = x cannot equal r = 1.
  const model::DiscreteLti s1 =
      system(Matrix::Constant(1, 1, 0.5), Matrix::Zero(1, 1), Matrix::Identity(1, 1), Matrix::Zero(1, 1));
  Matrix Mx, Mu;
  try {
    tracking_target(s1, {0}, Mx, Mu);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("cannot track output 0: no steady state"), std::string::npos) << e.what();
  }
  // Two outputs that are the same state, scaled differently: y1 = x, y2 = 2 x; r = (1, 0) impossible.
  const model::DiscreteLti s2 =
      system(Matrix::Constant(1, 1, 0.5), Matrix::Ones(1, 2), (Matrix(2, 1) << 1, 2).finished(), Matrix::Zero(2, 2));
  EXPECT_THROW(tracking_target(s2, {0, 1}, Mx, Mu), Error);
  // An invalid output index.
  EXPECT_THROW(tracking_target(s1, {1}, Mx, Mu), Error);
  // Through condense.
  MpcProblem p;
  p.model = s1;
  p.horizon = 2;
  p.Q = Matrix::Identity(1, 1);
  p.R = Matrix::Identity(1, 1);
  p.P = Matrix::Identity(1, 1);
  p.tracked_outputs = {0};
  EXPECT_THROW(condense(p), Error);
}

}  // namespace
}  // namespace empc::mpc
