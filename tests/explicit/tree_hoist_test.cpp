// Hoisting shared boundary checks as a pass of its own (detail::hoist_checks, src/explicit/tree_hoist.hpp).
// On a hand-made tree of a 1-D law the checks that every law leaf below a node makes become tests above
// it, failing into one outside leaf, and the leaves drop them; fewer than three law leaves keep theirs.
// The tree answers as before at every sampled parameter, on the facets and within the tolerance of
// them too. On a built tree the pass is the builder's last step: the same tree as with
// TreeSettings::hoist_checks.
#include "explicit/tree_hoist.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "explicit/controller_cases.hpp"
#include "explicit/line_laws.hpp"

namespace empc::explicit_ {
namespace {

// Four laws on [-2, 2], one per piece of width 1.
ExplicitController four_pieces() {
  return cases::line_law({{-2, -1, 0, -1}, {-1, 0, 1, 0}, {0, 1, 2, 0}, {1, 2, 0, 2}});
}

// Codes of the checks at the ends: theta <= 2 (hyperplane 3) and theta >= -2 (hyperplane 4).
constexpr int kUpperEnd = 2 * 3, kLowerEnd = 2 * 4 + 1;

// A tree over four_pieces: the root tests theta <= 0, its children theta <= -1 and theta <= 1; leaf l
// applies region l's law and makes `checks[l]`.
SearchTree four_leaf_tree(const std::vector<std::vector<int>>& checks) {
  SearchTree t;
  t.p = 1;
  t.hyperplanes = Matrix::Ones(5, 1);
  t.offsets = Vector(5);
  t.offsets << 0.0, -1.0, 1.0, 2.0, -2.0;
  t.node_hyperplane = {0, 1, 2};
  t.node_true = {1, -1, -3};
  t.node_false = {2, -2, -4};
  t.leaf_regions.assign(4, {});
  t.leaf_law = {0, 1, 2, 3};
  t.leaf_checks = checks;
  return t;
}

bool same_tree(const SearchTree& a, const SearchTree& b) {
  return a.p == b.p && a.hyperplanes == b.hyperplanes && a.offsets == b.offsets &&
         a.node_hyperplane == b.node_hyperplane && a.node_true == b.node_true && a.node_false == b.node_false &&
         a.leaf_regions == b.leaf_regions && a.leaf_law == b.leaf_law && a.leaf_checks == b.leaf_checks &&
         a.leaf_lattice == b.leaf_lattice && a.leaf_lattice_terms == b.leaf_lattice_terms &&
         a.single_leaf == b.single_leaf;
}

// The two trees give the same status and output as each other and as the sequential search, at random
// parameters around the law's interval, at its breakpoints and ends, within the tolerance of the ends,
// just beyond it, and for NaN.
void expect_same_answers(const ExplicitController& law, const SearchTree& a, const SearchTree& b) {
  ExplicitController la = law, lb = law;
  la.set_search_tree(a);
  lb.set_search_tree(b);
  const double tol = law.tolerance();
  std::vector<double> xs = {-2, -1, 0, 1, 2, -2 - 0.5 * tol, 2 + 0.5 * tol, -2 - 2 * tol, 2 + 2 * tol, std::nan("")};
  std::mt19937_64 rng(3);
  for (int s = 0; s < 2000; ++s) xs.push_back(std::uniform_real_distribution<double>(-3, 3)(rng));
  for (double x : xs) {
    double ua = 7, ub = 7, us = 7;
    const EvalStatus st = la.evaluate_tree(&x, &ua);
    ASSERT_EQ(st, lb.evaluate_tree(&x, &ub)) << x;
    ASSERT_EQ(st, law.evaluate(&x, &us)) << x;
    if (st == EvalStatus::found) {
      EXPECT_EQ(ua, ub) << x;
      EXPECT_EQ(ua, us) << x;
    }
  }
}

// Every leaf checks both ends: both become tests above the root (in code order), failing into one new
// outside leaf, and no leaf keeps a check.
TEST(TreeHoist, ChecksOfEveryLeafGoAboveTheRoot) {
  const ExplicitController law = four_pieces();
  const std::vector<int> ends = {kUpperEnd, kLowerEnd};
  const SearchTree before = four_leaf_tree({ends, ends, ends, ends});
  SearchTree t = before;
  const detail::HoistCounts counts = detail::hoist_checks(t, law.tolerance());
  EXPECT_EQ(counts.tests, 2);
  EXPECT_EQ(counts.checks_removed, 8);
  ASSERT_EQ(t.n_nodes(), 5);
  ASSERT_EQ(t.n_leaves(), 5);
  EXPECT_EQ(t.node_hyperplane, (std::vector<int>{5, 6, 0, 1, 2}));
  EXPECT_EQ(t.node_true, (std::vector<int>{1, 2, 3, -1, -3}));
  EXPECT_EQ(t.node_false, (std::vector<int>{-5, -5, 4, -2, -4}));
  EXPECT_TRUE(t.leaf_regions[4].empty());
  EXPECT_EQ(t.leaf_law[4], -1);
  for (const auto& checks : t.leaf_checks) EXPECT_TRUE(checks.empty());
  // The tests carry the leaf tolerance: theta <= 2 + tol and -theta <= 2 + tol.
  ASSERT_EQ(t.hyperplanes.rows(), 7);
  EXPECT_EQ(t.hyperplanes(5, 0), 1.0);
  EXPECT_EQ(t.offsets(5), 2.0 + law.tolerance());
  EXPECT_EQ(t.hyperplanes(6, 0), -1.0);
  EXPECT_EQ(t.offsets(6), -(-2.0 - law.tolerance()));
  EXPECT_EQ(t.fault(1, 4, 1), "");
  expect_same_answers(law, before, t);
}

// A check that three of the four leaves make is hoisted only where every law leaf below makes it: the
// upper end (made by all four) above the root; the lower end (made by three) stays in its leaves.
TEST(TreeHoist, OnlyChecksSharedByEveryLawLeafBelowAreHoisted) {
  const ExplicitController law = four_pieces();
  const SearchTree before =
      four_leaf_tree({{kUpperEnd, kLowerEnd}, {kUpperEnd, kLowerEnd}, {kUpperEnd, kLowerEnd}, {kUpperEnd}});
  SearchTree t = before;
  const detail::HoistCounts counts = detail::hoist_checks(t, law.tolerance());
  EXPECT_EQ(counts.tests, 1);
  EXPECT_EQ(counts.checks_removed, 4);
  ASSERT_EQ(t.n_nodes(), 4);
  EXPECT_EQ(t.node_hyperplane.front(), 5);
  EXPECT_EQ(t.leaf_checks,
            (std::vector<std::vector<int>>{{kLowerEnd}, {kLowerEnd}, {kLowerEnd}, {}, {}}));  // and the outside leaf
  expect_same_answers(law, before, t);
}

// Below three law leaves a test would store more than the checks it saves: the tree stays as it is.
TEST(TreeHoist, FewerThanThreeLawLeavesKeepTheirChecks) {
  const ExplicitController law = four_pieces();
  const std::vector<int> ends = {kUpperEnd, kLowerEnd};
  const SearchTree before = four_leaf_tree({ends, ends, {}, {kUpperEnd}});
  SearchTree t = before;
  const detail::HoistCounts counts = detail::hoist_checks(t, law.tolerance());
  EXPECT_EQ(counts.tests, 0);
  EXPECT_EQ(counts.checks_removed, 0);
  EXPECT_TRUE(same_tree(t, before));
  expect_same_answers(law, before, t);
}

// On a built tree (a random law of two outputs) the pass gives the tree that the builder gives with
// hoisting on, keeps every answer, and removes more checks than the tests it adds.
TEST(TreeHoist, OnABuiltTreeItIsTheBuildersLastStep) {
  const cases::Case c = cases::random_case(3, 2, 12, 3);
  TreeSettings off;
  off.hoist_checks = false;
  TreeReport with;
  const SearchTree flat = build_search_tree(c.law, off);
  const SearchTree hoisted = build_search_tree(c.law, {}, &with);
  SearchTree t = flat;
  const detail::HoistCounts counts = detail::hoist_checks(t, c.law.tolerance());
  ASSERT_GT(counts.tests, 0);
  EXPECT_GT(counts.checks_removed, counts.tests);
  EXPECT_EQ(counts.tests, with.hoisted_tests);
  EXPECT_EQ(counts.checks_removed, with.checks_removed);
  EXPECT_TRUE(same_tree(t, hoisted));
  ExplicitController a = c.law, b = c.law;
  a.set_search_tree(flat);
  b.set_search_tree(t);
  EXPECT_LE(b.tree_cost().max_halfspace_tests, a.tree_cost().max_halfspace_tests);
  std::mt19937_64 rng(17);
  Vector ua(2), ub(2);
  long outside = 0, found = 0;
  for (int s = 0; s < 5000; ++s) {
    const Vector theta = cases::sample(rng, c.lo, c.hi);
    const EvalStatus st = a.evaluate_tree(theta.data(), ua.data());
    ASSERT_EQ(st, b.evaluate_tree(theta.data(), ub.data())) << "sample " << s;
    if (st == EvalStatus::outside) {
      ++outside;
      continue;
    }
    ++found;
    EXPECT_EQ(ua, ub) << "sample " << s;
  }
  EXPECT_GT(outside, 0);
  EXPECT_GT(found, 0);
}

}  // namespace
}  // namespace empc::explicit_
