#pragma once
// Lattice leaves (TreeSettings::max_lattice_laws, search_tree.hpp): a pass over a finished search tree
// of law leaves that replaces a subtree by one leaf evaluating a max-min of its laws. Internal to the
// library.
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "explicit/tree_builder.hpp"

namespace empc::explicit_::detail {

struct LatticeCounts {
  long leaves = 0;         ///< lattice leaves made (TreeReport::lattice_leaves)
  long nodes_removed = 0;  ///< internal nodes they replace (TreeReport::lattice_nodes_removed)
  long lps = 0;            ///< LPs solved
};

/// Replaces the highest subtrees of `tree` whose output has a lattice form over at most `max_laws` of
/// their laws by one leaf each, when the leaf's worst path stays within `path_tests` half-space tests
/// (0: the worst path of `tree` as it is). A tree of `law` with law leaves (a complete controller,
/// one output); `law_of_region` numbers the distinct laws (regions with the same law share a number),
/// `limits` are the law's output limits (clamps and OutputLimit), which the clamped output obeys.
/// Leaves are renumbered, hyperplanes that no node tests and no leaf checks any more are dropped; with
/// no lattice leaf made, leaf_lattice and leaf_lattice_terms stay empty. Does nothing for max_laws < 2,
/// a law of several outputs or a tree without internal node. The LPs run on `pool`'s threads (when
/// given) where they can; the result does not depend on their number. `leaf_points` (p values a leaf,
/// NaN for none) gives a point of each leaf's cell, where its LPs start.
///
/// With one output u, clamps lo(theta) <= u <= hi(theta) (lo the largest lower limit, hi the
/// smallest upper one) and g_j = clamp(L_j): on a subtree whose law leaves c (law L_c, cell C_c,
/// checks; the output there is g_c) satisfy the lattice form, its output is max over terms T of min
/// over j in T of g_j, i.e. clamp of the same max-min of the L_j (clamp is monotone). The term of leaf
/// c is I_c = {c} and every j with g_j >= g_c on C_c within its checks; the terms are the minimal I_c;
/// the form holds when every term has, for every leaf c, a law with g_j <= g_c there (then the term
/// I_c, or a subset of it, equals g_c and no term exceeds it). Each such relation is one LP: g_j >
/// g_c somewhere needs L_j > L_c, L_c < hi and L_j > lo at one point, so the largest t with
/// L_j - L_c >= t, hi_k - L_c >= t for every upper limit k and L_j - lo_k >= t for every lower one must
/// be <= tol (or the polytope empty). The leaf's checks are the union of those below: every check is
/// a boundary row, whose half-space holds on every region (the builder proves it, find_feasible_rows),
/// valid for all of the cell.
LatticeCounts make_lattice_leaves(SearchTree& tree, const ExplicitController& law,
                                  const std::vector<int>& law_of_region, const std::vector<Limit>& limits, int max_laws,
                                  int path_tests, mpqp::WorkPool* pool = nullptr,
                                  const std::vector<double>* leaf_points = nullptr);

}  // namespace empc::explicit_::detail
