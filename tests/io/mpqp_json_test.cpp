// The mpQP exchange format in process: exact round trip (infinite bounds as null), and errors as
// InputErrors with the file, the key and the reason.
#include "empc/io/mpqp_json.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "empc/core/error.hpp"
#include "support/random_mpqp.hpp"

namespace empc::io {
namespace {

InputError reject_json(const std::string& text) {
  try {
    (void)parse_mpqp_json(text, "q.json");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return InputError("", "", "");
}

const std::string kSmall =
    R"({"H": [[2.0]], "f": [0.0], "F": [[1.0, 0.0]], "A": [[1.0]], "b": [1.0], "B": [[0.0, 1.0]],
        "theta_lb": [-1.0, null], "theta_ub": [1.0, null])";

TEST(MpqpJson, RoundTripIsExact) {
  testing::RandomMpqpOptions o;
  o.n = 4;
  o.m = 7;
  o.p = 3;
  mpc::ParametricQp qp = testing::random_mpqp(77, o);
  qp.theta_lb(1) = -std::numeric_limits<double>::infinity();
  qp.theta_ub(2) = std::numeric_limits<double>::infinity();
  qp.theta_A = Matrix::Ones(1, 3);
  qp.theta_b = Vector::Constant(1, 2.0);
  qp.parameter_names = {"a", "b", "c"};
  const mpc::ParametricQp back = parse_mpqp_json(mpqp_to_json(qp), "q.json");
  EXPECT_EQ(back.H, qp.H);
  EXPECT_EQ(back.f, qp.f);
  EXPECT_EQ(back.F, qp.F);
  EXPECT_EQ(back.A, qp.A);
  EXPECT_EQ(back.b, qp.b);
  EXPECT_EQ(back.B, qp.B);
  EXPECT_EQ(back.theta_lb, qp.theta_lb);
  EXPECT_EQ(back.theta_ub, qp.theta_ub);
  EXPECT_EQ(back.theta_A, qp.theta_A);
  EXPECT_EQ(back.theta_b, qp.theta_b);
  EXPECT_EQ(back.parameter_names, qp.parameter_names);
  EXPECT_EQ(back.name, qp.name);
}

TEST(MpqpJson, NullBoundsReadAsInfinite) {
  const mpc::ParametricQp qp = parse_mpqp_json(kSmall + "}", "q.json");
  EXPECT_EQ(qp.theta_lb(1), -std::numeric_limits<double>::infinity());
  EXPECT_EQ(qp.theta_ub(1), std::numeric_limits<double>::infinity());
}

TEST(MpqpJson, ErrorsNameFileKeyAndReason) {
  InputError e = reject_json(kSmall + R"(, "thetaA": []})");
  EXPECT_EQ(e.file(), "q.json");
  EXPECT_EQ(e.key(), "thetaA");
  EXPECT_NE(e.reason().find("did you mean 'theta_A'"), std::string::npos);
  e = reject_json(R"({"H": [[1.0, 0.0], [0.0, -1.0]], "f": [0, 0], "F": [[1], [1]], "A": [], "b": [], "B": [],
               "theta_lb": [0], "theta_ub": [1]})");
  EXPECT_EQ(e.key(), "H");
  EXPECT_NE(e.reason().find("positive definite"), std::string::npos);
  e = reject_json(kSmall + R"(, "theta_A": [[1.0, 1.0]], "theta_b": ["x"]})");
  EXPECT_EQ(e.key(), "theta_b[0]");
  e = reject_json("{\"H\": [[1e999]]}");
  EXPECT_EQ(e.file(), "q.json");
  EXPECT_NE(e.reason().find("not valid JSON"), std::string::npos) << e.what();
}

TEST(MpqpJson, EmptyRegionOfInterestIsRejectedAndANonEmptyOneIsNot) {
  // theta0 in [-1, 1] and theta0 + theta1 <= b; theta1 free (null): never empty ...
  EXPECT_NO_THROW((void)parse_mpqp_json(kSmall + R"(, "theta_A": [[1.0, 1.0]], "theta_b": [-100.0]})", "q.json"));
  // ... but theta0 <= -2 is.
  InputError e = reject_json(kSmall + R"(, "theta_A": [[1.0, 0.0]], "theta_b": [-2.0]})");
  EXPECT_EQ(e.key(), "theta_A");
  EXPECT_NE(e.reason().find("region of interest"), std::string::npos);
  // A zero row with a negative right-hand side holds for no theta.
  e = reject_json(kSmall + R"(, "theta_A": [[0.0, 0.0]], "theta_b": [-1.0]})");
  EXPECT_EQ(e.key(), "theta_A");
  // A hyperplane (not empty, but without interior) is not a region of interest either, as the solver
  // and the verifier need one that holds a ball.
  e = reject_json(kSmall + R"(, "theta_A": [[1.0, 0.0], [-1.0, 0.0]], "theta_b": [0.5, -0.5]})");
  EXPECT_EQ(e.key(), "theta_A");
  EXPECT_NE(e.reason().find("no interior"), std::string::npos) << e.what();
  // Nor is a box with a side of relative width 1e-12 (the width is named, not called zero).
  e = reject_json(R"({"H": [[2.0]], "f": [0.0], "F": [[1.0]], "A": [[1.0]], "b": [1.0], "B": [[0.0]],
                      "theta_lb": [1000.0], "theta_ub": [1000.000000001]})");
  EXPECT_EQ(e.key(), "theta_ub");
  EXPECT_NE(e.reason().find("theta_ub - theta_lb = 1e-09"), std::string::npos) << e.what();
}

TEST(MpqpJson, AnHessianTooIllConditionedIsRejectedNamingH) {
  InputError e = reject_json(R"({"H": [[1.0, 0.0], [0.0, 1e-9]], "f": [0, 0], "F": [[1], [1]], "A": [[1, 1]],
                                 "b": [1], "B": [[0]], "theta_lb": [0], "theta_ub": [1]})");
  EXPECT_EQ(e.key(), "H");
  EXPECT_NE(e.reason().find("condition number 1e+09 is above 1e+08"), std::string::npos) << e.what();
}

TEST(MpqpJson, HugeDeclaredShapesDoNotAllocate) {
  // A 1-row matrix whose rows disagree in length is rejected before any rows x cols allocation.
  std::string row(199999, '0');
  for (std::size_t i = 1; i < row.size(); i += 2) row[i] = ',';
  const InputError e = reject_json("{\"H\": [[" + row + "], [1]]}");
  EXPECT_EQ(e.key(), "H[1]");
}

}  // namespace
}  // namespace empc::io
