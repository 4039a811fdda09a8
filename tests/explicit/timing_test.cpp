// The timing helpers of the benchmarks and `empc bench`: the statistics of per-call times, the
// costliest paths of a tree (each makes the tests it is said to make) and the sampling box.
#include "empc/explicit/timing.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "empc/explicit/search_tree.hpp"
#include "explicit/controller_cases.hpp"

namespace empc::explicit_ {
namespace {

using namespace cases;

TEST(Timing, SummaryOfKnownTimes) {
  std::vector<double> ns;
  for (int k = 100; k >= 1; --k) ns.push_back(k);  // 1 .. 100, unsorted
  const TimingReport s = summarize_ns(ns);
  EXPECT_EQ(s.samples, 100);
  EXPECT_NEAR(s.median_ns, 50.5, 0.5);
  EXPECT_NEAR(s.p99_ns, 99.0, 1.0);
  EXPECT_EQ(s.max_ns, 100.0);
  EXPECT_DOUBLE_EQ(s.mean_ns, 50.5);
  long calls = 0;
  const TimingReport t = time_calls(10, 3, [&](long) { ++calls; });
  EXPECT_EQ(calls, 40);  // one warm-up pass and three timed ones
  EXPECT_EQ(t.samples, 30);
  EXPECT_GE(timer_overhead_ns(1000), 0.0);
}

// The sampling box is the region of interest where it is bounded and the regions' extent where not:
// FJ-3's velocities are unbounded, and every region's centre lies in the box.
TEST(Timing, SamplingBoxHoldsEveryRegion) {
  const Case& c = fj3();
  Vector lo, hi;
  sampling_box(c.solution, lo, hi);
  ASSERT_EQ(lo.size(), 6);
  for (Index j = 0; j < 6; ++j) {
    EXPECT_TRUE(std::isfinite(lo(j)) && std::isfinite(hi(j))) << j;
    if (std::isfinite(c.solution.theta_lb(j))) {
      EXPECT_EQ(lo(j), c.solution.theta_lb(j)) << j;
    }
  }
  for (const auto& r : c.solution.regions)
    for (Index j = 0; j < 6; ++j) {
      EXPECT_GE(r.center(j), lo(j) - 1e-9);
      EXPECT_LE(r.center(j), hi(j) + 1e-9);
    }
}

// The points of the costliest paths reach their leaf, lie in the feasible set and make as many tests
// as stated (counted here by walking the tree's own arrays), costliest first.
TEST(Timing, CostliestPathsMakeTheirTests) {
  ExplicitController law = fj3_limited();
  explicit_::install_search_tree(law);
  const std::vector<WorstPath> worst = costliest_paths(law, 8);
  ASSERT_EQ(worst.size(), 8u);
  const SearchTree& t = law.search_tree();
  long law_leaf_max = 0;
  {
    std::vector<int> depth = t.node_depths();
    for (std::size_t i = 0; i < depth.size(); ++i)
      for (int ch : {t.node_true[i], t.node_false[i]})
        if (ch < 0 && t.is_law_leaf(-(ch + 1)))
          law_leaf_max = std::max(
              law_leaf_max, depth[i] + static_cast<long>(t.leaf_checks[static_cast<std::size_t>(-(ch + 1))].size()) +
                                t.leaf_extra_tests(-(ch + 1)));
  }
  EXPECT_EQ(worst.front().tests, law_leaf_max);
  EXPECT_LE(worst.front().tests, law.tree_cost().max_halfspace_tests);
  for (std::size_t k = 0; k < worst.size(); ++k) {
    const double* x = worst[k].theta.data();
    if (k > 0) {
      EXPECT_LE(worst[k].tests, worst[k - 1].tests);
    }
    long tests = 0;
    int node = 0, leaf = -1;
    while (leaf < 0) {
      const int h = t.node_hyperplane[static_cast<std::size_t>(node)];
      ++tests;
      const int ch = t.hyperplanes.row(h).dot(worst[k].theta) <= t.offsets(h)
                         ? t.node_true[static_cast<std::size_t>(node)]
                         : t.node_false[static_cast<std::size_t>(node)];
      if (ch < 0) leaf = -(ch + 1);
      node = ch;
    }
    ASSERT_TRUE(t.is_law_leaf(leaf));
    tests += static_cast<long>(t.leaf_checks[static_cast<std::size_t>(leaf)].size()) + t.leaf_extra_tests(leaf);
    EXPECT_EQ(tests, worst[k].tests) << "path " << k;
    Vector u(1);
    EXPECT_EQ(law.evaluate_tree(x, u.data()), EvalStatus::found) << "path " << k;
    EXPECT_GE(law.locate_sequential(x), 0) << "path " << k;
  }
  const WorstPathTiming timing = time_worst_paths(law, {}, 4, 50);
  EXPECT_EQ(timing.paths, 4);
  EXPECT_EQ(timing.tests, worst.front().tests);
  EXPECT_EQ(timing.warm.samples, 4);
  EXPECT_EQ(timing.cold.samples, 50);
}

}  // namespace
}  // namespace empc::explicit_
