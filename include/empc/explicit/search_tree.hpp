#pragma once
// Binary search tree over the regions' hyperplanes for point location (Tondel, Johansen and
// Bemporad, "Evaluation of piecewise affine control via binary search tree", Automatica 2003).
// Each internal node tests one hyperplane a'theta <= b and branches. A leaf is one of
//   * a law leaf: every region that meets the leaf's cell has the same law, so the leaf stores that
//     law (as a representative region) and the few rows of the feasible set's boundary that cross its
//     cell; a parameter that reaches the leaf and satisfies them lies in the feasible set and gets
//     the law (valid only for a complete partition, whose union is the convex feasible set);
//   * a region leaf: the regions that may hold the parameters reaching it, checked in order (the
//     leaf check), the first containing one giving the law; none: outside the feasible set;
//   * a lattice leaf (one output only): a law leaf whose cell holds a few laws L_1 .. L_k, its output
//     there being max over terms T of min over j in T of L_j (clamped), the lattice form of a
//     continuous piecewise-affine function (Tarela and Martinez 1999; Wen, Ma and Ydstie 2009): after
//     its checks it evaluates the k laws and applies that max-min. It stands for the subtree that
//     would otherwise tell the laws apart.
//
// The layout is flat so that it can be walked without recursion or allocation, and emitted as C
// tables as it is.
#include <functional>
#include <string>
#include <vector>

#include "empc/core/types.hpp"

namespace empc::explicit_ {

class ExplicitController;

struct SearchTree {
  Index p = 0;         ///< parameters
  Matrix hyperplanes;  ///< h x p, row j: a_j
  Vector offsets;      ///< h, test a_j' theta <= b_j
  /// Internal node i tests hyperplane node_hyperplane[i]; its children are node_true[i] (test holds)
  /// and node_false[i]. A child c >= 0 is an internal node, c < 0 is leaf -(c + 1). Node 0 is the
  /// root; a tree with no internal node has root_leaf() >= 0.
  std::vector<int> node_hyperplane, node_true, node_false;
  /// Regions to check at each leaf, in order (indices into the controller's regions); empty for a
  /// law leaf.
  std::vector<std::vector<int>> leaf_regions;
  /// Per leaf (or empty: every leaf is a region leaf): for a law leaf, a region whose law the leaf
  /// applies; -1 for a region leaf.
  std::vector<int> leaf_law;
  /// Per leaf (or empty): the rows a law leaf checks, as codes 2 h + s into the hyperplanes: s = 0 is
  /// the test a_h' theta <= b_h, s = 1 the test a_h' theta >= b_h.
  std::vector<std::vector<int>> leaf_checks;
  /// Per leaf (or empty: no lattice leaf): for a lattice leaf, regions with its laws (at least two,
  /// distinct laws, the first being leaf_law); empty for any other leaf.
  std::vector<std::vector<int>> leaf_lattice;
  /// Per leaf (or empty): a lattice leaf's terms, bit j of a term standing for leaf_lattice[leaf][j];
  /// the output is the largest over the terms of the smallest of their laws.
  std::vector<std::vector<unsigned>> leaf_lattice_terms;
  static constexpr int kMaxLatticeLaws = 16;  ///< laws of one lattice leaf at most
  /// The work of a lattice leaf beyond one law, in half-space tests: kLatticeBaseTests, one per extra
  /// law and one per kLatticeEntriesPerTest entries of its terms: the relative costs of those steps
  /// against one half-space test (docs/explicit.md, "Lattice leaves"), rounded up, since a lattice
  /// leaf on the tree's worst path must not make it slower.
  static constexpr long kLatticeBaseTests = 6;
  static constexpr long kLatticeEntriesPerTest = 2;
  static long lattice_extra_tests(std::size_t laws, const std::vector<unsigned>& terms) {
    if (laws <= 1) return 0;
    long entries = 0;
    for (unsigned m : terms)
      for (; m != 0; m &= m - 1) ++entries;
    return kLatticeBaseTests + static_cast<long>(laws) - 1 +
           (entries + kLatticeEntriesPerTest - 1) / kLatticeEntriesPerTest;
  }
  long leaf_extra_tests(Index leaf) const {
    const auto lu = static_cast<std::size_t>(leaf);
    if (!is_law_leaf(leaf) || lu >= leaf_lattice.size()) return 0;
    return lattice_extra_tests(leaf_lattice[lu].size(), leaf_lattice_terms[lu]);
  }
  int single_leaf = -1;  ///< when >= 0, the tree has no internal node and this is the only leaf

