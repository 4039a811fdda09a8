#include "law_options.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>

#include "command.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/box_tree.hpp"
#include "empc/explicit/merge.hpp"

namespace empc::cli {

void add_law_options(CLI::App* sub, LawOptions& o) {
  sub->add_option("--lattice-laws", o.lattice_laws,
                  "Tree leaves that stand for a subtree as a max-min of at most this many laws (one output; 1: "
                  "off, at most 16)")
      ->capture_default_str();
  sub->add_option("--max-path-tests", o.max_path_tests,
                  "Split the checks of tree leaves whose path makes more half-space tests than this (0: off)")
      ->capture_default_str();
  sub->add_flag("--merge", o.merge, "Merge regions with equal (clamped) laws first");
  sub->add_option("--symmetry", o.symmetry,
                  "Point symmetry u(-theta) = -u(theta): auto (store one half when the law has it), on (required), "
                  "off")
      ->capture_default_str();
  sub->add_option("--tree-method", o.tree_method,
                  fmt::format("Search tree: hyperplanes (leaves of one law, the smallest worst case), boxes (region "
                              "leaves over the regions' bounding boxes: 2p LPs a region, for large laws of many "
                              "distinct laws) or auto (boxes above {} regions, else hyperplanes of at most {} "
                              "nodes, the nodes left then region leaves as at the time limit)",
                              explicit_::kBoxTreeRegions, explicit_::kHyperplaneTreeNodes))
      ->capture_default_str();
  sub->add_option("--time-limit", o.time_limit,
                  "Seconds the search tree's build may take (0: none); then the nodes left become region leaves, "
                  "indexed by box subtrees over their regions (exact answers, a larger worst case)")
      ->capture_default_str();
}

void check_law_options(const LawOptions& o) {
  if (o.tree_method != "hyperplanes" && o.tree_method != "boxes" && o.tree_method != "auto")
    throw Error(fmt::format("--tree-method: expected hyperplanes, boxes or auto, got '{}'", o.tree_method));
  if (o.lattice_laws < 1 || o.lattice_laws > explicit_::SearchTree::kMaxLatticeLaws)
    throw Error(fmt::format("--lattice-laws: expected 1 (off) to {}, got {}", explicit_::SearchTree::kMaxLatticeLaws,
                            o.lattice_laws));
  if (o.max_path_tests < 0)
    throw Error(fmt::format("--max-path-tests: expected 0 (off) or a positive count, got {}", o.max_path_tests));
  if (!(o.time_limit >= 0) || !std::isfinite(o.time_limit))
    throw Error(fmt::format("--time-limit: expected 0 (none) or a positive number of seconds, got {}", o.time_limit));
}

PreparedLaw prepare_law(const explicit_::SolutionFile& file, const std::string& path, const LawOptions& o,
                        bool build_tree, bool keep_whole) {
  PreparedLaw r;
  r.law = explicit_::ExplicitController(file.solution, file.n_output);
  explicit_::install_mpc_limits(file, r.law);  // exact clamps: smaller trees
  r.solution_regions = r.law.n_regions();
  if (o.merge) {
    explicit_::MergeSettings ms;
    if (file.u_min.size() == r.law.n_output() && file.u_max.size() == r.law.n_output() && file.u_min.allFinite() &&
        file.u_max.allFinite()) {
      ms.clip = true;
      ms.out_min = file.u_min;
      ms.out_max = file.u_max;
    }
    r.law = explicit_::merge_regions(r.law, ms);
  }
  r.merged_regions = r.law.n_regions();
  if (keep_whole) r.whole = r.law;
  r.halved = apply_symmetry_option(o.symmetry, path, r.law);  // an odd law: one half, theta mirrored online
  if (!build_tree) return r;
  bool shown = false;
  explicit_::TreeSettings ts;
  ts.max_path_tests = o.max_path_tests;
  ts.max_lattice_laws = o.lattice_laws;
  ts.time_limit = o.time_limit;
  ts.progress = [&](long n, long l, long pending, double t, double done) {
    shown = true;
    tree_progress_line(n, l, pending, t, done);
  };
  r.tree_method = o.tree_method;
  if (o.tree_method == "auto") {
    r.tree_method = explicit_::prefer_box_tree(r.law) ? "boxes" : "hyperplanes";
    if (r.tree_method == "boxes")
      std::fprintf(stderr,
                   "empc: %ld regions (more than %ld): the box tree (--tree-method auto; --tree-method hyperplanes "
                   "for the hyperplane tree, slower to build and of a smaller worst case)\n",
                   static_cast<long>(r.law.n_regions()), static_cast<long>(explicit_::kBoxTreeRegions));
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (r.tree_method == "hyperplanes") {
    if (o.tree_method == "auto") ts.max_nodes = explicit_::kHyperplaneTreeNodes;
    r.law.set_search_tree(explicit_::build_search_tree(r.law, ts, &r.tree));
    if (shown && ::isatty(2)) std::fputc('\n', stderr);
  } else {
    explicit_::BoxTreeSettings bs;
    bs.progress = [&](long boxed, long regions, double t) {
      shown = true;
      box_progress_line(boxed, regions, t);
    };
    r.law.set_search_tree(explicit_::build_box_tree(r.law, bs, &r.tree));
    if (shown && ::isatty(2)) std::fputc('\n', stderr);
  }
  r.tree_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.tree_built = true;
  if (r.tree.node_limit)
    std::fprintf(stderr,
                 "empc: warning: the hyperplane tree passed %ld nodes (--tree-method auto): its unfinished nodes are "
                 "region leaves (%ld of %ld leaves; %ld of them indexed by box subtrees; exact, a larger worst case; "
                 "--tree-method hyperplanes builds it in full)\n",
                 explicit_::kHyperplaneTreeNodes, r.tree.region_leaves, r.tree.leaves, r.tree.boxed_leaves);
  if (r.tree.timed_out)
    std::fprintf(stderr,
                 "empc: warning: the search tree reached --time-limit %g s: its unfinished nodes are region leaves "
                 "(%ld of %ld leaves; %ld of them indexed by box subtrees; exact, a larger worst case)\n",
                 o.time_limit, r.tree.region_leaves, r.tree.leaves, r.tree.boxed_leaves);
  return r;
}

}  // namespace empc::cli
