// Point location of the explicit law: sequential search, search tree and neighbour walk agree with
// each other and with the online QP (the independent reference), they say "outside" exactly where
// the QP is infeasible, the stated worst-case costs bound the work actually done, and the online
// paths allocate nothing.
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/symmetry.hpp"
#include "empc/explicit/timing.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cstdlib>
#include <random>
#include <set>

#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/qp/lp_solver.hpp"
#include "empc/qp/qp_solver.hpp"
#include "explicit/box_index.hpp"
#include "explicit/controller_cases.hpp"
#include "support/random_mpqp.hpp"

#include "support/allocation_counter.hpp"

using empc::testing::g_allocations;
using empc::testing::g_count_allocations;

namespace empc::explicit_ {
namespace {

using namespace cases;

TEST(ExplicitController, Fj3TreeWalkSequentialAndQpAgree) {
  const Case& c = fj3();
  ASSERT_GT(c.law.n_regions(), 300);
  int found = 0, outside = 0;
  check_against_qp(c, 4000, 11, found, outside);
  EXPECT_GT(found, 200);
  EXPECT_GT(outside, 200);
}

TEST(ExplicitController, RandomMpqpsTreeWalkSequentialAndQpAgree) {
  for (unsigned seed = 1; seed <= 6; ++seed) {
    const int p = 2 + static_cast<int>(seed % 2);
    const Case c = random_case(seed, 3, 10 + 2 * static_cast<int>(seed), p);
    ASSERT_GE(c.law.n_regions(), 3) << "seed " << seed;
    int found = 0, outside = 0;
    check_against_qp(c, 1500, 100 + seed, found, outside);
    EXPECT_GT(found, 100) << "seed " << seed;
    EXPECT_GT(outside, 10) << "seed " << seed;
  }
}

// The clamps from a solution file and from the MPC problem itself are the same.
TEST(ExplicitController, MpcLimitsFromTheFileAndFromTheProblemAgree) {
  const ExplicitController a = fj3_limited();
  ExplicitController b(fj3().solution, 1);
  const mpc::MpcProblem problem = mpc::flexible_joint_benchmark(3);
  install_mpc_limits(problem, mpc::condense(problem).layout, b);
  ASSERT_TRUE(a.clamps_output() && b.clamps_output());
  EXPECT_EQ(a.output_min(), b.output_min());
  EXPECT_EQ(a.output_max(), b.output_max());
  ASSERT_EQ(a.output_limits().size(), 2u);
  ASSERT_EQ(b.output_limits().size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    EXPECT_EQ(a.output_limits()[k].a, b.output_limits()[k].a);
    EXPECT_EQ(a.output_limits()[k].b, b.output_limits()[k].b);
    EXPECT_EQ(a.output_limits()[k].upper, b.output_limits()[k].upper);
  }
  EXPECT_EQ(b.output_limits()[0].a, Vector::Unit(6, 4));  // u_prev is the fifth parameter
}

// The walk along a closed-loop-like trajectory (small steps): it mostly stays or moves a few regions,
// and agrees with the sequential search.
TEST(ExplicitController, WalkAlongTrajectoryAgreesAndIsShort) {
  const Case& c = fj3();
  std::mt19937_64 rng(5);
  Vector theta = Vector::Zero(6);
  const Vector bound = c.hi;
  int region = c.law.locate_sequential(theta.data());
  ASSERT_GE(region, 0);
  long walked = 0, fell_back = 0, calls = 0;
  for (int k = 0; k < 3000; ++k) {
    Vector next = theta;
    for (Index j = 0; j < 6; ++j)
      next(j) = std::clamp(theta(j) + 0.03 * bound(j) * std::uniform_real_distribution<double>(-1, 1)(rng), -bound(j),
                           bound(j));
    if (c.law.locate_sequential(next.data()) < 0) continue;  // stay feasible, like a closed loop
    theta = next;
    int steps = 0;
    const int r = c.law.locate_walk(theta.data(), region, &steps);
    ASSERT_GE(r, 0);
    if (steps >= 0) {
      ASSERT_TRUE(c.law.contains(r, theta.data()));  // else the tree's region of the same law
    }
    const int ref = c.law.locate_sequential(theta.data());
    Vector u1(1), u2(1);
    c.law.apply_law(r, theta.data(), u1.data());
    c.law.apply_law(ref, theta.data(), u2.data());
    ASSERT_LE(std::abs(u1(0) - u2(0)), 1e-9);
    ++calls;
    if (steps < 0)
      ++fell_back;
    else
      walked += steps;
    region = r;
  }
  ASSERT_GT(calls, 1000);
  EXPECT_LT(fell_back, calls / 5);                                           // the walk usually succeeds
  EXPECT_LT(static_cast<double>(walked) / static_cast<double>(calls), 3.0);  // a few steps on average
}

// An independent evaluation of the SearchTree layout that counts the half-space tests done.
int reference_tree_locate(const ExplicitController& law, const SearchTree& t, const Vector& theta, long& tests) {
  tests = 0;
  int leaf = t.single_leaf;
  if (t.n_nodes() > 0) {
    int node = 0;
    for (;;) {
      const int h = t.node_hyperplane[static_cast<std::size_t>(node)];
      ++tests;
      const int child = t.hyperplanes.row(h).dot(theta) <= t.offsets(h) ? t.node_true[static_cast<std::size_t>(node)]
                                                                        : t.node_false[static_cast<std::size_t>(node)];
      if (child < 0) {
        leaf = -(child + 1);
        break;
      }
      node = child;
    }
  }
  if (t.is_law_leaf(leaf)) {
    for (int code : t.leaf_checks[static_cast<std::size_t>(leaf)]) {
      ++tests;
      const double v = t.hyperplanes.row(code / 2).dot(theta), b = t.offsets(code / 2);
      if ((code % 2 == 0) ? v > b + law.tolerance() : v < b - law.tolerance()) return -1;
    }
    const auto lu = static_cast<std::size_t>(leaf);
    if (lu >= t.leaf_lattice.size() || t.leaf_lattice[lu].empty()) return t.leaf_law[lu];
    // A lattice leaf: max over the terms of min over their laws (first minimum, first maximum).
    tests += t.leaf_extra_tests(leaf);
    const auto& lat = t.leaf_lattice[lu];
    std::vector<double> value;
    for (int r : lat) {
      const PwaRegion reg = law.region(r);
      value.push_back(reg.K.row(0).dot(theta) + reg.k(0));
    }
    int best = -1;
    for (unsigned m : t.leaf_lattice_terms[lu]) {
      int low = -1;
      for (std::size_t i = 0; i < lat.size(); ++i)
        if (((m >> i) & 1u) && (low < 0 || value[i] < value[static_cast<std::size_t>(low)])) low = static_cast<int>(i);
      if (best < 0 || value[static_cast<std::size_t>(low)] > value[static_cast<std::size_t>(best)]) best = low;
    }
    return lat[static_cast<std::size_t>(best)];
  }
  for (int r : t.leaf_regions[static_cast<std::size_t>(leaf)]) {
    const PwaRegion reg = law.region(r);
    for (Index i = 0; i < reg.E.rows(); ++i) {
      ++tests;
      if (reg.E.row(i).dot(theta) > reg.e(i) + law.tolerance()) break;
      if (i + 1 == reg.E.rows()) return r;
    }
  }
  return -1;
}

TEST(ExplicitController, CostBoundsTheWork) {
  const Case& c = fj3();
  const SearchTree& t = c.law.search_tree();
  const EvaluationCost tree = c.law.tree_cost(), seq = c.law.sequential_cost();
  EXPECT_EQ(seq.max_halfspace_tests, static_cast<long>(c.law.n_rows()));
  EXPECT_EQ(seq.max_multiply_adds, seq.max_halfspace_tests * 6 + 6);
  EXPECT_EQ(tree.law_multiply_adds, 6);
  EXPECT_EQ(tree.max_multiply_adds, tree.max_halfspace_tests * 6 + 6);
  EXPECT_GT(tree.depth, 5);
  EXPECT_LE(tree.depth, TreeSettings{}.max_depth);
  EXPECT_LT(tree.max_halfspace_tests, seq.max_halfspace_tests);  // below the sequential worst case
  // Independent depth / worst-case count by an explicit stack over the layout.
  long depth = 0, worst = 0;
  std::vector<std::pair<int, long>> stack{{0, 1}};
  while (!stack.empty()) {
    const auto [node, d] = stack.back();
    stack.pop_back();
    for (int child : {t.node_true[static_cast<std::size_t>(node)], t.node_false[static_cast<std::size_t>(node)]}) {
      if (child >= 0) {
        stack.emplace_back(child, d + 1);
        continue;
      }
      const int leaf = -(child + 1);
      long rows = t.is_law_leaf(leaf) ? static_cast<long>(t.leaf_checks[static_cast<std::size_t>(leaf)].size()) +
                                            t.leaf_extra_tests(leaf)
                                      : 0;
      for (int r : t.leaf_regions[static_cast<std::size_t>(leaf)]) rows += static_cast<long>(c.law.region_rows(r));
      depth = std::max(depth, d);
      worst = std::max(worst, d + rows);
    }
  }
  EXPECT_EQ(tree.depth, depth);
  EXPECT_EQ(tree.max_halfspace_tests, worst);
  // The work on samples never exceeds the stated bound, and the reference walk agrees.
  std::mt19937_64 rng(3);
  long most = 0;
  for (int s = 0; s < 3000; ++s) {
    const Vector theta = sample(rng, c.lo, c.hi);
    long tests = 0;
    const int r = reference_tree_locate(c.law, t, theta, tests);
    EXPECT_EQ(r, c.law.locate_tree(theta.data()));
    most = std::max(most, tests);
  }
  EXPECT_LE(most, tree.max_halfspace_tests);
  EXPECT_GE(c.law.walk_cost().max_halfspace_tests, tree.max_halfspace_tests);
  // Footprints: the region tables as counted by hand.
  const Footprint f = c.law.footprint();
  EXPECT_EQ(f.reals, c.law.n_rows() * 7 + c.law.n_regions() * 7);
  EXPECT_EQ(f.bytes_double(), 8 * f.reals + 4 * f.indices);
  EXPECT_GT(c.law.tree_footprint().bytes_float(), 0);
}

TEST(ExplicitController, OnlinePathsAllocateNothing) {
  if (!empc::testing::kAllocationCounting) GTEST_SKIP() << "allocation counting needs the plain allocator (not ASan's)";
  const Case& c = fj3();
  // Also the half of the point-symmetric law with the MPC clamps (symmetry.hpp), which mirrors theta.
  ExplicitController half = symmetric_half(fj3_limited());
  explicit_::install_search_tree(half);
  std::mt19937_64 rng(9);
  std::vector<Vector> thetas;
  for (int s = 0; s < 500; ++s) thetas.push_back(sample(rng, c.lo, c.hi));
  Vector u(1);
  int region = -1, half_region = -1;
  long found = 0, half_found = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (const auto& th : thetas) {
    found += c.law.evaluate(th.data(), u.data()) == EvalStatus::found;
    found += c.law.evaluate_tree(th.data(), u.data()) == EvalStatus::found;
    found += c.law.evaluate_walk(th.data(), u.data(), region) == EvalStatus::found;
    found += c.law.evaluate(th, u) == EvalStatus::found;
    half_found += half.evaluate(th.data(), u.data()) == EvalStatus::found;
    half_found += half.evaluate_tree(th.data(), u.data()) == EvalStatus::found;
    half_found += half.evaluate_walk(th.data(), u.data(), half_region) == EvalStatus::found;
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations.load(), 0);
  EXPECT_GT(found, 0);
  EXPECT_EQ(4 * half_found, 3 * found);  // the same parameters found
  // The counter works.
  g_count_allocations = true;
  void* volatile p = std::malloc(64);
  std::free(p);
  g_count_allocations = false;
  EXPECT_GE(g_allocations.load(), 1);
}

// Hand-made 1-D law with three intervals and known answers.
std::vector<PwaRegion> intervals(const std::vector<double>& cuts, const std::vector<double>& slopes) {
  std::vector<PwaRegion> out;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    PwaRegion r;
    r.E = (Matrix(2, 1) << -1.0, 1.0).finished();
    r.e = (Vector(2) << -cuts[i], cuts[i + 1]).finished();
    r.K = Matrix::Constant(1, 1, slopes[i]);
    r.k = Vector::Zero(1);
    r.neighbours = {i == 0 ? -1 : static_cast<int>(i) - 1, i + 2 == cuts.size() ? -1 : static_cast<int>(i) + 1};
    out.push_back(std::move(r));
  }
  return out;
}

TEST(ExplicitController, HandMadeLawKnownAnswers) {
  ExplicitController law(intervals({-1, 0, 1, 2}, {1, 2, 3}), 1, 1);
  explicit_::install_search_tree(law);
  const EvaluationCost cost = law.tree_cost();
  EXPECT_LE(cost.depth, 3);
  for (double x : {-0.5, 0.5, 1.5, 1.99, -0.99}) {
    const int expect = x < 0 ? 0 : (x < 1 ? 1 : 2);
    EXPECT_EQ(law.locate_tree(&x), expect) << x;
    EXPECT_EQ(law.locate_sequential(&x), expect) << x;
    for (int start = 0; start < 3; ++start) EXPECT_EQ(law.locate_walk(&x, start), expect) << x;
    double u = 0;
    ASSERT_EQ(law.evaluate_tree(&x, &u), EvalStatus::found);
    EXPECT_DOUBLE_EQ(u, (expect + 1.0) * x);
  }
  for (double x : {-1.5, 2.5}) {
    double u = 0;
    EXPECT_EQ(law.evaluate_tree(&x, &u), EvalStatus::outside);
    int region = 1;
    EXPECT_EQ(law.evaluate_walk(&x, &u, region), EvalStatus::outside);
    EXPECT_EQ(region, -1);
  }
  // Clamping.
  law.set_output_bounds(Vector::Constant(1, -0.5), Vector::Constant(1, 2.0));
  double x = 1.5, u = 0;
  ASSERT_EQ(law.evaluate_tree(&x, &u), EvalStatus::found);
  EXPECT_DOUBLE_EQ(u, 2.0);
  x = -0.9;
  ASSERT_EQ(law.evaluate(&x, &u), EvalStatus::found);
  EXPECT_DOUBLE_EQ(u, -0.5);
  // One region only: a tree without nodes.
  ExplicitController one(intervals({0, 1}, {1}), 1, 1);
  explicit_::install_search_tree(one);
  EXPECT_EQ(one.search_tree().n_nodes(), 0);
  EXPECT_EQ(one.search_tree().single_leaf, 0);
  x = 0.5;
  EXPECT_EQ(one.locate_tree(&x), 0);
  x = 1.5;
  EXPECT_EQ(one.locate_tree(&x), -1);
}

// A parameter just past a facet of one region (within the tolerance) and inside its neighbour gets the
// neighbour's law from every search. Across the facet theta = 0 the law's slope goes from 1e6 to 0:
// region 0's law at theta = 5e-10 is 5e-4, the law there 0.
TEST(ExplicitController, TheRegionThatHoldsTheParameterWithinItsRowsAnswers) {
  ExplicitController law(intervals({-1, 0, 1}, {1e6, 0}), 1, 1);
  const double past = 5e-10;
  ASSERT_EQ(law.containment(0, &past), Containment::tolerated);
  ASSERT_EQ(law.containment(1, &past), Containment::inside);
  EXPECT_EQ(law.locate_sequential(&past), 1);
  int steps = -2;
  EXPECT_EQ(law.locate_walk(&past, 0, &steps), 1);  // across the facet it is just past
  EXPECT_EQ(steps, 1);
  const BoxIndex boxes(law, {-1, 0}, {0, 1});
  EXPECT_EQ(boxes.locate(Vector::Constant(1, past)), 1);
  explicit_::install_search_tree(law);
  double u = 1;
  ASSERT_EQ(law.evaluate_tree(&past, &u), EvalStatus::found);
  EXPECT_EQ(u, 0.0);
  ASSERT_EQ(law.evaluate(&past, &u), EvalStatus::found);
  EXPECT_EQ(u, 0.0);
  // Just past the outer facet theta <= 1 only: the region it is just past, by each search.
  const double out = 1 + 5e-10;
  EXPECT_EQ(law.locate_sequential(&out), 1);
  EXPECT_EQ(law.locate_walk(&out, 1), 1);
  EXPECT_EQ(law.locate_walk(&out, 0), 1);
  EXPECT_EQ(boxes.locate(Vector::Constant(1, out)), 1);
}

// In a crack between two regions (narrower than the tolerance: neither holds the parameter within its
// rows), the sequential search, the walk and the box index give the law of the region the parameter is
// least far past, whichever comes first; a tree's leaf, of the regions it lists.
TEST(ExplicitController, InACrackTheRegionLeastFarPastAnswers) {
  std::vector<PwaRegion> regions = intervals({-1, 0, 1}, {1e6, 0});
  regions[1].e(0) = -3e-10;  // region 1 is [3e-10, 1]
  ExplicitController law(regions, 1, 1);
  const BoxIndex boxes(law, {-1, 0}, {0, 1});
  for (const double x : {2e-10, 1e-10}) {
    SCOPED_TRACE(x);
    ASSERT_EQ(law.containment(0, &x), Containment::tolerated);
    ASSERT_EQ(law.containment(1, &x), Containment::tolerated);
    const int expect = x > 1.5e-10 ? 1 : 0;  // the nearer one
    EXPECT_EQ(law.locate_sequential(&x), expect);
    EXPECT_EQ(law.locate_walk(&x, 0), expect);
    EXPECT_EQ(law.locate_walk(&x, 1), expect);
    EXPECT_EQ(boxes.locate(Vector::Constant(1, x)), expect);
  }
  // A leaf that lists both regions: the nearer one.
  SearchTree both;
  both.p = 1;
  both.hyperplanes.resize(0, 1);
  both.leaf_regions = {{1, 0}};
  both.single_leaf = 0;
  law.set_search_tree(both);
  for (const double x : {2e-10, 1e-10}) EXPECT_EQ(law.locate_tree(&x), x > 1.5e-10 ? 1 : 0) << x;
}

// Limits clamp the output after the law, in order; misuse throws.
TEST(ExplicitController, OutputLimitsClamp) {
  ExplicitController law(intervals({-1, 0, 1, 2}, {1, 2, 3}), 1, 1);
  law.set_output_limits({{0, Vector::Constant(1, 1.0), 0.5, true}, {0, Vector::Zero(1), -0.25, false}});
  double x = 1.5, u = 0;  // law 3 x = 4.5, capped at x + 0.5 = 2
  ASSERT_EQ(law.evaluate(&x, &u), EvalStatus::found);
  EXPECT_DOUBLE_EQ(u, 2.0);
  x = -0.5;  // law x = -0.5 (below x + 0.5 = 0), raised to -0.25
  ASSERT_EQ(law.evaluate(&x, &u), EvalStatus::found);
  EXPECT_DOUBLE_EQ(u, -0.25);
  EXPECT_THROW(law.set_output_limits({{1, Vector::Zero(1), 0.0, true}}), Error);
  EXPECT_THROW(law.set_output_limits({{0, Vector::Zero(2), 0.0, true}}), Error);
  EXPECT_THROW(law.set_output_limits({{0, Vector::Zero(1), NAN, true}}), Error);
}

TEST(ExplicitController, MisuseThrows) {
  ExplicitController law(intervals({-1, 0, 1}, {1, 2}), 1, 1);
  SearchTree bad;
  bad.p = 2;
  EXPECT_THROW(law.set_search_tree(bad), Error);
  SearchTree t = build_search_tree(law);
  t.leaf_regions[0].push_back(7);
  EXPECT_THROW(law.set_search_tree(t), Error);
  EXPECT_THROW(law.set_output_bounds(Vector::Constant(1, 1.0), Vector::Constant(1, 0.0)), Error);
  EXPECT_THROW(law.set_output_bounds(Vector::Constant(2, 0.0), Vector::Constant(2, 1.0)), Error);
  EXPECT_THROW(law.set_max_walk_steps(-1), Error);
  EXPECT_THROW(law.region(5), Error);
}

}  // namespace
}  // namespace empc::explicit_