  Index n_nodes() const { return static_cast<Index>(node_hyperplane.size()); }
  Index n_leaves() const { return static_cast<Index>(leaf_regions.size()); }
  bool is_law_leaf(Index leaf) const {
    return static_cast<std::size_t>(leaf) < leaf_law.size() && leaf_law[static_cast<std::size_t>(leaf)] >= 0;
  }
  /// Why the tree does not fit a controller of p parameters, n_regions regions and n_output outputs
  /// (sizes, node, child, leaf, law, check and lattice indices out of range, a child numbered before
  /// its parent, which also rules out cycles); empty when it fits. The one check of every tree that is
  /// installed or emitted as C.
  std::string fault(Index p, Index n_regions, Index n_output) const;
  /// Why the lattice fields are malformed for a controller with n_regions regions and n_output
  /// outputs (sizes, a lattice on a non-law leaf, law regions, terms); empty when they are fine.
  std::string lattice_fault(Index n_regions, Index n_output) const;
  /// Per internal node: the hyperplane tests on the path from the root to it, its own included
  /// (children are numbered after their parents, as build_search_tree makes them).
  std::vector<int> node_depths() const;
};

/// What a leaf of the tree checks.
enum class LeafCheck : int {
  automatic = 0,  ///< `boundary` for a complete controller, else `regions`
  regions = 1,    ///< every leaf lists its candidate regions (valid for any set of regions)
  boundary = 2,   ///< law leaves check the feasible set's boundary rows (complete partitions only)
};

struct TreeSettings {
  int max_depth = 100;      ///< a node at this depth becomes a region leaf
  int max_candidates = 40;  ///< splitting hyperplanes estimated per node (those bounding the most law changes)
  int shortlist = 8;        ///< best estimated hyperplanes settled exactly (by LP) per node
  /// Split cost: laws in both children together + balance x laws in the larger child (0: least
  /// duplication, the smallest trees; larger: shallower trees).
  double balance = 4.0;
  /// With region leaves (LeafCheck::regions): a node with at most this many region parts may end as
  /// a region leaf when no hyperplane makes progress (one child would keep all its parts and laws);
  /// larger nodes always split. With law leaves every node splits while a plane divides its parts at
  /// all (at most 16 such splits without progress in a row).
  int max_leaf_regions = 8;
  /// Called about once a second during long builds with the nodes and leaves so far, the nodes
  /// waiting to be split, the seconds since the start and the share of the tree finished: the sum of
  /// 2^-depth over the leaves made, which is 1 for the whole tree (every node has two children).
  std::function<void(long nodes, long leaves, long pending, double seconds, double done)> progress;
  /// Seconds the build may take (0: no limit). Once they have passed, every node not yet built becomes
  /// a region leaf (its regions tried in turn: the answers stay exact, the worst case grows), each of
  /// more than 8 regions then indexed by a box subtree over them (index_region_leaves, box_tree.hpp: 2p
  /// LPs for each region they list, after the limit), and the lattice pass is skipped. The preparation
  /// (a few LPs per region) is not interrupted. TreeReport::timed_out tells.
  double time_limit = 0.0;
  /// Internal nodes the build may make (0: no limit); past them the build ends as at the time limit
  /// (TreeReport::node_limit). Whether a law's tree passes the limit does not depend on the threads or
  /// the clock (the tree in full is the same), the cut tree does.
  long max_nodes = 0;
  /// Threads that build the tree (0: one per hardware thread): subtrees below the top as tasks, one
  /// per thread, and in the top a node's LPs shared among them; the tree does not depend on their
  /// number (docs/explicit.md, "Threads").
  int threads = 0;
  double tolerance = 1e-9;  ///< a region counts as on one side when it crosses the hyperplane by less
  LeafCheck leaf_check = LeafCheck::automatic;
  /// A boundary check that every law leaf below a node makes becomes one test above that node (its
  /// failing side an outside leaf), checked once instead of in every leaf: the same answers and the
  /// same worst case, fewer stored checks.
  bool hoist_checks = true;
  /// A law leaf drops the checks that its cell and its other checks imply (one LP each).
  bool prune_checks = true;
  /// A law leaf whose tests on the path plus checks exceed this (and whose path alone does not) splits
  /// its checks between two children, by the bisector of two of them, while that is judged to leave
  /// each side two checks fewer: a smaller worst case for a few more nodes. 0: off.
  int max_path_tests = 48;
  /// Lattice leaves (one output, law leaves only): a subtree whose output on its cell has a lattice
  /// form (max over terms of min over laws, search_tree.hpp) over at most this many of its laws
  /// (2 .. SearchTree::kMaxLatticeLaws; at most 8 terms) becomes one leaf that evaluates them all,
  /// when its worst path (tests, checks and the extra law evaluations, each counted as one test)
  /// stays within the tree's worst path. Each form is proved by LPs over the leaves' cells. 1: off.
  int max_lattice_laws = 8;
  /// The worst path a lattice leaf may make, in half-space tests; 0: the tree's worst path without
  /// lattice leaves (the worst case stays). Larger: smaller trees for a larger worst case.
  int lattice_path_tests = 0;
  /// Throws empc::Error naming the first setting out of range.
  void validate() const;
};

struct TreeReport {
  long nodes = 0, leaves = 0;      ///< internal nodes, leaves (law + region + outside + lattice leaves)
  long law_leaves = 0;             ///< leaves with one law (boundary checks), lattice leaves not counted
  long region_leaves = 0;          ///< leaves that list regions
  long outside_leaves = 0;         ///< leaves whose cell meets no region
  long laws = 0;                   ///< distinct laws of the controller
  long saturated_regions = 0;      ///< regions whose law is one of the clamps (left to the clamp)
  long planes = 0;                 ///< distinct hyperplanes of the regions' rows
  long law_change_planes = 0;      ///< of which those with a facet across which the law changes
  long lps = 0;                    ///< LPs solved
  long hoisted_tests = 0;          ///< nodes that test a hoisted boundary check (TreeSettings::hoist_checks)
  long checks_removed = 0;         ///< leaf check entries those nodes replace
  long checks_pruned = 0;          ///< leaf checks dropped as implied by the cell and the other checks
  long check_splits = 0;           ///< nodes that split a law leaf's checks (TreeSettings::max_path_tests)
  long lattice_leaves = 0;         ///< lattice leaves (TreeSettings::max_lattice_laws)
  long lattice_nodes_removed = 0;  ///< internal nodes they replace
  long boxed_leaves = 0;           ///< region leaves left by the time limit that got a box subtree
  int depth = 0;
  double seconds = 0.0;
  /// TreeSettings::time_limit was reached: the nodes left became region leaves, those of more than a few
  /// regions indexed by a box subtree (boxed_leaves)
  bool timed_out = false;
  /// TreeSettings::max_nodes was passed: the build ended there as at the time limit (timed_out false)
  bool node_limit = false;
};

/// Builds the binary search tree of `law` (Tondel, Johansen and Bemporad 2003; leaves hold one law
/// rather than one region). The candidate hyperplanes of a node are the facets of its regions across
/// which the law changes, ranked by how many such facets lie on them; each is scored by the distinct
/// laws on either side (TreeSettings::balance), estimated from points inside every region's part of
/// the node's cell, and the best few are settled exactly by LP over those parts.
/// Regions that straddle go to both children. A node becomes a leaf when its regions share one law
/// (a law leaf, see search_tree.hpp; with LeafCheck::regions it lists them), or, listing its regions,
/// at the depth limit or when no hyperplane splits them.
SearchTree build_search_tree(const ExplicitController& law, const TreeSettings& settings = {},
                             TreeReport* report = nullptr);
/// build_search_tree and ExplicitController::set_search_tree in one call.
void install_search_tree(ExplicitController& law, const TreeSettings& settings = {}, TreeReport* report = nullptr);

}  // namespace empc::explicit_
