#include "empc/codegen/codegen.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <limits>

#include "codegen/c_names.hpp"
#include "codegen/codegen_tables.hpp"
#include "codegen/codegen_writers.hpp"
#include "empc/core/error.hpp"

namespace empc::codegen {

std::string_view to_string(RealType t) { return t == RealType::float32 ? "float" : "double"; }

std::string_view to_string(IndexType t) {
  switch (t) {
    case IndexType::int8: return "int8";
    case IndexType::int16: return "int16";
    case IndexType::int32: return "int32";
    case IndexType::uint8: return "uint8";
    case IndexType::uint16: return "uint16";
    case IndexType::uint32: return "uint32";
    case IndexType::automatic: return "auto";
  }
  return "?";
}

RealType parse_real_type(std::string_view name) {
  if (name == "float" || name == "float32") return RealType::float32;
  if (name == "double" || name == "float64") return RealType::float64;
  throw Error(fmt::format("real type: expected float or double, got '{}'", name));
}

IndexType parse_index_type(std::string_view name) {
  std::string s(name);
  if (s == "auto") return IndexType::automatic;
  if (s.size() > 2 && s.compare(s.size() - 2, 2, "_t") == 0) s.resize(s.size() - 2);
  for (IndexType t :
       {IndexType::int8, IndexType::int16, IndexType::int32, IndexType::uint8, IndexType::uint16, IndexType::uint32})
    if (s == to_string(t)) return t;
  throw Error(fmt::format("index type: expected auto, int8, int16, int32, uint8, uint16 or uint32, got '{}'", name));
}

std::int64_t index_max(IndexType t) {
  switch (t) {
    case IndexType::int8: return std::numeric_limits<std::int8_t>::max();
    case IndexType::int16: return std::numeric_limits<std::int16_t>::max();
    case IndexType::int32: return std::numeric_limits<std::int32_t>::max();
    case IndexType::uint8: return std::numeric_limits<std::uint8_t>::max();
    case IndexType::uint16: return std::numeric_limits<std::uint16_t>::max();
    case IndexType::uint32:
    case IndexType::automatic: return std::numeric_limits<std::uint32_t>::max();
  }
  return 0;
}

std::string c_literal(double x, bool as_float) {
  if (!std::isfinite(x)) throw Error(fmt::format("cannot write the non-finite value {} as a C literal", x));
  char buf[64];
  std::to_chars_result res{};
  if (as_float) {
    const auto f = static_cast<float>(x);
    if (!std::isfinite(f)) throw Error(fmt::format("the value {} is outside the range of float", x));
    res = std::to_chars(buf, buf + sizeof buf, f);
  } else {
    res = std::to_chars(buf, buf + sizeof buf, x);
  }
  std::string s(buf, res.ptr);
  // "1" or "123456789012345680000" would be integer literals (the second too large for any integer
  // type); "1f" is no literal at all.
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  if (as_float) s += 'f';
  return s;
}

explicit_::SearchTree sequential_tree(Index n_regions, Index n_parameter) {
  require(n_regions >= 0 && n_parameter >= 1, "sequential_tree: needs n_regions >= 0 and n_parameter >= 1");
  explicit_::SearchTree tree;
  tree.p = n_parameter;
  tree.hyperplanes.resize(0, n_parameter);
  tree.offsets.resize(0);
  tree.leaf_regions.emplace_back();
  for (Index r = 0; r < n_regions; ++r) tree.leaf_regions[0].push_back(static_cast<int>(r));
  tree.single_leaf = 0;
  return tree;
}

GeneratedCode generate_c(const explicit_::ExplicitController& law, const explicit_::SearchTree& tree,
                         const CodegenSettings& options) {
  require(detail::is_c_identifier(options.prefix),
          fmt::format("codegen: prefix '{}' is not a C identifier (letters, digits and _, not starting with a digit, "
                      "at most 40 characters, no C keyword)",
                      options.prefix));
  const CodegenTables tables = make_tables(law, tree, options);
  GeneratedCode out;
  out.prefix = options.prefix;
  out.stats = tables.report;
  out.header = write_header(tables, options);
  out.source = write_source(tables, options);
  out.cmake = write_cmake(tables, options);
  out.example_main = write_example(tables, options);
  return out;
}

GeneratedCode generate_c(const explicit_::ExplicitController& law, const CodegenSettings& options) {
  if (law.has_search_tree()) return generate_c(law, law.search_tree(), options);
  return generate_c(law, sequential_tree(law.n_regions(), law.n_parameter()), options);
}

GeneratedCode generate_c(const mpqp::ExplicitSolution& solution, Index n_output, const explicit_::SearchTree& tree,
                         const CodegenSettings& options) {
  require(n_output >= 1 && n_output <= solution.n,
          fmt::format("codegen: n_output must be between 1 and {}, got {}", solution.n, n_output));
  for (std::size_t r = 0; r < solution.regions.size(); ++r) {
    const auto& reg = solution.regions[r];
    require(reg.E.cols() == solution.p && reg.e.size() == reg.E.rows() && reg.K.rows() == solution.n &&
                reg.K.cols() == solution.p && reg.k.size() == solution.n,
            fmt::format("codegen: region {}: inconsistent sizes", r));
  }
  const explicit_::ExplicitController law(solution, n_output);
  if (!options.parameter_names.empty() || solution.parameter_names.empty()) return generate_c(law, tree, options);
  CodegenSettings o = options;
  o.parameter_names = solution.parameter_names;
  return generate_c(law, tree, o);
}

std::vector<std::string> write_generated(const std::string& folder, const GeneratedCode& code) {
  return detail::write_files(folder, {{code.prefix + ".h", &code.header},
                                      {code.prefix + ".c", &code.source},
                                      {"CMakeLists.txt", &code.cmake},
                                      {"main.c", &code.example_main}});
}

}  // namespace empc::codegen
