// The fixed C evaluation (src/codegen/c/evaluator.c) compiled as C on its own, for every feature
// combination, against the hand-written tables of tests/codegen/evaluator/tables.h, and run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "codegen/codegen_support.hpp"
#include "empc/core/atomic_file.hpp"

namespace empc::codegen {
namespace {

struct EvaluatorFeatures {
  bool tree = false, direct = false, mirrored = false, lattice = false, clamp = false, limits = false;
};

struct EvaluatorAnswer {
  int status = 1;  // 0: found
  long region = -1;
  double u = 99.0;  // the driver's initial value, left untouched outside
};

// The law of tables.h from its description (its comment), evaluated in double.
EvaluatorAnswer evaluator_reference(double x, const EvaluatorFeatures& f) {
  EvaluatorAnswer a;
  if (!std::isfinite(x)) return a;
  const bool flip = f.mirrored && x > 0;
  const double h = flip ? -x : x;
  const double tol = 1e-6;
  if (h < -2 - tol || h > 2 + tol) return a;
  a.status = 0;
  a.region = h <= -1 + tol ? 0 : h <= 1 + tol ? 1 : 2;
  double u = a.region == 0 ? -1.0 : a.region == 2 ? 1.0 : f.lattice ? std::max(std::min(h, 0.5), -0.5) : h;
  if (f.clamp) u = std::min(std::max(u, -0.75), 0.75);
  if (f.limits) {
    u = std::min(u, 0.25 * h + 0.3);
    u = std::max(u, 0.25 * h - 0.3);
  }
  a.u = flip ? -u : u;
  return a;
}

TEST(Evaluator, CompilesAsStrictC99AndRunsForEveryFeatureCombination) {
  if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler (cc)";
  const std::string src = EMPC_SOURCE_DIR;
  const std::string dir = testing::temp_folder("evaluator");
  const std::vector<std::string> xs = {"-2.5", "-1.7", "-1.2", "-0.6", "-0.2", "0.3", "0.45",
                                       "0.9",  "1.4",  "1.95", "2.3",  "nan",  "inf", "-inf"};
  std::string args;
  for (const auto& x : xs) args += " " + x;
  int combinations = 0;
  for (int bits = 0; bits < 64; ++bits) {
    EvaluatorFeatures f;
    f.tree = bits & 1;
    f.direct = bits & 2;
    f.mirrored = bits & 4;
    f.lattice = bits & 8;
    f.clamp = bits & 16;
    f.limits = bits & 32;
    if (f.direct && !f.tree) continue;
    for (bool as_float : {false, true}) {
      const std::string name = "combo" + std::to_string(bits) + (as_float ? "f" : "d");
      SCOPED_TRACE(name);
      std::string defines = as_float ? " -DTEST_FLOAT" : "";
      for (auto [macro, on] :
           {std::pair{"EMPC_TREE", f.tree}, std::pair{"EMPC_DIRECT", f.direct}, std::pair{"EMPC_MIRRORED", f.mirrored},
            std::pair{"EMPC_LATTICE", f.lattice}, std::pair{"EMPC_CLAMP", f.clamp}, std::pair{"EMPC_LIMITS", f.limits}})
        defines += std::string(" -D") + macro + "=" + (on ? "1" : "0");
      const std::string exe = dir + "/" + name;
      const std::string cmd = "cc -std=c99 -Wall -Wextra -Werror -pedantic -O1" + defines + " -I" + src +
                              "/tests/codegen/evaluator -I" + src + "/src/codegen/c " + src +
                              "/tests/codegen/evaluator/driver.c -o " + exe;
      ASSERT_EQ(testing::run_logged(cmd, dir + "/cc.log"), 0) << cmd << "\n" << read_file(dir + "/cc.log");
      ASSERT_EQ(testing::run_logged(exe + args, exe + ".txt"), 0);
      std::ifstream in(exe + ".txt");
      for (const auto& x : xs) {
        EvaluatorAnswer got;
        std::string u;
        ASSERT_TRUE(in >> got.status >> got.region >> u) << x;
        got.u = std::strtod(u.c_str(), nullptr);
        const EvaluatorAnswer want = evaluator_reference(std::strtod(x.c_str(), nullptr), f);
        EXPECT_EQ(got.status, want.status) << "x = " << x;
        EXPECT_EQ(got.region, want.region) << "x = " << x;
        EXPECT_NEAR(got.u, want.u, as_float ? 1e-6 : 1e-15) << "x = " << x;
      }
      ++combinations;
    }
  }
  EXPECT_EQ(combinations, 2 * 48);
}

}  // namespace
}  // namespace empc::codegen
