// <prefix>.h of a generated law.
#include <fmt/format.h>

#include "codegen/c_names.hpp"
#include "codegen/codegen_writers.hpp"

namespace empc::codegen {

namespace header_detail {

std::string parameter_name(const CodegenSettings& settings, Index j) {
  return j < static_cast<Index>(settings.parameter_names.size()) ? settings.parameter_names[static_cast<std::size_t>(j)]
                                                                 : fmt::format("param{}", j + 1);
}

std::string output_name(const CodegenSettings& settings, Index i) {
  return i < static_cast<Index>(settings.output_names.size()) ? settings.output_names[static_cast<std::size_t>(i)]
                                                              : fmt::format("u{}", i + 1);
}

// `/* param = [names], u = [names] */`
std::string names_comment(const CodegenTables& t, const CodegenSettings& settings) {
  using writer_text::comment_safe;
  std::string h = "/* param = [";
  for (Index j = 0; j < t.n_parameter; ++j) h += (j ? ", " : "") + comment_safe(parameter_name(settings, j));
  h += "], u = [";
  for (Index i = 0; i < t.n_output; ++i) h += (i ? ", " : "") + comment_safe(output_name(settings, i));
  h += "] */\n";
  return h;
}

// The size macros and the point-symmetry flag.
std::string size_macros(const CodegenTables& t, const std::string& P) {
  const std::string region_note =
      t.has_law_leaves
          ? fmt::format(" /* in the tables: {} of the law's {} regions and {} pseudo-regions for the {} law leaves */",
                        t.n_regions - t.n_pseudo_regions, t.n_law_regions, t.n_pseudo_regions, t.n_law_leaves)
          : fmt::format(" /* in the tables: every region of the law */");
  std::string h;
  h += fmt::format("#define {}_N_PARAMETER {}\n", P, t.n_parameter);
  h += fmt::format("#define {}_N_OUTPUT {}\n", P, t.n_output);
  h += fmt::format("#define {}_N_REGIONS {}{}\n", P, t.n_regions, region_note);
  h += fmt::format("#define {}_N_LAWS {} /* distinct laws */\n", P, t.laws.size());
  h += fmt::format("#define {}_N_HYPERPLANES {} /* distinct hyperplanes (regions and tree) */\n", P,
                   t.hyperplanes.size());
  h += fmt::format("#define {}_N_REGION_ROWS {} /* half-spaces of all regions */\n", P, t.region_rows.values.size());
  h += fmt::format("#define {}_N_NODES {} /* internal tree nodes */\n", P, t.n_nodes);
  h +=
      fmt::format("#define {}_N_LEAVES {} /* distinct leaves (cells with the same list share one) */\n", P, t.n_leaves);
  h += fmt::format("#define {}_TREE_DEPTH {} /* hyperplane tests on the longest path */\n", P, t.tree_depth);
  h += fmt::format("#define {}_MAX_LEAF_REGIONS {} /* candidate regions of the largest leaf */\n", P,
                   t.max_leaf_regions);
  if (t.lattice)
    h += fmt::format("#define {}_MAX_LATTICE_LAWS {} /* laws of the largest lattice leaf */\n", P, t.max_lattice_laws);
  h += fmt::format(
      "#define {}_POINT_SYMMETRIC {}{}\n\n", P, t.mirrored ? 1 : 0,
      t.mirrored ? " /* the tables hold the half mirror'param <= 0 of an odd law u(-param) = -u(param) */" : "");
  return h;
}

}  // namespace header_detail

std::string write_header(const CodegenTables& t, const CodegenSettings& settings) {
  const std::string& prefix = settings.prefix;
  const std::string P = detail::upper_case(prefix);
  const std::string real_t = prefix + "_real", index_t = prefix + "_index";
  std::string h = writer_text::banner(t, settings);
  h += fmt::format("#ifndef {0}_H\n#define {0}_H\n\n", P);
  h += "/* Explicit MPC law: piecewise affine in the parameter param, located by a binary search tree whose\n"
       "   leaves list candidate regions; see the empc documentation, docs/codegen.md. */\n";
  h += "#include <stdint.h>\n\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n";
  h += header_detail::names_comment(t, settings);
  h += header_detail::size_macros(t, P);
  h += fmt::format(
      "/* Status of {}_evaluate. */\n#define {}_FOUND 0\n#define {}_OUTSIDE 1 /* param is in no region: "
      "outside the feasible set; u is left untouched */\n\n",
      prefix, P, P);
  h += fmt::format("typedef {} {};\ntypedef {}_t {};{}\n\n", to_string(settings.real), real_t, to_string(t.index_type),
                   index_t,
                   settings.index == IndexType::automatic
                       ? " /* the widest index type; each table has the narrowest that holds it */"
                       : "");
  h += fmt::format(
      "/* Half-space tolerance of the leaf check: param is in a region when every row a'param <= b + tol. */\n"
      "#ifndef {0}_TOLERANCE\n#define {0}_TOLERANCE (({1}){2})\n#endif\n\n",
      P, real_t, c_literal(t.tolerance, settings.real == RealType::float32));
  h += fmt::format(
      "/* Index of the region holding param, or -1 when param is outside the feasible set{3}. */\n"
      "long {0}_locate(const {1} param[{2}_N_PARAMETER]);\n\n"
      "/* Writes the law at param into u; returns {2}_FOUND, or {2}_OUTSIDE (u untouched). No allocation,\n"
      "   no recursion: at most {2}_TREE_DEPTH tree tests, {2}_MAX_LEAF_REGIONS region checks and one affine "
      "law. */\n"
      "int {0}_evaluate(const {1} param[{2}_N_PARAMETER], {1} u[{2}_N_OUTPUT]);\n\n",
      prefix, real_t, P,
      t.mirrored ? " (of -param, in the stored half, when\n   mirror'param > 0: see " + P + "_POINT_SYMMETRIC)"
                 : std::string());
  h += fmt::format("#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {}_H */\n", P);
  return h;
}

}  // namespace empc::codegen
