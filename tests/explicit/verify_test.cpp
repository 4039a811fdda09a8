#include "empc/explicit/verify.hpp"

#include <gtest/gtest.h>

#include <string>

#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/enumerate.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "support/degenerate_mpqp.hpp"
#include "support/random_mpqp.hpp"

namespace empc::explicit_ {
namespace {

mpqp::ExplicitSolution solved(const mpc::ParametricQp& qp) {
  auto sol = mpqp::solve_mpqp(qp);
  EXPECT_EQ(sol.status, mpqp::MpqpStatus::solved);
  return sol;
}

long failures_of(const VerifyReport& r, const std::string& kind) {
  long n = 0;
  for (const auto& f : r.failures) n += f.kind == kind;
  return n;
}

TEST(Verify, PassesOnCorrectSolutionsAndSeesBothSides) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const auto qp = testing::random_mpqp(seed, {.n = 3, .m = 12, .p = 2, .degenerate = seed % 2 == 0, .margin = 0.1});
    VerifySettings s;
    s.samples = 2000;
    s.centres = true;
    const auto rep = verify_solution(qp, solved(qp), s);
    EXPECT_TRUE(rep.passed()) << "seed " << seed;
    EXPECT_EQ(rep.samples.checked, 2000);
    EXPECT_GT(rep.samples.feasible, 100) << "seed " << seed;
    EXPECT_GT(rep.samples.infeasible, 100) << "seed " << seed;
    EXPECT_EQ(rep.centres.checked, static_cast<long>(solved(qp).regions.size()));
    EXPECT_LE(rep.max_error, 1e-9);
    EXPECT_EQ(rep.reference_disagreements, 0);
  }
}

TEST(Verify, FindsAHoleAnExtraRegionAndAWrongLaw) {
  const auto qp = testing::random_mpqp(3, {.n = 3, .m = 12, .p = 2, .margin = 0.1});
  const auto good = solved(qp);
  ASSERT_GT(good.regions.size(), 4u);
  VerifySettings s;
  s.samples = 4000;
  s.centres = true;
  // The largest region removed: a hole (its centre, and the samples in it).
  std::size_t big = 0;
  for (std::size_t r = 0; r < good.regions.size(); ++r)
    if (good.regions[r].radius > good.regions[big].radius) big = r;
  auto holed = good;
  const Vector centre = holed.regions[big].center;
  holed.regions.erase(holed.regions.begin() + static_cast<std::ptrdiff_t>(big));
  VerifySettings sp = s;
  sp.points = {centre};
  const auto h = verify_solution(qp, holed, sp);
  EXPECT_FALSE(h.passed());
  EXPECT_GT(h.samples.holes, 0);
  EXPECT_EQ(h.points.holes, 1);
  EXPECT_EQ(h.samples.extra + h.samples.wrong, 0);
  EXPECT_GT(failures_of(h, "hole"), 0);
  // A region covering the whole box appended last: the feasible parameters keep their own regions
  // (the search takes the first), the infeasible ones are now answered.
  auto extra = good;
  mpqp::CriticalRegion all = good.regions[0];
  all.E = Matrix(2 * qp.p(), qp.p());
  all.e = Vector::Constant(2 * qp.p(), 1.0);
  all.E << Matrix::Identity(qp.p(), qp.p()), -Matrix::Identity(qp.p(), qp.p());
  all.neighbours.assign(static_cast<std::size_t>(2 * qp.p()), -1);
  extra.regions.push_back(all);
  const auto x = verify_solution(qp, extra, s);
  EXPECT_GT(x.samples.extra, 0);
  EXPECT_EQ(x.samples.holes + x.samples.wrong, 0);
  // A law off by 1e-4: wrong, at its centre and at the samples in it.
  auto wrong = good;
  wrong.regions[big].k(0) += 1e-4;
  const auto w = verify_solution(qp, wrong, s);
  EXPECT_GT(w.samples.wrong, 0);
  EXPECT_EQ(w.centres.wrong, 1);
  EXPECT_GT(w.max_error, 1e-5);
  EXPECT_EQ(w.samples.holes + w.samples.extra, 0);
}

