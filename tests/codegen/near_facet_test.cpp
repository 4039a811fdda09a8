// The generated C, like the library, gives a parameter just past a facet of one region (within the
// tolerance) and inside the region beyond the law of the latter: by sequential search over the regions
// and at a leaf of a tree that lists both.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "codegen/codegen_support.hpp"
#include "empc/codegen/codegen.hpp"
#include "empc/explicit/explicit_controller.hpp"

namespace empc::codegen {
namespace {

// On [-1, 1]: region 0 is [-1, 0] with u = 1e6 theta, region 1 is [0, 1] with u = 0 (the same value on
// the facet theta = 0, a steep law on one side).
explicit_::ExplicitController steep_law(double gap = 0) {
  std::vector<explicit_::PwaRegion> regions(2);
  const double cuts[3] = {-1, 0, 1}, slopes[2] = {1e6, 0};
  for (int i = 0; i < 2; ++i) {
    auto& r = regions[static_cast<std::size_t>(i)];
    r.E = (Matrix(2, 1) << -1.0, 1.0).finished();
    r.e = (Vector(2) << -cuts[i] - (i == 1 ? gap : 0.0), cuts[i + 1]).finished();
    r.K = Matrix::Constant(1, 1, slopes[i]);
    r.k = Vector::Zero(1);
    r.neighbours = {i == 0 ? -1 : 0, i == 0 ? 1 : -1};
  }
  explicit_::ExplicitController law(regions, 1, 1);
  law.set_complete(true);
  return law;
}

// The generated code at each parameter of `at`, with the leaf listing the regions in order and
// reversed: found, the library's answer bit for bit, and `expect` (the law of the region that should
// answer).
void expect_generated_answers(const explicit_::ExplicitController& law, const std::vector<double>& at,
                              const std::vector<double>& expect, const std::string& prefix) {
  std::vector<Vector> thetas;
  for (double x : at) thetas.push_back(Vector::Constant(1, x));
  explicit_::SearchTree tree = sequential_tree(2, 1);
  for (const bool reversed : {false, true}) {
    SCOPED_TRACE(reversed);
    if (reversed) tree.leaf_regions[0] = {1, 0};
    CodegenSettings o;
    o.prefix = prefix + (reversed ? "_rev" : "_seq");
    const GeneratedCode code = generate_c(law, tree, o);
    const auto got = testing::compile_and_run(code, testing::temp_folder(o.prefix), thetas);
    ASSERT_EQ(got.size(), thetas.size());
    for (std::size_t i = 0; i < at.size(); ++i) {
      SCOPED_TRACE(at[i]);
      ASSERT_EQ(got[i].status, 0);
      double u = 0;
      ASSERT_EQ(law.evaluate(&at[i], &u), explicit_::EvalStatus::found);
      EXPECT_EQ(got[i].u(0), u);
      EXPECT_EQ(u, expect[i]);
    }
  }
}

TEST(NearFacet, TheGeneratedCodeTakesTheRegionThatHoldsTheParameterWithinItsRows) {
  if (!testing::have_program("cc")) GTEST_SKIP() << "no C compiler";
  // past 0 (in region 1), before 0 (in region 0), past the outer facet theta <= 1 (region 1 only)
  expect_generated_answers(steep_law(), {5e-10, 9e-10, -5e-10, 1 + 5e-10}, {0.0, 0.0, 1e6 * -5e-10, 0.0}, "near");
}

// In a crack between the regions (region 1 starts at 3e-10: a gap narrower than the tolerance), the
// generated code, like the library, takes the region the parameter is least far past, in either order.
TEST(NearFacet, InACrackTheGeneratedCodeTakesTheRegionLeastFarPast) {
  if (!testing::have_program("cc")) GTEST_SKIP() << "no C compiler";
  // nearer region 0 (its law 1e6 theta), nearer region 1 (0)
  expect_generated_answers(steep_law(3e-10), {1e-10, 2e-10}, {1e6 * 1e-10, 0.0}, "crack");
}

}  // namespace
}  // namespace empc::codegen
