// The certified iteration bound (certify_iterations) against the library's solver on sampled
// parameters (no sample may need more), on QPs whose counts are known by hand, and its refusals.
#include "empc/codegen/online_certify.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <iostream>

#include "codegen/online_support.hpp"
#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::codegen {
namespace online_certify_test {

mpc::ParametricQp box_qp(int n) {
  // min 1/2 |z|^2 - theta'z  s.t.  -1 <= z <= 1, theta in [-3, 3]^n: z = clip(theta), one iteration per
  // clipped coordinate.
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(n, n);
  qp.f = Vector::Zero(n);
  qp.F = -Matrix::Identity(n, n);
  qp.A.resize(2 * n, n);
  qp.A << Matrix::Identity(n, n), -Matrix::Identity(n, n);
  qp.b = Vector::Ones(2 * n);
  qp.B = Matrix::Zero(2 * n, n);
  qp.theta_lb = Vector::Constant(n, -3.0);
  qp.theta_ub = Vector::Constant(n, 3.0);
  qp.theta_A.resize(0, n);
  qp.theta_b.resize(0);
  return qp;
}

TEST(OnlineCertify, BoxQpNeedsOneIterationPerClippedCoordinate) {
  for (const int n : {1, 2, 3}) {
    const IterationCertificate c = certify_iterations(box_qp(n));
    ASSERT_TRUE(c.certified) << c.reason;
    EXPECT_EQ(c.max_iterations, n) << n;
    EXPECT_NE(c.statement().find(fmt::format("certified in exact arithmetic: at most {} iterations", n)),
              std::string::npos);
  }
}

// No sampled parameter needs more than the bound; the bound is reached or nearly.
TEST(OnlineCertify, FlexibleJointBoundHoldsOnSamples) {
  for (const int horizon : {2, 3}) {
    const auto cm = mpc::condense(mpc::flexible_joint_benchmark(horizon));
    const IterationCertificate c = certify_iterations(cm.qp);
    ASSERT_TRUE(c.certified) << c.reason;
    // At a point deep inside each final piece the library takes the piece's count, or fewer where the
    // piece came from an over-approximated choice; never more.
    const auto at = testing::library_answers(cm.qp, cm.nu, c.final_centres);
    long deep = 0, equal = 0;
    int attained = 0;
    for (std::size_t i = 0; i < at.size(); ++i) {
      if (!(c.final_radius[i] > 1e-6)) continue;
      ++deep;
      EXPECT_LE(at[i].iterations, c.final_iterations[i]) << "piece " << i;
      equal += at[i].iterations == c.final_iterations[i];
      attained = std::max(attained, at[i].iterations);
    }
    EXPECT_GT(deep, 1000);
    EXPECT_GE(equal, deep * 95 / 100);
    EXPECT_LE(attained, c.max_iterations);
    EXPECT_GE(attained + 5, c.max_iterations);
    IterationSettings s;
    s.samples = 0;
    s.points = testing::online_samples(cm.qp, 20000, 30 + static_cast<unsigned>(horizon));
    const auto lib = testing::library_answers(cm.qp, cm.nu, s.points);
    int worst = 0;
    for (std::size_t i = 0; i < lib.size(); ++i) {
      // Inside the box (the samples reach 15 % beyond it).
      bool inside = true;
      for (Index j = 0; j < cm.qp.p(); ++j)
        inside = inside && s.points[i](j) >= c.box_lo(j) && s.points[i](j) <= c.box_hi(j);
      if (!inside) continue;
      EXPECT_LE(lib[i].iterations, c.max_iterations) << "sample " << i;
      worst = std::max(worst, lib[i].iterations);
    }
    std::cout << "[ certify ] FJ-" << horizon << ": " << c.statement() << "; " << c.lps << " LPs, " << c.seconds
              << " s; the library at the pieces' centres: at most " << attained << " (" << equal << " of " << deep
              << " centres as the piece says); at 20 000 uniform samples at most " << worst << "\n";
  }
}

TEST(OnlineCertify, RefusesWhatItCannotFinish) {
  const auto cm = mpc::condense(mpc::flexible_joint_benchmark(3));
  CertifySettings s;
  s.max_pieces = 10;
  const IterationCertificate few = certify_iterations(cm.qp, s);
  EXPECT_FALSE(few.certified);
  EXPECT_NE(few.statement().find("not certified: more than 10 pieces"), std::string::npos) << few.statement();
  s.max_pieces = 200000;
  s.qp.max_iterations = 1;
  const IterationCertificate capped = certify_iterations(cm.qp, s);
  EXPECT_FALSE(capped.certified);
  EXPECT_NE(capped.reason.find("reaches the cap of 1 iterations"), std::string::npos) << capped.reason;
  s.max_pieces = 0;
  EXPECT_THROW(certify_iterations(cm.qp, s), Error);
}

}  // namespace online_certify_test
}  // namespace empc::codegen
