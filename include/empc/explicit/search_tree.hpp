#pragma once
// Binary search tree over the regions' hyperplanes for point location (Tondel, Johansen and
// Bemporad, "Evaluation of piecewise affine control via binary search tree", Automatica 2003).
// Each internal node tests one hyperplane a'theta <= b and branches. A leaf is one of
//   * a law leaf: every region that meets the leaf's cell has the same law, so the leaf stores that
//     law (as a representative region) and the few rows of the feasible set's boundary that cross its
//     cell; a parameter that reaches the leaf and satisfies them lies in the feasible set and gets
//     the law (valid only for a complete partition, whose union is the convex feasible set);
//   * a region leaf: the regions that may hold the parameters reaching it, checked in order (the
//     leaf check), the first containing one giving the law; none: outside the feasible set.
//
// The layout is flat so that it can be walked without recursion or allocation, and emitted as C
// tables as it is.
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
  int single_leaf = -1;  ///< when >= 0, the tree has no internal node and this is the only leaf

  Index n_nodes() const { return static_cast<Index>(node_hyperplane.size()); }
  Index n_leaves() const { return static_cast<Index>(leaf_regions.size()); }
  bool is_law_leaf(Index leaf) const {
    return static_cast<std::size_t>(leaf) < leaf_law.size() && leaf_law[static_cast<std::size_t>(leaf)] >= 0;
  }
  /// Per internal node: the hyperplane tests on the path from the root to it, its own included
  /// (children are numbered after their parents, as build_search_tree makes them).
  std::vector<int> node_depths() const;
};

}  // namespace empc::explicit_
