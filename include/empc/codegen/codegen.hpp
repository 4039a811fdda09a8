#pragma once
// C99 code for embedded targets from an explicit solution and a binary search tree over its
// regions (docs/codegen.md). The generated folder holds `<prefix>.h`, `<prefix>.c`, a
// `CMakeLists.txt` and an example `main.c`: no allocation, no recursion, only standard headers, every
// table `static const` (flash), configurable real and index types, numbers printed so that they read
// back exactly.
//
// Evaluation in C: walk the tree (at most TREE_DEPTH hyperplane tests), then check the leaf's
// candidate regions' half-spaces within <PREFIX>_TOLERANCE and apply the first containing region's
// law; no containing region: <PREFIX>_OUTSIDE, u untouched.
//
// Storage: the hyperplanes of the regions and of the tree are stored once each (rows that are equal
// or opposite after rounding to the real type share one entry), and regions with equal laws share
// one law, so that neighbouring regions do not store their common facet twice.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::codegen {

/// The C type of every number of the generated controller.
enum class RealType { float32, float64 };
/// The C type of the table indices: int8_t .. uint32_t (<stdint.h>) for every table, or `automatic`:
/// each table gets the narrowest of uint8_t, uint16_t, uint32_t that holds its values.
enum class IndexType { int8, int16, int32, uint8, uint16, uint32, automatic };

/// "float" / "double".
std::string_view to_string(RealType t);
/// "int8" .. "uint32".
std::string_view to_string(IndexType t);
/// Parses "float"/"double" (also "float32"/"float64"); throws empc::Error naming the choices.
RealType parse_real_type(std::string_view name);
/// Parses "int8".."uint32" (also "int8_t".."uint32_t"); throws empc::Error naming the choices.
IndexType parse_index_type(std::string_view name);
/// Largest value the index type holds (for `automatic`, that of uint32_t).
std::int64_t index_max(IndexType t);

struct CodegenSettings {
  std::string prefix = "empc_controller";  ///< C identifier: functions <prefix>_..., macros <PREFIX>_...
  RealType real = RealType::float64;
  IndexType index = IndexType::automatic;
  /// Half-space tolerance of the leaf check (the <PREFIX>_TOLERANCE macro); negative: the
  /// controller's tolerance (1e-9) for double, 1e-5 for float (a few float ulps of the offsets, so
  /// that shared facets leave no gap).
  double tolerance = -1.0;
  std::string source = "<memory>";  ///< what the code is generated from, for the banner
  /// How the law came from its solution, for the banner (e.g. "a solution of 1181 regions, the
  /// point-symmetric half stored"); empty: the law is the solution's.
  std::string provenance;
  std::vector<std::string> parameter_names, output_names;  ///< optional, for comments
};

/// Sizes of the generated tables.
struct CodegenReport {
  Index n_parameter = 0, n_output = 0;
  Index n_regions = 0;         ///< regions in the tables (<PREFIX>_N_REGIONS): the law's kept and pseudo-regions
  Index n_law_regions = 0;     ///< regions of the law given to generate_c
  Index n_kept_regions = 0;    ///< of those, the regions the tables hold (the rest: inside law leaves)
  Index n_pseudo_regions = 0;  ///< pseudo-regions of law leaves (their boundary checks)
  Index n_region_rows = 0;     ///< half-space references of all regions (sum of their rows)
  Index n_hyperplanes = 0;     ///< distinct hyperplanes stored (regions' rows and tree tests)
  Index n_laws = 0;            ///< distinct laws stored
  Index n_nodes = 0, n_leaves = 0, n_leaf_entries = 0;  ///< leaves: distinct leaf lists stored
  Index tree_depth = 0;                                 ///< hyperplane tests on the longest root-to-leaf path
  Index max_leaf_regions = 0;
  Index n_lattice_regions = 0;  ///< pseudo-regions of lattice leaves (several laws, a max-min)
  std::size_t table_bytes = 0;  ///< bytes of all static const tables (sizeof real / index)
};

struct GeneratedCode {
  std::string prefix;
  std::string header, source, cmake, example_main;  ///< <prefix>.h, <prefix>.c, CMakeLists.txt, main.c
  CodegenReport stats;
};

/// Generates the controller for `law` located with `tree` (a tree for this controller, e.g. from
/// explicit_::build_search_tree, or sequential_tree). When the controller clamps its output
/// (set_output_bounds), so does the generated code. Throws empc::Error on misuse: an invalid prefix,
/// a tree that does not match the controller (sizes, indices out of range, a cycle), non-finite
/// numbers (or finite doubles that overflow float), or an index type too small for a table's count.
GeneratedCode generate_c(const explicit_::ExplicitController& law, const explicit_::SearchTree& tree,
                         const CodegenSettings& options = {});
/// With the controller's installed tree, or sequential search when it has none.
GeneratedCode generate_c(const explicit_::ExplicitController& law, const CodegenSettings& options = {});
/// For the law z.head(n_output) of `solution` (its parameter names go into the comments).
GeneratedCode generate_c(const mpqp::ExplicitSolution& solution, Index n_output, const explicit_::SearchTree& tree,
                         const CodegenSettings& options = {});

/// Writes the four files into `folder` (created when missing), each atomically. Returns their paths.
std::vector<std::string> write_generated(const std::string& folder, const GeneratedCode& code);

/// The tree without internal nodes: one leaf listing every region in order (sequential search).
explicit_::SearchTree sequential_tree(Index n_regions, Index n_parameter);

/// Shortest text that reads back as exactly `x` in C: a double literal ("0.1", "1.0", "-2.5e-07"),
/// or with `as_float`, the shortest text of the float nearest to x with an `f` suffix ("0.1f").
/// Throws empc::Error for non-finite values and doubles outside float's range.
std::string c_literal(double x, bool as_float);

}  // namespace empc::codegen
