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
#include "support/random_mpqp.hpp"

#include "support/allocation_counter.hpp"

using empc::testing::g_allocations;
using empc::testing::g_count_allocations;

namespace empc::explicit_ {
namespace {

// An mpQP with its explicit law (tree installed) and a sampler of parameters in an enlarged box.
struct Case {
  mpc::ParametricQp qp;
  mpqp::ExplicitSolution solution;
  ExplicitController law;
  Index n_output = 1;
  Vector lo, hi;  // sampling box
};

Case make_case(const mpc::ParametricQp& qp, Index n_output, Vector lo, Vector hi) {
  Case c;
  c.qp = qp;
  c.solution = mpqp::solve_mpqp(qp);
  EXPECT_EQ(c.solution.status, mpqp::MpqpStatus::solved);
  c.n_output = n_output;
  c.law = ExplicitController(c.solution, n_output);
  c.law.build_tree();
  c.lo = std::move(lo);
  c.hi = std::move(hi);
  return c;
}

// FJ-3 (351 regions): the tree builder is still too slow for FJ-4 in a unit test.
const Case& fj3() {
  static const Case c = [] {
    const mpc::CondensedMpc cm = mpc::condense(mpc::flexible_joint_benchmark(3));
    Vector bound(6);
    bound << 0.9, 0.65, 60.0, 50.0, 1.7, 0.9;  // a little beyond the region of interest
    return make_case(cm.qp, cm.nu, -bound, bound);
  }();
  return c;
}

Case random_case(unsigned seed, int n, int m, int p) {
  testing::RandomMpqpOptions o;
  o.n = n;
  o.m = m;
  o.p = p;
  o.margin = 0.2;
  const auto qp = testing::random_mpqp(seed, o);
  return make_case(qp, n, Vector::Constant(p, -1.2), Vector::Constant(p, 1.2));
}

Vector sample(std::mt19937_64& rng, const Vector& lo, const Vector& hi) {
  Vector x(lo.size());
  for (Index j = 0; j < x.size(); ++j) x(j) = std::uniform_real_distribution<double>(lo(j), hi(j))(rng);
  return x;
}

bool in_roi(const mpc::ParametricQp& qp, const Vector& theta) {
  for (Index j = 0; j < theta.size(); ++j)
    if (theta(j) < qp.theta_lb(j) || theta(j) > qp.theta_ub(j)) return false;
  return qp.theta_A.rows() == 0 || ((qp.theta_A * theta - qp.theta_b).array() <= 0).all();
}

// Checks tree == walk == sequential and law == the online QP's first move on `samples` parameters.
void check_against_qp(const Case& c, int samples, unsigned seed, int& found, int& outside) {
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

// The parts of an FJ-3 solution file that install_mpc_limits reads: the input and move-rate bounds.
SolutionFile fj3_mpc_limits() {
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
ExplicitController fj3_limited() {
  ExplicitController law(fj3().solution, 1);
  install_mpc_limits(fj3_mpc_limits(), law);
  return law;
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

// FJ-3 with its first move's constraints as clamps (install_mpc_limits): the tree leaves saturated
// regions to the clamp, is much smaller, and still gives the exact law (the sequential search of the
// unclamped controller) and says outside exactly where it does.
TEST(ExplicitController, Fj3TreeWithMpcLimitsIsExactAndSmaller) {
  const Case& c = fj3();
  ExplicitController law = fj3_limited();
  ASSERT_TRUE(law.clamps_output());
  ASSERT_EQ(law.output_limits().size(), 2u);
  TreeReport with, without;
  law.set_search_tree(build_search_tree(law, {}, &with));
  (void)build_search_tree(c.law, {}, &without);
  EXPECT_LT(2 * with.nodes, without.nodes);
  EXPECT_EQ(with.region_leaves, 0);
  EXPECT_EQ(law.tree_cost().law_multiply_adds, 3 * 6);  // the law and the two rate limits
  // Every check of a law leaf is a row of the feasible set: no region crosses it (independent LPs).
  const SearchTree& t = law.search_tree();
  std::set<int> codes;
  for (Index l = 0; l < t.n_leaves(); ++l)
    if (t.is_law_leaf(l))
      codes.insert(t.leaf_checks[static_cast<std::size_t>(l)].begin(),
                   t.leaf_checks[static_cast<std::size_t>(l)].end());
  ASSERT_GT(codes.size(), 10u);
  for (int code : codes) {
    const double sg = code % 2 == 0 ? 1.0 : -1.0;
    const Vector a = sg * t.hyperplanes.row(code / 2).transpose();
    const double b = sg * t.offsets(code / 2);
    for (Index r = 0; r < c.law.n_regions(); ++r) {
      const PwaRegion reg = c.law.region(static_cast<int>(r));
      const qp::LpResult lp = qp::solve_lp(-a, reg.E, reg.e);
      ASSERT_EQ(lp.status, qp::LpStatus::optimal);
      ASSERT_LE(-lp.objective, b + 1e-7) << "check " << code << " cuts region " << r;
    }
  }
  std::mt19937_64 rng(21);
  Vector u_ref(1), u_tree(1), u_walk(1);
  int region = -1;
  long found = 0;
  for (int s = 0; s < 20000; ++s) {
    const Vector theta = sample(rng, c.lo, c.hi);
    const EvalStatus ref = c.law.evaluate(theta.data(), u_ref.data());
    ASSERT_EQ(law.evaluate_tree(theta.data(), u_tree.data()), ref) << "sample " << s;
    ASSERT_EQ(law.evaluate_walk(theta.data(), u_walk.data(), region), ref) << "sample " << s;
    if (ref == EvalStatus::outside) continue;
    ++found;
    ASSERT_NEAR(u_tree(0), u_ref(0), 1e-9) << "sample " << s;
    ASSERT_NEAR(u_walk(0), u_ref(0), 1e-9) << "sample " << s;
  }
  EXPECT_GT(found, 2000);
}

// Without clamps FJ-3's saturated plateaus are separate laws; nodes where every split keeps all parts
// and laws on one side are still split (not left as region leaves that check each region's rows), so
// every leaf is a law leaf and the worst case is that of the costliest law leaf (it was 271 tests
// with region leaves, 42 without).
TEST(ExplicitController, Fj3TreeWithoutClampsHasOnlyLawLeaves) {
  const Case& c = fj3();
  const SearchTree& t = c.law.search_tree();
  long region_leaves = 0;
  for (Index l = 0; l < t.n_leaves(); ++l)
    region_leaves += !t.is_law_leaf(l) && !t.leaf_regions[static_cast<std::size_t>(l)].empty() ? 1 : 0;
  EXPECT_EQ(region_leaves, 0);
  const std::vector<WorstPath> worst = costliest_paths(c.law, 1);
  ASSERT_EQ(worst.size(), 1u);
  EXPECT_EQ(worst.front().tests, c.law.tree_cost().max_halfspace_tests);
  EXPECT_LE(c.law.tree_cost().max_halfspace_tests, 60);
}

// Hoisting the boundary checks that all law leaves of a subtree share (TreeSettings::hoist_checks)
// changes where they are tested, not the answers, and never the worst case.
// Two trees of the same law give the same status and output as each other and as the sequential
// search, on 20000 parameters in and just around the feasible set and the box.
void expect_same_answers(const Case& c, const ExplicitController& a, const ExplicitController& b, unsigned seed) {
  std::mt19937_64 rng(seed);
  const Vector pad = 0.05 * (c.hi - c.lo);
  Vector ua(1), ub(1), us(1);
  long outside = 0;
  for (int s = 0; s < 20000; ++s) {
    const Vector theta = sample(rng, c.lo - pad, c.hi + pad);
    const EvalStatus st = a.evaluate_tree(theta.data(), ua.data());
    ASSERT_EQ(st, b.evaluate_tree(theta.data(), ub.data())) << "sample " << s;
    ASSERT_EQ(st, a.evaluate(theta.data(), us.data())) << "sample " << s;
    if (st == EvalStatus::outside) {
      ++outside;
      continue;
    }
    ASSERT_NEAR(ua(0), ub(0), 1e-12) << "sample " << s;
    ASSERT_NEAR(ua(0), us(0), 1e-9) << "sample " << s;
  }
  EXPECT_GT(outside, 1000);
}

long check_entries(const SearchTree& t) {
  long n = 0;
  for (const auto& l : t.leaf_checks) n += static_cast<long>(l.size());
  return n;
}

TEST(ExplicitController, HoistedChecksGiveTheSameAnswersAndWorstCase) {
  const Case& c = fj3();
  ExplicitController hoisted = fj3_limited(), flat = fj3_limited();
  TreeSettings off;
  off.hoist_checks = false;
  TreeReport rh, rf;
  hoisted.set_search_tree(build_search_tree(hoisted, {}, &rh));
  flat.set_search_tree(build_search_tree(flat, off, &rf));
  EXPECT_EQ(rf.hoisted_tests, 0);
  ASSERT_GT(rh.hoisted_tests, 0);
  EXPECT_EQ(rh.nodes, rf.nodes + rh.hoisted_tests);
  EXPECT_EQ(check_entries(hoisted.search_tree()), check_entries(flat.search_tree()) - rh.checks_removed);
  EXPECT_GT(rh.checks_removed, rh.hoisted_tests);  // each hoisted test replaces several checks
  EXPECT_LE(hoisted.tree_cost().max_halfspace_tests, flat.tree_cost().max_halfspace_tests);
  // Same status and law everywhere, also just outside the feasible set and the box.
  expect_same_answers(c, hoisted, flat, 5);
}

// Dropping the checks that a leaf's cell and its other checks imply changes no answer: the pruned
// and the unpruned tree agree with each other and with the sequential search, inside and outside.
TEST(ExplicitController, PrunedChecksGiveTheSameAnswers) {
  const Case& c = fj3();
  ExplicitController pruned = fj3_limited(), full = fj3_limited();
  TreeSettings on, off;
  on.hoist_checks = off.hoist_checks = false;
  on.max_path_tests = off.max_path_tests = 0;      // the same splits in both
  on.max_lattice_laws = off.max_lattice_laws = 1;  // and no lattice leaves (they merge leaves)
  off.prune_checks = false;
  TreeReport rp, rf;
  pruned.set_search_tree(build_search_tree(pruned, on, &rp));
  full.set_search_tree(build_search_tree(full, off, &rf));
  EXPECT_EQ(rf.checks_pruned, 0);
  ASSERT_GT(rp.checks_pruned, 0);
  EXPECT_EQ(rp.nodes, rf.nodes);  // the splits are the same, only the leaves' checks differ
  EXPECT_EQ(check_entries(pruned.search_tree()), check_entries(full.search_tree()) - rp.checks_pruned);
  EXPECT_LE(pruned.tree_cost().max_halfspace_tests, full.tree_cost().max_halfspace_tests);
  // Leaf by leaf (the two trees split alike): the kept checks are some of the full ones, and each
  // dropped one holds on the cell cut by the kept ones (LP: its maximum there is at most its offset).
  const SearchTree &tp = pruned.search_tree(), &tf = full.search_tree();
  ASSERT_EQ(tp.n_leaves(), tf.n_leaves());
  std::vector<std::pair<int, bool>> parent(static_cast<std::size_t>(tp.n_leaves()), {-1, true}),
      node_parent(static_cast<std::size_t>(tp.n_nodes()), {-1, true});
  for (Index i = 0; i < tp.n_nodes(); ++i)
    for (bool side : {true, false}) {
      const int ch = side ? tp.node_true[static_cast<std::size_t>(i)] : tp.node_false[static_cast<std::size_t>(i)];
      (ch >= 0 ? node_parent[static_cast<std::size_t>(ch)] : parent[static_cast<std::size_t>(-(ch + 1))]) = {
          static_cast<int>(i), side};
    }
  auto row_of = [](const SearchTree& t, int code) {
    const double sg = (code & 1) ? -1.0 : 1.0;
    Vector r(t.p + 1);
    r.head(t.p) = sg * t.hyperplanes.row(code >> 1).transpose();
    r(t.p) = sg * t.offsets(code >> 1);
    return r;
  };
  long dropped = 0;
  for (Index l = 0; l < tp.n_leaves(); ++l) {
    const auto lu = static_cast<std::size_t>(l);
    ASSERT_EQ(tp.is_law_leaf(l), tf.is_law_leaf(l));
    if (!tp.is_law_leaf(l)) continue;
    std::vector<Vector> kept, all;
    for (int code : tp.leaf_checks[lu]) kept.push_back(row_of(tp, code));
    for (int code : tf.leaf_checks[lu]) all.push_back(row_of(tf, code));
    std::vector<Vector> rows;
    for (auto at = parent[lu]; at.first >= 0; at = node_parent[static_cast<std::size_t>(at.first)]) {
      const int h = tp.node_hyperplane[static_cast<std::size_t>(at.first)];
      rows.push_back(row_of(tp, 2 * h + (at.second ? 0 : 1)));
    }
    rows.insert(rows.end(), kept.begin(), kept.end());
    Matrix A(static_cast<Index>(rows.size()), tp.p);
    Vector b(static_cast<Index>(rows.size()));
    for (std::size_t k = 0; k < rows.size(); ++k) {
      A.row(static_cast<Index>(k)) = rows[k].head(tp.p).transpose();
      b(static_cast<Index>(k)) = rows[k](tp.p);
    }
    for (const Vector& r : all) {
      const bool is_kept =
          std::any_of(kept.begin(), kept.end(), [&](const Vector& k) { return (k - r).norm() <= 1e-12; });
      if (is_kept) continue;
      ++dropped;
      const qp::LpResult lp = qp::solve_lp(Vector(-r.head(tp.p)), A, b);
      ASSERT_EQ(lp.status, qp::LpStatus::optimal) << "leaf " << l;
      EXPECT_LE(-lp.objective, r(tp.p) + 1e-7 * (1.0 + std::abs(r(tp.p)))) << "leaf " << l;
    }
    for (const Vector& k : kept)
      EXPECT_TRUE(std::any_of(all.begin(), all.end(), [&](const Vector& r) { return (k - r).norm() <= 1e-12; }))
          << "leaf " << l;
  }
  EXPECT_EQ(dropped, rp.checks_pruned);
  expect_same_answers(c, pruned, full, 11);
}

// Splitting the checks of the costliest law leaves (TreeSettings::max_path_tests) lowers the worst
// case for a few nodes and changes no answer: against the tree without it and the sequential search,
// in and around the feasible set.
TEST(ExplicitController, CheckSplitsLowerTheWorstCaseAndKeepTheAnswers) {
  const Case& c = fj3();
  ExplicitController split = fj3_limited(), plain = fj3_limited();
  TreeSettings on, off;
  on.max_path_tests = 36;  // below the 41 tests of the tree without it
  off.max_path_tests = 0;
  on.max_lattice_laws = off.max_lattice_laws = 1;  // lattice leaves merge split leaves again
  TreeReport rs, rp;
  split.set_search_tree(build_search_tree(split, on, &rs));
  plain.set_search_tree(build_search_tree(plain, off, &rp));
  EXPECT_EQ(rp.check_splits, 0);
  ASSERT_GT(rs.check_splits, 0);
  EXPECT_LT(rs.nodes, rp.nodes + 20 * rs.check_splits);  // a few nodes per split
  const long worst = split.tree_cost().max_halfspace_tests;
  EXPECT_LT(worst, plain.tree_cost().max_halfspace_tests);
  EXPECT_LE(worst, 36);
  const std::vector<WorstPath> paths = costliest_paths(split, 1);
  ASSERT_EQ(paths.size(), 1u);
  EXPECT_EQ(paths.front().tests, worst);
  expect_same_answers(c, split, plain, 13);
  TreeSettings bad;
  bad.max_path_tests = -1;
  EXPECT_THROW((void)build_search_tree(split, bad), Error);
}

// The points of the costliest paths reach their leaf, lie in the feasible set and make as many tests
// as stated (counted here by walking the tree's own arrays), costliest first.
TEST(ExplicitController, CostliestPathsMakeTheirTests) {
  ExplicitController law = fj3_limited();
  law.build_tree();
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
  half.build_tree();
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
  law.build_tree();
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
  one.build_tree();
  EXPECT_EQ(one.search_tree().n_nodes(), 0);
  EXPECT_EQ(one.search_tree().single_leaf, 0);
  x = 0.5;
  EXPECT_EQ(one.locate_tree(&x), 0);
  x = 1.5;
  EXPECT_EQ(one.locate_tree(&x), -1);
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
