// Lattice leaves of the search tree (TreeSettings::max_lattice_laws, search_tree.hpp): a subtree
// whose output is a max-min of a few of its laws becomes one leaf. Checked against the sequential
// search (an independent path: it never looks at the tree), leaf by leaf inside every lattice leaf's
// cell, on hand-made laws with known answers, and in the tree's validation.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/symmetry.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/qp/lp_solver.hpp"
#include "explicit/line_laws.hpp"
#include "support/facet_distance.hpp"

namespace empc::explicit_ {
namespace {

using cases::lattice_value;
using cases::line_law;

// FJ-3's law with its first move's constraints as clamps, as `empc codegen` builds it.
ExplicitController fj3_clamped() {
  static const ExplicitController law = [] {
    const mpc::MpcProblem problem = mpc::flexible_joint_benchmark(3);
    const mpc::CondensedMpc cm = mpc::condense(problem);
    const mpqp::ExplicitSolution solution = mpqp::solve_mpqp(cm.qp);
    EXPECT_EQ(solution.status, mpqp::MpqpStatus::solved);
    ExplicitController c(solution, 1);
    install_mpc_limits(problem, cm.layout, c);
    return c;
  }();
  return law;
}

double clamped(const ExplicitController& law, const Vector& theta, double u) {
  if (law.clamps_output()) u = std::clamp(u, law.output_min()(0), law.output_max()(0));
  for (const OutputLimit& lim : law.output_limits()) {
    const double v = lim.a.dot(theta) + lim.b;
    u = lim.upper ? std::min(u, v) : std::max(u, v);
  }
  return u;
}

// FJ-3 with clamps: lattice leaves make the tree much smaller, keep its worst case, and answer like the
// sequential search of the whole law on 10^5 parameters (status everywhere, |du| <= 1e-9 away from
// facets), for the whole law and for its point-symmetric half.
TEST(Lattice, Fj3TreeIsSmallerAndAnswersLikeTheSequentialSearch) {
  const ExplicitController whole = fj3_clamped();
  for (bool half : {false, true}) {
    ExplicitController with = half ? symmetric_half(whole) : whole;
    ExplicitController without = with;
    TreeSettings off;
    off.max_lattice_laws = 1;
    TreeReport rw, ro;
    with.set_search_tree(build_search_tree(with, {}, &rw));
    without.set_search_tree(build_search_tree(without, off, &ro));
    EXPECT_EQ(ro.lattice_leaves, 0);
    ASSERT_GT(rw.lattice_leaves, 10) << "half " << half;
    EXPECT_LT(2 * rw.nodes, ro.nodes) << "half " << half;  // less than half the nodes
    EXPECT_GT(rw.lattice_nodes_removed, 0);
    EXPECT_LE(with.tree_cost().max_halfspace_tests, without.tree_cost().max_halfspace_tests);
    EXPECT_LT(with.tree_footprint().bytes_float(), without.tree_footprint().bytes_float());

    std::mt19937_64 rng(half ? 21 : 22);
    Vector bound(6);
    bound << 0.9, 0.65, 60.0, 50.0, 1.7, 0.9;
    long found = 0, excused = 0;
    Vector theta(6), u(1), ref(1);
    for (int s = 0; s < 50000; ++s) {
      for (Index j = 0; j < 6; ++j) {
        const double scale = (s % 3 == 0) ? 0.1 : 1.0;  // a third near the origin, where the regions are small
        theta(j) = scale * std::uniform_real_distribution<double>(-bound(j), bound(j))(rng);
      }
      const EvalStatus a = whole.evaluate(theta.data(), ref.data());
      const EvalStatus b = with.evaluate_tree(theta.data(), u.data());
      if (a != b || (a == EvalStatus::found && std::abs(u(0) - ref(0)) > 1e-9)) {
        // Only on a facet (within 1e-7) may the answers differ.
        ASSERT_LE(empc::testing::facet_distance(whole, theta), 1e-7)
            << "half " << half << " sample " << s << " u " << u(0) << " ref " << ref(0);
        ++excused;
        continue;
      }
      found += a == EvalStatus::found ? 1 : 0;
    }
    EXPECT_GT(found, 10000);
    EXPECT_LT(excused, 5);
  }
}

// Inside every lattice leaf's cell (its path and its checks): at the Chebyshev centre and at random
// points of the cell, the leaf's max-min, clamped, is the law (sequential search), and the controller
// applies exactly that.
TEST(Lattice, EveryLatticeLeafReproducesTheLawInItsCell) {
  ExplicitController law = fj3_clamped();
  explicit_::install_search_tree(law);
  const SearchTree& t = law.search_tree();
  ASSERT_FALSE(t.leaf_lattice.empty());
  std::vector<std::pair<int, bool>> node_parent(static_cast<std::size_t>(t.n_nodes()), {-1, true}),
      leaf_parent(static_cast<std::size_t>(t.n_leaves()), {-1, true});
  for (Index i = 0; i < t.n_nodes(); ++i)
    for (bool side : {true, false}) {
      const int ch = side ? t.node_true[static_cast<std::size_t>(i)] : t.node_false[static_cast<std::size_t>(i)];
      (ch >= 0 ? node_parent[static_cast<std::size_t>(ch)] : leaf_parent[static_cast<std::size_t>(-(ch + 1))]) = {
          static_cast<int>(i), side};
    }
  std::mt19937_64 rng(4);
  long leaves = 0, points = 0;
  for (std::size_t l = 0; l < t.leaf_lattice.size(); ++l) {
    if (t.leaf_lattice[l].empty()) continue;
    ++leaves;
    EXPECT_TRUE(t.is_law_leaf(static_cast<Index>(l)));
    EXPECT_GE(t.leaf_lattice[l].size(), 2u);
    EXPECT_LE(t.leaf_lattice[l].size(), static_cast<std::size_t>(TreeSettings{}.max_lattice_laws));
    std::vector<Vector> a;
    std::vector<double> b;
    for (auto at = leaf_parent[l]; at.first >= 0; at = node_parent[static_cast<std::size_t>(at.first)]) {
      const int h = t.node_hyperplane[static_cast<std::size_t>(at.first)];
      const double sg = at.second ? 1.0 : -1.0;
      a.push_back(sg * t.hyperplanes.row(h).transpose());
      b.push_back(sg * t.offsets(h));
    }
    for (int code : t.leaf_checks[l]) {
      const double sg = (code & 1) ? -1.0 : 1.0;
      a.push_back(sg * t.hyperplanes.row(code >> 1).transpose());
      b.push_back(sg * t.offsets(code >> 1));
    }
    Matrix A(static_cast<Index>(a.size()), 6);
    Vector bb(static_cast<Index>(a.size()));
    for (std::size_t k = 0; k < a.size(); ++k) {
      A.row(static_cast<Index>(k)) = a[k].transpose();
      bb(static_cast<Index>(k)) = b[k];
    }
    const qp::ChebyshevBall ball = qp::chebyshev_ball(A, bb);
    ASSERT_EQ(ball.status, qp::LpStatus::optimal) << "leaf " << l;
    if (!(ball.radius > 1e-7)) continue;
    for (int s = 0; s < 40; ++s) {
      Vector theta = ball.center;
      if (s > 0) {  // a random point of the cell: a random direction, up to the cell's boundary
        Vector d(6);
        for (Index j = 0; j < 6; ++j) d(j) = std::normal_distribution<double>()(rng);
        double step = INFINITY;
        for (Index k = 0; k < A.rows(); ++k) {
          const double ad = A.row(k).dot(d);
          if (ad > 0) step = std::min(step, (bb(k) - A.row(k).dot(ball.center)) / ad);
        }
        if (!std::isfinite(step)) step = 1.0;
        theta = ball.center + 0.999 * std::uniform_real_distribution<double>(0, 1)(rng) * step * d;
      }
      Vector ref(1), u(1);
      if (law.evaluate(theta.data(), ref.data()) != EvalStatus::found) {
        ADD_FAILURE() << "leaf " << l << ": a point of the cell within its checks lies in no region";
        continue;
      }
      ++points;
      const double lattice = clamped(law, theta, lattice_value(law, t, l, theta));
      ASSERT_EQ(law.evaluate_tree(theta.data(), u.data()), EvalStatus::found);
      if (empc::testing::facet_distance(law, theta) < 1e-7) continue;
      EXPECT_NEAR(lattice, ref(0), 1e-9) << "leaf " << l << " sample " << s;
      EXPECT_NEAR(u(0), ref(0), 1e-9) << "leaf " << l << " sample " << s;
    }
  }
  EXPECT_GT(leaves, 10);
  EXPECT_GT(points, 20 * leaves);
}

// u = max(min(theta, 1), -1) on [-2, 2] as three regions: with a path budget that allows it the whole
// tree is one lattice leaf with the terms min(theta, 1) and min(-1, 1), known answers inside and
// "outside" beyond the ends. Within the two-test tree's own worst path it stays a tree.
TEST(Lattice, HandMadeSaturationIsOneLatticeLeaf) {
  ExplicitController law = line_law({{-2, -1, 0, -1}, {-1, 1, 1, 0}, {1, 2, 0, 1}});
  TreeReport plain;
  (void)build_search_tree(law, {}, &plain);
  EXPECT_EQ(plain.nodes, 2);
  EXPECT_EQ(plain.lattice_leaves, 0);
  TreeSettings budget;
  budget.lattice_path_tests = 20;
  TreeReport rep;
  law.set_search_tree(build_search_tree(law, budget, &rep));
  EXPECT_EQ(rep.nodes, 0);
  EXPECT_EQ(rep.lattice_leaves, 1);
  const SearchTree& t = law.search_tree();
  ASSERT_GE(t.single_leaf, 0);
  const auto leaf = static_cast<std::size_t>(t.single_leaf);
  ASSERT_EQ(t.leaf_lattice[leaf].size(), 3u);
  EXPECT_EQ(t.leaf_lattice_terms[leaf].size(), 2u);
  for (const auto& [x, want] : std::vector<std::pair<double, double>>{
           {-2.0, -1.0}, {-1.5, -1.0}, {-1.0, -1.0}, {-0.25, -0.25}, {0.0, 0.0}, {0.7, 0.7}, {1.5, 1.0}, {2.0, 1.0}}) {
    double u = 7.0;
    ASSERT_EQ(law.evaluate_tree(&x, &u), EvalStatus::found) << x;
    EXPECT_DOUBLE_EQ(u, want) << x;
  }
  for (double x : {-2.5, 2.5, std::nan("")}) {
    double u = 7.0;
    EXPECT_EQ(law.evaluate_tree(&x, &u), EvalStatus::outside) << x;
    EXPECT_EQ(u, 7.0);
  }
  // The cost states the lattice's work: its checks (the two ends) and its extra laws and compares.
  EXPECT_EQ(law.tree_cost().max_halfspace_tests, 2 + t.leaf_extra_tests(t.single_leaf));
}

// A law that is no max-min of its laws (a jump: u = 0 then 1) keeps its node, whatever the path
// budget; so does every law when lattice leaves are off.
TEST(Lattice, ADiscontinuousLawKeepsItsNodes) {
  ExplicitController law = line_law({{-1, 0, 0, 0}, {0, 1, 0, 1}});
  TreeSettings budget;
  budget.lattice_path_tests = 20;
  TreeReport rep;
  law.set_search_tree(build_search_tree(law, budget, &rep));
  EXPECT_EQ(rep.lattice_leaves, 0);
  EXPECT_EQ(rep.nodes, 1);
  for (const auto& [x, want] : std::vector<std::pair<double, double>>{{-0.5, 0.0}, {0.5, 1.0}}) {
    double u = 7.0;
    ASSERT_EQ(law.evaluate_tree(&x, &u), EvalStatus::found);
    EXPECT_EQ(u, want);
  }
  ExplicitController sat = line_law({{-2, -1, 0, -1}, {-1, 1, 1, 0}, {1, 2, 0, 1}});
  TreeSettings off = budget;
  off.max_lattice_laws = 1;
  TreeReport r2;
  sat.set_search_tree(build_search_tree(sat, off, &r2));
  EXPECT_EQ(r2.lattice_leaves, 0);
  EXPECT_EQ(r2.nodes, 2);
  TreeSettings bad;
  bad.max_lattice_laws = 0;
  EXPECT_THROW((void)build_search_tree(sat, bad), Error);
  bad.max_lattice_laws = SearchTree::kMaxLatticeLaws + 1;
  EXPECT_THROW((void)build_search_tree(sat, bad), Error);
  bad.max_lattice_laws = 8;
  bad.lattice_path_tests = -1;
  EXPECT_THROW((void)build_search_tree(sat, bad), Error);
}

// set_search_tree refuses malformed lattice leaves.
TEST(Lattice, MalformedLatticeLeavesAreRefused) {
  ExplicitController law = line_law({{-2, -1, 0, -1}, {-1, 1, 1, 0}, {1, 2, 0, 1}});
  TreeSettings budget;
  budget.lattice_path_tests = 20;
  const SearchTree good = build_search_tree(law, budget);
  ASSERT_FALSE(good.leaf_lattice.empty());
  const auto leaf = static_cast<std::size_t>(good.single_leaf);
  auto refused = [&](auto&& change) {
    SearchTree t = good;
    change(t);
    EXPECT_THROW(law.set_search_tree(t), Error);
  };
  refused([&](SearchTree& t) { t.leaf_lattice_terms[leaf] = {1u << 3}; });  // a fourth law
  refused([&](SearchTree& t) { t.leaf_lattice_terms[leaf] = {0u}; });       // an empty term
  refused([&](SearchTree& t) { t.leaf_lattice_terms[leaf].clear(); });      // no term
  refused([&](SearchTree& t) { t.leaf_lattice[leaf] = {t.leaf_lattice[leaf][1], t.leaf_lattice[leaf][0]}; });
  refused([&](SearchTree& t) { t.leaf_lattice[leaf].back() = 3; });  // no such region
  refused([&](SearchTree& t) { t.leaf_lattice_terms.pop_back(); });  // sizes differ
  law.set_search_tree(good);                                         // and the good one is accepted
  EXPECT_TRUE(law.has_search_tree());
}

}  // namespace
}  // namespace empc::explicit_
