#include "empc/mpqp/enumerate.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <string>

#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "support/degenerate_mpqp.hpp"
#include "support/random_mpqp.hpp"

namespace empc::mpqp {
namespace {

using testing::Degeneracy;

mpc::ParametricQp clamp_problem() {
  // min 1/2 z^2 - theta z  s.t. z <= 1, -z <= 1: z = clamp(theta, -1, 1), three regions.
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(1, 1);
  qp.f = Vector::Zero(1);
  qp.F = -Matrix::Identity(1, 1);
  qp.A = (Matrix(2, 1) << 1, -1).finished();
  qp.b = Vector::Ones(2);
  qp.B = Matrix::Zero(2, 1);
  qp.theta_lb = Vector::Constant(1, -3);
  qp.theta_ub = Vector::Constant(1, 3);
  qp.theta_A.resize(0, 1);
  qp.theta_b.resize(0);
  return qp;
}

TEST(Enumerate, OneDimensionalKnownSolution) {
  const Enumeration en = enumerate_regions(clamp_problem());
  ASSERT_TRUE(en.complete);
  ASSERT_EQ(en.regions.size(), 3u);
  EXPECT_EQ(en.regions[0].active_set, std::vector<int>{});
  EXPECT_EQ(en.regions[1].active_set, std::vector<int>{0});
  EXPECT_EQ(en.regions[2].active_set, std::vector<int>{1});
  EXPECT_NEAR(en.regions[0].center(0), 0.0, 1e-12);     // [-1, 1]
  EXPECT_NEAR(en.regions[1].center(0), 2.0, 1e-12);     // [1, 3]
  EXPECT_NEAR(en.regions[2].center(0), -2.0, 1e-12);    // [-3, -1]
  EXPECT_NEAR(en.regions[0].radius, 1.0 / 3.0, 1e-12);  // (normalised: theta = 3 t)
}

TEST(Enumerate, DuplicatesCountOnceAndTheEqualityPairHasOneBasisPerSide) {
  // z <= 1 twice (and scaled), and z = theta / 2 as two inequalities: z = theta / 2 wherever
  // feasible, which the multiplier of the equality's upper or lower row holds depending on its sign.
  mpc::ParametricQp qp = clamp_problem();
  qp.A = (Matrix(5, 1) << 1, 1, 2, 1, -1).finished();
  qp.b = (Vector(5) << 1, 1, 2, 0, 0).finished();
  qp.B = (Matrix(5, 1) << 0, 0, 0, 0.5, -0.5).finished();
  const Enumeration en = enumerate_regions(qp);
  ASSERT_TRUE(en.complete);
  // z = theta/2 <= 1 on [-3, 2]; the multiplier of the equality changes sign at theta = 0
  // (z* = theta unconstrained): {3} on one side, {4} on the other; beyond theta = 2 infeasible.
  ASSERT_EQ(en.regions.size(), 2u);
  EXPECT_EQ(en.regions[0].active_set, std::vector<int>{3});
  EXPECT_EQ(en.regions[1].active_set, std::vector<int>{4});
}

// z in R^2 with z1 <= theta1, z2 <= theta2 and z1 + z2 <= theta1 + theta2 (dependent on the first two
// for every theta), cost 1/2 |z|^2 - (5, 5)'z: z* = theta, all three active everywhere. The bases
// {0, 1} (the whole box), {0, 2} (theta2 >= theta1) and {1, 2} (theta1 >= theta2) all hold the law;
// the lexicographic rule keeps the last two, which partition the box.
mpc::ParametricQp concurrent_problem() {
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(2, 2);
  qp.f = Vector::Constant(2, -5.0);
  qp.F = Matrix::Zero(2, 2);
  qp.A = (Matrix(3, 2) << 1, 0, 0, 1, 1, 1).finished();
  qp.b = Vector::Zero(3);
  qp.B = (Matrix(3, 2) << 1, 0, 0, 1, 1, 1).finished();
  qp.theta_lb = Vector::Constant(2, -1);
  qp.theta_ub = Vector::Constant(2, 1);
  qp.theta_A.resize(0, 2);
  qp.theta_b.resize(0);
  return qp;
}

TEST(Enumerate, ConcurrentRowsArePartitionedByTheLexicographicRule) {
  const auto qp = concurrent_problem();
  const Enumeration en = enumerate_regions(qp);
  const ExplicitSolution sol = solve_mpqp(qp);
  ASSERT_TRUE(en.complete);
  ASSERT_EQ(en.regions.size(), 2u);
  EXPECT_EQ(en.regions[0].active_set, (std::vector<int>{0, 2}));
  EXPECT_EQ(en.regions[1].active_set, (std::vector<int>{1, 2}));
  ASSERT_EQ(sol.regions.size(), 2u);
  EXPECT_EQ(sol.regions[0].active_set, (std::vector<int>{0, 2}));
  EXPECT_EQ(sol.regions[1].active_set, (std::vector<int>{1, 2}));
  EXPECT_EQ(sol.diagnostics.equivalent_bases, 1);
  for (const auto& r : sol.regions) {
    EXPECT_NEAR(r.radius, 2.0 / (2.0 + std::sqrt(2.0)), 1e-9);  // half of the box: a right triangle
    EXPECT_LE((r.K - Matrix::Identity(2, 2)).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Enumerate, StopsAtTheTimeLimitAndSaysSo) {
  const auto qp = testing::random_mpqp(3, {.n = 8, .m = 60, .p = 6});
  EnumerationSettings s;
  s.time_limit = 0.05;
  const Enumeration en = enumerate_regions(qp, s);
  EXPECT_FALSE(en.complete);
  EXPECT_GT(en.sets_examined, 0);
}

// The solver's regions against the enumeration's, by active set: equal, except for sets whose
// Chebyshev radius is within a factor 100 of the tolerance that decides full-dimensionality (there
// the two computations may round to different sides).
void expect_same_regions(const mpc::ParametricQp& qp, const ExplicitSolution& sol, const Enumeration& en,
                         const std::string& what) {
  ASSERT_TRUE(en.complete) << what;
  std::map<std::vector<int>, double> solver, reference;
  double scale = 1.0;  // (the solver's radii are in the parameters' units)
  for (Index j = 0; j < qp.p(); ++j)
    if (std::isfinite(qp.theta_ub(j) - qp.theta_lb(j)))
      scale = std::max(scale, 0.5 * (qp.theta_ub(j) - qp.theta_lb(j)));
  for (const auto& r : sol.regions) solver[r.active_set] = r.radius / scale;
  for (const auto& r : en.regions) reference[r.active_set] = r.radius;
  long borderline = 0;
  for (const auto& [set, radius] : reference)
    if (!solver.count(set)) {
      EXPECT_LT(radius, 1e-5) << what << ": the solver misses a region of radius " << radius;
      ++borderline;
    }
  for (const auto& [set, radius] : solver)
    if (!reference.count(set)) {
      EXPECT_LT(radius, 1e-5) << what << ": the solver has a region the enumeration does not, radius " << radius;
      ++borderline;
    }
  if (borderline == 0) {
    EXPECT_EQ(sol.regions.size(), en.regions.size()) << what;
  }
}

TEST(Enumerate, SolverFindsEveryRegionUnderEveryDegeneracy) {
  long licq = 0, lower = 0, equivalent = 0, weak = 0, regions = 0;
  for (Degeneracy kind : testing::every_degeneracy())
    for (unsigned seed = 1; seed <= 6; ++seed) {
      const testing::DegenerateMpqpOptions o{
          .n = 2 + static_cast<int>(seed % 3), .m = 8, .p = 1 + static_cast<int>(seed % 3)};
      const auto qp = testing::degenerate_mpqp(seed, kind, o);
      const std::string what = testing::to_string(kind) + " seed " + std::to_string(seed);
      const auto sol = solve_mpqp(qp);
      ASSERT_EQ(sol.status, MpqpStatus::solved) << what;
      expect_same_regions(qp, sol, enumerate_regions(qp), what);
      // The exhaustive adjacency (every one-constraint change) gives the same partition.
      MpqpSettings all;
      all.adjacency = Adjacency::exhaustive;
      const auto ex = solve_mpqp(qp, all);
      ASSERT_EQ(ex.regions.size(), sol.regions.size()) << what;
      for (std::size_t r = 0; r < sol.regions.size(); ++r)
        EXPECT_EQ(ex.regions[r].active_set, sol.regions[r].active_set) << what << ", region " << r;
      licq += sol.diagnostics.licq_violations;
      lower += sol.diagnostics.lower_dimensional;
      equivalent += sol.diagnostics.equivalent_bases;
      weak += sol.diagnostics.weakly_active;
      regions += sol.diagnostics.regions;
    }
  // The set exercises every degenerate case the solver distinguishes.
  EXPECT_GT(licq, 100);
  EXPECT_GT(lower, 10);
  EXPECT_GT(equivalent, 0);
  EXPECT_GT(weak, 0);
  EXPECT_GT(regions, 300);
}

TEST(Enumerate, SolverFindsEveryRegionOfRandomAndFlexibleJointProblems) {
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const auto qp = testing::random_mpqp(seed, {.n = 2 + static_cast<int>(seed % 4),
                                                .m = 8 + static_cast<int>(seed % 5) * 2,
                                                .p = 1 + static_cast<int>(seed % 3),
                                                .degenerate = seed % 2 == 0,
                                                .margin = seed % 3 ? 0.5 : 0.05});
    expect_same_regions(qp, solve_mpqp(qp), enumerate_regions(qp), "random seed " + std::to_string(seed));
  }
  for (int N = 1; N <= 4; ++N) {
    const auto qp = mpc::condense(mpc::flexible_joint_benchmark(N)).qp;
    EnumerationSettings s;
    s.time_limit = 120;
    expect_same_regions(qp, solve_mpqp(qp), enumerate_regions(qp, s), "FJ-" + std::to_string(N));
  }
}

// The comparison `empc verify --enumerate` prints: each distinct set once, on either side.
TEST(Enumerate, ActiveSetsAreComparedSetBySet) {
  Enumeration en;
  for (const std::vector<int>& a : std::vector<std::vector<int>>{{0}, {2}, {0}})
    en.regions.push_back({a, Vector(), 0.0});
  const ActiveSetComparison c = compare_active_sets({{0}, {1}, {0, 1}, {1}}, en);
  EXPECT_EQ(c.both, 1);
  EXPECT_EQ(c.only_solution, 2);
  EXPECT_EQ(c.only_enumeration, 1);
  // A solver's solution against its enumeration (FJ-2: no degeneracy): the same sets.
  const auto qp = mpc::condense(mpc::flexible_joint_benchmark(2)).qp;
  const ExplicitSolution sol = solve_mpqp(qp);
  std::vector<std::vector<int>> sets;
  for (const auto& r : sol.regions) sets.push_back(r.active_set);
  const ActiveSetComparison same = compare_active_sets(sets, enumerate_regions(qp));
  EXPECT_EQ(same.both, static_cast<long>(sol.regions.size()));
  EXPECT_EQ(same.only_solution + same.only_enumeration, 0);
}

// The offset-free flexible joint (the input disturbance d a seventh parameter): the same regions as the
// enumeration.
TEST(Enumerate, SolverFindsEveryRegionOfTheOffsetFreeFlexibleJoint) {
  for (int N = 1; N <= 3; ++N) {
    mpc::MpcProblem problem = mpc::flexible_joint_benchmark(N);
    problem.disturbance = "input";
    const auto qp = mpc::condense(problem).qp;
    EnumerationSettings s;
    s.time_limit = 120;
    expect_same_regions(qp, solve_mpqp(qp), enumerate_regions(qp, s), "offset-free FJ-" + std::to_string(N));
  }
}

}  // namespace
}  // namespace empc::mpqp
