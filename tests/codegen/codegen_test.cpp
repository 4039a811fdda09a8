#include "empc/codegen/codegen.hpp"

#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <iostream>
#include <memory>
#include <random>
#include <sstream>

#include "codegen/codegen_support.hpp"
#include "empc/core/error.hpp"
#include "empc/core/version.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/merge.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/symmetry.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "support/random_mpqp.hpp"

namespace empc::codegen {
namespace {

using testing::CResult;

// ---------------------------------------------------------------------------------------------
// Problems, solved once per test binary.

struct Problem {
  mpqp::ExplicitSolution solution;
  Index n_output = 1;
  std::string name;
};

const Problem& fj(int horizon) {
  static std::unique_ptr<Problem> cache[8];
  auto& slot = cache[horizon];
  if (!slot) {
    slot = std::make_unique<Problem>();
    const auto cm = mpc::condense(mpc::flexible_joint_benchmark(horizon));
    slot->solution = mpqp::solve_mpqp(cm.qp);
    slot->n_output = cm.nu;
    slot->name = "fj" + std::to_string(horizon);
  }
  return *slot;
}

const Problem& random_problem() {
  static std::unique_ptr<Problem> slot;
  if (!slot) {
    slot = std::make_unique<Problem>();
    empc::testing::RandomMpqpOptions o;
    o.n = 3;
    o.m = 12;
    o.p = 3;
    o.margin = 0.3;
    slot->solution = mpqp::solve_mpqp(empc::testing::random_mpqp(7, o));
    slot->n_output = 2;
    slot->name = "rand";
  }
  return *slot;
}

// Sampling box: the region of interest where finite, else the spread of the regions' centres;
// enlarged by 15% on each side so that part of the samples lie outside the feasible set.
void sampling_box(const mpqp::ExplicitSolution& s, Vector& lo, Vector& hi) {
  lo.resize(s.p);
  hi.resize(s.p);
  for (Index j = 0; j < s.p; ++j) {
    double a = std::numeric_limits<double>::infinity(), b = -a;
    for (const auto& r : s.regions) {
      a = std::min(a, r.center(j) - r.radius);
      b = std::max(b, r.center(j) + r.radius);
    }
    if (s.theta_lb.size() == s.p && std::isfinite(s.theta_lb(j))) a = s.theta_lb(j);
    if (s.theta_ub.size() == s.p && std::isfinite(s.theta_ub(j))) b = s.theta_ub(j);
    const double w = b - a;
    lo(j) = a - 0.15 * w;
    hi(j) = b + 0.15 * w;
  }
}

// Half of the samples uniform in the sampling box, half near the regions (a random region's centre
// plus up to three radii in each direction), so that both the inside and the outside are well covered.
std::vector<Vector> samples(const mpqp::ExplicitSolution& s, std::size_t count, unsigned seed) {
  Vector lo, hi;
  sampling_box(s, lo, hi);
  auto out = testing::sample_box(lo, hi, count, seed);
  std::mt19937_64 gen(seed + 1000);
  std::uniform_int_distribution<std::size_t> pick(0, s.regions.size() - 1);
  std::uniform_real_distribution<double> unif(-3.0, 3.0);
  for (std::size_t i = 0; i < count / 2; ++i) {
    const auto& r = s.regions[pick(gen)];
    for (Index j = 0; j < s.p; ++j) out[i](j) = r.center(j) + r.radius * unif(gen);
  }
  return out;
}

struct Comparison {
  long found = 0, outside = 0;  // as the library says
  long near_boundary = 0;       // mismatches excused by a facet closer than the skip distance
  double max_du = 0;            // over points both found
  CodegenReport stats;
};

void check_with_library(const explicit_::ExplicitController& law, const std::vector<Vector>& thetas,
                        const std::vector<testing::CResult>& got, const std::string& name, double tol_u, bool rel,
                        double skip, Comparison& c);

// Runs the code generated for (law, tree) on `count` samples of the box and compares with the
// library's sequential evaluation of `law`. tol_u: |du| <= tol_u * (rel ? max(1, |u|) : 1).
// Mismatches (status or u) are excused only when theta lies within `skip` of a facet (skip = 0: none).
Comparison compare(const explicit_::ExplicitController& law, const explicit_::SearchTree& tree,
                   const std::vector<Vector>& thetas, RealType real, const std::string& name, double tol_u, bool rel,
                   double skip) {
  CodegenSettings o;
  o.prefix = "ctl_" + name;
  o.real = real;
  o.source = name;
  const GeneratedCode code = generate_c(law, tree, o);
  const auto got = testing::compile_and_run(code, testing::temp_folder(name), thetas);
  Comparison c;
  c.stats = code.stats;
  if (got.size() != thetas.size()) return c;
  check_with_library(law, thetas, got, name, tol_u, rel, skip, c);
  return c;
}

// The answers `got` of generated code on `thetas` against the library's sequential evaluation of
// `law` (the counts and max |du| into c), as compare() describes.
void check_with_library(const explicit_::ExplicitController& law, const std::vector<Vector>& thetas,
                        const std::vector<testing::CResult>& got, const std::string& name, double tol_u, bool rel,
                        double skip, Comparison& c) {
  Vector u(law.n_output());
  long reported = 0;
  for (std::size_t i = 0; i < thetas.size(); ++i) {
    const bool found = law.evaluate(thetas[i], u) == explicit_::EvalStatus::found;
    (found ? c.found : c.outside) += 1;
    bool ok = got[i].status == (found ? 0 : 1);
    double du = 0;
    if (ok && found) {
      du = (got[i].u - u).cwiseAbs().maxCoeff();
      const double scale = rel ? std::max(1.0, u.cwiseAbs().maxCoeff()) : 1.0;
      ok = du <= tol_u * scale;
    }
    if (!ok && skip > 0 && testing::facet_distance(law, thetas[i]) < skip) {
      ++c.near_boundary;
      continue;
    }
    if (found && got[i].status == 0) c.max_du = std::max(c.max_du, du);
    if (!ok && reported++ < 5)
      ADD_FAILURE() << name << " sample " << i << ": library " << (found ? "found" : "outside") << ", C status "
                    << got[i].status << ", |du| " << du;
  }
  EXPECT_EQ(reported, 0) << name;
}

Comparison compare(const Problem& pr, const explicit_::SearchTree& tree, RealType real, const std::string& name,
                   std::size_t count, unsigned seed, double tol_u, bool rel, double skip) {
  const explicit_::ExplicitController law(pr.solution, pr.n_output);
  return compare(law, tree, samples(pr.solution, count, seed), real, name, tol_u, rel, skip);
}

constexpr std::size_t kSamples = 100000;

// ---------------------------------------------------------------------------------------------
// Literals, names, options.

TEST(CLiteral, DoublesAreShortestAndReadBackExactly) {
  EXPECT_EQ(c_literal(0.1, false), "0.1");
  EXPECT_EQ(c_literal(1.0, false), "1.0");
  EXPECT_EQ(c_literal(-2.5e-7, false), "-2.5e-07");
  EXPECT_EQ(c_literal(-0.0, false), "-0.0");
  EXPECT_EQ(c_literal(1e20, false), "1e+20");
  const double values[] = {
      1.0 / 3.0,           5e-324,   1.7976931348623157e308, -123456789012345678901.0, 2.2250738585072014e-308,
      0.30000000000000004, 12345.678};
  for (double x : values) {
    const std::string s = c_literal(x, false);
    EXPECT_TRUE(s.find_first_of(".e") != std::string::npos) << s;  // a floating literal, never an integer one
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), x) << s;
    EXPECT_LE(s.size(), 24u) << s;
  }
}

