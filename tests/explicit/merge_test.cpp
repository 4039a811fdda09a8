// Merging of regions with equal laws (and with clipping): known-by-construction cases and the FJ-4
// law, whose merged version must equal the original on samples.
#include "empc/explicit/merge.hpp"

#include <gtest/gtest.h>

#include <random>

#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::explicit_ {
namespace {

PwaRegion box(double x0, double x1, double y0, double y1, double slope) {
  PwaRegion r;
  r.E = (Matrix(4, 2) << -1, 0, 1, 0, 0, -1, 0, 1).finished();
  r.e = (Vector(4) << -x0, x1, -y0, y1).finished();
  r.K = (Matrix(1, 2) << slope, 0.0).finished();
  r.k = Vector::Zero(1);
  return r;
}

TEST(Merge, LShapeMergesToTwoConvexPieces) {
  // A = [0,1]^2, B = [1,2]x[0,1], C = [0,1]x[1,2], all with the law x; D = [1,2]x[1,2] with another law.
  std::vector<PwaRegion> regs{box(0, 1, 0, 1, 1), box(1, 2, 0, 1, 1), box(0, 1, 1, 2, 1), box(1, 2, 1, 2, 5)};
  regs[0].neighbours = {-1, 1, -1, 2};
  regs[1].neighbours = {0, -1, -1, 3};
  regs[2].neighbours = {-1, 3, 0, -1};
  regs[3].neighbours = {2, -1, 1, -1};
  const ExplicitController law(regs, 2, 1);
  MergeReport rep;
  const ExplicitController merged = merge_regions(law, {}, &rep);
  // A u B (or A u C) is convex, the L-shape A u B u C is not: 3 regions remain.
  EXPECT_EQ(merged.n_regions(), 3);
  EXPECT_EQ(rep.regions_before, 4);
  EXPECT_EQ(rep.regions_after, 3);
  EXPECT_EQ(rep.merges, 1);
  EXPECT_LT(rep.after.reals, rep.before.reals);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> u(-0.5, 2.5);
  for (int s = 0; s < 2000; ++s) {
    const double th[2] = {u(rng), u(rng)};
    double a = 0, b = 0;
    const EvalStatus sa = law.evaluate(th, &a), sb = merged.evaluate(th, &b);
    ASSERT_EQ(sa, sb);
    if (sa == EvalStatus::found) {
      ASSERT_NEAR(a, b, 1e-12);
    }
  }
  // The merged region is a rectangle with 4 rows (no redundant ones kept).
  for (int r = 0; r < merged.n_regions(); ++r) EXPECT_EQ(merged.region_rows(r), 4);
}

TEST(Merge, ClippingMergesSaturatedRegionsExactly) {
  // u = 2x on [0,1] (reaches u_max = 2 at x = 1), u = 2 on [1,3] (saturated): with clipping one region.
  PwaRegion a, b;
  a.E = (Matrix(2, 1) << -1, 1).finished();
  a.e = (Vector(2) << 0, 1).finished();
  a.K = Matrix::Constant(1, 1, 2.0);
  a.k = Vector::Zero(1);
  a.neighbours = {-1, 1};
  b.E = a.E;
  b.e = (Vector(2) << -1, 3).finished();
  b.K = Matrix::Zero(1, 1);
  b.k = Vector::Constant(1, 2.0);
  b.neighbours = {0, -1};
  const ExplicitController law({a, b}, 1, 1);
  EXPECT_EQ(merge_regions(law).n_regions(), 2);  // different laws: no merge without clipping
  MergeSettings s;
  s.clip = true;
  s.out_min = Vector::Constant(1, -2.0);
  s.out_max = Vector::Constant(1, 2.0);
  MergeReport rep;
  const ExplicitController merged = merge_regions(law, s, &rep);
  ASSERT_EQ(merged.n_regions(), 1);
  EXPECT_EQ(rep.clipped_merges, 1);
  EXPECT_TRUE(merged.clamps_output());
  for (double x = -0.5; x <= 3.5; x += 0.01) {
    double u1 = 0, u2 = 0;
    const EvalStatus s1 = law.evaluate(&x, &u1), s2 = merged.evaluate(&x, &u2);
    ASSERT_EQ(s1, s2) << x;
    if (s1 == EvalStatus::found) {
      ASSERT_NEAR(u1, u2, 1e-12) << x;
    }
  }
  // Not exact when the saturated value is not the bound: no merge.
  s.out_max = Vector::Constant(1, 2.5);
  EXPECT_EQ(merge_regions(law, s).n_regions(), 2);
}

TEST(Merge, Fj4MergedLawEqualsOriginal) {
  const mpc::CondensedMpc cm = mpc::condense(mpc::flexible_joint_benchmark(4));
  const mpqp::ExplicitSolution sol = mpqp::solve_mpqp(cm.qp);
  const ExplicitController law(sol, 1);
  MergeReport rep, rep_clip;
  const ExplicitController merged = merge_regions(law, {}, &rep);
  MergeSettings s;
  s.clip = true;
  s.out_min = Vector::Constant(1, -1.65);
  s.out_max = Vector::Constant(1, 1.65);
  ExplicitController clipped = merge_regions(law, s, &rep_clip);
  explicit_::install_search_tree(clipped);
  EXPECT_LT(merged.n_regions(), law.n_regions());
  EXPECT_LE(clipped.n_regions(), merged.n_regions());
  EXPECT_LT(rep.after.bytes_double(), rep.before.bytes_double());
  std::mt19937_64 rng(2);
  Vector bound(6);
  bound << 0.9, 0.65, 60.0, 50.0, 1.7, 0.9;
  int found = 0;
  for (int k = 0; k < 4000; ++k) {
    Vector th(6);
    for (Index j = 0; j < 6; ++j) th(j) = std::uniform_real_distribution<double>(-bound(j), bound(j))(rng);
    double u0 = 0, u1 = 0, u2 = 0, u3 = 0;
    int region = -1;
    const EvalStatus s0 = law.evaluate(th.data(), &u0);
    ASSERT_EQ(s0, merged.evaluate(th.data(), &u1)) << k;
    ASSERT_EQ(s0, clipped.evaluate_tree(th.data(), &u2)) << k;
    ASSERT_EQ(s0, clipped.evaluate_walk(th.data(), &u3, region)) << k;
    if (s0 != EvalStatus::found) continue;
    ++found;
    ASSERT_NEAR(u0, u1, 1e-9) << k;
    ASSERT_NEAR(u0, u2, 1e-9) << k;
    ASSERT_NEAR(u2, u3, 1e-12) << k;
  }
  EXPECT_GT(found, 200);
  std::printf(
      "FJ-4 merge: %ld -> %ld regions (%ld -> %ld bytes double) in %.2f s; with clipping -> %ld regions "
      "(%ld bytes) in %.2f s\n",
      rep.regions_before, rep.regions_after, rep.before.bytes_double(), rep.after.bytes_double(), rep.seconds,
      rep_clip.regions_after, rep_clip.after.bytes_double(), rep_clip.seconds);
}

TEST(Merge, MisuseThrows) {
  const ExplicitController law({box(0, 1, 0, 1, 1)}, 2, 1);
  MergeSettings s;
  s.clip = true;  // no bounds
  EXPECT_THROW(merge_regions(law, s), Error);
}

}  // namespace
}  // namespace empc::explicit_
