// Point symmetry (symmetric_half): the half-size controller of an odd law answers like the whole law
// (sequential search of the original regions, the reference) with every locator, asymmetric laws
// are recognised as such (the mirrored online paths allocate nothing: explicit_controller_test.cpp).
#include "empc/explicit/symmetry.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "empc/core/error.hpp"
#include "empc/explicit/merge.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "support/facet_distance.hpp"
#include "support/random_mpqp.hpp"

namespace empc::explicit_ {
namespace {

// The law of an MPC problem with its first move's constraints as clamps (as empc codegen installs them).
ExplicitController mpc_law(const mpc::MpcProblem& problem) {
  const mpc::CondensedMpc cm = mpc::condense(problem);
  const mpqp::ExplicitSolution solution = mpqp::solve_mpqp(cm.qp);
  EXPECT_EQ(solution.status, mpqp::MpqpStatus::solved);
  ExplicitController law(solution, cm.nu);
  install_mpc_limits(problem, cm.layout, law);
  return law;
}

const ExplicitController& fj3_law() {
  static const ExplicitController law = mpc_law(mpc::flexible_joint_benchmark(3));
  return law;
}

// FJ-3 (351 regions) halved: fewer regions, and on 10^5 parameters (uniform in a box a little beyond
// the region of interest, and a random walk through it that crosses the mirror's plane) the half's
// sequential search, tree and neighbour walk give the whole law's status and output.
TEST(Symmetry, Fj3HalfAnswersLikeTheWholeLaw) {
  const ExplicitController& full = fj3_law();
  std::string why;
  ASSERT_TRUE(is_point_symmetric(full, &why)) << why;
  SymmetryReport rep;
  ExplicitController half = symmetric_half(full, {}, &rep);
  ASSERT_TRUE(half.mirrored());
  EXPECT_TRUE(rep.symmetric);
  EXPECT_NEAR(rep.normal.norm(), 1.0, 1e-12);
  EXPECT_EQ(rep.regions_before, 351);
  EXPECT_EQ(rep.regions_after, half.n_regions());
  EXPECT_GT(rep.cut_regions, 0);
  // Each stored region is a region of the whole law or its part in the half: about half of them.
  EXPECT_LT(half.n_regions(), (full.n_regions() + rep.cut_regions) / 2 + 10);
  EXPECT_GT(half.n_regions(), full.n_regions() / 2);
  EXPECT_TRUE(half.complete());
  EXPECT_TRUE(half.clamps_output());
  explicit_::install_search_tree(half);
  ExplicitController whole = full;
  explicit_::install_search_tree(whole);
  EXPECT_LT(half.tree_footprint().bytes_float(), 0.75 * static_cast<double>(whole.tree_footprint().bytes_float()));

  Vector bound(6);
  bound << 0.9, 0.65, 60.0, 50.0, 1.7, 0.9;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unif(-1.0, 1.0);
  Vector theta = Vector::Zero(6), u_ref(1);
  int region = -1;
  long found = 0, outside = 0, mirrored = 0, excused = 0;
  for (int s = 0; s < 100000; ++s) {
    if (s % 2 == 0) {
      for (Index j = 0; j < 6; ++j) theta(j) = bound(j) * unif(rng);
    } else {
      for (Index j = 0; j < 6; ++j) theta(j) = std::clamp(theta(j) + 0.02 * bound(j) * unif(rng), -bound(j), bound(j));
    }
    const bool in = full.evaluate(theta, u_ref) == EvalStatus::found;
    (in ? found : outside) += 1;
    mirrored += half.mirror_sign(theta.data()) < 0;
    for (int k = 0; k < 3; ++k) {
      double v[1] = {0};
      const EvalStatus st = k == 0   ? half.evaluate(theta.data(), v)
                            : k == 1 ? half.evaluate_tree(theta.data(), v)
                                     : half.evaluate_walk(theta.data(), v, region);
      const bool ok = (st == EvalStatus::found) == in && (!in || std::abs(v[0] - u_ref(0)) <= 1e-9);
      if (ok) continue;
      if (testing::facet_distance(full, theta) < 1e-7) {
        ++excused;
        continue;
      }
      ADD_FAILURE() << "locator " << k << " sample " << s << ": whole law " << (in ? "found" : "outside") << " u "
                    << u_ref(0) << ", half " << static_cast<int>(st) << " u " << v[0];
      return;
    }
  }
  EXPECT_GT(found, 20000);
  EXPECT_GT(outside, 20000);
  EXPECT_GT(mirrored, 30000);
  EXPECT_LT(excused, 10);
  // The costs count the mirror's test.
  EXPECT_EQ(half.sequential_cost().max_halfspace_tests, half.n_rows() + 1);
}

// Merging a half keeps it a half (the mirror carried over): it still answers like the whole law.
TEST(Symmetry, MergedHalfStaysMirrored) {
  const ExplicitController& full = fj3_law();
  const ExplicitController merged = merge_regions(symmetric_half(full));
  ASSERT_TRUE(merged.mirrored());
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> unif(-1.0, 1.0);
  Vector bound(6);
  bound << 0.9, 0.65, 60.0, 50.0, 1.7, 0.9;
  Vector theta(6), u_ref(1), u(1);
  long found = 0, mirrored = 0;
  for (int s = 0; s < 5000; ++s) {
    for (Index j = 0; j < 6; ++j) theta(j) = bound(j) * unif(rng);
    const bool in = full.evaluate(theta, u_ref) == EvalStatus::found;
    if ((merged.evaluate(theta, u) == EvalStatus::found) != in || (in && std::abs(u(0) - u_ref(0)) > 1e-9)) {
      EXPECT_LT(testing::facet_distance(full, theta), 1e-7) << "sample " << s;
      continue;
    }
    found += in;
    mirrored += in && merged.mirror_sign(theta.data()) < 0;
  }
  EXPECT_GT(found, 1000);
  EXPECT_GT(mirrored, 400);
}

// A law that is not odd is recognised (and symmetric_half refuses it, saying why): asymmetric input
// bounds of the MPC problem, asymmetric clamps on an odd law, a random mpQP.
TEST(Symmetry, AsymmetricLawsAreRecognised) {
  mpc::MpcProblem problem = mpc::flexible_joint_benchmark(2);
  problem.u_min(0) = -1.2;  // u_max stays 1.65
  const ExplicitController lopsided = mpc_law(problem);
  std::string why;
  EXPECT_FALSE(is_point_symmetric(lopsided, &why));
  EXPECT_NE(why.find("output 0 has bounds"), std::string::npos) << why;
  // The same regions without the clamps: the regions themselves are not symmetric.
  ExplicitController unclamped = lopsided;
  unclamped.set_output_limits({});
  unclamped.set_output_bounds(Vector(), Vector());
  EXPECT_FALSE(is_point_symmetric(unclamped, &why));
  EXPECT_NE(why.find("has no mirror image"), std::string::npos) << why;
  EXPECT_THROW((void)symmetric_half(unclamped), Error);

  ExplicitController clamped = fj3_law();
  clamped.set_output_bounds(Vector::Constant(1, -1.0), Vector::Constant(1, 1.65));
  EXPECT_FALSE(is_point_symmetric(clamped, &why));
  EXPECT_THROW((void)symmetric_half(clamped), Error);

  testing::RandomMpqpOptions o;
  o.n = 3;
  o.m = 10;
  o.p = 2;
  const mpqp::ExplicitSolution random = mpqp::solve_mpqp(testing::random_mpqp(11, o));
  ASSERT_GT(random.regions.size(), 3u);
  EXPECT_FALSE(is_point_symmetric(ExplicitController(random, 1), &why));
  EXPECT_FALSE(why.empty());

  // A half cannot be halved again, and its clamps must stay odd.
  ExplicitController half = symmetric_half(fj3_law());
  EXPECT_FALSE(is_point_symmetric(half, &why));
  EXPECT_THROW(half.set_output_bounds(Vector::Constant(1, -1.0), Vector::Constant(1, 1.65)), Error);
  EXPECT_THROW(half.set_output_limits({{0, Vector::Unit(6, 4), 1.2, true}}), Error);
  EXPECT_THROW(half.set_mirror(Vector::Constant(6, 1.0)), Error);  // not of unit length
  EXPECT_THROW(half.set_mirror(Vector::Unit(5, 0)), Error);        // wrong size
}

// The regions of an odd law on [-2, 2]: u = -1 on [-2, -1], theta on [-1, 1], 1 on [1, 2].
std::vector<PwaRegion> odd_law_regions() {
  std::vector<PwaRegion> regions(3);
  const double cuts[4] = {-2, -1, 1, 2};
  const double K[3] = {0, 1, 0}, k[3] = {-1, 0, 1};
  for (int i = 0; i < 3; ++i) {
    auto& r = regions[static_cast<std::size_t>(i)];
    r.E = (Matrix(2, 1) << -1.0, 1.0).finished();
    r.e = (Vector(2) << -cuts[i], cuts[i + 1]).finished();
    r.K = Matrix::Constant(1, 1, K[i]);
    r.k = Vector::Constant(1, k[i]);
  }
  return regions;
}

// A hand-made odd law on [-2, 2]: u = -1 on [-2, -1], theta on [-1, 1], 1 on [1, 2]. The half keeps
// theta <= 0 (the first axis cuts one region), and the known values come back on both sides.
TEST(Symmetry, HandMadeOddLawKnownAnswers) {
  std::vector<PwaRegion> regions = odd_law_regions();
  for (int i = 0; i < 3; ++i) regions[static_cast<std::size_t>(i)].neighbours = {i - 1, i == 2 ? -1 : i + 1};
  ExplicitController law(regions, 1, 1);
  law.set_complete(true);
  SymmetryReport rep;
  ExplicitController half = symmetric_half(law, {}, &rep);
  ASSERT_EQ(half.n_regions(), 2);
  EXPECT_EQ(rep.cut_regions, 1);
  ASSERT_EQ(rep.normal.size(), 1);
  EXPECT_EQ(std::abs(rep.normal(0)), 1.0);
  explicit_::install_search_tree(half);
  for (double t : {-1.9, -1.5, -0.5, -0.25, 0.0, 0.25, 0.5, 1.5, 1.9}) {
    const double want = std::clamp(t, -1.0, 1.0);
    double u = 99;
    ASSERT_EQ(half.evaluate(&t, &u), EvalStatus::found) << t;
    EXPECT_EQ(u, want) << t;
    u = 99;
    ASSERT_EQ(half.evaluate_tree(&t, &u), EvalStatus::found) << t;
    EXPECT_EQ(u, want) << t;
    int region = 0;
    u = 99;
    ASSERT_EQ(half.evaluate_walk(&t, &u, region), EvalStatus::found) << t;
    EXPECT_EQ(u, want) << t;
  }
  explicit_::install_search_tree(law);
  for (double t : {-2.5, 2.5, std::nan(""), HUGE_VAL, -HUGE_VAL}) {
    for (const ExplicitController* c : {&half, &law}) {
      double u = 99;
      int region = 1;
      EXPECT_EQ(c->evaluate(&t, &u), EvalStatus::outside) << t;
      EXPECT_EQ(c->evaluate_tree(&t, &u), EvalStatus::outside) << t;
      EXPECT_EQ(c->evaluate_walk(&t, &u, region), EvalStatus::outside) << t;
      EXPECT_EQ(u, 99);
    }
  }
}

// The odd law above with a row in region [-2, -1] that its mirror image [1, 2] lacks: redundant there
// (theta <= 0), the two are mirror images all the same (minimal descriptions of slivers differ so); a
// row that cuts the region (theta <= -1.5) leaves it without one.
TEST(Symmetry, ARedundantRowOnOneSideKeepsTheMirrorImage) {
  auto law_with_row = [](double b) {
    std::vector<PwaRegion> regions = odd_law_regions();
    regions[0].E = (Matrix(3, 1) << -1.0, 1.0, 1.0).finished();
    regions[0].e = (Vector(3) << 2.0, -1.0, b).finished();
    ExplicitController law(regions, 1, 1);
    law.set_complete(true);
    return law;
  };
  std::string why;
  const ExplicitController redundant = law_with_row(0.0);
  ASSERT_TRUE(is_point_symmetric(redundant, &why)) << why;
  const ExplicitController half = symmetric_half(redundant);
  double u = 99;
  for (double t : {-1.9, -1.5, -0.5, 0.5, 1.5, 1.9}) {
    ASSERT_EQ(half.evaluate(&t, &u), EvalStatus::found) << t;
    EXPECT_EQ(u, std::clamp(t, -1.0, 1.0)) << t;
  }
  EXPECT_FALSE(is_point_symmetric(law_with_row(-1.5), &why));
  EXPECT_NE(why.find("has no mirror image"), std::string::npos) << why;
}

// The middle region of the odd law above with its lower row given twice: after the cut, each copy is
// implied by the other, but not both may go (the region would lose its lower bound and swallow
// parameters outside the feasible set).
TEST(Symmetry, DuplicatedRowsSurviveTheCut) {
  std::vector<PwaRegion> regions = odd_law_regions();
  regions[1].E = (Matrix(4, 1) << -1.0, 1.0, -1.0, 1.0).finished();  // each row twice
  regions[1].e = (Vector(4) << 1.0, 1.0, 1.0, 1.0).finished();
  ExplicitController law(regions, 1, 1);
  law.set_complete(true);
  const ExplicitController half = symmetric_half(law);
  ASSERT_EQ(half.n_regions(), 2);
  double u = 99;
  for (double t : {-2.5, -1e6, 2.5}) EXPECT_EQ(half.evaluate(&t, &u), EvalStatus::outside) << t;
  for (double t : {-1.5, -0.5, 0.5, 1.5}) {
    ASSERT_EQ(half.evaluate(&t, &u), EvalStatus::found) << t;
    EXPECT_EQ(u, std::clamp(t, -1.0, 1.0)) << t;
  }
}

}  // namespace
}  // namespace empc::explicit_