TEST(CLiteral, FloatsAreTheFloatValuesShortestTextWithSuffix) {
  EXPECT_EQ(c_literal(0.1, true), "0.1f");
  EXPECT_EQ(c_literal(1.0, true), "1.0f");
  EXPECT_EQ(c_literal(16777217.0, true), "16777216.0f");  // rounds to the float first
  EXPECT_EQ(c_literal(1.0 / 3.0, true), "0.33333334f");
  const double values[] = {1.0 / 3.0, 1e-40, 3.4028234663852886e38, -7.25e-3, 0.1};
  for (double x : values) {
    const std::string s = c_literal(x, true);
    ASSERT_EQ(s.back(), 'f');
    EXPECT_EQ(std::strtof(s.c_str(), nullptr), static_cast<float>(x)) << s;
  }
}

TEST(CLiteral, RefusesNonFiniteAndFloatOverflow) {
  EXPECT_THROW(c_literal(std::numeric_limits<double>::quiet_NaN(), false), Error);
  EXPECT_THROW(c_literal(std::numeric_limits<double>::infinity(), true), Error);
  EXPECT_THROW(c_literal(-std::numeric_limits<double>::infinity(), false), Error);
  EXPECT_THROW(c_literal(1e39, true), Error);
  EXPECT_EQ(c_literal(1e39, false), "1e+39");
}

TEST(Types, ParseAndRanges) {
  EXPECT_EQ(parse_real_type("float"), RealType::float32);
  EXPECT_EQ(parse_real_type("double"), RealType::float64);
  EXPECT_THROW(parse_real_type("half"), Error);
  EXPECT_EQ(parse_index_type("int16"), IndexType::int16);
  EXPECT_EQ(parse_index_type("uint32_t"), IndexType::uint32);
  EXPECT_THROW(parse_index_type("int64"), Error);
  EXPECT_EQ(index_max(IndexType::int8), 127);
  EXPECT_EQ(index_max(IndexType::uint16), 65535);
  EXPECT_EQ(index_max(IndexType::int32), 2147483647);
}

// ---------------------------------------------------------------------------------------------
// Misuse.

TEST(Generate, IndexTypeTooSmallIsAnError) {
  const Problem& pr = fj(4);
  const auto tree = sequential_tree(static_cast<Index>(pr.solution.regions.size()), pr.solution.p);
  // Every region listed 30 times: leaf_start reaches 30 * 1183 = 35490 > 32767.
  auto long_tree = tree;
  for (int k = 0; k < 29; ++k)
    long_tree.leaf_regions[0].insert(long_tree.leaf_regions[0].end(), tree.leaf_regions[0].begin(),
                                     tree.leaf_regions[0].end());
  CodegenSettings o;
  for (IndexType t : {IndexType::int8, IndexType::uint8, IndexType::int16}) {
    o.index = t;
    // 1183 regions need more than 8 bits.
    try {
      generate_c(pr.solution, 1, t == IndexType::int16 ? long_tree : tree, o);
      ADD_FAILURE() << "index type " << to_string(t) << " accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("too small"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::string(to_string(t))), std::string::npos) << e.what();
    }
  }
  o.index = IndexType::int16;
  EXPECT_NO_THROW(generate_c(pr.solution, 1, tree, o));
  o.index = IndexType::uint16;
  const auto code = generate_c(pr.solution, 1, long_tree, o);
  EXPECT_EQ(code.stats.n_leaf_entries, 30 * code.stats.n_regions);
}

TEST(Generate, AutomaticIndexTypesAreTheNarrowestPerTable) {
  const Problem& pr = fj(4);
  const auto tree = sequential_tree(static_cast<Index>(pr.solution.regions.size()), pr.solution.p);
  CodegenSettings o;
  EXPECT_EQ(o.index, IndexType::automatic);  // the default
  EXPECT_EQ(parse_index_type("auto"), IndexType::automatic);
  const auto narrow = generate_c(pr.solution, 1, tree, o);
  o.index = IndexType::uint32;
  const auto wide = generate_c(pr.solution, 1, tree, o);
  // 1183 regions: the region tables need 16 bits, the rows (tens of thousands of codes) 16 or 32; a
  // table of at most 255 values gets 8 bits. Every table is declared with its own type.
  auto declared = [&](const std::string& src, const std::string& table) {
    const auto at = src.find("_" + table + "[");
    if (at == std::string::npos) return std::string();
    const auto line = src.rfind("static const ", at);
    return src.substr(line + 13, src.find(' ', line + 13) - line - 13);
  };
  EXPECT_EQ(declared(narrow.source, "region_law"), "uint16_t");
  EXPECT_EQ(declared(narrow.source, "leaf_start"), "uint16_t");  // {0, 1183}
  EXPECT_EQ(declared(wide.source, "region_law"), "empc_controller_index");
  const std::int64_t max_start = narrow.stats.n_region_rows;
  EXPECT_EQ(declared(narrow.source, "region_start"), max_start <= 65535 ? "uint16_t" : "uint32_t");
  EXPECT_LT(narrow.stats.table_bytes, wide.stats.table_bytes);
  // The typedef names the widest type used.
  EXPECT_NE(narrow.header.find(max_start <= 65535 ? "typedef uint16_t empc_controller_index;"
                                                  : "typedef uint32_t empc_controller_index;"),
            std::string::npos);
}

