// <prefix>.c of a generated law: the tables, then the fixed evaluation (src/codegen/c/evaluator.c,
// embedded at build time as kEvaluatorC) specialised for the law's features.
#include <fmt/format.h>

#include <algorithm>

#include "codegen/c_names.hpp"
#include "codegen/c_template.hpp"
#include "codegen/codegen_writers.hpp"
#include "codegen/evaluator_c.hpp"

namespace empc::codegen {

namespace source_detail {

using writer_text::append_wrapped;
using writer_text::row_items;

// The comment above an index table.
std::string index_comment(const CodegenTables& t, const std::string& name) {
  if (name == "node_test") return "hyperplane code (2 h + negated) tested by each node";
  if (name == "node_true")
    return t.direct ? "child when the test holds (< N_NODES: node, else the region child - N_NODES; "
                      "N_NODES + N_REGIONS: outside)"
                    : "child when the test holds (< N_NODES: node, else leaf - N_NODES)";
  if (name == "node_false") return "child when the test fails";
  if (name == "leaf_start") return "leaf l lists leaf_regions[leaf_start[l] .. leaf_start[l + 1] - 1]";
  if (name == "leaf_regions") return "candidate regions of the leaves, checked in order";
  if (name == "region_start") return "region r has the rows region_rows[region_start[r] .. region_start[r + 1] - 1]";
  if (name == "region_rows") return "hyperplane code (2 h + negated) of each region row";
  if (name == "region_law")
    return t.lattice ? "region r applies the laws law_list[region_law[r] .. region_law[r + 1] - 1]"
                     : "law of each region";
  if (name == "law_list") return "laws of the regions";
  if (name == "region_term")
    return "region r has the lattice terms term_mask[region_term[r] .. region_term[r + 1] - 1]";
  if (name == "term_mask")
    return "lattice term: bit i stands for the region's law i; the output is the largest over the terms of the "
           "smallest of their laws (no term: the one law)";
  if (name == "limit_output") return "output that each limit applies to";
  if (name == "limit_upper") return "1: output <= a'param + b, 0: output >= a'param + b";
  return name;
}

// The hyperplanes and the laws.
std::string real_tables(const CodegenTables& t, const CodegenSettings& settings, const std::string& P) {
  const std::string& prefix = settings.prefix;
  const std::string real_t = prefix + "_real";
  const bool as_float = settings.real == RealType::float32;
  std::string c = fmt::format(
      "/* Hyperplanes [a' b], each stored once; code 2 h means a'param <= b, 2 h + 1 means -a'param <= -b. "
      "*/\nstatic const {} {}_hyperplane[{}][{}_N_PARAMETER + 1] = {{\n",
      real_t, prefix, std::max<std::size_t>(t.hyperplanes.size(), 1), P);
  if (t.hyperplanes.empty())
    append_wrapped(
        c,
        row_items(std::vector<double>(static_cast<std::size_t>(t.n_parameter + 1), 0.0), "", " /* unused */", as_float),
        "  ");
  for (std::size_t r = 0; r < t.hyperplanes.size(); ++r)
    append_wrapped(c, row_items(t.hyperplanes[r], "", r + 1 < t.hyperplanes.size() ? "," : "", as_float), "  ");
  c += "};\n\n";
  c += fmt::format(
      "/* Laws [K k] (one row per output): u = K param + k. */\nstatic const {} {}_law[{}][{}_N_OUTPUT]"
      "[{}_N_PARAMETER + 1] = {{\n",
      real_t, prefix, t.laws.size(), P, P);
  const Index p = t.n_parameter, q = t.n_output;
  for (std::size_t l = 0; l < t.laws.size(); ++l) {
    const auto& coeffs = t.laws[l];
    std::vector<std::string> items;
    for (Index i = 0; i < q; ++i) {
      const std::vector<double> row(coeffs.begin() + i * (p + 1), coeffs.begin() + (i + 1) * (p + 1));
      const std::string close = i + 1 < q ? "," : (l + 1 < t.laws.size() ? "}," : "}");
      auto part = row_items(row, i == 0 ? "{" : "", close, as_float);
      items.insert(items.end(), part.begin(), part.end());
    }
    append_wrapped(c, items, "  ");
  }
  c += "};\n\n";
  return c;
}

// The mirror, the output bounds and the affine limits, of the laws that have them.
std::string output_tables(const CodegenTables& t, const CodegenSettings& settings, const std::string& P) {
  const std::string& prefix = settings.prefix;
  const std::string real_t = prefix + "_real";
  const bool as_float = settings.real == RealType::float32;
  std::string c;
  if (t.mirrored) {
    c += fmt::format(
        "/* Point symmetry: a parameter with mirror'param > 0 is located and evaluated at -param (in the\n"
        "   stored half) and the output negated. */\nstatic const {} {}_mirror[{}_N_PARAMETER] = ",
        real_t, prefix, P);
    append_wrapped(c, row_items(t.mirror, "", ";", as_float), "");
    c += "\n";
  }
  if (t.clamp) {
    c += fmt::format(
        "/* The law's output is clamped to [out_min, out_max]. */\nstatic const {} {}_out_min[{}_N_OUTPUT] = ", real_t,
        prefix, P);
    append_wrapped(c, row_items(t.out_min, "", ";", as_float), "");
    c += fmt::format("static const {} {}_out_max[{}_N_OUTPUT] = ", real_t, prefix, P);
    append_wrapped(c, row_items(t.out_max, "", ";", as_float), "");
    c += "\n";
  }
  if (!t.limits.empty()) {
    c += fmt::format(
        "/* Affine limits [a' b] of the output (e.g. move-rate bounds), applied after the law. */\n"
        "static const {} {}_limit[{}][{}_N_PARAMETER + 1] = {{\n",
        real_t, prefix, t.limits.size(), P);
    for (std::size_t k = 0; k < t.limits.size(); ++k)
      append_wrapped(c, row_items(t.limits[k], "", k + 1 < t.limits.size() ? "," : "", as_float), "  ");
    c += "};\n\n";
  }
  return c;
}

// The index tables, each with its own type (automatic) or <prefix>_index.
std::string index_tables(const CodegenTables& t, const CodegenSettings& settings) {
  const std::string& prefix = settings.prefix;
  std::string c;
  for (IndexTable CodegenTables::*m : t.index_tables()) {
    const IndexTable& table = t.*m;
    const std::string type =
        settings.index == IndexType::automatic ? fmt::format("{}_t", to_string(table.type)) : prefix + "_index";
    c += fmt::format("/* {} */\nstatic const {} {}_{}[{}] = {{\n", index_comment(t, table.name), type, prefix,
                     table.name, std::max<std::size_t>(table.values.size(), 1));
    std::vector<std::string> items;
    for (std::size_t k = 0; k < table.values.size(); ++k)
      items.push_back(std::to_string(table.values[k]) + (k + 1 < table.values.size() ? "," : ""));
    if (items.empty()) items.push_back("0 /* unused */");
    append_wrapped(c, items, "  ");
    c += "};\n\n";
  }
  return c;
}

// The evaluation: the code of the features this law uses.
std::string evaluation(const CodegenTables& t, const std::string& prefix, const std::string& P) {
  const std::map<std::string, bool> features = {{"EMPC_TREE", t.n_nodes > 0},  {"EMPC_DIRECT", t.direct},
                                                {"EMPC_MIRRORED", t.mirrored}, {"EMPC_LATTICE", t.lattice},
                                                {"EMPC_CLAMP", t.clamp},       {"EMPC_LIMITS", !t.limits.empty()}};
  const std::map<std::string, std::string> values = {{"EMPC_ROOT_LEAF", std::to_string(t.root_leaf)},
                                                     {"EMPC_N_LIMITS", std::to_string(t.limits.size())}};
  return specialise_c_template(kEvaluatorC, features, values, prefix, P);
}

}  // namespace source_detail

std::string write_source(const CodegenTables& t, const CodegenSettings& settings) {
  const std::string P = detail::upper_case(settings.prefix);
  std::string c = writer_text::banner(t, settings);
  c += fmt::format("#include \"{}.h\"\n\n", settings.prefix);
  c += source_detail::real_tables(t, settings, P);
  c += source_detail::output_tables(t, settings, P);
  c += source_detail::index_tables(t, settings);
  c += source_detail::evaluation(t, settings.prefix, P);
  return c;
}

}  // namespace empc::codegen
