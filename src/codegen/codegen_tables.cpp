#include "codegen/codegen_tables.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <map>
#include <utility>

#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::codegen {

// File-local helpers in a namespace of their own (the unity build joins the stage's files).
namespace tables_detail {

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

// The value as the target holds it (rounded to float for float targets), checked.
class Rounding {
public:
  explicit Rounding(bool as_float) : as_float_(as_float) {}
  double operator()(double x, const std::string& what) const {
    if (!std::isfinite(x)) throw Error(fmt::format("{}: non-finite value {} cannot be generated", what, x));
    if (!as_float_) return x;
    const auto f = static_cast<float>(x);
    if (!std::isfinite(f)) throw Error(fmt::format("{}: the value {} is outside the range of float", what, x));
    return static_cast<double>(f);
  }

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
  std::vector<std::vector<double>> take_rows() { return std::move(rows_); }

private:
  bool signed_;
  std::map<std::vector<double>, std::int64_t> index_;
  std::vector<std::vector<double>> rows_;
};

// A region of the tables: a region of the law, or the pseudo-region of a law leaf.
struct TableRegion {
  Index region = -1;  // >= 0: a region of the controller
  Index leaf = -1;    // >= 0: the pseudo-region of a law leaf
};

// The law regions of a law leaf (its lattice, or its law).
std::vector<int> leaf_laws(const explicit_::SearchTree& tree, std::size_t lu) {
  if (lu < tree.leaf_lattice.size() && !tree.leaf_lattice[lu].empty()) return tree.leaf_lattice[lu];
  return std::vector<int>{tree.leaf_law[lu]};
}

std::vector<unsigned> leaf_terms(const explicit_::SearchTree& tree, std::size_t lu) {
  return lu < tree.leaf_lattice_terms.size() ? tree.leaf_lattice_terms[lu] : std::vector<unsigned>();
}

// The regions of the tables and the list of each leaf. Without law leaves: every region, in order.
// With law leaves: the regions that region leaves list, and one pseudo-region per law leaf (its
// boundary checks as rows, its law), so that the generated evaluation is the same for both kinds of leaf.
// Returns the leaf lists (indices into `regions`), one per leaf of the tree.
std::vector<std::vector<std::int64_t>> collect_regions(const explicit_::ExplicitController& law,
                                                       const explicit_::SearchTree& tree, bool has_law_leaves,
                                                       std::vector<TableRegion>& regions) {
  const Index n_regions = law.n_regions(), n_leaves = tree.n_leaves();
  const auto w = static_cast<std::size_t>(law.n_output() * (law.n_parameter() + 1));
  std::vector<Index> table_index(static_cast<std::size_t>(n_regions), -1);
  std::vector<std::vector<std::int64_t>> lists(static_cast<std::size_t>(n_leaves));
  if (!has_law_leaves) {
    for (Index r = 0; r < n_regions; ++r) {
      table_index[static_cast<std::size_t>(r)] = r;
      regions.push_back({r, -1});
    }
  }
  // Law leaves with the same law and the same checks (often none: cells inside the feasible set)
  // share one pseudo-region.
  std::map<std::pair<std::vector<double>, std::vector<int>>, Index> pseudo_index;
  for (Index l = 0; l < n_leaves; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    if (tree.is_law_leaf(l)) {
      std::vector<double> law_key;
      const std::vector<int> lrs = leaf_laws(tree, lu);
      for (int r : lrs) {
        const auto lr = static_cast<std::size_t>(r);
        law_key.insert(law_key.end(), law.law_table().begin() + static_cast<std::ptrdiff_t>(lr * w),
                       law.law_table().begin() + static_cast<std::ptrdiff_t>((lr + 1) * w));
      }
      law_key.push_back(static_cast<double>(lrs.size()));
      for (unsigned m : leaf_terms(tree, lu)) law_key.push_back(static_cast<double>(m));
      std::vector<int> checks = lu < tree.leaf_checks.size() ? tree.leaf_checks[lu] : std::vector<int>();
      std::sort(checks.begin(), checks.end());
      auto [it, inserted] =
          pseudo_index.try_emplace({std::move(law_key), std::move(checks)}, static_cast<Index>(regions.size()));
      if (inserted) regions.push_back({-1, l});
      lists[lu].push_back(it->second);
      continue;
    }
    for (int r : tree.leaf_regions[lu]) {
      auto& e = table_index[static_cast<std::size_t>(r)];
      if (e < 0) {
        e = static_cast<Index>(regions.size());
        regions.push_back({r, -1});
      }
      lists[lu].push_back(e);
    }
  }
  return lists;
}

// Leaves with the same list are stored once and the nodes point to the shared copy (in a tree with
// law leaves many cells end in the same pseudo-region); this also keeps the child indices small.
// Replaces `lists` by the distinct lists and returns the stored leaf of each leaf of the tree.
std::vector<std::int64_t> share_leaf_lists(std::vector<std::vector<std::int64_t>>& lists) {
  std::vector<std::int64_t> stored(lists.size());
  std::map<std::vector<std::int64_t>, std::int64_t> first;
  std::vector<std::vector<std::int64_t>> shared;
  for (std::size_t l = 0; l < lists.size(); ++l) {
    const auto [it, inserted] = first.try_emplace(lists[l], static_cast<std::int64_t>(shared.size()));
    if (inserted) shared.push_back(lists[l]);
    stored[l] = it->second;
  }
  lists = std::move(shared);
  return stored;
}

// Longest path from the root (Kahn's order over the internal nodes; a cycle leaves nodes unordered).
Index longest_path(const explicit_::SearchTree& tree) {
  const Index n_nodes = tree.n_nodes();
  Index depth = 0;
  if (n_nodes == 0) return depth;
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
  return depth;
}

// Row `h` of the tree's hyperplanes [a' b], times `sign`, rounded.
std::vector<double> tree_row(const explicit_::SearchTree& tree, Index h, double sign, const Rounding& round) {
  const Index p = tree.hyperplanes.cols();
  std::vector<double> row(static_cast<std::size_t>(p + 1));
  const std::string what = fmt::format("tree hyperplane {}", h);
  for (Index j = 0; j < p; ++j) row[static_cast<std::size_t>(j)] = round(sign * tree.hyperplanes(h, j), what);
  row[static_cast<std::size_t>(p)] = round(sign * tree.offsets(h), what);
  return row;
}

// The rows and laws of every table region: region_start, region_rows, region_law and, with lattice
// leaves, law_list, region_term and term_mask.
void fill_regions(const explicit_::ExplicitController& law, const explicit_::SearchTree& tree,
                  const std::vector<TableRegion>& regions, const Rounding& round, RowTable& hyperplanes, RowTable& laws,
                  CodegenTables& t) {
  const auto& E = law.E_table();
  const auto& e = law.e_table();
  const auto& start = law.start_table();
  const auto& L = law.law_table();
  const auto pu = static_cast<std::size_t>(law.n_parameter());
  const auto wu = static_cast<std::size_t>(law.n_output() * (law.n_parameter() + 1));
  auto& region_start = t.region_start.values;
  auto& region_rows = t.region_rows.values;
  region_start.push_back(0);
  for (const TableRegion& em : regions) {
    if (em.region >= 0) {
      const auto ru = static_cast<std::size_t>(em.region);
      for (Index i = start[ru]; i < start[ru + 1]; ++i) {
        const auto iu = static_cast<std::size_t>(i);
        std::vector<double> row(pu + 1);
        const std::string what = fmt::format("region {} row {}", em.region, i - start[ru]);
        for (std::size_t j = 0; j < pu; ++j) row[j] = round(E[iu * pu + j], what);
        row[pu] = round(e[iu], what);
        region_rows.push_back(hyperplanes.add(std::move(row)));
      }
    } else {
      const auto lu = static_cast<std::size_t>(em.leaf);
      if (lu < tree.leaf_checks.size())
        for (int code : tree.leaf_checks[lu])
          region_rows.push_back(hyperplanes.add(tree_row(tree, code / 2, (code & 1) ? -1.0 : 1.0, round)));
    }
    region_start.push_back(static_cast<std::int64_t>(region_rows.size()));
    const std::vector<int> lrs = em.region >= 0 ? std::vector<int>{static_cast<int>(em.region)}
                                                : leaf_laws(tree, static_cast<std::size_t>(em.leaf));
    if (t.lattice) {
      t.region_law.values.push_back(static_cast<std::int64_t>(t.law_list.values.size()));
      t.region_term.values.push_back(static_cast<std::int64_t>(t.term_mask.values.size()));
      if (em.region < 0)
        for (unsigned m : leaf_terms(tree, static_cast<std::size_t>(em.leaf))) t.term_mask.values.push_back(m);
    }
    for (int r : lrs) {
      const auto ru = static_cast<std::size_t>(r);
      std::vector<double> coeffs(wu);
      const std::string what = fmt::format("region {} law", ru);
      for (std::size_t k = 0; k < wu; ++k) coeffs[k] = round(L[ru * wu + k], what);
      (t.lattice ? t.law_list : t.region_law).values.push_back(laws.add(std::move(coeffs)));
    }
  }
  if (t.lattice) {
    auto& region_law = t.region_law.values;
    region_law.push_back(static_cast<std::int64_t>(t.law_list.values.size()));
    t.region_term.values.push_back(static_cast<std::int64_t>(t.term_mask.values.size()));
    for (std::size_t r = 0; r + 1 < region_law.size(); ++r)
      t.max_lattice_laws = std::max<Index>(t.max_lattice_laws, static_cast<Index>(region_law[r + 1] - region_law[r]));
  }
}

// The constant output bounds and the affine output limits (rows [a' b]).
void fill_output_limits(const explicit_::ExplicitController& law, const Rounding& round, CodegenTables& t) {
  const Index p = law.n_parameter();
  t.clamp = law.clamps_output();
  if (t.clamp)
    for (Index i = 0; i < law.n_output(); ++i) {
      t.out_min.push_back(round(law.output_min()(i), "output_min"));
      t.out_max.push_back(round(law.output_max()(i), "output_max"));
    }
  const auto& limits = law.output_limits();
  for (std::size_t k = 0; k < limits.size(); ++k) {
    std::vector<double> row(static_cast<std::size_t>(p + 1));
    const std::string what = fmt::format("output limit {}", k);
    for (Index j = 0; j < p; ++j) row[static_cast<std::size_t>(j)] = round(limits[k].a(j), what);
    row[static_cast<std::size_t>(p)] = round(limits[k].b, what);
    t.limits.push_back(std::move(row));
    t.limit_output.values.push_back(limits[k].output);
    t.limit_upper.values.push_back(limits[k].upper ? 1 : 0);
  }
}

// The node tables and the leaf tables. Children in one index space: internal nodes 0 .. n_nodes-1,
// then the stored leaves, or with direct leaves the table regions (n_regions: none, outside).
void fill_tree(const explicit_::SearchTree& tree, const std::vector<std::vector<std::int64_t>>& lists,
               const std::vector<std::int64_t>& stored_leaf, const Rounding& round, RowTable& hyperplanes,
               CodegenTables& t) {
  for (Index i = 0; i < t.n_nodes; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    t.node_test.values.push_back(hyperplanes.add(tree_row(tree, tree.node_hyperplane[iu], 1.0, round)));
    for (auto [c, dst] :
         {std::pair{tree.node_true[iu], &t.node_true.values}, std::pair{tree.node_false[iu], &t.node_false.values}}) {
      if (c >= 0) {
        dst->push_back(c);
        continue;
      }
      const std::int64_t leaf = stored_leaf[static_cast<std::size_t>(-(static_cast<std::int64_t>(c) + 1))];
      const auto& list = lists[static_cast<std::size_t>(leaf)];
      dst->push_back(t.n_nodes + (!t.direct ? leaf : list.empty() ? t.n_regions : list.front()));
    }
  }
  t.leaf_start.values.push_back(0);
  for (const auto& list : lists) {
    for (std::int64_t r : list) t.leaf_regions.values.push_back(r);
    t.leaf_start.values.push_back(static_cast<std::int64_t>(t.leaf_regions.values.size()));
  }
}

// Each index table's type; throws when a chosen type does not hold a table's values.
void choose_index_types(IndexType chosen, CodegenTables& t) {
  const std::int64_t imax = index_max(chosen);
  IndexType widest = IndexType::uint8;
  for (IndexTable CodegenTables::*m : t.index_tables()) {
    IndexTable& table = t.*m;
    const std::int64_t vmax = table.values.empty() ? 0 : *std::max_element(table.values.begin(), table.values.end());
    table.type = table_type(chosen, vmax);
    if (index_bytes(table.type) > index_bytes(widest)) widest = table.type;
    if (vmax > imax)
      throw Error(
          fmt::format("codegen: index type {} is too small: table {} needs values up to {} (the type holds "
                      "at most {}); choose a wider index type",
                      to_string(chosen), table.name, vmax, imax));
  }
  t.index_type = chosen == IndexType::automatic ? widest : chosen;
}

CodegenReport make_report(const CodegenTables& t, bool as_float) {
  CodegenReport st;
  const Index p = t.n_parameter, q = t.n_output;
  st.n_parameter = p;
  st.n_output = q;
  st.n_regions = t.n_regions;
  st.n_law_regions = t.n_law_regions;
  st.n_pseudo_regions = t.n_pseudo_regions;
  st.n_kept_regions = t.n_regions - t.n_pseudo_regions;
  st.n_region_rows = static_cast<Index>(t.region_rows.values.size());
  st.n_hyperplanes = static_cast<Index>(t.hyperplanes.size());
  st.n_laws = static_cast<Index>(t.laws.size());
  st.n_nodes = t.n_nodes;
  st.n_leaves = t.n_leaves;
  st.n_leaf_entries = t.n_leaf_entries;
  st.tree_depth = t.tree_depth;
  st.max_leaf_regions = t.max_leaf_regions;
  const auto& region_law = t.region_law.values;
  for (std::size_t r = 0; t.lattice && r + 1 < region_law.size(); ++r)
    st.n_lattice_regions += region_law[r + 1] - region_law[r] > 1 ? 1 : 0;
  const std::size_t rb = as_float ? 4 : 8;
  st.table_bytes =
      rb * static_cast<std::size_t>(std::max<Index>(st.n_hyperplanes, 1) * (p + 1) + st.n_laws * q * (p + 1));
  for (IndexTable CodegenTables::*m : t.index_tables())
    st.table_bytes += index_bytes((t.*m).type) * std::max<std::size_t>((t.*m).values.size(), 1);
  st.table_bytes += rb * t.limits.size() * static_cast<std::size_t>(p + 1);
  if (t.mirrored) st.table_bytes += rb * static_cast<std::size_t>(p);
  return st;
}

// main.c's parameter: the Chebyshev centre of region 0 (zero when it has none).
std::vector<double> example_param(const explicit_::ExplicitController& law, const Rounding& round) {
  const Index p = law.n_parameter();
  const explicit_::PwaRegion r0 = law.region(0);
  const qp::ChebyshevBall ball = qp::chebyshev_ball(r0.E, r0.e);
  const bool ok = ball.status == qp::LpStatus::optimal && ball.center.size() == p && ball.center.allFinite();
  std::vector<double> centre;
  for (Index j = 0; j < p; ++j) centre.push_back(ok ? round(ball.center(j), "region 0 centre") : 0.0);
  return centre;
}

}  // namespace tables_detail