TEST(Generate, LeavesWithTheSameListAreStoredOnce) {
  const Problem& pr = random_problem();
  const auto n = static_cast<Index>(pr.solution.regions.size());
  // One node whose two children list the same regions: one stored leaf, both children point to it.
  auto tree = sequential_tree(n, pr.solution.p);
  tree.single_leaf = -1;
  tree.hyperplanes = Matrix::Zero(1, pr.solution.p);
  tree.hyperplanes(0, 0) = 1.0;
  tree.offsets = Vector::Zero(1);
  tree.node_hyperplane = {0};
  tree.node_true = {-1};
  tree.node_false = {-2};
  tree.leaf_regions.push_back(tree.leaf_regions[0]);
  const auto code = generate_c(pr.solution, 2, tree, CodegenSettings{});
  EXPECT_EQ(code.stats.n_nodes, 1);
  EXPECT_EQ(code.stats.n_leaves, 1);
  EXPECT_EQ(code.stats.n_leaf_entries, n);
  // Child values >= N_NODES name leaves: both are leaf 0, i.e. 1.
  EXPECT_NE(code.source.find("_node_true[1] = {\n  1\n}"), std::string::npos) << code.source.substr(0, 4000);
  EXPECT_NE(code.source.find("_node_false[1] = {\n  1\n}"), std::string::npos);
}

TEST(Generate, RefusesNonFiniteNumbers) {
  const Problem& pr = random_problem();
  const auto tree = sequential_tree(static_cast<Index>(pr.solution.regions.size()), pr.solution.p);
  {
    auto s = pr.solution;
    s.regions[1].E(0, 0) = std::numeric_limits<double>::quiet_NaN();
    EXPECT_THROW(generate_c(s, 2, tree), Error);
  }
  {
    auto s = pr.solution;
    s.regions.back().k(1) = std::numeric_limits<double>::infinity();
    EXPECT_THROW(generate_c(s, 2, tree), Error);
    EXPECT_NO_THROW(generate_c(s, 1, tree));  // the law's output is only z(0)
  }
  {
    auto s = pr.solution;
    s.regions[0].K(0, 0) = 1e300;  // finite in double, not in float
    EXPECT_NO_THROW(generate_c(s, 2, tree));
    CodegenSettings o;
    o.real = RealType::float32;
    EXPECT_THROW(generate_c(s, 2, tree, o), Error);
  }
}

TEST(Generate, RefusesInvalidTreesAndPrefixes) {
  const Problem& pr = random_problem();
  const auto nr = static_cast<Index>(pr.solution.regions.size());
  auto good = sequential_tree(nr, pr.solution.p);
  EXPECT_NO_THROW(generate_c(pr.solution, 2, good));
  CodegenSettings o;
  for (const char* bad : {"", "9lives", "int", "a-b", "with space"}) {
    o.prefix = bad;
    EXPECT_THROW(generate_c(pr.solution, 2, good, o), Error) << bad;
  }
  auto t = good;
  t.leaf_regions[0].push_back(static_cast<int>(nr));
  EXPECT_THROW(generate_c(pr.solution, 2, t), Error);  // region out of range
  t = good;
  t.p = 5;
  EXPECT_THROW(generate_c(pr.solution, 2, t), Error);
  // Two nodes pointing at each other: a cycle below the root.
  explicit_::SearchTree c;
  c.p = pr.solution.p;
  c.hyperplanes = Matrix::Identity(1, c.p);
  c.offsets = Vector::Zero(1);
  c.node_hyperplane = {0, 0, 0};
  c.node_true = {1, 2, -1};
  c.node_false = {-1, -1, 1};
  c.leaf_regions = {{0}};
  EXPECT_THROW(generate_c(pr.solution, 2, c), Error);
  c.node_false = {-1, -1, -2};  // leaf 1 does not exist
  c.node_true = {1, 2, -1};
  EXPECT_THROW(generate_c(pr.solution, 2, c), Error);
  EXPECT_THROW(generate_c(pr.solution, 0, good), Error);
  EXPECT_THROW(generate_c(pr.solution, 4, good), Error);
}

