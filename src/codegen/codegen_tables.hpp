#pragma once
// The tables of a generated law (internal): every number the writers of <prefix>.h, <prefix>.c and
// main.c print, collected and checked once by make_tables (docs/codegen.md, "Tables and storage").
// Reals are already rounded to the target's real type; index tables carry the C type they are
// declared with.
#include <cstdint>
#include <string>
#include <vector>

#include "empc/codegen/codegen.hpp"

namespace empc::codegen {

/// One index table of <prefix>.c: `static const <type> <prefix>_<name>[] = {values}`.
struct IndexTable {
  std::string name;
  std::vector<std::int64_t> values;
  IndexType type = IndexType::int32;  ///< with IndexType::automatic, the narrowest type that holds the values
};

struct CodegenTables {
  Index n_parameter = 0, n_output = 0;
  Index n_law_regions = 0;  ///< regions of the law
  Index n_regions = 0;      ///< regions of the tables: kept regions and pseudo-regions
  Index n_pseudo_regions = 0;
  Index n_law_leaves = 0;
  Index n_nodes = 0;
  Index n_leaves = 0;  ///< distinct leaf lists stored
  Index n_leaf_entries = 0;
  Index max_leaf_regions = 0;
  Index tree_depth = 0;
  Index max_lattice_laws = 1;  ///< laws of the largest lattice region (1 without lattice leaves)
  Index root_leaf = -1;        ///< without internal nodes: the stored leaf that lists the candidates

  bool has_law_leaves = false;
  bool lattice = false;   ///< some region applies a max-min of several laws
  bool direct = false;    ///< a leaf child names its region: no leaf tables
  bool mirrored = false;  ///< the tables hold the half mirror'param <= 0 of an odd law
  bool clamp = false;     ///< the output is clamped to [out_min, out_max]

  double tolerance = 0.0;  ///< <PREFIX>_TOLERANCE

  std::vector<std::vector<double>> hyperplanes;  ///< distinct rows [a' b]
  std::vector<std::vector<double>> laws;         ///< distinct laws [K k], row-major, q (p + 1) each
  std::vector<double> mirror;                    ///< with `mirrored`
  std::vector<double> out_min, out_max;          ///< with `clamp`
  std::vector<std::vector<double>> limits;       ///< affine output limits [a' b]
  std::vector<double> example_param;             ///< main.c's parameter: the Chebyshev centre of region 0

  IndexTable node_test{"node_test", {}}, node_true{"node_true", {}}, node_false{"node_false", {}};
  IndexTable leaf_start{"leaf_start", {}}, leaf_regions{"leaf_regions", {}};
  IndexTable region_start{"region_start", {}}, region_rows{"region_rows", {}};
  IndexTable region_law{"region_law", {}}, law_list{"law_list", {}}, region_term{"region_term", {}},
      term_mask{"term_mask", {}};
  IndexTable limit_output{"limit_output", {}}, limit_upper{"limit_upper", {}};
  IndexType index_type = IndexType::uint8;  ///< the <prefix>_index typedef: the chosen type, or the widest table's

  CodegenReport report;

  /// The index tables <prefix>.c declares, in its order (those of the features the law uses).
  std::vector<IndexTable CodegenTables::*> index_tables() const;
};

/// Collects the tables of `law` located with `tree` for `settings` (its real and index types and
/// tolerance). Throws empc::Error on misuse: an empty law, a tree that does not match it, non-finite
/// numbers (or doubles outside float's range for float), an index type too small for a table.
CodegenTables make_tables(const explicit_::ExplicitController& law, const explicit_::SearchTree& tree,
                          const CodegenSettings& settings);

}  // namespace empc::codegen
