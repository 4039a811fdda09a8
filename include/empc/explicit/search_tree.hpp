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
#include <string>
#include <vector>

#include "empc/core/types.hpp"

namespace empc::explicit_ {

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
  /// law and one per kLatticeEntriesPerTest entries of its terms. Measured on FJ-5 (about 2.5 ns a
  /// test; a lattice leaf about 9 ns more, an extra law 1.7 ns, a term entry 0.75 ns) and rounded up,
  /// since a lattice leaf on the tree's worst path must not make it slower.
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
  /// Why the lattice fields are malformed for a controller with n_regions regions and n_output
  /// outputs (sizes, a lattice on a non-law leaf, law regions, terms); empty when they are fine.
  std::string lattice_fault(Index n_regions, Index n_output) const;
  /// Per internal node: the hyperplane tests on the path from the root to it, its own included
  /// (children are numbered after their parents, as build_search_tree makes them).
  std::vector<int> node_depths() const;
};

}  // namespace empc::explicit_