TEST(Generate, BannerSizesAndStructure) {
  const Problem& pr = random_problem();
  const auto nr = static_cast<Index>(pr.solution.regions.size());
  CodegenSettings o;
  o.prefix = "mpc_law";
  o.source = "/data/solutions/rand.empc";
  const GeneratedCode code = generate_c(pr.solution, 2, sequential_tree(nr, pr.solution.p), o);
  const std::string banner = "generated by empc " + std::string(empc::kVersion) +
                             " from /data/solutions/rand.empc: a law of " + std::to_string(nr) +
                             " regions; do not edit";
  for (const std::string* f : {&code.header, &code.source, &code.cmake, &code.example_main})
    EXPECT_NE(f->find(banner), std::string::npos) << f->substr(0, 200);
  EXPECT_NE(code.header.find("#define MPC_LAW_N_REGIONS " + std::to_string(nr) + " /* in the tables: every region"),
            std::string::npos);
  EXPECT_EQ(code.stats.n_law_regions, nr);
  EXPECT_EQ(code.stats.n_kept_regions, nr);
  EXPECT_EQ(code.stats.n_pseudo_regions, 0);
  EXPECT_NE(code.header.find("#define MPC_LAW_N_PARAMETER 3\n"), std::string::npos);
  EXPECT_NE(code.header.find("#define MPC_LAW_N_OUTPUT 2\n"), std::string::npos);
  EXPECT_NE(code.header.find("#define MPC_LAW_FOUND 0\n"), std::string::npos);
  EXPECT_NE(code.header.find("#define MPC_LAW_OUTSIDE 1 "), std::string::npos);
  EXPECT_NE(code.header.find("int mpc_law_evaluate(const mpc_law_real param[MPC_LAW_N_PARAMETER], "
                             "mpc_law_real u[MPC_LAW_N_OUTPUT]);"),
            std::string::npos);
  // Only standard headers, no allocation, every table static const.
  for (const std::string* f : {&code.header, &code.source}) {
    EXPECT_EQ(f->find("malloc"), std::string::npos);
    std::size_t pos = 0;
    while ((pos = f->find("#include", pos)) != std::string::npos) {
      const std::string inc = f->substr(pos, f->find('\n', pos) - pos);
      EXPECT_TRUE(inc == "#include <stdint.h>" || inc == "#include \"mpc_law.h\"") << inc;
      ++pos;
    }
  }
  std::size_t pos = 0;
  while ((pos = code.source.find("] = {", pos)) != std::string::npos) {
    const std::size_t line = code.source.rfind('\n', pos) + 1;
    EXPECT_EQ(code.source.compare(line, 13, "static const "), 0) << code.source.substr(line, pos - line);
    ++pos;
  }
  // A comment cannot be closed by the source path.
  o.source = "evil */ int x; /*";
  const GeneratedCode evil = generate_c(pr.solution, 2, sequential_tree(nr, pr.solution.p), o);
  EXPECT_EQ(evil.source.find("evil */"), std::string::npos);
  // The stats agree with the solution.
  Index rows = 0;
  for (const auto& r : pr.solution.regions) rows += r.E.rows();
  EXPECT_EQ(code.stats.n_region_rows, rows);
  EXPECT_LE(code.stats.n_hyperplanes, rows);
  EXPECT_LT(code.stats.n_hyperplanes, rows);  // neighbours share facets
  EXPECT_LE(code.stats.n_laws, nr);
  EXPECT_EQ(code.stats.tree_depth, 0);
  EXPECT_EQ(code.stats.max_leaf_regions, nr);
}

// ---------------------------------------------------------------------------------------------
// The generated code against the library, compiled and run.

class Compiled : public ::testing::Test {
protected:
  void SetUp() override {
    if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler (cc)";
  }
};

TEST_F(Compiled, RandomMpqpDoubleSequentialMatchesExactly) {
  const Problem& pr = random_problem();
  const auto tree = sequential_tree(static_cast<Index>(pr.solution.regions.size()), pr.solution.p);
  const auto c = compare(pr, tree, RealType::float64, "rand_seq_d", kSamples, 11, 1e-9, false, 0);
  EXPECT_GT(c.found, 10000);
  EXPECT_GT(c.outside, 10000);
  EXPECT_EQ(c.max_du, 0.0);  // same operations in the same order
}

TEST_F(Compiled, RandomMpqpDoubleTree) {
  const Problem& pr = random_problem();
  const auto tree = testing::box_tree(pr.solution, 12, 3);
  ASSERT_GT(tree.n_nodes(), 10);
  const auto c = compare(pr, tree, RealType::float64, "rand_tree_d", kSamples, 12, 1e-9, false, 0);
  EXPECT_GT(c.found, 10000);
  EXPECT_GT(c.outside, 10000);
  EXPECT_LE(c.max_du, 1e-9);
}

TEST_F(Compiled, RandomMpqpFloatTree) {
  const Problem& pr = random_problem();
  const auto tree = testing::box_tree(pr.solution, 12, 3);
  const auto c = compare(pr, tree, RealType::float32, "rand_tree_f", kSamples, 13, 1e-4, true, 1e-4);
  EXPECT_GT(c.found, 10000);
  EXPECT_LT(c.near_boundary, static_cast<long>(kSamples / 100));
}

TEST_F(Compiled, HandBuiltTreeWalksBothBranches) {
  // Root: theta_1 <= 0; its true child tests theta_2 <= 0.2. The leaves list every region, in different
  // orders; then leaf 2 (theta_1 > 0) is emptied, so that every parameter reaching it is outside.
  const Problem& pr = random_problem();
  const auto nr = static_cast<int>(pr.solution.regions.size());
  explicit_::SearchTree t;
  t.p = pr.solution.p;
  t.hyperplanes = Matrix::Zero(2, t.p);
  t.hyperplanes(0, 0) = 1;
  t.hyperplanes(1, 1) = 1;
  t.offsets = Vector(2);
  t.offsets << 0.0, 0.2;
  t.node_hyperplane = {0, 1};
  t.node_true = {1, -1};
  t.node_false = {-3, -2};
  t.leaf_regions.resize(3);
  for (int r = 0; r < nr; ++r) {
    t.leaf_regions[0].push_back(r);
    t.leaf_regions[1].push_back(nr - 1 - r);
    t.leaf_regions[2].push_back(r);
  }
  std::reverse(t.leaf_regions[2].begin() + nr / 2, t.leaf_regions[2].end());
  const auto code = generate_c(pr.solution, 2, t);
  EXPECT_EQ(code.stats.tree_depth, 2);
  EXPECT_EQ(code.stats.n_nodes, 2);
  auto empty = t;
  empty.leaf_regions[2].clear();
  const auto c = compare(pr, t, RealType::float64, "rand_hand", 20000, 14, 1e-9, false, 0);
  EXPECT_GT(c.found, 2000);
  CodegenSettings o;
  o.prefix = "ctl_empty";
  const auto code_empty = generate_c(pr.solution, 2, empty, o);
  Vector lo, hi;
  sampling_box(pr.solution, lo, hi);
  const auto thetas = testing::sample_box(lo, hi, 2000, 15);
  const auto got = testing::compile_and_run(code_empty, testing::temp_folder("rand_hand_empty"), thetas);
  ASSERT_EQ(got.size(), thetas.size());
  const explicit_::ExplicitController law(pr.solution, 2);
  Vector u;
  long right_found = 0;
  for (std::size_t i = 0; i < thetas.size(); ++i) {
    const bool found = law.evaluate(thetas[i], u) == explicit_::EvalStatus::found;
    if (thetas[i](0) > 0) {
      EXPECT_EQ(got[i].status, 1);
      right_found += found;
    } else {
      EXPECT_EQ(got[i].status, found ? 0 : 1);
    }
  }
  EXPECT_GT(right_found, 100);  // the empty leaf did hide regions
}

