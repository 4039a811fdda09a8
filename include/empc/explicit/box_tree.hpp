#pragma once
// A search tree over the regions' bounding boxes (Christophersen, Kvasnica, Jones and Morari,
// "Efficient evaluation of piecewise control laws defined over a large number of polyhedra", ECC
// 2007): each internal node tests one coordinate against a threshold, theta_j <= v, and each leaf lists
// the regions whose box meets its cell, checked in order of their index. It is built from 2p LPs a
// region (its box) and sorting, without an LP per split, so it scales to laws of many regions and many
// distinct laws, where the hyperplane tree (search_tree.hpp) splits law by law; its worst case (the
// largest leaf's rows) is larger. The result is a SearchTree of region leaves only, installed and
// emitted as C like any other, and it answers exactly as the sequential search does: a region that
// holds a parameter (within the controller's tolerance) is listed in the leaf the parameter reaches,
// and the leaf tries its regions in the sequential search's order.
#include <functional>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"

namespace empc::explicit_ {

struct BoxTreeSettings {
  int leaf_regions = 8;  ///< a node of at most this many regions is a leaf
  int max_depth = 60;    ///< a node at this depth is a leaf
  /// A split must leave each child at most this share of the node's regions; otherwise the node is a
  /// leaf (boxes that overlap too much to be told apart by a coordinate).
  double max_child_share = 0.9;
  int threads = 0;  ///< threads for the boxes' LPs (0: one per hardware thread)
  /// Called about once a second while the boxes are computed (most of the build) with the regions boxed
  /// so far, their number in all and the seconds since the boxes began; from one thread.
  std::function<void(long boxed, long regions, double seconds)> progress;
  /// Throws empc::Error naming the first setting out of range.
  void validate() const;
};

/// Laws of more regions than this get the box tree from `--tree-method auto`, the default of `empc codegen`
/// and `empc bench` (prefer_box_tree); fewer, the hyperplane tree. Above it, laws of many distinct laws
/// (an mpQP's) make hyperplane trees that take minutes to hours and outgrow any target's flash, where the
/// box tree builds in about 35 s per 10^5 regions (docs/benchmarks.md, "Box trees").
constexpr Index kBoxTreeRegions = 20000;
/// Below kBoxTreeRegions, `--tree-method auto` builds the hyperplane tree with at most this many internal
/// nodes (TreeSettings::max_nodes; the nodes left then become region leaves, as at the time limit): a
/// tree of 10^6 nodes holds tens of MB of tables, and some laws of a few hundred regions need millions.
constexpr long kHyperplaneTreeNodes = 1000000;
/// Whether `law` (the law the tree is for: the point-symmetric half when halved) has more than
/// kBoxTreeRegions regions.
inline bool prefer_box_tree(const ExplicitController& law) { return law.n_regions() > kBoxTreeRegions; }

/// The box tree of `law` (its stored regions; a point-symmetric controller maps theta first, as for any
/// tree). The report counts nodes, leaves, region leaves, outside leaves (cells that meet no box), LPs,
/// the depth and the seconds.
SearchTree build_box_tree(const ExplicitController& law, const BoxTreeSettings& settings = {},
                          TreeReport* report = nullptr);

/// Replaces every region leaf of `tree` (a tree of `law`) that lists more than settings.leaf_regions
/// regions by a box tree over those regions, built as build_box_tree builds one over all of them. Each new
/// leaf lists the regions in the old leaf's order whose box meets its cell, so the tree answers as before
/// (the first listed region that holds the parameter), with fewer tests where the boxes separate the
/// regions. What a hyperplane tree cut short by its time limit falls back to (TreeSettings::time_limit).
/// Adds the boxes' LPs to *lps when given; returns the number of leaves replaced.
long index_region_leaves(SearchTree& tree, const ExplicitController& law, const BoxTreeSettings& settings = {},
                         long* lps = nullptr);

}  // namespace empc::explicit_