// A crack 1e-7 wide between two neighbours (one region's facet moved in): uniform samples do not land
// in it, the facet probes do, and they pass the solution as solved.
TEST(Verify, FacetProbesFindACrackThatSamplesMiss) {
  const auto qp = testing::random_mpqp(3, {.n = 3, .m = 12, .p = 2, .margin = 0.1});
  const auto good = solved(qp);
  VerifySettings s;
  s.samples = 4000;
  s.facets = 2000;
  const auto g = verify_solution(qp, good, s);
  EXPECT_TRUE(g.passed());
  EXPECT_GT(g.facets.feasible, 4000);
  EXPECT_LE(g.max_error, 1e-9);
  std::size_t a = 0;
  Index row = -1;
  for (std::size_t r = 0; r < good.regions.size() && row < 0; ++r)
    for (std::size_t i = 0; i < good.regions[r].neighbours.size() && row < 0; ++i)
      if (good.regions[r].neighbours[i] >= 0) a = r, row = static_cast<Index>(i);
  ASSERT_GE(row, 0);
  auto cracked = good;
  cracked.regions[a].e(row) -= 1e-7;
  const auto c = verify_solution(qp, cracked, s);
  EXPECT_EQ(c.samples.holes, 0);
  EXPECT_GT(c.facets.holes, 0);
  EXPECT_EQ(c.facets.extra + c.facets.wrong, 0);
  bool listed = false;
  for (const auto& f : c.failures) listed = listed || (f.kind == "hole" && f.where == "facet");
  EXPECT_TRUE(listed);
  // Without probes the samples alone pass the cracked solution.
  s.facets = 0;
  const auto alone = verify_solution(qp, cracked, s);
  EXPECT_EQ(alone.facets.checked, 0);
  EXPECT_TRUE(alone.passed());
}

// Where the feasible set of z is one point for every parameter (z1 <= 0, z2 <= 0, z1 + z2 >= 0), every
// parameter lies in the boundary band; the law is judged by the optimum there, not called unchecked.
TEST(Verify, APointFeasibleSetIsJudgedByItsOptimum) {
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(2, 2);
  qp.f = Vector::Zero(2);
  qp.F = (Matrix(2, 1) << 1.0, -2.0).finished();
  qp.A = (Matrix(3, 2) << 1, 0, 0, 1, -1, -1).finished();
  qp.b = Vector::Zero(3);
  qp.B = Matrix::Zero(3, 1);
  qp.theta_lb = Vector::Constant(1, -1.0);
  qp.theta_ub = Vector::Constant(1, 1.0);
  qp.theta_A.resize(0, 1);
  qp.theta_b.resize(0);
  const auto sol = solved(qp);
  ASSERT_FALSE(sol.regions.empty());
  VerifySettings s;
  s.samples = 500;
  s.facets = 100;
  const auto rep = verify_solution(qp, sol, s);
  EXPECT_TRUE(rep.passed());
  EXPECT_FALSE(rep.vacuous);
  EXPECT_EQ(rep.samples.near_boundary, 500);
  EXPECT_EQ(rep.samples.judged_near_boundary, 500);
  EXPECT_LE(rep.max_error, 1e-12);
  auto wrong = sol;
  for (auto& r : wrong.regions) r.k(0) += 1e-3;
  const auto w = verify_solution(qp, wrong, s);
  EXPECT_EQ(w.samples.wrong, 500);
  EXPECT_FALSE(w.passed());
}