TEST_F(Compiled, Fj4DoubleSequentialMatchesExactly) {
  const Problem& pr = fj(4);
  ASSERT_GT(pr.solution.regions.size(), 1000u);
  const auto tree = sequential_tree(static_cast<Index>(pr.solution.regions.size()), pr.solution.p);
  const auto c = compare(pr, tree, RealType::float64, "fj4_seq_d", kSamples, 21, 1e-9, false, 0);
  EXPECT_GT(c.found, 10000);
  EXPECT_GT(c.outside, 10000);
  EXPECT_EQ(c.max_du, 0.0);
}

TEST_F(Compiled, Fj4FloatSequential) {
  const Problem& pr = fj(4);
  const auto tree = sequential_tree(static_cast<Index>(pr.solution.regions.size()), pr.solution.p);
  const auto c = compare(pr, tree, RealType::float32, "fj4_seq_f", kSamples, 23, 1e-4, true, 1e-4);
  EXPECT_GT(c.found, 10000);
  EXPECT_LT(c.near_boundary, static_cast<long>(kSamples / 100));
}

TEST_F(Compiled, ExampleAndCMakeBuild) {
  const Problem& pr = random_problem();
  CodegenSettings o;
  o.prefix = "example_law";
  o.real = RealType::float32;
  o.index = IndexType::uint16;
  const auto code = generate_c(pr.solution, 2, testing::box_tree(pr.solution, 8, 4), o);
  const std::string dir = testing::temp_folder("example");
  write_generated(dir, code);
  ASSERT_EQ(testing::run_logged("cc -std=c99 -Wall -Wextra -Werror -pedantic -I" + dir + " " + dir + "/example_law.c " +
                                    dir + "/main.c -o " + dir + "/example",
                                dir + "/cc.log"),
            0)
      << read_file(dir + "/cc.log");
  ASSERT_EQ(testing::run_logged(dir + "/example", dir + "/run.log"), 0) << read_file(dir + "/run.log");
  EXPECT_NE(read_file(dir + "/run.log").find("u[1] = "), std::string::npos);
  if (!testing::have_program("cmake")) return;
  const std::string build = dir + "/build";
  ASSERT_EQ(testing::run_logged("cmake -S " + dir + " -B " + build + " && cmake --build " + build, dir + "/cmake.log"),
            0)
      << read_file(dir + "/cmake.log");
  EXPECT_EQ(testing::run(build + "/example_law_example"), 0);
}

// The explicit stage's tree builder and region merging (with clamped laws).

explicit_::ExplicitController merged_clipped(const Problem& pr) {
  const explicit_::ExplicitController law(pr.solution, pr.n_output);
  explicit_::MergeSettings ms;
  ms.clip = true;
  ms.out_min = Vector::Constant(1, -1.65);  // the FJ-N input bounds
  ms.out_max = Vector::Constant(1, 1.65);
  return explicit_::merge_regions(law, ms);
}

// The tree of FJ-3 (law leaves with boundary checks, emitted as one pseudo-region per leaf). FJ-4's
// takes about 30 s to build: benchmarks and docs/benchmarks.md.
TEST_F(Compiled, Fj3DoubleBuiltTree) {
  const Problem& pr = fj(3);
  const explicit_::ExplicitController law(pr.solution, pr.n_output);
  ASSERT_TRUE(law.complete());
  explicit_::TreeReport rep;
  const auto tree = explicit_::build_search_tree(law, {}, &rep);
  EXPECT_GT(rep.law_leaves, rep.region_leaves);
  const auto c = compare(law, tree, samples(pr.solution, kSamples, 24), RealType::float64, "fj3_bst_d", 1e-9, false, 0);
  EXPECT_GT(c.found, 10000);
  EXPECT_GT(c.outside, 10000);
  EXPECT_LE(c.max_du, 1e-9);
  EXPECT_GT(c.stats.tree_depth, 5);
  EXPECT_LT(c.stats.max_leaf_regions, 100);
  // The same tree with region leaves only (what an incomplete controller gets) agrees too.
  explicit_::TreeSettings ts;
  ts.leaf_check = explicit_::LeafCheck::regions;
  const auto tree_r = explicit_::build_search_tree(law, ts);
  for (Index l = 0; l < tree_r.n_leaves(); ++l) ASSERT_FALSE(tree_r.is_law_leaf(l));
  const auto r =
      compare(law, tree_r, samples(pr.solution, kSamples / 4, 27), RealType::float64, "fj3_bst_r", 1e-9, false, 0);
  EXPECT_LE(r.max_du, 1e-9);
  EXPECT_GT(r.outside, 1000);
  // With law leaves every leaf has at most one (pseudo-)region: the leaf children name it, and the
  // leaf tables are not emitted; region leaves list several and keep them.
  CodegenSettings o;
  EXPECT_EQ(generate_c(law, tree, o).source.find("_leaf_start"), std::string::npos);
  ASSERT_GT(r.stats.max_leaf_regions, 1);
  EXPECT_NE(generate_c(law, tree_r, o).source.find("_leaf_start"), std::string::npos);
}

// FJ-N's first-move constraints as clamps (what empc codegen installs): input bounds and move-rate
// limits on u_prev.
explicit_::ExplicitController with_mpc_limits(const Problem& pr, int horizon) {
  const mpc::MpcProblem problem = mpc::flexible_joint_benchmark(horizon);
  explicit_::ExplicitController law(pr.solution, pr.n_output);
  explicit_::install_mpc_limits(problem, mpc::condense(problem).layout, law);
  return law;
}

