// The search tree of a large law: FJ-10 (about 16 000 regions, its first move clamped as `empc bench`
// and `empc codegen` clamp it). Its facets are far thinner than FJ-3's, and the mpQP leaves out slivers
// it finds lower-dimensional next to some of them: rows without a neighbour there are interior, and a
// tree that checked them turned away parameters that lie in a region (27 in 1000 samples of `empc bench`
// before the boundary rows were settled, tree_prepare.cpp). Slow (about half a minute): the sanitizer
// job leaves it out (scripts/sanitize.sh).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/timing.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {
namespace {

TEST(LargeLaw, Fj10TreeAnswersAsTheSequentialSearch) {
  const mpc::MpcProblem problem = mpc::flexible_joint_benchmark(10);
  const mpc::CondensedMpc cm = mpc::condense(problem);
  const mpqp::ExplicitSolution solution = mpqp::solve_mpqp(cm.qp);
  ASSERT_EQ(solution.status, mpqp::MpqpStatus::solved);
  ASSERT_GT(solution.regions.size(), 10000u);
  ExplicitController law(solution, cm.nu);
  install_mpc_limits(problem, cm.layout, law);
  ASSERT_TRUE(law.clamps_output());
  TreeReport report;
  install_search_tree(law, {}, &report);
  EXPECT_FALSE(report.timed_out);
  EXPECT_FALSE(report.node_limit);

  // Uniform in a box a little beyond `empc bench`'s (the region of interest), and steps of a random walk inside it
  // (each walk starting in the region the last one found, as in a closed loop).
  const Index p = law.n_parameter();
  Vector lo, hi;
  sampling_box(solution, lo, hi);
  const Vector mid = 0.5 * (lo + hi), half = 0.55 * (hi - lo);
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> unit(-1.0, 1.0);
  Vector theta(p), walk = mid, u_seq(cm.nu), u_tree(cm.nu), u_walk(cm.nu);
  int region = -1;
  long found = 0, mismatches = 0;
  for (int s = 0; s < 6000; ++s) {
    if (s < 3000) {
      for (Index j = 0; j < p; ++j) theta(j) = mid(j) + half(j) * unit(rng);
    } else {
      for (Index j = 0; j < p; ++j)
        walk(j) = std::clamp(walk(j) + 0.02 * half(j) * unit(rng), mid(j) - half(j), mid(j) + half(j));
      theta = walk;
    }
    const EvalStatus seq = law.evaluate(theta.data(), u_seq.data());
    const EvalStatus tree = law.evaluate_tree(theta.data(), u_tree.data());
    const EvalStatus step = law.evaluate_walk(theta.data(), u_walk.data(), region);
    bool same = tree == seq && step == seq;
    if (same && seq == EvalStatus::found) {
      ++found;
      for (Index i = 0; i < cm.nu; ++i)
        same = same && std::abs(u_tree(i) - u_seq(i)) <= 1e-9 * (1.0 + std::abs(u_seq(i))) &&
               std::abs(u_walk(i) - u_seq(i)) <= 1e-9 * (1.0 + std::abs(u_seq(i)));
    }
    if (!same) {
      ++mismatches;
      ADD_FAILURE() << "sample " << s << ": sequential " << static_cast<int>(seq) << ", tree " << static_cast<int>(tree)
                    << ", walk " << static_cast<int>(step);
      if (mismatches >= 5) break;
    }
  }
  EXPECT_EQ(mismatches, 0);
  EXPECT_GT(found, 1000);  // both kinds of sample reach many regions
}

}  // namespace
}  // namespace empc::explicit_
