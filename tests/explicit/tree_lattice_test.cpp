// Lattice leaves as a pass of their own (detail::make_lattice_leaves, src/explicit/tree_lattice.hpp),
// on a hand-made tree of a 1-D law of four pieces. A continuous law becomes one leaf whose max-min of
// its laws (read from the tree's arrays) is the law, and the controller answers with it as the
// sequential search does; the worst path of the tree, the path budget and max_laws bound what is
// replaced; a jump keeps its node while the continuous side of the tree becomes a leaf.
#include "explicit/tree_lattice.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "explicit/line_laws.hpp"

namespace empc::explicit_ {
namespace {

// u = max(-1, min(theta, 1, 3 - theta)) on [-3, 3]: -1, theta, 1 and 3 - theta on [-3, -1], [-1, 1],
// [1, 2] and [2, 3]. With `jump`, 2 - theta on the last piece instead (a jump from 1 to 0 at 2).
ExplicitController four_laws(bool jump) {
  return cases::line_law({{-3, -1, 0, -1}, {-1, 1, 1, 0}, {1, 2, 0, 1}, {2, 3, -1, jump ? 2.0 : 3.0}});
}

// The tree over four_laws: the root tests theta <= 1, its children theta <= -1 and theta <= 2; leaf l
// applies region l's law; the first leaf checks theta >= -3 (code 7), the last theta <= 3 (code 8).
SearchTree four_leaf_tree() {
  SearchTree t;
  t.p = 1;
  t.hyperplanes = Matrix::Ones(5, 1);
  t.offsets = Vector(5);
  t.offsets << 1.0, -1.0, 2.0, -3.0, 3.0;
  t.node_hyperplane = {0, 1, 2};
  t.node_true = {1, -1, -3};
  t.node_false = {2, -2, -4};
  t.leaf_regions.assign(4, {});
  t.leaf_law = {0, 1, 2, 3};
  t.leaf_checks = {{7}, {}, {}, {8}};
  return t;
}

const std::vector<int> kLawOfRegion = {0, 1, 2, 3};  // four distinct laws

detail::LatticeCounts lattice_pass(SearchTree& t, const ExplicitController& law, int max_laws, int path_tests) {
  return detail::make_lattice_leaves(t, law, kLawOfRegion, {}, max_laws, path_tests);
}

// The tree installed on the law answers as the sequential search does: at random parameters around
// [-3, 3], at the breakpoints and ends, and for NaN. Every lattice leaf's max-min of its laws (from
// the tree's arrays) is the law wherever the tree reaches it.
void expect_law(const ExplicitController& law, const SearchTree& t) {
  ExplicitController with = law;
  with.set_search_tree(t);
  std::vector<double> xs = {-3, -1, 1, 2, 3, std::nan("")};
  std::mt19937_64 rng(5);
  for (int s = 0; s < 2000; ++s) xs.push_back(std::uniform_real_distribution<double>(-4, 4)(rng));
  for (double x : xs) {
    double u = 7, ref = 7;
    const EvalStatus st = with.evaluate_tree(&x, &u);
    ASSERT_EQ(st, law.evaluate(&x, &ref)) << x;
    if (st != EvalStatus::found) continue;
    EXPECT_NEAR(u, ref, 1e-12) << x;
    int leaf = t.single_leaf;
    for (int node = 0; leaf < 0;) {
      const auto nu = static_cast<std::size_t>(node);
      const int h = t.node_hyperplane[nu];
      const int c = t.hyperplanes(h, 0) * x <= t.offsets(h) ? t.node_true[nu] : t.node_false[nu];
      if (c < 0) leaf = -(c + 1);
      node = c;
    }
    const auto lu = static_cast<std::size_t>(leaf);
    if (lu < t.leaf_lattice.size() && !t.leaf_lattice[lu].empty()) {
      EXPECT_NEAR(cases::lattice_value(law, t, lu, Vector::Constant(1, x)), ref, 1e-12) << x;
    }
  }
}

// With a path budget that allows it the whole tree is one lattice leaf: the four laws (the first
// leaf's first), the terms of max(-1, min(theta, 1, 3 - theta)), the checks of both ends, and only
// the two hyperplanes of those checks left.
TEST(TreeLattice, AContinuousLawBecomesOneLeafWhoseMaxMinIsTheLaw) {
  const ExplicitController law = four_laws(false);
  SearchTree t = four_leaf_tree();
  const detail::LatticeCounts counts = lattice_pass(t, law, 8, 20);
  EXPECT_EQ(counts.leaves, 1);
  EXPECT_EQ(counts.nodes_removed, 3);
  EXPECT_GT(counts.lps, 0);
  EXPECT_EQ(t.n_nodes(), 0);
  ASSERT_EQ(t.n_leaves(), 1);
  EXPECT_EQ(t.single_leaf, 0);
  EXPECT_EQ(t.leaf_law, (std::vector<int>{0}));
  EXPECT_EQ(t.leaf_lattice, (std::vector<std::vector<int>>{{0, 1, 2, 3}}));
  // Terms over the laws' bits: {-1, 1, 3 - theta} and {theta, 1, 3 - theta}.
  EXPECT_EQ(t.leaf_lattice_terms, (std::vector<std::vector<unsigned>>{{0b1101u, 0b1110u}}));
  ASSERT_EQ(t.hyperplanes.rows(), 2);
  EXPECT_EQ(t.offsets(0), -3.0);
  EXPECT_EQ(t.offsets(1), 3.0);
  EXPECT_EQ(t.leaf_checks, (std::vector<std::vector<int>>{{1, 2}}));
  EXPECT_EQ(t.fault(1, 4, 1), "");
  expect_law(law, t);
}

// Within the tree's own worst path (two tests and a check) no lattice leaf fits, and with
// max_lattice_laws 1 none is tried: the tree stays as it is.
TEST(TreeLattice, WithinTheTreesWorstPathTheTreeStays) {
  const ExplicitController law = four_laws(false);
  const SearchTree before = four_leaf_tree();
  for (int max_laws : {8, 1}) {
    SearchTree t = before;
    const detail::LatticeCounts counts = lattice_pass(t, law, max_laws, 0);
    EXPECT_EQ(counts.leaves, 0);
    EXPECT_EQ(counts.nodes_removed, 0);
    EXPECT_EQ(counts.lps > 0, max_laws > 1);
    EXPECT_EQ(t.node_hyperplane, before.node_hyperplane);
    EXPECT_EQ(t.node_true, before.node_true);
    EXPECT_EQ(t.node_false, before.node_false);
    EXPECT_EQ(t.leaf_law, before.leaf_law);
    EXPECT_EQ(t.leaf_checks, before.leaf_checks);
    EXPECT_EQ(t.hyperplanes, before.hyperplanes);
    EXPECT_EQ(t.offsets, before.offsets);
    EXPECT_TRUE(t.leaf_lattice.empty());
    EXPECT_TRUE(t.leaf_lattice_terms.empty());
    expect_law(law, t);
  }
}

// At most three laws per leaf: the root (four laws) stays, each child becomes a lattice leaf of two,
// max(-1, theta) and min(1, 3 - theta).
TEST(TreeLattice, MaxLawsBoundsTheLeaves) {
  const ExplicitController law = four_laws(false);
  SearchTree t = four_leaf_tree();
  const detail::LatticeCounts counts = lattice_pass(t, law, 3, 20);
  EXPECT_EQ(counts.leaves, 2);
  EXPECT_EQ(counts.nodes_removed, 2);
  EXPECT_EQ(t.n_nodes(), 1);
  ASSERT_EQ(t.n_leaves(), 2);
  EXPECT_EQ(t.leaf_lattice, (std::vector<std::vector<int>>{{0, 1}, {2, 3}}));
  EXPECT_EQ(t.leaf_lattice_terms, (std::vector<std::vector<unsigned>>{{0b01u, 0b10u}, {0b11u}}));
  expect_law(law, t);
}

// A jump between the last two pieces: no max-min of their laws gives both, so their node (and the
// root above it) stays; the continuous side, max(-1, theta), becomes a lattice leaf.
TEST(TreeLattice, AJumpKeepsItsNode) {
  const ExplicitController law = four_laws(true);
  SearchTree t = four_leaf_tree();
  const detail::LatticeCounts counts = lattice_pass(t, law, 8, 20);
  EXPECT_EQ(counts.leaves, 1);
  EXPECT_EQ(counts.nodes_removed, 1);
  ASSERT_EQ(t.n_nodes(), 2);
  EXPECT_EQ(t.node_true[0], -1);  // the lattice leaf
  ASSERT_EQ(t.n_leaves(), 3);
  EXPECT_EQ(t.leaf_lattice[0], (std::vector<int>{0, 1}));
  EXPECT_TRUE(t.leaf_lattice[1].empty());
  EXPECT_TRUE(t.leaf_lattice[2].empty());
  expect_law(law, t);
}

}  // namespace
}  // namespace empc::explicit_