// The FJ-3 tree with the MPC clamps (saturated regions left to the clamp): the generated code applies
// the rate limits as the library does, in double and float. The path budget is below FJ-3's 41
// tests, so the tree also has nodes on bisectors of two checks (TreeSettings::max_path_tests).
// FJ-3 with the MPC clamps, halved by its point symmetry (explicit_::symmetric_half): the generated
// code mirrors theta into the stored half, and agrees with the whole law (the original regions, not
// the half) on 10^5 samples, double within 1e-9 and float within 1e-4; its tables are smaller.
TEST_F(Compiled, Fj3PointSymmetricHalfDoubleAndFloat) {
  const Problem& pr = fj(3);
  const explicit_::ExplicitController whole = with_mpc_limits(pr, 3);
  const explicit_::ExplicitController half = explicit_::symmetric_half(whole);
  ASSERT_TRUE(half.mirrored());
  const auto tree = explicit_::build_search_tree(half);
  for (RealType real : {RealType::float64, RealType::float32}) {
    const bool f = real == RealType::float32;
    const std::string name = f ? "fj3_sym_f" : "fj3_sym_d";
    CodegenSettings o;
    o.prefix = "ctl_" + name;
    o.real = real;
    o.source = name;
    const GeneratedCode code = generate_c(half, tree, o);
    EXPECT_NE(code.header.find("_POINT_SYMMETRIC 1"), std::string::npos);
    EXPECT_NE(code.source.find("_to_half(param, half)"), std::string::npos);
    const GeneratedCode plain = generate_c(whole, explicit_::build_search_tree(whole), o);
    EXPECT_NE(plain.header.find("_POINT_SYMMETRIC 0"), std::string::npos);
    EXPECT_LT(static_cast<double>(code.stats.table_bytes), 0.75 * static_cast<double>(plain.stats.table_bytes));
    const auto thetas = samples(pr.solution, kSamples / 2, f ? 31 : 30);
    const auto got = testing::compile_and_run(code, testing::temp_folder(name), thetas);
    ASSERT_EQ(got.size(), thetas.size());
    Comparison c;
    check_with_library(whole, thetas, got, name, f ? 1e-4 : 1e-9, f, f ? 1e-4 : 0.0, c);
    EXPECT_GT(c.found, 5000) << name;
    EXPECT_GT(c.outside, 5000) << name;
    if (f) {
      EXPECT_LT(c.near_boundary, static_cast<long>(kSamples / 100));
    }
    std::cout << "[ symmetric ] " << name << ": " << code.stats.table_bytes << " B (whole law "
              << plain.stats.table_bytes << " B), found " << c.found << ", outside " << c.outside << ", max |du| "
              << c.max_du << "\n";
  }
}

TEST_F(Compiled, Fj3TreeWithMpcLimitsDoubleAndFloat) {
  const Problem& pr = fj(3);
  const explicit_::ExplicitController law = with_mpc_limits(pr, 3);
  ASSERT_EQ(law.output_limits().size(), 2u);
  explicit_::TreeSettings ts;
  ts.max_path_tests = 36;
  explicit_::TreeReport rep;
  const auto tree = explicit_::build_search_tree(law, ts, &rep);
  EXPECT_GT(rep.check_splits, 0);
  // Lattice leaves (the default) are among the leaves compared: their tables are emitted.
  ASSERT_GT(rep.lattice_leaves, 0);
  {
    CodegenSettings o;
    const GeneratedCode code = generate_c(law, tree, o);
    EXPECT_NE(code.source.find("_term_mask["), std::string::npos);
    EXPECT_NE(code.header.find("_MAX_LATTICE_LAWS"), std::string::npos);
    EXPECT_GT(code.stats.n_lattice_regions, 0);
  }
  const auto d =
      compare(law, tree, samples(pr.solution, kSamples / 2, 28), RealType::float64, "fj3_lim_d", 1e-9, false, 0);
  EXPECT_GT(d.found, 5000);
  EXPECT_LE(d.max_du, 1e-9);
  const auto f =
      compare(law, tree, samples(pr.solution, kSamples / 2, 29), RealType::float32, "fj3_lim_f", 1e-4, true, 1e-4);
  EXPECT_GT(f.found, 5000);
  EXPECT_LT(f.near_boundary, static_cast<long>(kSamples / 100));
}

// Merging with clipping, then the tree of FJ-3, in double and float.
TEST_F(Compiled, Fj3MergedClampedDoubleAndFloat) {
  const Problem& pr = fj(3);
  explicit_::ExplicitController law = merged_clipped(pr);
  ASSERT_TRUE(law.clamps_output());
  ASSERT_LT(law.n_regions(), static_cast<Index>(pr.solution.regions.size()));
  const auto tree = explicit_::build_search_tree(law);
  const auto d =
      compare(law, tree, samples(pr.solution, kSamples / 2, 25), RealType::float64, "fj3_merged_d", 1e-9, false, 0);
  EXPECT_GT(d.found, 5000);
  const auto f =
      compare(law, tree, samples(pr.solution, kSamples / 2, 26), RealType::float32, "fj3_merged_f", 1e-4, true, 1e-4);
  EXPECT_LT(f.near_boundary, static_cast<long>(kSamples / 100));
}

// ---------------------------------------------------------------------------------------------
// Cross-compilation for a Cortex-M4F.

struct ArmSize {
  long text = 0, rodata = 0, data = 0, bss = 0;
  long flash() const { return text + rodata + data; }
  long ram() const { return data + bss; }
};

ArmSize arm_compile(const GeneratedCode& code, const std::string& dir) {
  write_generated(dir, code);
  ArmSize s;
  const std::string obj = dir + "/" + code.prefix + ".o";
  const std::string cmd =
      "arm-none-eabi-gcc -std=c99 -Wall -Wextra -Werror -pedantic -mcpu=cortex-m4 -mthumb "
      "-mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os -c " +
      dir + "/" + code.prefix + ".c -o " + obj;
  if (testing::run_logged(cmd, dir + "/cc.log") != 0) {
    ADD_FAILURE() << "arm-none-eabi-gcc failed:\n" << read_file(dir + "/cc.log");
    return s;
  }
  EXPECT_EQ(testing::run_logged("arm-none-eabi-size -A " + obj, dir + "/size.txt"), 0);
  std::istringstream in(read_file(dir + "/size.txt"));
  std::string name;
  long size = 0, addr = 0;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    if (!(ls >> name >> size >> addr)) continue;
    if (name.rfind(".text", 0) == 0)
      s.text += size;
    else if (name.rfind(".rodata", 0) == 0)
      s.rodata += size;
    else if (name.rfind(".data", 0) == 0)
      s.data += size;
    else if (name.rfind(".bss", 0) == 0)
      s.bss += size;
  }
  return s;
}

