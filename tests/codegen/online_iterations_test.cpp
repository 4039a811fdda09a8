// The measured iteration counts (measure_iterations) against the library's solver run here on the
// same parameters; the box; the statement's honesty; misuse.
#include "empc/codegen/online_iterations.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <numeric>

#include "codegen/online_support.hpp"
#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::codegen {
namespace online_iterations_test {

TEST(OnlineIterations, GivenPointsAreCountedAsTheLibrarySolvesThem) {
  const auto cm = mpc::condense(mpc::flexible_joint_benchmark(3));
  IterationSettings s;
  s.samples = 0;
  s.points = testing::online_samples(cm.qp, 300, 11);
  s.points_label = "test points";
  const IterationMeasurement m = measure_iterations(cm.qp, s);
  const auto lib = testing::library_answers(cm.qp, cm.nu, s.points);
  long feasible = 0;
  int max_it = 0;
  for (const auto& a : lib)
    if (a.status == 0) {
      ++feasible;
      max_it = std::max(max_it, a.iterations);
    }
  EXPECT_EQ(m.points, 300);
  EXPECT_EQ(m.points_feasible, feasible);
  EXPECT_EQ(m.max_points, max_it);
  EXPECT_EQ(m.max_iterations(), max_it);
  EXPECT_EQ(m.draws, 0);
  EXPECT_EQ(std::accumulate(m.histogram.begin(), m.histogram.end(), 0L), feasible);
  EXPECT_EQ(static_cast<int>(m.histogram.size()) - 1, max_it);
  EXPECT_GT(m.histogram.back(), 0);
  EXPECT_GT(max_it, 1);
  const std::string st = m.statement();
  EXPECT_NE(st.find("measured, not certified"), std::string::npos) << st;
  EXPECT_NE(st.find(fmt::format("at most {} iterations over {} feasible parameters", max_it, feasible)),
            std::string::npos)
      << st;
  EXPECT_NE(st.find("test points"), std::string::npos) << st;
  // The worst parameter found needs that many iterations.
  ASSERT_EQ(m.worst_parameter.size(), cm.qp.p());
  EXPECT_EQ(testing::library_answers(cm.qp, cm.nu, {m.worst_parameter})[0].iterations, max_it);
}

TEST(OnlineIterations, RandomFeasibleParametersInTheBox) {
  const auto cm = mpc::condense(mpc::flexible_joint_benchmark(3));
  IterationSettings s;
  s.samples = 400;
  s.seed = 4;
  const IterationMeasurement m = measure_iterations(cm.qp, s);
  EXPECT_EQ(m.random_feasible, 400);
  EXPECT_GE(m.draws, 400);
  EXPECT_EQ(m.draws, m.random_feasible + m.random_infeasible + m.random_failed);
  EXPECT_EQ(m.random_failed, 0);
  for (Index j = 0; j < cm.qp.p(); ++j) {
    EXPECT_TRUE(std::isfinite(m.box_lo(j)) && std::isfinite(m.box_hi(j)));
    if (std::isfinite(cm.qp.theta_lb(j))) {
      EXPECT_EQ(m.box_lo(j), cm.qp.theta_lb(j));
    }
    if (std::isfinite(cm.qp.theta_ub(j))) {
      EXPECT_EQ(m.box_hi(j), cm.qp.theta_ub(j));
    }
  }
  // The same seed, the same measurement.
  const IterationMeasurement again = measure_iterations(cm.qp, s);
  EXPECT_EQ(again.draws, m.draws);
  EXPECT_EQ(again.histogram, m.histogram);
  IterationSettings none;
  none.samples = 0;
  const IterationMeasurement empty = measure_iterations(cm.qp, none);
  EXPECT_EQ(empty.statement(), "not measured: no feasible parameter among the 0 tried");
  EXPECT_FALSE(IterationMeasurement{}.measured);
  EXPECT_EQ(IterationMeasurement{}.statement(), "not measured");
}

TEST(OnlineIterations, Misuse) {
  const auto cm = mpc::condense(mpc::flexible_joint_benchmark(3));
  IterationSettings s;
  s.samples = -1;
  EXPECT_THROW(measure_iterations(cm.qp, s), Error);
  s.samples = 1;
  s.points = {Vector::Zero(2)};
  EXPECT_THROW(measure_iterations(cm.qp, s), Error);
  // A parameter that no constraint bounds: no box to sample.
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(1, 1);
  qp.f = Vector::Zero(1);
  qp.F = Matrix::Identity(1, 1);
  qp.A = Matrix{{1.0}};
  qp.b = Vector::Ones(1);
  qp.B = Matrix::Zero(1, 1);
  qp.theta_lb = Vector::Constant(1, -std::numeric_limits<double>::infinity());
  qp.theta_ub = Vector::Constant(1, std::numeric_limits<double>::infinity());
  qp.theta_A.resize(0, 1);
  qp.theta_b.resize(0);
  s.points.clear();
  try {
    measure_iterations(qp, s);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("unbounded"), std::string::npos) << e.what();
  }
}

}  // namespace online_iterations_test
}  // namespace empc::codegen
