#include "empc/mpc/fingerprint.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpc {
namespace {

TEST(Fingerprint, NamesThePartThatDiffers) {
  const MpcProblem a = flexible_joint_benchmark(4);
  const auto fa = fingerprint(a);
  EXPECT_EQ(fa, fingerprint(flexible_joint_benchmark(4)));
  EXPECT_EQ(first_difference(fa, fingerprint(a)), "");
  ASSERT_FALSE(fa.empty());
  for (const auto& p : fa) EXPECT_EQ(p.hash.rfind("fnv1a64:", 0), 0u) << p.key;
  MpcProblem b = a;
  b.Q(0, 0) *= 1.0 + 1e-15;
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "mpc.Q");
  b = a;
  b.horizon = 5;
  b.move_blocks.clear();
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "mpc.horizon");
  b = a;
  b.y_max(1) = 0.6;
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "mpc.y_max");
  b = a;
  b.soft_outputs = true;
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "mpc.soft");
  b = a;
  b.model.A(0, 1) += 1e-9;
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "model.A");
  // A part missing from the record counts as different.
  auto partial = fa;
  partial.pop_back();
  EXPECT_EQ(first_difference(partial, fa), fa.back().key);
}

TEST(Fingerprint, OfAnMpqpNamesThePartThatDiffers) {
  const ParametricQp a = condense(flexible_joint_benchmark(3)).qp;
  const auto fa = fingerprint(a);
  ASSERT_EQ(fa.size(), 10u);
  EXPECT_EQ(fa.front().key, "qp.H");
  EXPECT_EQ(first_difference(fa, fingerprint(condense(flexible_joint_benchmark(3)).qp)), "");
  ParametricQp b = a;
  b.B(2, 1) += 1e-12;
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "qp.B");
  b = a;
  b.theta_ub(0) = std::numeric_limits<double>::infinity();
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "qp.theta_ub");
  b = a;
  b.name = "renamed";
  b.parameter_names.assign(static_cast<std::size_t>(a.p()), "x");
  EXPECT_EQ(first_difference(fa, fingerprint(b)), "");  // names are no part of the problem
}

}  // namespace
}  // namespace empc::mpc