TEST(Verify, SameReportForEveryThreadCount) {
  const auto qp = testing::random_mpqp(4, {.n = 4, .m = 14, .p = 3, .degenerate = true, .margin = 0.2});
  auto sol = solved(qp);
  sol.regions.erase(sol.regions.begin() + 1);  // (so that there are failures to list)
  VerifySettings s;
  s.samples = 3000;
  s.threads = 1;
  const auto a = verify_solution(qp, sol, s);
  s.threads = 3;
  const auto b = verify_solution(qp, sol, s);
  EXPECT_EQ(a.samples.holes, b.samples.holes);
  EXPECT_EQ(a.samples.feasible, b.samples.feasible);
  EXPECT_EQ(a.max_error, b.max_error);
  ASSERT_EQ(a.failures.size(), b.failures.size());
  for (std::size_t i = 0; i < a.failures.size(); ++i) EXPECT_EQ(a.failures[i].index, b.failures[i].index);
}

TEST(Verify, ImplicitBoundsAreSampledAroundTheFeasibleSet) {
  const auto qp = mpc::condense(mpc::flexible_joint_benchmark(2)).qp;  // velocities unbounded in theta
  VerifySettings s;
  s.samples = 3000;
  const auto rep = verify_solution(qp, solved(qp), s);
  EXPECT_TRUE(rep.passed());
  EXPECT_TRUE(rep.sample_lb.allFinite());
  EXPECT_TRUE(rep.sample_ub.allFinite());
  EXPECT_GT(rep.samples.feasible, 100);
}

TEST(Verify, RejectsAProblemOfOtherSizes) {
  const auto qp = testing::random_mpqp(1, {.n = 3, .m = 10, .p = 2});
  const auto other = testing::random_mpqp(1, {.n = 3, .m = 11, .p = 2});
  EXPECT_THROW(verify_solution(other, solved(qp)), Error);
}

// Every kind of degeneracy: the random parameters, the regions' centres and the centres of the
// exhaustive enumeration's regions.
TEST(Verify, DegenerateProblemsPass) {
  for (testing::Degeneracy kind : testing::every_degeneracy())
    for (unsigned seed = 1; seed <= 4; ++seed) {
      const auto qp = testing::degenerate_mpqp(seed, kind, {.n = 3, .m = 8, .p = 2});
      const std::string what = testing::to_string(kind) + " seed " + std::to_string(seed);
      VerifySettings s;
      s.samples = 1000;
      s.centres = true;
      const auto en = mpqp::enumerate_regions(qp);
      ASSERT_TRUE(en.complete) << what;
      for (const auto& r : en.regions) s.points.push_back(r.center);
      const auto rep = verify_solution(qp, solved(qp), s);
      EXPECT_TRUE(rep.passed()) << what << ": holes " << rep.samples.holes << "/" << rep.points.holes << ", extra "
                                << rep.samples.extra << ", wrong " << rep.samples.wrong << "/" << rep.centres.wrong
                                << "/" << rep.points.wrong;
    }
}

// An equality written as two inequalities leaves no strictly feasible z: the margin is taken within it,
// so that the parameters are checked (not all counted in the boundary band), and a wrong law is found.
TEST(Verify, AnEqualityWrittenAsTwoInequalitiesIsCheckedWithinIt) {
  for (unsigned seed = 1; seed <= 3; ++seed) {
    const auto qp = testing::degenerate_mpqp(seed, testing::Degeneracy::equality, {.n = 3, .m = 8, .p = 2});
    VerifySettings s;
    s.samples = 1000;
    auto sol = solved(qp);
    const auto rep = verify_solution(qp, sol, s);
    EXPECT_TRUE(rep.passed()) << "seed " << seed;
    EXPECT_GT(rep.samples.feasible, 100) << "seed " << seed;
    EXPECT_LT(rep.samples.near_boundary, 50) << "seed " << seed;
    for (auto& r : sol.regions) r.k.array() += 1e-3;
    const auto bad = verify_solution(qp, sol, s);
    EXPECT_FALSE(bad.passed()) << "seed " << seed;
    EXPECT_GT(bad.samples.wrong, 100) << "seed " << seed;
  }
}

}  // namespace
}  // namespace empc::explicit_