TEST(CortexM4, FlexibleJointFloatControllersFitInFlash) {
  if (!testing::have_program("arm-none-eabi-gcc") || !testing::have_program("arm-none-eabi-size"))
    GTEST_SKIP() << "arm-none-eabi-gcc not installed";
  struct Case {
    std::string name;
    const Problem* problem;
    bool merge;
  };
  // Sequential search (one leaf) for FJ-4 and FJ-5, and the FJ-3 tree; the FJ-4 and FJ-5 trees (slow
  // to build) on request.
  struct Located : Case {
    bool tree;
  };
  std::vector<Located> cases = {
      {{"fj4", &fj(4), false}, false}, {{"fj5", &fj(5), false}, false}, {{"fj3_tree", &fj(3), false}, true}};
  cases.push_back({{"fj3_tree_sym", &fj(3), false}, true});
  // The FJ-5 controller as empc codegen emits it by default (the point-symmetric half, a tree with
  // lattice leaves): it must fit in 128 KiB.
  cases.push_back({{"fj5_tree_sym", &fj(5), false}, true});
  if (std::getenv("EMPC_CODEGEN_ARM_TREE") != nullptr) {
    cases.push_back({{"fj4_tree", &fj(4), false}, true});
    cases.push_back({{"fj5_tree", &fj(5), false}, true});
    cases.push_back({{"fj4_tree_sym", &fj(4), false}, true});
  }
  for (const auto& k : cases) {
    // Trees with the MPC clamps installed, as empc codegen does.
    const int horizon = k.name[2] - '0';
    // "_sym": halved by the point symmetry (explicit_::symmetric_half), as empc codegen does by default.
    const bool sym = k.name.size() > 4 && k.name.compare(k.name.size() - 4, 4, "_sym") == 0;
    explicit_::ExplicitController law = k.merge ? merged_clipped(*k.problem)
                                                : (k.tree ? with_mpc_limits(*k.problem, horizon)
                                                          : explicit_::ExplicitController(k.problem->solution, 1));
    if (sym) law = explicit_::symmetric_half(law);
    const auto tree = k.tree ? explicit_::build_search_tree(law) : sequential_tree(law.n_regions(), law.n_parameter());
    CodegenSettings o;
    o.prefix = "m4_" + k.name;
    o.real = RealType::float32;
    o.index = IndexType::automatic;  // the narrowest type per table
    o.source = k.name;
    const GeneratedCode code = generate_c(law, tree, o);
    const ArmSize s = arm_compile(code, testing::temp_folder("arm_" + k.name));
    ASSERT_GT(s.text, 0) << k.name;
    EXPECT_EQ(s.data + s.bss, 0) << k.name;  // every table is const: no RAM
    // The tables are all of .rodata, as the generator counts them; the code is small.
    EXPECT_NEAR(static_cast<double>(s.rodata), static_cast<double>(code.stats.table_bytes), 64.0) << k.name;
    EXPECT_LT(s.text, 1024) << k.name;
    std::cout << "[ Cortex-M4F ] " << k.name << " float: " << code.stats.n_regions << " regions, "
              << code.stats.n_hyperplanes << " hyperplanes, " << code.stats.n_region_rows << " region rows, "
              << code.stats.n_laws << " laws, " << code.stats.n_nodes << " nodes, " << code.stats.n_leaves
              << " leaves, tree depth " << code.stats.tree_depth << ", max leaf " << code.stats.max_leaf_regions << ", "
              << to_string(o.index) << " indices: .text " << s.text << " .rodata " << s.rodata << " .data " << s.data
              << " .bss " << s.bss << ", flash " << s.flash() << " B (" << s.flash() / 1024.0 << " KiB), estimate "
              << code.stats.table_bytes << " B\n";
    RecordProperty(k.name + "_flash", static_cast<int>(s.flash()));
    if (k.name.rfind("fj5", 0) == 0) {
      const long limit = 128 * 1024;
      std::cout << "[ Cortex-M4F ] " << k.name << " float " << (s.flash() <= limit ? "fits in" : "exceeds")
                << " 128 KiB by " << std::abs(limit - s.flash()) << " B\n";
      // The default controller (the half's tree) fits; the whole law's tree and the sequential search
      // do not (docs/benchmarks.md).
      if (k.name == "fj5_tree_sym") {
        EXPECT_LE(s.flash(), limit) << "FJ-5 float does not fit in 128 KiB, by " << s.flash() - limit << " B";
      }
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The cross-compiled controller run on an emulated Cortex-M4F (QEMU's mps2-an386 board, ARM
// semihosting for output and exit; start-up and linker script in tests/codegen/cortex_m4/).

// Writes the controller, a main() that evaluates it on `thetas` (embedded as float literals) and prints
// "status bits..." per parameter (the outputs' IEEE bits in hex), builds it bare-metal for the
// Cortex-M4F and runs it under qemu-system-arm.
std::vector<testing::CResult> run_emulated(const GeneratedCode& code, const std::string& dir,
                                           const std::vector<Vector>& thetas, Index p, Index q) {
  std::vector<testing::CResult> out;
  write_generated(dir, code);
  std::string P = code.prefix;
  for (char& c : P) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  std::string src = "#include <stdint.h>\n#include \"" + code.prefix + ".h\"\n";
  src += "void semihost_write0(const char* text);\n";
  src += fmt::format("static const {}_real params[{}][{}_N_PARAMETER] = {{\n", code.prefix, thetas.size(), P);
  for (const Vector& t : thetas) {
    src += "  {";
    for (Index j = 0; j < p; ++j) src += (j ? ", " : "") + c_literal(t(j), true);
    src += "},\n";
  }
  src += "};\n";
  src += fmt::format(R"(static void hex(char* at, uint32_t v) {{
  int i;
  for (i = 0; i < 8; ++i) at[i] = "0123456789abcdef"[(v >> (28 - 4 * i)) & 15u];
}}
int main(void) {{
  char line[2 + 9 * {1}_N_OUTPUT + 1];
  unsigned long k;
  int i;
  for (k = 0; k < sizeof params / sizeof params[0]; ++k) {{
    {0}_real u[{1}_N_OUTPUT];
    const int status = {0}_evaluate(params[k], u);
    line[0] = (char)('0' + status);
    for (i = 0; i < {1}_N_OUTPUT; ++i) {{
      union {{
        float f;
        uint32_t bits;
      }} b;
      b.f = status == {1}_FOUND ? u[i] : 0.0f;
      line[1 + 9 * i] = ' ';
      hex(line + 2 + 9 * i, b.bits);
    }}
    line[1 + 9 * {1}_N_OUTPUT] = '\n';
    line[2 + 9 * {1}_N_OUTPUT] = 0;
    semihost_write0(line);
  }}
  return 0;
}}
)",
                     code.prefix, P);
  write_file_atomic(dir + "/emulated_main.c", src);
  const std::string harness = std::string(EMPC_SOURCE_DIR) + "/tests/codegen/cortex_m4";
  const std::string cpu = "-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os -ffreestanding";
  const std::string elf = dir + "/controller.elf";
  const std::string cc = "arm-none-eabi-gcc " + cpu + " -std=c99 -Wall -Wextra -Werror -pedantic -c " + dir + "/" +
                         code.prefix + ".c -o " + dir + "/controller.o && arm-none-eabi-gcc " + cpu +
                         " -std=c99 -Wall -Wextra -Werror -I" + dir + " -c " + dir + "/emulated_main.c -o " + dir +
                         "/main.o && arm-none-eabi-gcc " + cpu + " -std=gnu99 -Wall -Wextra -Werror -c " + harness +
                         "/startup.c -o " + dir + "/startup.o && arm-none-eabi-gcc " + cpu + " -nostdlib -T " +
                         harness + "/mps2_an386.ld " + dir + "/startup.o " + dir + "/main.o " + dir +
                         "/controller.o -lgcc -o " + elf;
  if (testing::run_logged(cc, dir + "/cc.log") != 0) {
    ADD_FAILURE() << "building for the Cortex-M4F failed:\n" << read_file(dir + "/cc.log");
    return out;
  }
  const std::string result = dir + "/semihosting.txt";
  const std::string qemu =
      "timeout 300 qemu-system-arm -M mps2-an386 -display none -monitor none -serial none -semihosting-config "
      "enable=on,target=native,chardev=sh -chardev file,id=sh,path=" +
      result + " -kernel " + elf;
  const int rc = testing::run_logged(qemu, dir + "/qemu.log");
  if (rc != 0) {
    ADD_FAILURE() << "qemu-system-arm failed (" << rc << "):\n" << read_file(dir + "/qemu.log");
    return out;
  }
  std::istringstream in(read_file(result));
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    int status = -1;
    ls >> status;
    testing::CResult r;
    r.status = status;
    r.u.resize(q);
    Index c = 0;
    std::string h;
    for (; c < q && ls >> h; ++c) {
      const auto bits = static_cast<std::uint32_t>(std::stoul(h, nullptr, 16));
      float f;
      std::memcpy(&f, &bits, sizeof f);
      r.u(c) = f;
    }
    if (c != q || ls >> h) break;
    out.push_back(std::move(r));
  }
  EXPECT_EQ(out.size(), thetas.size()) << "lines in " << result;
  return out;
}

