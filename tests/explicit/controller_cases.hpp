#pragma once
// Explicit laws shared by the tests of the controller and of its search tree: FJ-3 and random mpQPs
// with their solution and a sampling box, and the check of every point location against the online QP.
#include <gtest/gtest.h>

#include <random>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/qp/qp_solver.hpp"
#include "support/random_mpqp.hpp"

namespace empc::explicit_::cases {

// An mpQP with its explicit law (tree installed) and a sampler of parameters in an enlarged box.
struct Case {
  mpc::ParametricQp qp;
  mpqp::ExplicitSolution solution;
  ExplicitController law;
  Index n_output = 1;
  Vector lo, hi;  // sampling box
};

inline Case make_case(const mpc::ParametricQp& qp, Index n_output, Vector lo, Vector hi) {
  Case c;
  c.qp = qp;
  c.solution = mpqp::solve_mpqp(qp);
  EXPECT_EQ(c.solution.status, mpqp::MpqpStatus::solved);
  c.n_output = n_output;
  c.law = ExplicitController(c.solution, n_output);
  explicit_::install_search_tree(c.law);
  c.lo = std::move(lo);
  c.hi = std::move(hi);
  return c;
}

// FJ-3 (351 regions): the tree builder is still too slow for FJ-4 in a unit test.
inline const Case& fj3() {
  static const Case c = [] {
    const mpc::CondensedMpc cm = mpc::condense(mpc::flexible_joint_benchmark(3));
    Vector bound(6);
    bound << 0.9, 0.65, 60.0, 50.0, 1.7, 0.9;  // a little beyond the region of interest
    return make_case(cm.qp, cm.nu, -bound, bound);
  }();
  return c;
}

inline Case random_case(unsigned seed, int n, int m, int p) {
  testing::RandomMpqpOptions o;
  o.n = n;
  o.m = m;
  o.p = p;
  o.margin = 0.2;
  const auto qp = testing::random_mpqp(seed, o);
  return make_case(qp, n, Vector::Constant(p, -1.2), Vector::Constant(p, 1.2));
}

inline Vector sample(std::mt19937_64& rng, const Vector& lo, const Vector& hi) {
  Vector x(lo.size());
  for (Index j = 0; j < x.size(); ++j) x(j) = std::uniform_real_distribution<double>(lo(j), hi(j))(rng);
  return x;
}

inline bool in_roi(const mpc::ParametricQp& qp, const Vector& theta) {
  for (Index j = 0; j < theta.size(); ++j)
    if (theta(j) < qp.theta_lb(j) || theta(j) > qp.theta_ub(j)) return false;
  return qp.theta_A.rows() == 0 || ((qp.theta_A * theta - qp.theta_b).array() <= 0).all();
}

// Checks tree == walk == sequential and law == the online QP's first move on `samples` parameters.
inline void check_against_qp(const Case& c, int samples, unsigned seed, int& found, int& outside) {
  std::mt19937_64 rng(seed);
  qp::DualActiveSetSolver solver(c.qp.H, c.qp.A);
  qp::QpResult res;
  const Index q = c.n_output;
  Vector u_seq(q), u_tree(q), u_walk(q);
  int walk_region = -1;
  found = outside = 0;
  for (int s = 0; s < samples; ++s) {
    const Vector theta = sample(rng, c.lo, c.hi);
    const EvalStatus s_seq = c.law.evaluate(theta.data(), u_seq.data());
    const EvalStatus s_tree = c.law.evaluate_tree(theta.data(), u_tree.data());
    const EvalStatus s_walk = c.law.evaluate_walk(theta.data(), u_walk.data(), walk_region);
    ASSERT_EQ(s_seq, s_tree) << "sample " << s;
    ASSERT_EQ(s_seq, s_walk) << "sample " << s;
    const Vector f = c.qp.f + c.qp.F * theta, b = c.qp.b + c.qp.B * theta;
    const qp::QpStatus st = solver.solve(f, b, res);
    const bool feasible = st == qp::QpStatus::optimal && in_roi(c.qp, theta);
    ASSERT_EQ(s_seq == EvalStatus::found, feasible) << "sample " << s << " qp status " << static_cast<int>(st);
    if (s_seq == EvalStatus::outside) {
      ++outside;
      continue;
    }
    ++found;
    for (Index i = 0; i < q; ++i) {
      // Law leaves apply a region with the same law (equal within ExplicitController::same_law).
      ASSERT_LE(std::abs(u_tree(i) - u_seq(i)), 1e-9 * (1.0 + std::abs(u_seq(i)))) << "sample " << s;
      ASSERT_LE(std::abs(u_walk(i) - u_seq(i)), 1e-9 * (1.0 + std::abs(u_seq(i)))) << "sample " << s;
      ASSERT_NEAR(u_seq(i), res.z(i), 1e-6 * (1.0 + std::abs(res.z(i)))) << "sample " << s;
    }
  }
}

// The parts of an FJ-3 solution file that install_mpc_limits reads: the input and move-rate bounds.
inline SolutionFile fj3_mpc_limits() {
  const mpc::MpcProblem problem = mpc::flexible_joint_benchmark(3);
  SolutionFile file;
  file.kind = "mpc";
  file.n_output = 1;
  file.layout = mpc::condense(problem).layout;
  file.u_min = problem.u_min;
  file.u_max = problem.u_max;
  file.du_min = problem.du_min;
  file.du_max = problem.du_max;
  return file;
}

// FJ-3's law with its first move's constraints installed as clamps (no tree yet).
inline ExplicitController fj3_limited() {
  ExplicitController law(fj3().solution, 1);
  install_mpc_limits(fj3_mpc_limits(), law);
  return law;
}

}  // namespace empc::explicit_::cases
