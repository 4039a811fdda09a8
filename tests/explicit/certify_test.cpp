#include "empc/explicit/certify.hpp"

#include <gtest/gtest.h>

#include <random>
#include <string>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/mpc/disturbance.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {
namespace {

// x+ = a x + u, |u| <= 1, |x| <= 10 on x_1 .. x_N, regulated to 0; the law's file (with an input
// disturbance model: offset-free, the observer in the file).
SolutionFile scalar_law(double a, int N, double x_box, const std::string& disturbance = "none") {
  mpc::MpcProblem p;
  p.model =
      model::DiscreteLti(Matrix::Constant(1, 1, a), Matrix::Ones(1, 1), Matrix::Ones(1, 1), Matrix::Zero(1, 1), 1.0);
  p.horizon = N;
  p.Q = Matrix::Ones(1, 1);
  p.R = Matrix::Constant(1, 1, 0.1);
  p.P = Matrix::Ones(1, 1);
  p.u_min = Vector::Constant(1, -1.0);
  p.u_max = Vector::Constant(1, 1.0);
  p.x_min = Vector::Constant(1, -10.0);
  p.x_max = Vector::Constant(1, 10.0);
  p.x_lb = Vector::Constant(1, -x_box);
  p.x_ub = Vector::Constant(1, x_box);
  p.disturbance = disturbance;
  const auto cm = mpc::condense(p);
  SolutionFile f;
  f.solution = mpqp::solve_mpqp(cm.qp);
  f.kind = "mpc";
  f.n_output = 1;
  f.layout = cm.layout;
  f.u_min = p.u_min;
  f.u_max = p.u_max;
  f.dt = 1.0;
  if (disturbance != "none") f.observer = mpc::design_observer(p.model, cm.disturbance);
  return f;
}

// The successor of sampled parameters of the domain, by the law: does any leave the domain?
bool some_successor_leaves(const SolutionFile& f, double a) {
  const ExplicitController law(f.solution, 1);
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> unif(f.solution.theta_lb(0), f.solution.theta_ub(0));
  for (int k = 0; k < 20000; ++k) {
    const double x = unif(gen);
    double u = 0;
    if (law.evaluate(&x, &u) != EvalStatus::found) continue;
    const double next = a * x + u;
    double v = 0;
    if (law.evaluate(&next, &v) != EvalStatus::found) return true;
  }
  return false;
}

TEST(Certify, AStableLawIsCertifiedAndAnUnstableOneIsNotWithAWitness) {
  // Stable: from every |x| <= 10 the law brings x closer to 0.
  const SolutionFile stable = scalar_law(0.9, 2, 10.0);
  const model::DiscreteLti m09(Matrix::Constant(1, 1, 0.9), Matrix::Ones(1, 1), Matrix::Ones(1, 1), Matrix::Zero(1, 1),
                               1.0);
  const CertifyReport ok = certify(stable, m09);
  EXPECT_TRUE(ok.certified);
  EXPECT_EQ(ok.leaving, 0);
  EXPECT_GT(ok.boundary_rows, 0);
  EXPECT_FALSE(some_successor_leaves(stable, 0.9));

  // Unstable: x+ = 2x + u with |u| <= 1. The QP is feasible for |x| <= 5.5 at N = 1 (|2x + u| <= 10),
  // but from x = 5.5 the next state is 10, outside: the law is not recursively feasible.
  const SolutionFile unstable = scalar_law(2.0, 1, 10.0);
  const model::DiscreteLti m2(Matrix::Constant(1, 1, 2.0), Matrix::Ones(1, 1), Matrix::Ones(1, 1), Matrix::Zero(1, 1),
                              1.0);
  const CertifyReport bad = certify(unstable, m2);
  EXPECT_FALSE(bad.certified);
  EXPECT_GT(bad.leaving, 0);
  ASSERT_FALSE(bad.listed.empty());
  const LeavingRegion& w = bad.listed.front();
  ASSERT_EQ(w.witness.size(), 1);
  // The witness's successor is outside the domain, as the law itself says.
  const ExplicitController law(unstable.solution, 1);
  double u = 0;
  ASSERT_EQ(law.evaluate(w.witness.data(), &u), EvalStatus::found);
  EXPECT_NEAR(w.successor(0), 2.0 * w.witness(0) + u, 1e-9);
  double v = 0;
  EXPECT_EQ(law.evaluate(w.successor.data(), &v), EvalStatus::outside);
  EXPECT_GT(bad.leaving_share, 0.0);
  EXPECT_LT(bad.leaving_share, 1.0);
  EXPECT_TRUE(some_successor_leaves(unstable, 2.0));
}

// An offset-free law (an input disturbance d a parameter): the successor carries d, x+ = a x + u + d,
// d+ = d. The verdict agrees with sampling the law's own successors, and a witness's successor is the
// nominal model's with its disturbance.
TEST(Certify, OffsetFreeLawsCarryTheirDisturbance) {
  for (const double a : {0.9, 2.0}) {
    SolutionFile f = scalar_law(a, a < 1 ? 2 : 1, 10.0, "input");
    ASSERT_EQ(f.layout.d_offset, 1);
    const model::DiscreteLti model(Matrix::Constant(1, 1, a), Matrix::Ones(1, 1), Matrix::Ones(1, 1),
                                   Matrix::Zero(1, 1), 1.0);
    const CertifyReport rep = certify(f, model);
    // Sampled successors of the law on its domain.
    const ExplicitController law(f.solution, 1);
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> ux(-10.0, 10.0), ud(f.solution.theta_lb(1), f.solution.theta_ub(1));
    bool leaves = false;
    for (int k = 0; k < 20000 && !leaves; ++k) {
      const double th[2] = {ux(gen), ud(gen)};
      double u = 0;
      if (law.evaluate(th, &u) != EvalStatus::found) continue;
      const double next[2] = {a * th[0] + u + th[1], th[1]};
      double v = 0;
      leaves = law.evaluate(next, &v) != EvalStatus::found;
    }
    EXPECT_EQ(rep.certified, !leaves) << "a = " << a;
    if (!rep.certified) {
      ASSERT_FALSE(rep.listed.empty());
      const LeavingRegion& w = rep.listed.front();
      double u = 0;
      ASSERT_EQ(law.evaluate(w.witness.data(), &u), EvalStatus::found);
      EXPECT_NEAR(w.successor(0), a * w.witness(0) + u + w.witness(1), 1e-9);
      EXPECT_NEAR(w.successor(1), w.witness(1), 1e-12);
    }
    f.observer = {};
    EXPECT_THROW(certify(f, model), Error);  // without the augmented model there is no successor
  }
}

TEST(Certify, RejectsAnIncompleteSolutionAndAnotherModel) {
  SolutionFile f = scalar_law(0.9, 2, 10.0);
  const model::DiscreteLti two(Matrix::Identity(2, 2), Matrix::Ones(2, 1), Matrix::Identity(2, 2), Matrix::Zero(2, 1),
                               1.0);
  EXPECT_THROW(certify(f, two), Error);
  f.solution.status = mpqp::MpqpStatus::time_limit;
  const model::DiscreteLti m(Matrix::Constant(1, 1, 0.9), Matrix::Ones(1, 1), Matrix::Ones(1, 1), Matrix::Zero(1, 1),
                             1.0);
  EXPECT_THROW(certify(f, m), Error);
}

}  // namespace
}  // namespace empc::explicit_
