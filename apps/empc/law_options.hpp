#pragma once
// What `empc codegen` and `empc bench` do to a solution before they emit or time it, with the same
// options and defaults in both, so that `bench` times what `codegen` emits: the MPC's clamps, merging
// (--merge), the point-symmetric half (--symmetry) and the search tree (--tree-method, --lattice-laws,
// --max-path-tests, --time-limit), with a progress line and its estimate of the time left.
#include <CLI/CLI.hpp>

#include <string>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "empc/explicit/solution_file.hpp"

namespace empc::cli {

struct LawOptions {
  int max_path_tests = explicit_::TreeSettings{}.max_path_tests;
  int lattice_laws = explicit_::TreeSettings{}.max_lattice_laws;
  std::string symmetry = "auto";
  bool merge = false;
  double time_limit = 0.0;  ///< of the tree's build [s], 0: none
  /// "hyperplanes" (build_search_tree), "boxes" (build_box_tree: region leaves over bounding boxes, for
  /// laws too large or with too many distinct laws for the other) or "auto" (boxes for laws of more than
  /// explicit_::kBoxTreeRegions regions, else hyperplanes of at most explicit_::kHyperplaneTreeNodes nodes)
  std::string tree_method = "auto";
};

/// Registers the options of LawOptions on `sub`.
void add_law_options(CLI::App* sub, LawOptions& o);
/// Throws empc::Error naming the first option out of range.
void check_law_options(const LawOptions& o);

/// The law of a solution as codegen emits it and bench times it.
struct PreparedLaw {
  explicit_::ExplicitController law;  ///< merged and halved as asked, with its tree when one was built
  /// The law before halving (merged when asked), what the half answers for; kept with `keep_whole` only.
  explicit_::ExplicitController whole;
  Index solution_regions = 0, merged_regions = 0;
  std::string halved;  ///< what the symmetry option did ("" : the whole law)
  explicit_::TreeReport tree;
  std::string tree_method;  ///< the tree built: "hyperplanes" or "boxes" (auto resolved)
  bool tree_built = false;
  double tree_seconds = 0.0;
};

/// Prepares the law of `file` (read from `path`; the options checked before by check_law_options) and
/// builds its search tree when `build_tree`. A tree cut short by --time-limit is reported on stderr (its
/// nodes left are region leaves: exact, slower in the worst case).
PreparedLaw prepare_law(const explicit_::SolutionFile& file, const std::string& path, const LawOptions& o,
                        bool build_tree, bool keep_whole = false);

}  // namespace empc::cli
