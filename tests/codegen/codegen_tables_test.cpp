#include "codegen/codegen_tables.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "explicit/line_laws.hpp"
#include "support/random_mpqp.hpp"

namespace empc::codegen {
namespace {

using Values = std::vector<std::int64_t>;
using Rows = std::vector<std::vector<double>>;

// One parameter x: u = -1 on [-2, -1], u = x on [-1, 1], u = 1 on [1, 2].
explicit_::ExplicitController three_intervals() {
  return explicit_::cases::line_law({{-2, -1, 0, -1}, {-1, 1, 1, 0}, {1, 2, 0, 1}});
}

// A tree over one parameter whose nodes test x <= offsets[node_hyperplane[i]].
explicit_::SearchTree tree_1d(const std::vector<double>& offsets) {
  explicit_::SearchTree t;
  t.p = 1;
  t.hyperplanes = Matrix::Ones(static_cast<Index>(offsets.size()), 1);
  t.offsets = Vector(static_cast<Index>(offsets.size()));
  for (std::size_t i = 0; i < offsets.size(); ++i) t.offsets(static_cast<Index>(i)) = offsets[i];
  return t;
}

std::vector<std::string> table_names(const CodegenTables& t) {
  std::vector<std::string> names;
  for (IndexTable CodegenTables::*m : t.index_tables()) names.push_back((t.*m).name);
  return names;
}

TEST(CodegenTables, HandBuiltTreeWithRegionLeaves) {
  // node 0: x <= -1 ? leaf {0} : node 1;  node 1: x <= 1 ? leaf {0, 1} : leaf {2}.
  auto tree = tree_1d({-1.0, 1.0});
  tree.node_hyperplane = {0, 1};
  tree.node_true = {-1, -2};
  tree.node_false = {1, -3};
  tree.leaf_regions = {{0}, {0, 1}, {2}};
  const CodegenTables t = make_tables(three_intervals(), tree, CodegenSettings{});
  // Rows in order of appearance, each [a b] with a >= 0; codes 2 h (+1 when negated).
  // Region 0: x <= -1 (h0), -x <= 2 (-h1); region 1: x <= 1 (h2), -x <= 1 (-h0); region 2: x <= 2
  // (h3), -x <= -1 (-h2). The tree's tests x <= -1 and x <= 1 are h0 and h2.
  EXPECT_EQ(t.hyperplanes, (Rows{{1, -1}, {1, -2}, {1, 1}, {1, 2}}));
  EXPECT_EQ(t.region_start.values, (Values{0, 2, 4, 6}));
  EXPECT_EQ(t.region_rows.values, (Values{0, 3, 4, 1, 6, 5}));
  EXPECT_EQ(t.laws, (Rows{{0, -1}, {1, 0}, {0, 1}}));
  EXPECT_EQ(t.region_law.values, (Values{0, 1, 2}));
  EXPECT_EQ(t.node_test.values, (Values{0, 4}));
  // Children: < 2 a node, else leaf child - 2.
  EXPECT_EQ(t.node_true.values, (Values{2, 3}));
  EXPECT_EQ(t.node_false.values, (Values{1, 4}));
  EXPECT_EQ(t.leaf_start.values, (Values{0, 1, 3, 4}));
  EXPECT_EQ(t.leaf_regions.values, (Values{0, 0, 1, 2}));
  EXPECT_FALSE(t.direct);
  EXPECT_FALSE(t.lattice);
  EXPECT_FALSE(t.has_law_leaves);
  EXPECT_EQ(t.n_regions, 3);
  EXPECT_EQ(t.n_nodes, 2);
  EXPECT_EQ(t.n_leaves, 3);
  EXPECT_EQ(t.n_leaf_entries, 4);
  EXPECT_EQ(t.max_leaf_regions, 2);
  EXPECT_EQ(t.tree_depth, 2);
  EXPECT_EQ(t.root_leaf, -1);
  EXPECT_EQ(table_names(t), (std::vector<std::string>{"node_test", "node_true", "node_false", "leaf_start",
                                                      "leaf_regions", "region_start", "region_rows", "region_law"}));
  // Every table's values fit in 8 bits.
  for (IndexTable CodegenTables::*m : t.index_tables()) EXPECT_EQ((t.*m).type, IndexType::uint8) << (t.*m).name;
  EXPECT_EQ(t.index_type, IndexType::uint8);
  ASSERT_EQ(t.example_param.size(), 1u);
  EXPECT_NEAR(t.example_param[0], -1.5, 1e-9);  // the centre of [-2, -1]
  EXPECT_EQ(t.tolerance, three_intervals().tolerance());
  // 4 hyperplanes and 3 laws of 2 doubles, 27 one-byte index values.
  EXPECT_EQ(t.report.table_bytes, 8u * (4 * 2 + 3 * 2) + 27u);
}

TEST(CodegenTables, LeavesWithEqualListsAreStoredOnce) {
  auto tree = tree_1d({0.0, 0.5});
  tree.node_hyperplane = {0, 1};
  tree.node_true = {1, -2};
  tree.node_false = {-1, -3};
  tree.leaf_regions = {{0, 1, 2}, {1, 2}, {0, 1, 2}};
  const CodegenTables t = make_tables(three_intervals(), tree, CodegenSettings{});
  EXPECT_EQ(t.n_leaves, 2);
  EXPECT_EQ(t.n_leaf_entries, 5);
  EXPECT_EQ(t.leaf_start.values, (Values{0, 3, 5}));
  EXPECT_EQ(t.leaf_regions.values, (Values{0, 1, 2, 1, 2}));
  // Leaves 0 and 2 of the tree are stored leaf 0.
  EXPECT_EQ(t.node_true.values, (Values{1, 2 + 1}));
  EXPECT_EQ(t.node_false.values, (Values{2 + 0, 2 + 0}));
}

TEST(CodegenTables, WithoutNodesTheRootLeafListsTheCandidates) {
  auto tree = tree_1d({});
  tree.leaf_regions = {{2, 0, 1}};
  tree.single_leaf = 0;
  const CodegenTables t = make_tables(three_intervals(), tree, CodegenSettings{});
  EXPECT_EQ(t.n_nodes, 0);
  EXPECT_EQ(t.root_leaf, 0);
  EXPECT_EQ(t.tree_depth, 0);
  EXPECT_EQ(t.leaf_regions.values, (Values{2, 0, 1}));
  EXPECT_EQ(table_names(t),
            (std::vector<std::string>{"leaf_start", "leaf_regions", "region_start", "region_rows", "region_law"}));
}

TEST(CodegenTables, DirectLeavesNameTheirRegion) {
  // node 0: x <= -1 ? {0} : node 1;  node 1: x <= 1 ? {1} : {} (outside).
  auto tree = tree_1d({-1.0, 1.0});
  tree.node_hyperplane = {0, 1};
  tree.node_true = {-1, -2};
  tree.node_false = {1, -3};
  tree.leaf_regions = {{0}, {1}, {}};
  const CodegenTables t = make_tables(three_intervals(), tree, CodegenSettings{});
  EXPECT_TRUE(t.direct);
  EXPECT_EQ(t.node_true.values, (Values{2 + 0, 2 + 1}));
  EXPECT_EQ(t.node_false.values, (Values{1, 2 + 3}));  // N_NODES + N_REGIONS: outside
  EXPECT_EQ(table_names(t), (std::vector<std::string>{"node_test", "node_true", "node_false", "region_start",
                                                      "region_rows", "region_law"}));
}

// node 0: x <= 0 ? node 1 : law leaf 0 (law of region 1, no check);  node 1: x <= -1 ? law leaf 1
// (law of region 0, check x >= -2) : law leaf 2 (law of region 1, no check).
explicit_::SearchTree law_leaf_tree() {
  auto tree = tree_1d({0.0, -1.0, -2.0});
  tree.node_hyperplane = {0, 1};
  tree.node_true = {1, -2};
  tree.node_false = {-1, -3};
  tree.leaf_regions = {{}, {}, {}};
  tree.leaf_law = {1, 0, 1};
  tree.leaf_checks = {{}, {2 * 2 + 1}, {}};
  return tree;
}

TEST(CodegenTables, LawLeavesWithTheSameLawAndChecksSharePseudoRegions) {
  const CodegenTables t = make_tables(three_intervals(), law_leaf_tree(), CodegenSettings{});
  EXPECT_TRUE(t.has_law_leaves);
  EXPECT_EQ(t.n_law_leaves, 3);
  EXPECT_EQ(t.n_regions, 2);  // leaves 0 and 2 share pseudo-region 0
  EXPECT_EQ(t.n_pseudo_regions, 2);
  EXPECT_EQ(t.report.n_kept_regions, 0);
  EXPECT_TRUE(t.direct);
  EXPECT_EQ(t.n_leaves, 2);
  // Pseudo-region 1 checks -x <= 2, stored as -h0 with h0 = [1 -2]; the tree's tests follow.
  EXPECT_EQ(t.hyperplanes, (Rows{{1, -2}, {1, 0}, {1, -1}}));
  EXPECT_EQ(t.region_start.values, (Values{0, 0, 1}));
  EXPECT_EQ(t.region_rows.values, (Values{1}));
  EXPECT_EQ(t.laws, (Rows{{1, 0}, {0, -1}}));
  EXPECT_EQ(t.region_law.values, (Values{0, 1}));
  EXPECT_EQ(t.node_test.values, (Values{2, 4}));
  EXPECT_EQ(t.node_true.values, (Values{1, 2 + 1}));
  EXPECT_EQ(t.node_false.values, (Values{2 + 0, 2 + 0}));
}

TEST(CodegenTables, LatticeLeavesListTheirLawsAndTerms) {
  auto tree = law_leaf_tree();
  tree.leaf_lattice = {{}, {}, {1, 0, 2}};
  tree.leaf_lattice_terms = {{}, {}, {3u, 4u}};  // max(min(L1, L0), L2)
  const CodegenTables t = make_tables(three_intervals(), tree, CodegenSettings{});
  EXPECT_TRUE(t.lattice);
  EXPECT_EQ(t.n_regions, 3);  // leaf 2 no longer shares leaf 0's pseudo-region
  EXPECT_EQ(t.laws, (Rows{{1, 0}, {0, -1}, {0, 1}}));
  EXPECT_EQ(t.region_law.values, (Values{0, 1, 2, 5}));
  EXPECT_EQ(t.law_list.values, (Values{0, 1, 0, 1, 2}));
  EXPECT_EQ(t.region_term.values, (Values{0, 0, 0, 2}));
  EXPECT_EQ(t.term_mask.values, (Values{3, 4}));
  EXPECT_EQ(t.max_lattice_laws, 3);
  EXPECT_EQ(t.report.n_lattice_regions, 1);
  EXPECT_EQ(table_names(t),
            (std::vector<std::string>{"node_test", "node_true", "node_false", "region_start", "region_rows",
                                      "region_law", "law_list", "region_term", "term_mask"}));
}

TEST(CodegenTables, OutputBoundsLimitsMirrorAndFloatRounding) {
  auto law = three_intervals();
  law.set_output_bounds(Vector::Constant(1, -0.7), Vector::Constant(1, 0.7));
  explicit_::OutputLimit up;
  up.output = 0;
  up.a = Vector::Constant(1, 0.25);
  up.b = 0.1;
  up.upper = true;
  explicit_::OutputLimit down = up;  // the mirror image, which point symmetry needs
  down.b = -0.1;
  down.upper = false;
  law.set_output_limits({up, down});
  law.set_mirror(Vector::Constant(1, 1.0));
  CodegenSettings s;
  s.real = RealType::float32;
  const CodegenTables t = make_tables(law, sequential_tree(3, 1), s);
  auto f = [](double x) { return static_cast<double>(static_cast<float>(x)); };
  EXPECT_TRUE(t.clamp);
  EXPECT_EQ(t.out_min, std::vector<double>{f(-0.7)});
  EXPECT_EQ(t.out_max, std::vector<double>{f(0.7)});
  EXPECT_EQ(t.limits, (Rows{{0.25, f(0.1)}, {0.25, f(-0.1)}}));
  EXPECT_EQ(t.limit_output.values, (Values{0, 0}));
  EXPECT_EQ(t.limit_upper.values, (Values{1, 0}));
  EXPECT_TRUE(t.mirrored);
  EXPECT_EQ(t.mirror, std::vector<double>{1.0});
  EXPECT_EQ(t.tolerance, 1e-5);  // the float default
  EXPECT_EQ(table_names(t).back(), "limit_upper");
}

// 300 unit intervals [i, i + 1] with u = i mod 2 and one leaf listing them all.
explicit_::ExplicitController many_intervals(Index n) {
  std::vector<explicit_::PwaRegion> regions;
  for (Index i = 0; i < n; ++i) {
    explicit_::PwaRegion r;
    r.E = Matrix(2, 1);
    r.E << 1.0, -1.0;
    r.e = Vector(2);
    r.e << static_cast<double>(i + 1), -static_cast<double>(i);
    r.K = Matrix::Zero(1, 1);
    r.k = Vector::Constant(1, static_cast<double>(i % 2));
    regions.push_back(r);
  }
  return explicit_::ExplicitController(regions, 1, 1);
}

TEST(CodegenTables, AutomaticIndexTypesAreTheNarrowestAndChosenOnesAreChecked) {
  const Index n = 300;
  auto tree = tree_1d({});
  tree.leaf_regions.emplace_back();
  for (Index r = 0; r < n; ++r) tree.leaf_regions[0].push_back(static_cast<int>(r));
  tree.single_leaf = 0;
  const CodegenTables t = make_tables(many_intervals(n), tree, CodegenSettings{});
  EXPECT_EQ(t.hyperplanes.size(), static_cast<std::size_t>(n + 1));  // neighbours share their facet
  EXPECT_EQ(t.laws.size(), 2u);
  EXPECT_EQ(t.leaf_start.type, IndexType::uint16);    // {0, 300}
  EXPECT_EQ(t.leaf_regions.type, IndexType::uint16);  // up to 299
  EXPECT_EQ(t.region_rows.type, IndexType::uint16);   // codes up to 2 * 300 + 1
  EXPECT_EQ(t.region_law.type, IndexType::uint8);     // 0 or 1
  EXPECT_EQ(t.index_type, IndexType::uint16);
  CodegenSettings s;
  s.index = IndexType::int32;
  const CodegenTables wide = make_tables(many_intervals(n), tree, s);
  for (IndexTable CodegenTables::*m : wide.index_tables()) EXPECT_EQ((wide.*m).type, IndexType::int32);
  EXPECT_GT(wide.report.table_bytes, t.report.table_bytes);
  s.index = IndexType::int8;
  try {
    make_tables(many_intervals(n), tree, s);
    ADD_FAILURE() << "int8 accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("table leaf_start needs values up to 300"), std::string::npos) << e.what();
  }
}

TEST(CodegenTables, TablesReproduceTheLawOfARandomMpqp) {
  empc::testing::RandomMpqpOptions o;
  o.n = 3;
  o.m = 10;
  o.p = 2;
  const auto solution = mpqp::solve_mpqp(empc::testing::random_mpqp(3, o));
  const explicit_::ExplicitController law(solution, 2);
  auto tree = tree_1d({});
  tree.p = 2;
  tree.hyperplanes.resize(0, 2);
  tree.leaf_regions.emplace_back();
  for (Index r = 0; r < law.n_regions(); ++r) tree.leaf_regions[0].push_back(static_cast<int>(r));
  tree.single_leaf = 0;
  const CodegenTables t = make_tables(law, tree, CodegenSettings{});
  ASSERT_EQ(t.n_regions, law.n_regions());
  ASSERT_EQ(t.region_start.values.size(), static_cast<std::size_t>(law.n_regions() + 1));
  EXPECT_EQ(t.region_start.values.back(), static_cast<std::int64_t>(t.region_rows.values.size()));
  EXPECT_EQ(t.report.n_region_rows, static_cast<Index>(t.region_rows.values.size()));
  // Each region's rows and law, read back through the codes, are the law's.
  for (Index r = 0; r < law.n_regions(); ++r) {
    const explicit_::PwaRegion reg = law.region(r);
    const auto ru = static_cast<std::size_t>(r);
    ASSERT_EQ(t.region_start.values[ru + 1] - t.region_start.values[ru], reg.E.rows());
    for (Index i = 0; i < reg.E.rows(); ++i) {
      const std::int64_t code = t.region_rows.values[static_cast<std::size_t>(t.region_start.values[ru] + i)];
      const auto& h = t.hyperplanes[static_cast<std::size_t>(code / 2)];
      const double sign = code % 2 ? -1.0 : 1.0;
      for (Index j = 0; j < 2; ++j) EXPECT_EQ(sign * h[static_cast<std::size_t>(j)], reg.E(i, j));
      EXPECT_EQ(sign * h[2], reg.e(i));
    }
    const auto& coeffs = t.laws[static_cast<std::size_t>(t.region_law.values[ru])];
    for (Index i = 0; i < 2; ++i) {
      for (Index j = 0; j < 2; ++j) EXPECT_EQ(coeffs[static_cast<std::size_t>(i * 3 + j)], reg.K(i, j));
      EXPECT_EQ(coeffs[static_cast<std::size_t>(i * 3 + 2)], reg.k(i));
    }
  }
  EXPECT_LT(t.hyperplanes.size(), t.region_rows.values.size());  // neighbours share facets
}

}  // namespace
}  // namespace empc::codegen
