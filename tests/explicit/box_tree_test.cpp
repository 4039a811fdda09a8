// The box tree: the sequential search's answers (the same region) everywhere, with and without clamps
// and for a point-symmetric half, a valid tree of region leaves, and leaves that shrink the search.
#include "empc/explicit/box_tree.hpp"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "explicit/line_laws.hpp"
#include "support/random_mpqp.hpp"

namespace empc::explicit_ {
namespace {

ExplicitController random_law(unsigned seed, int p, int n, int m) {
  testing::RandomMpqpOptions o;
  o.n = n;
  o.m = m;
  o.p = p;
  const auto sol = mpqp::solve_mpqp(testing::random_mpqp(seed, o));
  return ExplicitController(sol, n);
}

TEST(BoxTree, AnswersAsTheSequentialSearch) {
  for (const unsigned seed : {3u, 4u, 5u}) {
    SCOPED_TRACE(seed);
    ExplicitController law = random_law(seed, 3, 4, 14);
    ASSERT_GT(law.n_regions(), 40);
    TreeReport rep;
    SearchTree tree = build_box_tree(law, {}, &rep);
    EXPECT_EQ(tree.fault(law.n_parameter(), law.n_regions(), law.n_output()), "");
    EXPECT_EQ(rep.lps, 2 * 3 * law.n_regions());
    EXPECT_GT(rep.nodes, 4);
    EXPECT_EQ(rep.leaves, rep.region_leaves + rep.outside_leaves);
    std::size_t largest = 0;
    for (const auto& l : tree.leaf_regions) largest = std::max(largest, l.size());
    EXPECT_LT(largest, static_cast<std::size_t>(law.n_regions()) / 2);
    const ExplicitController sequential = law;
    law.set_search_tree(std::move(tree));
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> u(-1.3, 1.3);
    double theta[3];
    int found = 0;
    for (int k = 0; k < 20000; ++k) {
      for (double& t : theta) t = u(gen);
      const int r = sequential.locate_sequential(theta);
      ASSERT_EQ(law.locate_tree(theta), r) << k;
      found += r >= 0 ? 1 : 0;
    }
    EXPECT_GT(found, 1000);
    // On the regions' facets too (the tolerance band): the vertices of the grid of each region's rows.
    for (int r = 0; r < law.n_regions(); ++r) {
      const PwaRegion reg = law.region(r);
      for (Index i = 0; i < reg.E.rows(); ++i) {
        // The Chebyshev-free probe: the point of row i's plane nearest the origin, moved onto it.
        const double s = reg.e(i);
        for (Index j = 0; j < 3; ++j) theta[j] = reg.E(i, j) * s;
        ASSERT_EQ(law.locate_tree(theta), sequential.locate_sequential(theta)) << r << "," << i;
      }
    }
  }
}

// A tree of large region leaves (a box tree whose leaves may hold up to 10^4 regions: one leaf), indexed
// afterwards: the leaf becomes a box subtree of small leaves, and the answers stay the sequential
// search's.
TEST(BoxTree, IndexingLargeRegionLeavesKeepsTheAnswers) {
  ExplicitController law = random_law(4, 3, 4, 14);
  BoxTreeSettings coarse;
  coarse.leaf_regions = 10000;
  SearchTree tree = build_box_tree(law, coarse);
  ASSERT_EQ(tree.n_leaves(), 1);
  long lps = 0;
  EXPECT_EQ(index_region_leaves(tree, law, {}, &lps), 1);
  EXPECT_EQ(lps, 2 * 3 * law.n_regions());
  EXPECT_EQ(tree.fault(law.n_parameter(), law.n_regions(), law.n_output()), "");
  EXPECT_GT(tree.n_nodes(), 4);
  for (const auto& leaf : tree.leaf_regions) EXPECT_LT(leaf.size(), static_cast<std::size_t>(law.n_regions()) / 2);
  EXPECT_EQ(index_region_leaves(tree, law), 0);  // nothing left to index
  const ExplicitController sequential = law;
  law.set_search_tree(std::move(tree));
  std::mt19937 gen(9);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  double theta[3];
  for (int k = 0; k < 20000; ++k) {
    for (double& t : theta) t = u(gen);
    ASSERT_EQ(law.locate_tree(theta), sequential.locate_sequential(theta)) << k;
  }
}

// `--tree-method auto` takes the box tree for laws of more than kBoxTreeRegions regions.
TEST(BoxTree, PreferredAboveTheRegionCount) {
  for (const Index n : {kBoxTreeRegions, kBoxTreeRegions + 1}) {
    std::vector<std::array<double, 4>> pieces;
    for (Index i = 0; i < n; ++i) pieces.push_back({double(i), double(i + 1), 1.0, 0.0});
    EXPECT_EQ(prefer_box_tree(cases::line_law(pieces)), n > kBoxTreeRegions) << n;
  }
}

TEST(BoxTree, SettingsAreChecked) {
  const ExplicitController law = random_law(6, 2, 3, 8);
  BoxTreeSettings s;
  s.leaf_regions = 0;
  EXPECT_THROW((void)build_box_tree(law, s), Error);
  s = {};
  s.max_child_share = 1.0;
  EXPECT_THROW((void)build_box_tree(law, s), Error);
  s = {};
  s.leaf_regions = 1000000;  // one leaf of every region: the sequential search
  TreeReport rep;
  const SearchTree tree = build_box_tree(law, s, &rep);
  EXPECT_EQ(rep.nodes, 0);
  EXPECT_EQ(tree.single_leaf, 0);
  ASSERT_EQ(tree.leaf_regions.size(), 1u);
  EXPECT_EQ(static_cast<Index>(tree.leaf_regions[0].size()), law.n_regions());
}

}  // namespace
}  // namespace empc::explicit_
