#include "empc/codegen/codegen.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>

#include "empc/core/atomic_file.hpp"
#include "codegen/c_names.hpp"
#include "empc/core/error.hpp"
#include "empc/core/version.hpp"
#include "empc/qp/lp_solver.hpp"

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

namespace {

std::size_t index_bytes(IndexType t) {
  switch (t) {
    case IndexType::int8:
    case IndexType::uint8: return 1;
    case IndexType::int16:
    case IndexType::uint16: return 2;
    case IndexType::int32:
    case IndexType::uint32:
    case IndexType::automatic: return 4;
  }
  return 4;
}

// The type of one table: the chosen type, or with `automatic` the narrowest unsigned type holding vmax.
IndexType table_type(IndexType chosen, std::int64_t vmax) {
  if (chosen != IndexType::automatic) return chosen;
  if (vmax <= index_max(IndexType::uint8)) return IndexType::uint8;
  if (vmax <= index_max(IndexType::uint16)) return IndexType::uint16;
  return IndexType::uint32;
}

}  // namespace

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

namespace {

using detail::is_c_identifier;

// Text safe inside a C block comment on one line.
std::string comment_safe(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '\n' || c == '\r' || c == '\t') {
      out += ' ';
    } else if (c == '*' && i + 1 < s.size() && s[i + 1] == '/') {
      out += "* ";
    } else if (c == '/' && i + 1 < s.size() && s[i + 1] == '*') {
      out += "/ ";
    } else {
      out += c;
    }
  }
  return out;
}

// A table of values that are emitted with one C literal each.
class Literals {
public:
  explicit Literals(bool as_float) : as_float_(as_float) {}
  // The value as the target will hold it (rounded to float for float targets), checked.
  double rounded(double x, const std::string& what) const {
    if (!std::isfinite(x)) throw Error(fmt::format("{}: non-finite value {} cannot be generated", what, x));
    if (!as_float_) return x;
    const auto f = static_cast<float>(x);
    if (!std::isfinite(f)) throw Error(fmt::format("{}: the value {} is outside the range of float", what, x));
    return static_cast<double>(f);
  }
  std::string text(double x) const { return c_literal(x, as_float_); }

private:
  bool as_float_;
};

// Distinct rows (vectors of rounded values), each stored once; a row and its negation share one
// entry, referenced by code 2 * index + (negated ? 1 : 0).
class RowTable {
public:
  // Without `signed_sharing`, rows are only shared when equal.
  explicit RowTable(bool signed_sharing) : signed_(signed_sharing) {}
  std::int64_t add(std::vector<double> row) {
    bool negated = false;
    if (signed_) {
      for (double v : row) {
        if (v != 0.0) {
          negated = v < 0.0;
          break;
        }
      }
      if (negated)
        for (double& v : row) v = -v;
    }
    auto [it, inserted] = index_.try_emplace(row, static_cast<std::int64_t>(rows_.size()));
    if (inserted) rows_.push_back(std::move(row));
    return signed_ ? 2 * it->second + (negated ? 1 : 0) : it->second;
  }
  const std::vector<std::vector<double>>& rows() const { return rows_; }

private:
  bool signed_;
  std::map<std::vector<double>, std::int64_t> index_;
  std::vector<std::vector<double>> rows_;
};

struct IndexTable {
  std::string name, comment;
  std::vector<std::int64_t> values;
  IndexType type = IndexType::int32;  // set once the values are known
};

void append_wrapped(std::string& out, const std::vector<std::string>& items, const std::string& indent) {
  std::string line = indent;
  for (std::size_t i = 0; i < items.size(); ++i) {
    const std::string& item = items[i];
    if (line.size() > indent.size() && line.size() + 1 + item.size() > 118) {
      out += line + "\n";
      line = indent;
    }
    if (line.size() > indent.size()) line += ' ';
    line += item;
  }
  if (line.size() > indent.size()) out += line + "\n";
}

}  // namespace

