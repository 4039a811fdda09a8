// The binary search tree of an explicit law (build_search_tree): exact against the sequential search and
// the online QP with the MPC clamps, law leaves only without them, and hoisted, pruned and split checks
// that change where a test is made but not the answers or the worst case; its settings and its one
// validity check (SearchTree::fault) refuse what does not fit.
#include "empc/explicit/search_tree.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/symmetry.hpp"
#include "empc/explicit/timing.hpp"
#include "empc/qp/lp_solver.hpp"
#include "explicit/controller_cases.hpp"

namespace empc::explicit_ {
namespace {

using namespace cases;

// FJ-3 with its first move's constraints as clamps (install_mpc_limits): the tree leaves saturated
// regions to the clamp, is much smaller, and still gives the exact law (the sequential search of the
// unclamped controller) and says outside exactly where it does.
TEST(SearchTree, Fj3TreeWithMpcLimitsIsExactAndSmaller) {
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
TEST(SearchTree, Fj3TreeWithoutClampsHasOnlyLawLeaves) {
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

TEST(SearchTree, HoistedChecksGiveTheSameAnswersAndWorstCase) {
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
TEST(SearchTree, PrunedChecksGiveTheSameAnswers) {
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
TEST(SearchTree, CheckSplitsLowerTheWorstCaseAndKeepTheAnswers) {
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

// The trees of a few fixed laws, pinned: their report, their shape and a fingerprint of every index
// they store (nodes, children, leaves' regions, laws, checks and lattices). A change to the builder
// that should not change the tree (a refactoring) must leave these as they are; one that should
// changes them on purpose.
std::string tree_summary(const SearchTree& t, const TreeReport& r) {
  std::uint64_t h = 1469598103934665603ull;  // FNV-1a over the stored indices
  auto mix = [&](long long v) {
    for (int k = 0; k < 8; ++k) {
      h ^= static_cast<std::uint64_t>(v >> (8 * k)) & 0xffu;
      h *= 1099511628211ull;
    }
  };
  auto mix_all = [&](const auto& v) {
    mix(static_cast<long long>(v.size()));
    for (const auto x : v) mix(static_cast<long long>(x));
  };
  mix_all(t.node_hyperplane);
  mix_all(t.node_true);
  mix_all(t.node_false);
  mix_all(t.leaf_law);
  for (const auto& l : t.leaf_regions) mix_all(l);
  for (const auto& l : t.leaf_checks) mix_all(l);
  for (const auto& l : t.leaf_lattice) mix_all(l);
  for (const auto& l : t.leaf_lattice_terms) mix_all(l);
  mix(t.single_leaf);
  return fmt::format(
      "nodes {} leaves {} (law {} region {} outside {} lattice {}) lattice_removed {} hoisted {} removed {} "
      "pruned {} splits {} depth {} lps {} laws {} saturated {} planes {} change_planes {} hyperplanes {} "
      "checks {} fingerprint {:016x}",
      r.nodes, r.leaves, r.law_leaves, r.region_leaves, r.outside_leaves, r.lattice_leaves, r.lattice_nodes_removed,
      r.hoisted_tests, r.checks_removed, r.checks_pruned, r.check_splits, r.depth, r.lps, r.laws, r.saturated_regions,
      r.planes, r.law_change_planes, t.hyperplanes.rows(), check_entries(t), h);
}

std::string pinned_tree(const ExplicitController& law, const TreeSettings& s) {
  TreeReport r;
  const SearchTree t = build_search_tree(law, s, &r);
  EXPECT_EQ(r.nodes, t.n_nodes());
  const std::vector<int> depth = t.node_depths();
  EXPECT_EQ(r.depth, depth.empty() ? 0 : *std::max_element(depth.begin(), depth.end()));
  return tree_summary(t, r);
}

TEST(SearchTree, TreesOfFixedLawsArePinned) {
  const Case& c = fj3();
  const ExplicitController limited = fj3_limited();
  TreeSettings flat;  // no hoisting, pruning, check splits or lattice leaves
  flat.hoist_checks = flat.prune_checks = false;
  flat.max_path_tests = 0;
  flat.max_lattice_laws = 1;
  TreeSettings split;
  split.max_path_tests = 36;
  split.max_lattice_laws = 1;
  TreeSettings regions;
  regions.leaf_check = LeafCheck::regions;
  const Case r = random_case(3, 2, 12, 3);
  EXPECT_EQ(pinned_tree(c.law, {}),
            "nodes 2103 leaves 1410 (law 291 region 0 outside 1 lattice 1118) lattice_removed 5791 hoisted 695 "
            "removed 4920 pruned 1335 splits 0 depth 35 lps 263926 laws 115 saturated 0 planes 1114 change_planes "
            "676 hyperplanes 624 checks 5814 fingerprint 183f7b8dfb64b8ae");
  EXPECT_EQ(pinned_tree(limited, {}),
            "nodes 862 leaves 439 (law 50 region 0 outside 1 lattice 388) lattice_removed 2097 hoisted 425 "
            "removed 2783 pruned 583 splits 0 depth 25 lps 176522 laws 115 saturated 168 planes 1114 "
            "change_planes 676 hyperplanes 393 checks 2847 fingerprint a1f5924e3bc335e0");
  EXPECT_EQ(pinned_tree(limited, flat),
            "nodes 2534 leaves 2535 (law 2535 region 0 outside 0 lattice 0) lattice_removed 0 hoisted 0 removed 0 "
            "pruned 0 splits 0 depth 17 lps 134283 laws 115 saturated 168 planes 1114 change_planes 676 "
            "hyperplanes 494 checks 19552 fingerprint 8d2e416fc531800a");
  EXPECT_EQ(pinned_tree(limited, split),
            "nodes 3848 leaves 2539 (law 2538 region 0 outside 1 lattice 0) lattice_removed 0 hoisted 1311 "
            "removed 11614 pruned 590 splits 3 depth 26 lps 154423 laws 115 saturated 168 planes 1114 "
            "change_planes 676 hyperplanes 552 checks 7397 fingerprint 43f7a06fdc23a810");
  EXPECT_EQ(pinned_tree(symmetric_half(limited), {}),
            "nodes 649 leaves 327 (law 70 region 0 outside 1 lattice 256) lattice_removed 877 hoisted 324 removed "
            "1955 pruned 254 splits 0 depth 25 lps 82605 laws 80 saturated 116 planes 727 change_planes 428 "
            "hyperplanes 286 checks 1866 fingerprint c428d2d303033c32");
  EXPECT_EQ(pinned_tree(r.law, regions),
            "nodes 189 leaves 190 (law 0 region 190 outside 0 lattice 0) lattice_removed 0 hoisted 0 removed 0 "
            "pruned 0 splits 0 depth 11 lps 794 laws 40 saturated 0 planes 112 change_planes 112 hyperplanes 84 "
            "checks 0 fingerprint a7187d4aae8fa689");
  EXPECT_EQ(pinned_tree(r.law, {}),
            "nodes 197 leaves 191 (law 190 region 0 outside 1 lattice 0) lattice_removed 0 hoisted 8 removed 41 "
            "pruned 4 splits 0 depth 11 lps 1414 laws 40 saturated 0 planes 112 change_planes 84 hyperplanes 116 "
            "checks 190 fingerprint f10d17ff3c9ff213");
}

// The threads that settle the splits' sides share the parts of a node: the tree is the same for any
// number of them (the pinned trees above are built with one per hardware thread).
TEST(SearchTree, TheTreeDoesNotDependOnTheThreads) {
  const ExplicitController limited = fj3_limited();
  TreeSettings one, three;
  one.threads = 1;
  three.threads = 3;
  const std::string a = pinned_tree(limited, one);
  EXPECT_EQ(a, pinned_tree(limited, three));
  EXPECT_EQ(a, pinned_tree(limited, {}));
}

// The one check of a tree: what fits a controller passes, each kind of misfit is named.
TEST(SearchTree, FaultNamesWhatDoesNotFit) {
  const Case& c = fj3();
  const SearchTree& good = c.law.search_tree();
  const Index p = c.law.n_parameter(), nr = c.law.n_regions(), q = c.law.n_output();
  EXPECT_EQ(good.fault(p, nr, q), "");
  EXPECT_NE(good.fault(p + 1, nr, q).find("parameters"), std::string::npos);
  ASSERT_GT(good.n_nodes(), 2);
  SearchTree t = good;
  t.node_true[1] = 0;  // a child numbered before its parent (a cycle through the root)
  EXPECT_NE(t.fault(p, nr, q).find("children come after their parent"), std::string::npos) << t.fault(p, nr, q);
  t = good;
  t.node_hyperplane[0] = static_cast<int>(t.hyperplanes.rows());
  EXPECT_NE(t.fault(p, nr, q).find("tests hyperplane"), std::string::npos);
  t = good;
  t.node_false[0] = -static_cast<int>(t.n_leaves()) - 1;
  EXPECT_NE(t.fault(p, nr, q).find("leaf child"), std::string::npos);
  t = good;
  t.offsets.resize(0);
  EXPECT_NE(t.fault(p, nr, q).find("offsets"), std::string::npos);
  ExplicitController law(c.solution, c.n_output);
  t = good;
  t.node_true[1] = 0;
  EXPECT_THROW(law.set_search_tree(t), Error);
  EXPECT_NO_THROW(law.set_search_tree(good));
}

// A build cut short by its time limit: the nodes not yet built become region leaves, so the tree
// still answers as the complete one and the sequential search do, with a larger worst case; a
// generous limit changes nothing.
// Cut short, the nodes left are region leaves, indexed by box subtrees: the same answers, a worst case
// between the whole tree's and the sequential search's.
TEST(SearchTree, ATimeLimitLeavesRegionLeavesWithTheSameAnswers) {
  const Case& c = fj3();
  for (bool clamps : {true, false}) {
    ExplicitController cut = clamps ? fj3_limited() : c.law, full = cut, roomy = cut;
    TreeSettings limited, generous;
    limited.time_limit = 1e-9;
    generous.time_limit = 1e6;
    TreeReport rc, rf, rr;
    cut.set_search_tree(build_search_tree(cut, limited, &rc));
    full.set_search_tree(build_search_tree(full, {}, &rf));
    roomy.set_search_tree(build_search_tree(roomy, generous, &rr));
    EXPECT_TRUE(rc.timed_out);
    EXPECT_FALSE(rf.timed_out);
    EXPECT_FALSE(rr.timed_out);
    EXPECT_GT(rc.region_leaves, 0);
    EXPECT_EQ(rc.lattice_leaves, 0);  // the lattice pass is skipped
    EXPECT_EQ(rr.nodes, rf.nodes);
    EXPECT_EQ(rr.leaves, rf.leaves);
    EXPECT_GT(rc.boxed_leaves, 0);
    EXPECT_GT(cut.tree_cost().max_halfspace_tests, full.tree_cost().max_halfspace_tests);
    EXPECT_LT(cut.tree_cost().max_halfspace_tests, cut.sequential_cost().max_halfspace_tests);
    expect_same_answers(c, cut, full, clamps ? 7 : 8);
  }
}

// A node limit below the tree's size ends the build as the time limit does (node_limit, not timed_out),
// on one thread as on two; one at the tree's size or above changes nothing.
TEST(SearchTree, ANodeLimitEndsTheBuildAsTheTimeLimitDoes) {
  const Case& c = fj3();
  ExplicitController full = fj3_limited();
  TreeReport rf;
  full.set_search_tree(build_search_tree(full, {}, &rf));
  ASSERT_GT(rf.nodes, 100);
  for (int threads : {1, 2}) {
    ExplicitController cut = fj3_limited(), roomy = cut;
    TreeSettings small, enough;
    small.max_nodes = 100;
    small.threads = enough.threads = threads;
    enough.max_nodes = rf.nodes + rf.lattice_nodes_removed;  // the nodes made before the lattice pass
    TreeReport rc, rr;
    cut.set_search_tree(build_search_tree(cut, small, &rc));
    roomy.set_search_tree(build_search_tree(roomy, enough, &rr));
    EXPECT_TRUE(rc.node_limit) << threads;
    EXPECT_FALSE(rc.timed_out) << threads;
    EXPECT_GT(rc.region_leaves, 0) << threads;
    EXPECT_FALSE(rr.node_limit) << threads;
    EXPECT_EQ(rr.nodes, rf.nodes) << threads;
    expect_same_answers(c, cut, full, 7);
  }
}

TEST(SearchTree, SettingsAreValidatedInOnePlace) {
  EXPECT_NO_THROW(TreeSettings{}.validate());
  for (auto bad : std::vector<void (*)(TreeSettings&)>{
           [](TreeSettings& s) { s.max_depth = -1; }, [](TreeSettings& s) { s.max_candidates = 0; },
           [](TreeSettings& s) { s.shortlist = 0; }, [](TreeSettings& s) { s.tolerance = -1e-9; },
           [](TreeSettings& s) { s.balance = std::numeric_limits<double>::infinity(); },
           [](TreeSettings& s) { s.max_path_tests = -1; }, [](TreeSettings& s) { s.lattice_path_tests = -1; },
           [](TreeSettings& s) { s.max_lattice_laws = 0; },
           [](TreeSettings& s) { s.max_lattice_laws = SearchTree::kMaxLatticeLaws + 1; },
           [](TreeSettings& s) { s.time_limit = -1; }, [](TreeSettings& s) { s.threads = -1; },
           [](TreeSettings& s) { s.max_nodes = -1; },
           [](TreeSettings& s) { s.time_limit = std::numeric_limits<double>::quiet_NaN(); }}) {
    TreeSettings s;
    bad(s);
    EXPECT_THROW(s.validate(), Error);
    ExplicitController law = fj3().law;
    EXPECT_THROW(install_search_tree(law, s), Error);
  }
}

}  // namespace
}  // namespace empc::explicit_