std::vector<IndexTable CodegenTables::*> CodegenTables::index_tables() const {
  using T = CodegenTables;
  std::vector<IndexTable T::*> out;
  out.reserve(13);
  auto add = [&out](std::initializer_list<IndexTable T::*> members) {
    for (IndexTable T::*m : members) out.push_back(m);
  };
  if (n_nodes > 0) add({&T::node_test, &T::node_true, &T::node_false});
  if (!direct) add({&T::leaf_start, &T::leaf_regions});
  add({&T::region_start, &T::region_rows});
  if (lattice)
    add({&T::region_law, &T::law_list, &T::region_term, &T::term_mask});
  else
    add({&T::region_law});
  if (!limits.empty()) add({&T::limit_output, &T::limit_upper});
  return out;
}

CodegenTables make_tables(const explicit_::ExplicitController& law, const explicit_::SearchTree& tree,
                          const CodegenSettings& settings) {
  using namespace tables_detail;
  const bool as_float = settings.real == RealType::float32;
  CodegenTables t;
  const Index p = t.n_parameter = law.n_parameter();
  const Index q = t.n_output = law.n_output();
  const Index n_regions = t.n_law_regions = law.n_regions();
  require(p >= 1 && q >= 1, "codegen: the controller is empty");
  require(n_regions >= 1, "codegen: the controller has no region");
  t.tolerance = settings.tolerance >= 0 ? settings.tolerance : (as_float ? 1e-5 : law.tolerance());
  require(std::isfinite(t.tolerance), "codegen: tolerance must be finite");

  // The tree: sizes and indices (the same check as the controller's).
  if (const std::string fault = tree.fault(p, n_regions, q); !fault.empty()) throw Error("codegen: tree: " + fault);
  t.n_nodes = tree.n_nodes();
  const Index n_leaves = tree.n_leaves();
  for (Index l = 0; l < n_leaves; ++l) t.n_law_leaves += tree.is_law_leaf(l) ? 1 : 0;
  t.has_law_leaves = t.n_law_leaves > 0;
  for (const auto& lat : tree.leaf_lattice) t.lattice = t.lattice || !lat.empty();

  std::vector<TableRegion> regions;
  std::vector<std::vector<std::int64_t>> lists = collect_regions(law, tree, t.has_law_leaves, regions);
  const std::vector<std::int64_t> stored_leaf = share_leaf_lists(lists);
  if (t.n_nodes == 0) t.root_leaf = stored_leaf[static_cast<std::size_t>(tree.single_leaf)];
  t.n_leaves = static_cast<Index>(lists.size());
  for (const auto& list : lists) {
    t.n_leaf_entries += static_cast<Index>(list.size());
    t.max_leaf_regions = std::max(t.max_leaf_regions, static_cast<Index>(list.size()));
  }
  t.n_regions = static_cast<Index>(regions.size());
  for (const TableRegion& em : regions) t.n_pseudo_regions += em.region < 0 ? 1 : 0;
  // Direct leaves: when no stored leaf lists more than one region (a tree with law leaves, or one
  // region per leaf), a leaf child names its region itself and the leaf tables are not emitted.
  t.direct = t.n_nodes > 0 && t.max_leaf_regions <= 1;
  t.tree_depth = longest_path(tree);

  const Rounding round(as_float);
  RowTable hyperplanes(true), laws(false);
  fill_regions(law, tree, regions, round, hyperplanes, laws, t);
  fill_output_limits(law, round, t);
  fill_tree(tree, lists, stored_leaf, round, hyperplanes, t);
  t.hyperplanes = hyperplanes.take_rows();
  t.laws = laws.take_rows();
  choose_index_types(settings.index, t);
  t.mirrored = law.mirrored();
  if (t.mirrored)
    for (Index j = 0; j < p; ++j) t.mirror.push_back(round(law.mirror()(j), "mirror"));
  t.report = make_report(t, as_float);
  t.example_param = example_param(law, round);
  return t;
}

}  // namespace empc::codegen