GeneratedCode generate_c(const explicit_::ExplicitController& law, const explicit_::SearchTree& tree,
                         const CodegenSettings& options) {
  const std::string& prefix = options.prefix;
  require(is_c_identifier(prefix),
          fmt::format("codegen: prefix '{}' is not a C identifier (letters, digits and _, not starting with a digit, "
                      "at most 40 characters, no C keyword)",
                      prefix));
  const std::string P = detail::upper_case(prefix);
  const bool as_float = options.real == RealType::float32;
  const Index p = law.n_parameter();
  const Index q = law.n_output();
  const Index n_regions = law.n_regions();
  require(p >= 1 && q >= 1, "codegen: the controller is empty");
  require(n_regions >= 1, "codegen: the controller has no region");
  const double tol = options.tolerance >= 0 ? options.tolerance : (as_float ? 1e-5 : law.tolerance());
  require(std::isfinite(tol), "codegen: tolerance must be finite");

  // The tree: sizes and indices (the same check as the controller's).
  if (const std::string fault = tree.fault(p, n_regions, q); !fault.empty()) throw Error("codegen: tree: " + fault);
  const Index n_nodes = tree.n_nodes();
  const Index n_leaves = tree.n_leaves();
  const Index root_leaf = n_nodes == 0 ? tree.single_leaf : -1;
  bool has_law_leaves = false;
  for (Index l = 0; l < n_leaves; ++l) has_law_leaves = has_law_leaves || tree.is_law_leaf(l);
  bool has_lattice = false;  // lattice leaves (a max-min of a few laws, one output only)
  for (const auto& lat : tree.leaf_lattice) has_lattice = has_lattice || !lat.empty();
  // The law regions of a law leaf (its lattice, or its law) and its terms.
  auto leaf_laws = [&](std::size_t lu) {
    if (lu < tree.leaf_lattice.size() && !tree.leaf_lattice[lu].empty()) return tree.leaf_lattice[lu];
    return std::vector<int>{tree.leaf_law[lu]};
  };
  auto leaf_terms = [&](std::size_t lu) {
    return lu < tree.leaf_lattice_terms.size() ? tree.leaf_lattice_terms[lu] : std::vector<unsigned>();
  };
  // The regions of the tables. Without law leaves: every region, in order. With law leaves: the
  // regions that region leaves list, and one pseudo-region per law leaf (its boundary checks as rows,
  // its law), so that the generated evaluation is the same for both kinds of leaf.
  struct Emitted {
    Index region = -1;  // >= 0: a region of the controller
    Index leaf = -1;    // >= 0: the pseudo-region of a law leaf
  };
  std::vector<Emitted> emitted;
  std::vector<Index> emitted_of(static_cast<std::size_t>(n_regions), -1);
  std::vector<std::vector<std::int64_t>> leaf_lists(static_cast<std::size_t>(n_leaves));
  if (!has_law_leaves) {
    for (Index r = 0; r < n_regions; ++r) {
      emitted_of[static_cast<std::size_t>(r)] = r;
      emitted.push_back({r, -1});
    }
  }
  // Law leaves with the same law and the same checks (often none: cells inside the feasible set)
  // share one pseudo-region.
  std::map<std::pair<std::vector<double>, std::vector<int>>, Index> pseudo_index;
  for (Index l = 0; l < n_leaves; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    if (tree.is_law_leaf(l)) {
      const auto w = static_cast<std::size_t>(q * (p + 1));
      std::vector<double> law_key;
      const std::vector<int> lrs = leaf_laws(lu);
      for (int r : lrs) {
        const auto lr = static_cast<std::size_t>(r);
        law_key.insert(law_key.end(), law.law_table().begin() + static_cast<std::ptrdiff_t>(lr * w),
                       law.law_table().begin() + static_cast<std::ptrdiff_t>((lr + 1) * w));
      }
      law_key.push_back(static_cast<double>(lrs.size()));
      for (unsigned m : leaf_terms(lu)) law_key.push_back(static_cast<double>(m));
      std::vector<int> checks = lu < tree.leaf_checks.size() ? tree.leaf_checks[lu] : std::vector<int>();
      std::sort(checks.begin(), checks.end());
      auto [it, inserted] =
          pseudo_index.try_emplace({std::move(law_key), std::move(checks)}, static_cast<Index>(emitted.size()));
      if (inserted) emitted.push_back({-1, l});
      leaf_lists[lu].push_back(it->second);
      continue;
    }
    for (int r : tree.leaf_regions[lu]) {
      auto& e = emitted_of[static_cast<std::size_t>(r)];
      if (e < 0) {
        e = static_cast<Index>(emitted.size());
        emitted.push_back({r, -1});
      }
      leaf_lists[lu].push_back(e);
    }
  }
  // Leaves with the same list are stored once and the nodes point to the shared copy (in a tree
  // with law leaves many cells end in the same pseudo-region); this also keeps the child indices
  // small.
  std::vector<std::int64_t> leaf_id(static_cast<std::size_t>(n_leaves));
  {
    std::map<std::vector<std::int64_t>, std::int64_t> first;
    std::vector<std::vector<std::int64_t>> shared;
    for (std::size_t l = 0; l < leaf_lists.size(); ++l) {
      const auto [it, inserted] = first.try_emplace(leaf_lists[l], static_cast<std::int64_t>(shared.size()));
      if (inserted) shared.push_back(leaf_lists[l]);
      leaf_id[l] = it->second;
    }
    leaf_lists = std::move(shared);
  }
  const auto n_stored_leaves = static_cast<Index>(leaf_lists.size());
  Index n_leaf_entries = 0, max_leaf = 0;
  for (const auto& list : leaf_lists) {
    n_leaf_entries += static_cast<Index>(list.size());
    max_leaf = std::max(max_leaf, static_cast<Index>(list.size()));
  }
  const auto n_tables_regions = static_cast<Index>(emitted.size());
  // Direct leaves: when no stored leaf lists more than one region (a tree with law leaves, or one
  // region per leaf), a leaf child names its region itself (N_NODES + region, N_NODES + N_REGIONS for a
  // leaf with no region: outside) and the leaf tables are not emitted.
  const bool direct = n_nodes > 0 && max_leaf <= 1;
  Index n_law_leaves = 0, n_pseudo = 0;
  for (Index l = 0; l < n_leaves; ++l) n_law_leaves += tree.is_law_leaf(l) ? 1 : 0;
  for (const Emitted& em : emitted) n_pseudo += em.region < 0 ? 1 : 0;
  // Longest path from the root (Kahn's order over the internal nodes; a cycle leaves nodes unordered).
  Index depth = 0;
  if (n_nodes > 0) {
    std::vector<Index> indegree(static_cast<std::size_t>(n_nodes), 0), level(static_cast<std::size_t>(n_nodes), -1);
    for (Index i = 0; i < n_nodes; ++i)
      for (int c : {tree.node_true[static_cast<std::size_t>(i)], tree.node_false[static_cast<std::size_t>(i)]})
        if (c >= 0) ++indegree[static_cast<std::size_t>(c)];
    std::vector<Index> order;
    for (Index i = 0; i < n_nodes; ++i)
      if (indegree[static_cast<std::size_t>(i)] == 0) order.push_back(i);
    level[0] = 0;
    for (std::size_t k = 0; k < order.size(); ++k) {
      const auto i = static_cast<std::size_t>(order[k]);
      if (level[i] >= 0) depth = std::max(depth, level[i] + 1);
      for (int c : {tree.node_true[i], tree.node_false[i]}) {
        if (c < 0) continue;
        const auto cu = static_cast<std::size_t>(c);
        if (level[i] >= 0) level[cu] = std::max(level[cu], level[i] + 1);
        if (--indegree[cu] == 0) order.push_back(c);
      }
    }
  }

  // Tables.
  const Literals lit(as_float);
  RowTable hyperplanes(true), laws(false);
  std::vector<std::int64_t> region_start{0}, region_rows, region_law, law_list, region_term, term_mask;
  const auto& E = law.E_table();
  const auto& e = law.e_table();
  const auto& start = law.start_table();
  const auto& L = law.law_table();
  const auto pu = static_cast<std::size_t>(p), wu = static_cast<std::size_t>(q * (p + 1));
  for (const Emitted& em : emitted) {
    if (em.region >= 0) {
      const auto ru = static_cast<std::size_t>(em.region);
      for (Index i = start[ru]; i < start[ru + 1]; ++i) {
        const auto iu = static_cast<std::size_t>(i);
        std::vector<double> row(pu + 1);
        const std::string what = fmt::format("region {} row {}", em.region, i - start[ru]);
        for (std::size_t j = 0; j < pu; ++j) row[j] = lit.rounded(E[iu * pu + j], what);
        row[pu] = lit.rounded(e[iu], what);
        region_rows.push_back(hyperplanes.add(std::move(row)));
      }
    } else {
      const auto lu = static_cast<std::size_t>(em.leaf);
      if (lu < tree.leaf_checks.size())
        for (int code : tree.leaf_checks[lu]) {
          const Index hp = code / 2;
          const double sg = (code & 1) ? -1.0 : 1.0;
          std::vector<double> row(pu + 1);
          const std::string what = fmt::format("tree hyperplane {}", hp);
          for (Index j = 0; j < p; ++j)
            row[static_cast<std::size_t>(j)] = lit.rounded(sg * tree.hyperplanes(hp, j), what);
          row[pu] = lit.rounded(sg * tree.offsets(hp), what);
          region_rows.push_back(hyperplanes.add(std::move(row)));
        }
    }
    region_start.push_back(static_cast<std::int64_t>(region_rows.size()));
    const std::vector<int> lrs =
        em.region >= 0 ? std::vector<int>{static_cast<int>(em.region)} : leaf_laws(static_cast<std::size_t>(em.leaf));
    if (has_lattice) {
      region_law.push_back(static_cast<std::int64_t>(law_list.size()));
      region_term.push_back(static_cast<std::int64_t>(term_mask.size()));
      if (em.region < 0)
        for (unsigned m : leaf_terms(static_cast<std::size_t>(em.leaf))) term_mask.push_back(m);
    }
    for (int r : lrs) {
      const auto ru = static_cast<std::size_t>(r);
      std::vector<double> coeffs(wu);
      const std::string what = fmt::format("region {} law", ru);
      for (std::size_t k = 0; k < wu; ++k) coeffs[k] = lit.rounded(L[ru * wu + k], what);
      (has_lattice ? law_list : region_law).push_back(laws.add(std::move(coeffs)));
    }
  }
  Index max_lattice = 1;
  if (has_lattice) {
    region_law.push_back(static_cast<std::int64_t>(law_list.size()));
    region_term.push_back(static_cast<std::int64_t>(term_mask.size()));
    for (std::size_t r = 0; r + 1 < region_law.size(); ++r)
      max_lattice = std::max<Index>(max_lattice, static_cast<Index>(region_law[r + 1] - region_law[r]));
  }
  const bool clamp = law.clamps_output();
  std::vector<double> out_min, out_max;
  if (clamp)
    for (Index i = 0; i < q; ++i) {
      out_min.push_back(lit.rounded(law.output_min()(i), "output_min"));
      out_max.push_back(lit.rounded(law.output_max()(i), "output_max"));
    }
  // Affine output limits (rows [a' b]), applied after the constant bounds.
  const auto& limits = law.output_limits();
  std::vector<std::vector<double>> limit_rows;
  std::vector<std::int64_t> limit_output, limit_upper;
  for (std::size_t k = 0; k < limits.size(); ++k) {
    std::vector<double> row(pu + 1);
    const std::string what = fmt::format("output limit {}", k);
    for (Index j = 0; j < p; ++j) row[static_cast<std::size_t>(j)] = lit.rounded(limits[k].a(j), what);
    row[pu] = lit.rounded(limits[k].b, what);
    limit_rows.push_back(std::move(row));
    limit_output.push_back(limits[k].output);
    limit_upper.push_back(limits[k].upper ? 1 : 0);
  }
  std::vector<std::int64_t> node_test, node_true, node_false;
  for (Index i = 0; i < n_nodes; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    const Index h = tree.node_hyperplane[iu];
    std::vector<double> row(static_cast<std::size_t>(p + 1));
    const std::string what = fmt::format("tree hyperplane {}", h);
    for (Index j = 0; j < p; ++j) row[static_cast<std::size_t>(j)] = lit.rounded(tree.hyperplanes(h, j), what);
    row[static_cast<std::size_t>(p)] = lit.rounded(tree.offsets(h), what);
    node_test.push_back(hyperplanes.add(std::move(row)));
    // Children in one index space: internal nodes 0 .. n_nodes-1, then the leaves.
    for (auto [c, dst] : {std::pair{tree.node_true[iu], &node_true}, std::pair{tree.node_false[iu], &node_false}}) {
      if (c >= 0) {
        dst->push_back(c);
        continue;
      }
      const std::int64_t leaf = leaf_id[static_cast<std::size_t>(-(static_cast<std::int64_t>(c) + 1))];
      const auto& list = leaf_lists[static_cast<std::size_t>(leaf)];
      dst->push_back(n_nodes + (!direct ? leaf : list.empty() ? n_tables_regions : list.front()));
    }
  }
  std::vector<std::int64_t> leaf_start{0}, leaf_regions;
  for (const auto& list : leaf_lists) {
    for (std::int64_t r : list) leaf_regions.push_back(r);
    leaf_start.push_back(static_cast<std::int64_t>(leaf_regions.size()));
  }
  const auto n_hp = static_cast<Index>(hyperplanes.rows().size());
  const auto n_laws = static_cast<Index>(laws.rows().size());

  // The index type must hold every value of every index table.
  std::vector<IndexTable> tables;
  if (n_nodes > 0) {
    tables.push_back({"node_test", "hyperplane code (2 h + negated) tested by each node", node_test});
    tables.push_back({"node_true",
                      direct ? "child when the test holds (< N_NODES: node, else the region child - N_NODES; "
                               "N_NODES + N_REGIONS: outside)"
                             : "child when the test holds (< N_NODES: node, else leaf - N_NODES)",
                      node_true});
    tables.push_back({"node_false", "child when the test fails", node_false});
  }
  if (!direct) {
    tables.push_back({"leaf_start", "leaf l lists leaf_regions[leaf_start[l] .. leaf_start[l + 1] - 1]", leaf_start});
    tables.push_back({"leaf_regions", "candidate regions of the leaves, checked in order", leaf_regions});
  }
  tables.push_back(
      {"region_start", "region r has the rows region_rows[region_start[r] .. region_start[r + 1] - 1]", region_start});
  tables.push_back({"region_rows", "hyperplane code (2 h + negated) of each region row", region_rows});
  if (has_lattice) {
    tables.push_back(
        {"region_law", "region r applies the laws law_list[region_law[r] .. region_law[r + 1] - 1]", region_law});
    tables.push_back({"law_list", "laws of the regions", law_list});
    tables.push_back({"region_term",
                      "region r has the lattice terms term_mask[region_term[r] .. region_term[r + 1] - 1]",
                      region_term});
    tables.push_back({"term_mask",
                      "lattice term: bit i stands for the region's law i; the output is the largest over the terms "
                      "of the smallest of their laws (no term: the one law)",
                      term_mask});
  } else {
    tables.push_back({"region_law", "law of each region", region_law});
  }
  if (!limits.empty()) {
    tables.push_back({"limit_output", "output that each limit applies to", limit_output});
    tables.push_back({"limit_upper", "1: output <= a'param + b, 0: output >= a'param + b", limit_upper});
  }
  const std::int64_t imax = index_max(options.index);
  IndexType widest = IndexType::uint8;  // the <prefix>_index typedef with `automatic`
  for (auto& t : tables) {
    const std::int64_t vmax = t.values.empty() ? 0 : *std::max_element(t.values.begin(), t.values.end());
    t.type = table_type(options.index, vmax);
    if (index_bytes(t.type) > index_bytes(widest)) widest = t.type;
    if (vmax > imax)
      throw Error(
          fmt::format("codegen: index type {} is too small: table {} needs values up to {} (the type holds "
                      "at most {}); choose a wider index type",
                      to_string(options.index), t.name, vmax, imax));
  }

  GeneratedCode out;
  out.prefix = prefix;
  auto& st = out.stats;
  st.n_parameter = p;
  st.n_output = q;
  st.n_regions = n_tables_regions;
  st.n_law_regions = n_regions;
  st.n_pseudo_regions = n_pseudo;
  st.n_kept_regions = n_tables_regions - n_pseudo;
  st.n_region_rows = static_cast<Index>(region_rows.size());
  st.n_hyperplanes = n_hp;
  st.n_laws = n_laws;
  st.n_nodes = n_nodes;
  st.n_leaves = n_stored_leaves;
  st.n_leaf_entries = n_leaf_entries;
  st.tree_depth = depth;
  st.max_leaf_regions = max_leaf;
  for (std::size_t r = 0; has_lattice && r + 1 < region_law.size(); ++r)
    st.n_lattice_regions += region_law[r + 1] - region_law[r] > 1 ? 1 : 0;
  const std::size_t rb = as_float ? 4 : 8;
  st.table_bytes = rb * static_cast<std::size_t>(std::max<Index>(n_hp, 1) * (p + 1) + n_laws * q * (p + 1));
  for (const auto& t : tables) st.table_bytes += index_bytes(t.type) * std::max<std::size_t>(t.values.size(), 1);
  st.table_bytes += rb * limit_rows.size() * static_cast<std::size_t>(p + 1);
  const bool mirrored = law.mirrored();
  std::vector<double> mirror;
  if (mirrored) {
    for (Index j = 0; j < p; ++j) mirror.push_back(lit.rounded(law.mirror()(j), "mirror"));
    st.table_bytes += rb * static_cast<std::size_t>(p);
  }

  const std::string real_t = prefix + "_real", index_t = prefix + "_index";
  const std::string banner =
      fmt::format("/* generated by empc {} from {}: a law of {} regions{}; do not edit */\n", kVersion,
                  comment_safe(options.source), n_regions,
                  options.provenance.empty() ? std::string() : " (" + comment_safe(options.provenance) + ")");
  const std::string region_note =
      has_law_leaves
          ? fmt::format(" /* in the tables: {} of the law's {} regions and {} pseudo-regions for the {} law leaves */",
                        n_tables_regions - n_pseudo, n_regions, n_pseudo, n_law_leaves)
          : fmt::format(" /* in the tables: every region of the law */");
  auto param_name = [&](Index j) {
    return j < static_cast<Index>(options.parameter_names.size()) ? options.parameter_names[static_cast<std::size_t>(j)]
                                                                  : fmt::format("param{}", j + 1);
  };
  auto output_name = [&](Index i) {
    return i < static_cast<Index>(options.output_names.size()) ? options.output_names[static_cast<std::size_t>(i)]
                                                               : fmt::format("u{}", i + 1);
  };

  // ---- header
  std::string& h = out.header;
  h += banner;
  h += fmt::format("#ifndef {0}_H\n#define {0}_H\n\n", P);
  h += "/* Explicit MPC law: piecewise affine in the parameter param, located by a binary search tree whose\n"
       "   leaves list candidate regions; see the empc documentation, docs/codegen.md. */\n";
  h += "#include <stdint.h>\n\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n";
  h += fmt::format("/* param = [");
  for (Index j = 0; j < p; ++j) h += (j ? ", " : "") + comment_safe(param_name(j));
  h += "], u = [";
  for (Index i = 0; i < q; ++i) h += (i ? ", " : "") + comment_safe(output_name(i));
  h += "] */\n";
  h += fmt::format("#define {}_N_PARAMETER {}\n", P, p);
  h += fmt::format("#define {}_N_OUTPUT {}\n", P, q);
  h += fmt::format("#define {}_N_REGIONS {}{}\n", P, n_tables_regions, region_note);
  h += fmt::format("#define {}_N_LAWS {} /* distinct laws */\n", P, n_laws);
  h += fmt::format("#define {}_N_HYPERPLANES {} /* distinct hyperplanes (regions and tree) */\n", P, n_hp);
  h += fmt::format("#define {}_N_REGION_ROWS {} /* half-spaces of all regions */\n", P, region_rows.size());
  h += fmt::format("#define {}_N_NODES {} /* internal tree nodes */\n", P, n_nodes);
  h += fmt::format("#define {}_N_LEAVES {} /* distinct leaves (cells with the same list share one) */\n", P,
                   n_stored_leaves);
  h += fmt::format("#define {}_TREE_DEPTH {} /* hyperplane tests on the longest path */\n", P, depth);
  h += fmt::format("#define {}_MAX_LEAF_REGIONS {} /* candidate regions of the largest leaf */\n", P, max_leaf);
  if (has_lattice)
    h += fmt::format("#define {}_MAX_LATTICE_LAWS {} /* laws of the largest lattice leaf */\n", P, max_lattice);
  h += fmt::format(
      "#define {}_POINT_SYMMETRIC {}{}\n\n", P, mirrored ? 1 : 0,
      mirrored ? " /* the tables hold the half mirror'param <= 0 of an odd law u(-param) = -u(param) */" : "");
  h += fmt::format(
      "/* Status of {}_evaluate. */\n#define {}_FOUND 0\n#define {}_OUTSIDE 1 /* param is in no region: "
      "outside the feasible set; u is left untouched */\n\n",
      prefix, P, P);
  const IndexType index_type = options.index == IndexType::automatic ? widest : options.index;
  h += fmt::format(
      "typedef {} {};\ntypedef {}_t {};{}\n\n", to_string(options.real), real_t, to_string(index_type), index_t,
      options.index == IndexType::automatic ? " /* the widest index type; each table has the narrowest that holds it */"
                                            : "");
  h += fmt::format(
      "/* Half-space tolerance of the leaf check: param is in a region when every row a'param <= b + tol. */\n"
      "#ifndef {0}_TOLERANCE\n#define {0}_TOLERANCE (({1}){2})\n#endif\n\n",
      P, real_t, c_literal(tol, as_float));
  h += fmt::format(
      "/* Index of the region holding param, or -1 when param is outside the feasible set{3}. */\n"
      "long {0}_locate(const {1} param[{2}_N_PARAMETER]);\n\n"
      "/* Writes the law at param into u; returns {2}_FOUND, or {2}_OUTSIDE (u untouched). No allocation,\n"
      "   no recursion: at most {2}_TREE_DEPTH tree tests, {2}_MAX_LEAF_REGIONS region checks and one affine "
      "law. */\n"
      "int {0}_evaluate(const {1} param[{2}_N_PARAMETER], {1} u[{2}_N_OUTPUT]);\n\n",
      prefix, real_t, P,
      mirrored ? " (of -param, in the stored half, when\n   mirror'param > 0: see " + P + "_POINT_SYMMETRIC)"
               : std::string());
  h += fmt::format("#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {}_H */\n", P);

  // ---- source
  std::string& c = out.source;
  c += banner;
  c += fmt::format("#include \"{}.h\"\n\n", prefix);
  c += fmt::format(
      "/* Hyperplanes [a' b], each stored once; code 2 h means a'param <= b, 2 h + 1 means -a'param <= -b. "
      "*/\nstatic const {} {}_hyperplane[{}][{}_N_PARAMETER + 1] = {{\n",
      real_t, prefix, std::max<Index>(n_hp, 1), P);
  // A row {v0, v1, ...} of literals; `open`/`close` add braces around a group of rows.
  auto row_items = [&](const std::vector<double>& row, const std::string& open, const std::string& close) {
    std::vector<std::string> items;
    for (std::size_t k = 0; k < row.size(); ++k)
      items.push_back((k == 0 ? open + "{" : "") + lit.text(row[k]) + (k + 1 < row.size() ? "," : "}" + close));
    return items;
  };
  if (hyperplanes.rows().empty()) {
    append_wrapped(c, row_items(std::vector<double>(static_cast<std::size_t>(p + 1), 0.0), "", " /* unused */"), "  ");
  }
  for (std::size_t r = 0; r < hyperplanes.rows().size(); ++r)
    append_wrapped(c, row_items(hyperplanes.rows()[r], "", r + 1 < hyperplanes.rows().size() ? "," : ""), "  ");
  c += "};\n\n";
  c += fmt::format(
      "/* Laws [K k] (one row per output): u = K param + k. */\nstatic const {} {}_law[{}][{}_N_OUTPUT]"
      "[{}_N_PARAMETER + 1] = {{\n",
      real_t, prefix, n_laws, P, P);
  for (std::size_t l = 0; l < laws.rows().size(); ++l) {
    const auto& coeffs = laws.rows()[l];
    std::vector<std::string> items;
    for (Index i = 0; i < q; ++i) {
      const std::vector<double> row(coeffs.begin() + i * (p + 1), coeffs.begin() + (i + 1) * (p + 1));
      const std::string close = i + 1 < q ? "," : (l + 1 < laws.rows().size() ? "}," : "}");
      auto part = row_items(row, i == 0 ? "{" : "", close);
      items.insert(items.end(), part.begin(), part.end());
    }
    append_wrapped(c, items, "  ");
  }
  c += "};\n\n";
  if (mirrored) {
    c += fmt::format(
        "/* Point symmetry: a parameter with mirror'param > 0 is located and evaluated at -param (in the\n"
        "   stored half) and the output negated. */\nstatic const {} {}_mirror[{}_N_PARAMETER] = ",
        real_t, prefix, P);
    append_wrapped(c, row_items(mirror, "", ";"), "");
    c += "\n";
  }
  if (clamp) {
    c += fmt::format(
        "/* The law's output is clamped to [out_min, out_max]. */\nstatic const {} {}_out_min[{}_N_OUTPUT] = ", real_t,
        prefix, P);
    append_wrapped(c, row_items(out_min, "", ";"), "");
    c += fmt::format("static const {} {}_out_max[{}_N_OUTPUT] = ", real_t, prefix, P);
    append_wrapped(c, row_items(out_max, "", ";"), "");
    c += "\n";
  }
  if (!limit_rows.empty()) {
    c += fmt::format(
        "/* Affine limits [a' b] of the output (e.g. move-rate bounds), applied after the law. */\n"
        "static const {} {}_limit[{}][{}_N_PARAMETER + 1] = {{\n",
        real_t, prefix, limit_rows.size(), P);
    for (std::size_t k = 0; k < limit_rows.size(); ++k)
      append_wrapped(c, row_items(limit_rows[k], "", k + 1 < limit_rows.size() ? "," : ""), "  ");
    c += "};\n\n";
  }
  for (const auto& t : tables) {
    const std::string type = options.index == IndexType::automatic ? fmt::format("{}_t", to_string(t.type)) : index_t;
    c += fmt::format("/* {} */\nstatic const {} {}_{}[{}] = {{\n", t.comment, type, prefix, t.name,
                     std::max<std::size_t>(t.values.size(), 1));
    std::vector<std::string> items;
    for (std::size_t k = 0; k < t.values.size(); ++k)
      items.push_back(std::to_string(t.values[k]) + (k + 1 < t.values.size() ? "," : ""));
    if (items.empty()) items.push_back("0 /* unused */");
    append_wrapped(c, items, "  ");
    c += "};\n\n";
  }
  c += fmt::format(
      "/* Whether the hyperplane with this code holds at param within tol. */\n"
      "static int {0}_holds(unsigned long code, const {1} param[{2}_N_PARAMETER], {1} tol) {{\n"
      "  const {1} *row = {0}_hyperplane[code >> 1];\n"
      "  {1} s = ({1})0;\n"
      "  {1} b = row[{2}_N_PARAMETER];\n"
      "  int j;\n"
      "  for (j = 0; j < {2}_N_PARAMETER; ++j) s += row[j] * param[j];\n"
      "  if (code & 1u) {{\n"
      "    s = -s;\n"
      "    b = -b;\n"
      "  }}\n"
      "  return s <= b + tol;\n"
      "}}\n\n"
      "static int {0}_contains(unsigned long region, const {1} param[{2}_N_PARAMETER]) {{\n"
      "  unsigned long i;\n"
      "  int j;\n"
      "  const unsigned long end = (unsigned long){0}_region_start[region + 1];\n"
      "  for (i = (unsigned long){0}_region_start[region]; i < end; ++i)\n"
      "    if (!{0}_holds((unsigned long){0}_region_rows[i], param, {2}_TOLERANCE)) return 0;\n"
      "  /* A NaN or infinite param (which a leaf without rows would not catch) is in no region. */\n"
      "  for (j = 0; j < {2}_N_PARAMETER; ++j)\n"
      "    if (!(param[j] - param[j] == ({1})0)) return 0;\n"
      "  return 1;\n"
      "}}\n\n"
      "{4} {0}_locate{5}(const {1} param[{2}_N_PARAMETER]) {{\n"
      "{3}",
      prefix, real_t, P, direct ? "" : "  unsigned long leaf, i, end;\n", mirrored ? "static long" : "long",
      mirrored ? "_half" : "");
  if (direct) {
    c += fmt::format(
        "  unsigned long node = 0, step;\n"
        "  /* Walk the tree: node < {1}_N_NODES is internal, otherwise the leaf of region node - {1}_N_NODES\n"
        "     (none: outside). */\n"
        "  for (step = 0; step < {1}_TREE_DEPTH && node < {1}_N_NODES; ++step)\n"
        "    node = {0}_holds((unsigned long){0}_node_test[node], param, ({2})0) ? (unsigned long){0}_node_true[node]\n"
        "                                                                     : (unsigned long){0}_node_false[node];\n"
        "  if (node < {1}_N_NODES) return -1; /* not reached: the tree has no longer path */\n"
        "  node -= {1}_N_NODES;\n"
        "  return node < {1}_N_REGIONS && {0}_contains(node, param) ? (long)node : -1;\n"
        "}}\n\n",
        prefix, P, real_t);
  } else if (n_nodes > 0) {
    c += fmt::format(
        "  unsigned long node = 0, step;\n"
        "  /* Walk the tree: node < {1}_N_NODES is internal, otherwise the leaf node - {1}_N_NODES. */\n"
        "  for (step = 0; step < {1}_TREE_DEPTH && node < {1}_N_NODES; ++step)\n"
        "    node = {0}_holds((unsigned long){0}_node_test[node], param, ({2})0) ? (unsigned long){0}_node_true[node]\n"
        "                                                                     : (unsigned long){0}_node_false[node];\n"
        "  if (node < {1}_N_NODES) return -1; /* not reached: the tree has no longer path */\n"
        "  leaf = node - {1}_N_NODES;\n",
        prefix, P, real_t);
  } else {
    c += fmt::format("  leaf = {}; /* no internal node: one leaf */\n", leaf_id[static_cast<std::size_t>(root_leaf)]);
  }
  if (!direct)
    c += fmt::format(
        "  end = (unsigned long){0}_leaf_start[leaf + 1];\n"
        "  for (i = (unsigned long){0}_leaf_start[leaf]; i < end; ++i) {{\n"
        "    const unsigned long region = (unsigned long){0}_leaf_regions[i];\n"
        "    if ({0}_contains(region, param)) return (long)region;\n"
        "  }}\n"
        "  return -1;\n"
        "}}\n\n",
        prefix);
  if (mirrored)
    c += fmt::format(
        "/* Writes param, or -param when mirror'param > 0, into half; returns 1 when mirrored. */\n"
        "static int {0}_to_half(const {1} param[{2}_N_PARAMETER], {1} half[{2}_N_PARAMETER]) {{\n"
        "  {1} s = ({1})0;\n"
        "  int j, flip;\n"
        "  for (j = 0; j < {2}_N_PARAMETER; ++j) s += {0}_mirror[j] * param[j];\n"
        "  flip = s > ({1})0;\n"
        "  for (j = 0; j < {2}_N_PARAMETER; ++j) half[j] = flip ? -param[j] : param[j];\n"
        "  return flip;\n"
        "}}\n\n"
        "long {0}_locate(const {1} param[{2}_N_PARAMETER]) {{\n"
        "  {1} half[{2}_N_PARAMETER];\n"
        "  (void){0}_to_half(param, half);\n"
        "  return {0}_locate_half(half);\n"
        "}}\n\n",
        prefix, real_t, P);
  const std::string x = mirrored ? "half" : "param";
  c += fmt::format(
      "int {0}_evaluate(const {1} param[{2}_N_PARAMETER], {1} u[{2}_N_OUTPUT]) {{\n"
      "{5}"
      "  const long region = {0}_locate{6}({7});\n"
      "  const {1}(*law)[{2}_N_PARAMETER + 1];\n"
      "  int i, j;\n"
      "  if (region < 0) return {2}_OUTSIDE;\n"
      "{9}"
      "{3}"
      "    u[i] = s;\n"
      "  }}\n"
      "{4}{8}"
      "  return {2}_FOUND;\n"
      "}}\n",
      prefix, real_t, P,
      clamp ? fmt::format(
                  "    if (s < {0}_out_min[i]) s = {0}_out_min[i];\n    if ({0}_out_max[i] < s) s = {0}_out_max[i];\n",
                  prefix)
            : std::string(),
      limit_rows.empty() ? std::string()
                         : fmt::format("  for (i = 0; i < {3}; ++i) {{\n"
                                       "    const {1} *row = {0}_limit[i];\n"
                                       "    {1} v = row[{2}_N_PARAMETER];\n"
                                       "    const unsigned long o = (unsigned long){0}_limit_output[i];\n"
                                       "    for (j = 0; j < {2}_N_PARAMETER; ++j) v += row[j] * {4}[j];\n"
                                       "    if ({0}_limit_upper[i] ? u[o] > v : u[o] < v) u[o] = v;\n"
                                       "  }}\n",
                                       prefix, real_t, P, limit_rows.size(), x),
      mirrored ? fmt::format("  {1} half[{2}_N_PARAMETER];\n  const int flip = {0}_to_half(param, half);\n", prefix,
                             real_t, P)
               : std::string(),
      mirrored ? "_half" : "", x,
      mirrored ? fmt::format("  if (flip)\n    for (i = 0; i < {}_N_OUTPUT; ++i) u[i] = -u[i];\n", P) : std::string(),
      has_lattice
          ? fmt::format("  /* One output. A region with several laws (a lattice leaf) applies the largest over its\n"
                        "     terms of the smallest of the term's laws. */\n"
                        "  for (i = 0; i < {2}_N_OUTPUT; ++i) {{\n"
                        "    const unsigned long first = (unsigned long){0}_region_law[region];\n"
                        "    const unsigned long n = (unsigned long){0}_region_law[region + 1] - first;\n"
                        "    const unsigned long t1 = (unsigned long){0}_region_term[region + 1];\n"
                        "    unsigned long a, t;\n"
                        "    {1} v[{2}_MAX_LATTICE_LAWS];\n"
                        "    {1} s = ({1})0;\n"
                        "    for (a = 0; a < n; ++a) {{\n"
                        "      law = {0}_law[{0}_law_list[first + a]];\n"
                        "      v[a] = law[i][{2}_N_PARAMETER];\n"
                        "      for (j = 0; j < {2}_N_PARAMETER; ++j) v[a] += law[i][j] * {3}[j];\n"
                        "    }}\n"
                        "    s = v[0];\n"
                        "    for (t = (unsigned long){0}_region_term[region]; t < t1; ++t) {{\n"
                        "      const unsigned long mask = (unsigned long){0}_term_mask[t];\n"
                        "      {1} low = ({1})0;\n"
                        "      int seen = 0;\n"
                        "      for (a = 0; a < n; ++a)\n"
                        "        if (((mask >> a) & 1u) && (!seen || v[a] < low)) {{\n"
                        "          low = v[a];\n"
                        "          seen = 1;\n"
                        "        }}\n"
                        "      if (t == (unsigned long){0}_region_term[region] || low > s) s = low;\n"
                        "    }}\n",
                        prefix, real_t, P, x)
          : fmt::format("  law = {0}_law[{0}_region_law[region]];\n"
                        "  for (i = 0; i < {2}_N_OUTPUT; ++i) {{\n"
                        "    {1} s = law[i][{2}_N_PARAMETER];\n"
                        "    for (j = 0; j < {2}_N_PARAMETER; ++j) s += law[i][j] * {3}[j];\n",
                        prefix, real_t, P, x));

  // ---- CMakeLists.txt
  out.cmake = fmt::format(
      "# {0}\n"
      "cmake_minimum_required(VERSION 3.10)\n"
      "project({1} C)\n\n"
      "add_library({1} STATIC {1}.c)\n"
      "# An offset-free law comes with the observer of its disturbance (empc codegen writes it beside).\n"
      "if(EXISTS ${{CMAKE_CURRENT_SOURCE_DIR}}/{1}_observer.c)\n"
      "  target_sources({1} PRIVATE {1}_observer.c)\n"
      "endif()\n"
      "target_include_directories({1} PUBLIC ${{CMAKE_CURRENT_SOURCE_DIR}})\n"
      "set_target_properties({1} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)\n\n"
      "# The example program, for a hosted build of this folder on its own.\n"
      "if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)\n"
      "  add_executable({1}_example main.c)\n"
      "  target_link_libraries({1}_example PRIVATE {1})\n"
      "  set_target_properties({1}_example PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)\n"
      "endif()\n",
      banner.substr(3, banner.size() - 7), prefix);

  // ---- main.c: evaluates at the Chebyshev centre of the first region.
  std::vector<std::string> centre;
  {
    const explicit_::PwaRegion r0 = law.region(0);
    const qp::ChebyshevBall ball = qp::chebyshev_ball(r0.E, r0.e);
    const bool ok = ball.status == qp::LpStatus::optimal && ball.center.size() == p && ball.center.allFinite();
    for (Index j = 0; j < p; ++j) centre.push_back(lit.text(ok ? lit.rounded(ball.center(j), "region 0 centre") : 0.0));
  }
  std::string& m = out.example_main;
  m += banner;
  m += fmt::format("#include <stdio.h>\n\n#include \"{}.h\"\n\n", prefix);
  m += fmt::format(
      "int main(void) {{\n  /* The Chebyshev centre of region 0. */\n  const {} param[{}_N_PARAMETER] = {{", real_t, P);
  for (std::size_t j = 0; j < centre.size(); ++j) m += (j ? ", " : "") + centre[j];
  m += fmt::format(
      "}};\n"
      "  {0} u[{1}_N_OUTPUT];\n"
      "  int i;\n"
      "  if ({2}_evaluate(param, u) == {1}_OUTSIDE) {{\n"
      "    printf(\"outside the feasible set\\n\");\n"
      "    return 1;\n"
      "  }}\n"
      "  for (i = 0; i < {1}_N_OUTPUT; ++i) printf(\"u[%d] = %.9g\\n\", i, (double)u[i]);\n"
      "  return 0;\n"
      "}}\n",
      real_t, P, prefix);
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