// The FJ-3 tree with the MPC clamps (what `empc codegen` emits) and FJ-4 / FJ-5 by sequential search,
// float: under emulation the controller gives the hosted build's float answers bit for bit (both
// IEEE single precision, no contraction in ISO C), and the library's within the float tolerance.
TEST(CortexM4, EmulatedControllerAgreesWithTheLibrary) {
  if (!testing::have_program("arm-none-eabi-gcc") || !testing::have_program("qemu-system-arm"))
    GTEST_SKIP() << "arm-none-eabi-gcc or qemu-system-arm not installed";
  struct Case {
    std::string name;
    int horizon;
    bool tree;
    std::size_t count;
  };
  const Case cases[] = {{"fj3_tree", 3, true, 10000}, {"fj4_seq", 4, false, 3000}, {"fj5_seq", 5, false, 1500}};
  for (const Case& k : cases) {
    const Problem& pr = fj(k.horizon);
    const explicit_::ExplicitController law =
        k.tree ? with_mpc_limits(pr, k.horizon) : explicit_::ExplicitController(pr.solution, pr.n_output);
    const auto tree = k.tree ? explicit_::build_search_tree(law) : sequential_tree(law.n_regions(), law.n_parameter());
    // Parameters as floats, so that every build sees the same numbers.
    std::vector<Vector> thetas = samples(pr.solution, k.count, 40 + static_cast<unsigned>(k.horizon));
    for (Vector& t : thetas)
      for (Index j = 0; j < t.size(); ++j) t(j) = static_cast<double>(static_cast<float>(t(j)));
    CodegenSettings o;
    o.prefix = "m4e_" + k.name;
    o.real = RealType::float32;
    o.index = IndexType::automatic;
    o.source = k.name;
    const GeneratedCode code = generate_c(law, tree, o);
    const auto em =
        run_emulated(code, testing::temp_folder("qemu_" + k.name), thetas, law.n_parameter(), law.n_output());
    ASSERT_EQ(em.size(), thetas.size()) << k.name;
    const auto hosted = testing::compile_and_run(code, testing::temp_folder("hosted_" + k.name), thetas);
    ASSERT_EQ(hosted.size(), thetas.size()) << k.name;
    // The hosted float build, bit for bit (both give the float outputs exactly).
    for (std::size_t i = 0; i < thetas.size(); ++i) {
      EXPECT_EQ(em[i].status, hosted[i].status) << k.name << " sample " << i;
      if (em[i].status == 0 && hosted[i].status == 0) {
        for (Index c = 0; c < law.n_output(); ++c) EXPECT_EQ(em[i].u(c), hosted[i].u(c)) << k.name << " sample " << i;
      }
    }
    // The library (double), within the float tolerance except next to a facet.
    Comparison cmp;
    check_with_library(law, thetas, em, k.name + " emulated", 1e-4, true, 1e-4, cmp);
    const long found = cmp.found, excused = cmp.near_boundary;
    const double max_du = cmp.max_du;
    EXPECT_GT(found, static_cast<long>(k.count / 10)) << k.name;
    EXPECT_LT(excused, static_cast<long>(k.count / 100)) << k.name;
    std::cout << "[ Cortex-M4F emulated ] " << k.name << ": " << thetas.size() << " parameters, " << found
              << " in the feasible set, max |du| " << max_du << " against the library, " << excused
              << " excused next to a facet; bit for bit the hosted float build\n";
  }
}

}  // namespace
}  // namespace empc::codegen
