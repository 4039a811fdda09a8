#pragma once
// Hoisting of the boundary checks that every law leaf of a subtree makes (TreeSettings::hoist_checks):
// a pass over a finished search tree, the builder's last. Internal to the library.
#include "empc/explicit/search_tree.hpp"

namespace empc::explicit_::detail {

struct HoistCounts {
  long tests = 0;           ///< nodes added that test a hoisted check (TreeReport::hoisted_tests)
  long checks_removed = 0;  ///< leaf check entries they replace (TreeReport::checks_removed)
};

/// Boundary checks shared by every law leaf of a subtree (at least 3 of them), tested once above it.
/// The checks of a complete partition's law leaves are facets of the convex feasible set, so failing
/// one anywhere means "outside": the test may sit anywhere on the path. A hoisted check at a node costs
/// the paths below it one test and saves each of their leaves the same check, so the worst case stays,
/// and the stored checks shrink. The node's hyperplane carries the leaf tolerance `tol` in its offset
/// (a'theta <= b + tol, or -a'theta <= -b + tol), so it answers exactly as the leaf check did, in
/// floating point too; its failing side is one outside leaf added for all of them. Nodes are
/// renumbered in preorder (children after parents); leaves keep their numbers.
HoistCounts hoist_checks(SearchTree& tree, double tol);

}  // namespace empc::explicit_::detail
