// The fixed C of the online MPC (src/codegen/c/online_solver.c) compiled as C on its own, with and
// without rows free of variables, in double and float, against the hand-written QP of
// tests/codegen/online_solver/qp.h, and run: status, iterations and z as the library's QP solver gives
// them, and a few answers known by hand.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

#include "codegen/codegen_support.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::codegen {
namespace online_solver_test {

struct Triple {
  double t1, t2, c;
};

// The QP of qp.h, solved by the library.
qp::QpResult reference(const Triple& x, bool zero_row, const qp::QpSettings& settings) {
  const Index m = zero_row ? 7 : 6;
  Matrix A = Matrix::Zero(m, 2);
  A.topRows(6) << 1, 0, -1, 0, 0, 1, 0, -1, 1, 1, -1, -1;
  Vector b(m);
  b.head(6) << 1, 1, 1, 1, x.c, 1.5;
  if (zero_row) b(6) = 3 + x.c;
  return qp::solve_qp(Matrix::Identity(2, 2), Vector{{-x.t1, -x.t2}}, A, b, settings);
}

int status_of(qp::QpStatus s) {
  return s == qp::QpStatus::optimal           ? 0
         : s == qp::QpStatus::infeasible      ? 1
         : s == qp::QpStatus::iteration_limit ? 2
                                              : 3;
}

TEST(OnlineSolver, CompilesAsStrictC99AndSolvesLikeTheLibrary) {
  if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler (cc)";
  const std::string src = EMPC_SOURCE_DIR;
  const std::string dir = testing::temp_folder("online_solver");
  const std::vector<Triple> xs = {{0.5, 0.2, 5}, {2, 2, 5},       {2, 2, 1},     {-3, 0.4, 0.3}, {0.9, -5, -0.2},
                                  {0, 0, -2},    {0, 0, -4},      {1.2, 1.2, 2}, {-2, -2, -1.4}, {0.3, 0.3, 0.6},
                                  {5, -5, -1.5}, {1e3, 1e3, 1e3}, {-1, 1, 0},    {4, 1, 1.5},    {0.1, 0.1, 0.2}};
  std::string args;
  for (const auto& x : xs) args += fmt::format(" {} {} {}", x.t1, x.t2, x.c);
  args += " nan 0 0";
  for (const bool zero_row : {false, true})
    for (const bool as_float : {false, true})
      for (const int cap : {100, 1}) {
        const std::string name = fmt::format("z{}{}cap{}", zero_row, as_float ? "f" : "d", cap);
        SCOPED_TRACE(name);
        const std::string exe = dir + "/" + name;
        const std::string cmd = fmt::format(
            "cc -std=c99 -Wall -Wextra -Werror -pedantic -O1 {} -DEMPC_ZERO_ROWS={} -DEMPC_MAX_ITERATIONS={} -I{}"
            "/tests/codegen/online_solver -I{}/src/codegen/c {}/tests/codegen/online_solver/driver.c -o {}",
            as_float ? "-DTEST_FLOAT" : "", zero_row ? 1 : 0, cap, src, src, src, exe);
        ASSERT_EQ(testing::run_logged(cmd, dir + "/cc.log"), 0) << cmd << "\n" << read_file(dir + "/cc.log");
        ASSERT_EQ(testing::run_logged(exe + args, exe + ".txt"), 0);
        std::ifstream in(exe + ".txt");
        for (const auto& x : xs) {
          int status = -1, iterations = -1;
          std::string z1, z2;
          ASSERT_TRUE(in >> status >> iterations >> z1 >> z2);
          qp::QpSettings settings;
          settings.max_iterations = cap;
          const qp::QpResult lib = reference(x, zero_row, settings);
          const std::string at = fmt::format("at ({}, {}, {})", x.t1, x.t2, x.c);
          EXPECT_EQ(status, status_of(lib.status)) << at;
          if (!as_float) {
            EXPECT_EQ(iterations, lib.iterations) << at;
          }
          if (status == 0) {
            EXPECT_NEAR(std::strtod(z1.c_str(), nullptr), lib.z(0), as_float ? 1e-6 : 1e-14) << at;
            EXPECT_NEAR(std::strtod(z2.c_str(), nullptr), lib.z(1), as_float ? 1e-6 : 1e-14) << at;
          } else {
            EXPECT_EQ(z1, "99") << at;
            EXPECT_EQ(z2, "99") << at;
          }
        }
        int status = -1, iterations = -1;
        std::string z1, z2;
        ASSERT_TRUE(in >> status >> iterations >> z1 >> z2);
        EXPECT_EQ(status, 4);  // NaN
        EXPECT_EQ(z1, "99");
      }
  // Answers known by hand (the projection of (t1, t2)), with the library's solver as above.
  qp::QpSettings settings;
  EXPECT_LT((reference({2, 2, 5}, false, settings).z - Vector{{1.0, 1.0}}).norm(), 1e-14);
  EXPECT_LT((reference({2, 2, 1}, false, settings).z - Vector{{0.5, 0.5}}).norm(), 1e-14);
  EXPECT_LT((reference({0.5, 0.2, 5}, false, settings).z - Vector{{0.5, 0.2}}).norm(), 1e-14);
  EXPECT_EQ(reference({0, 0, -2}, false, settings).status, qp::QpStatus::infeasible);
  const qp::QpResult at_once = reference({0, 0, -4}, true, settings);
  EXPECT_EQ(at_once.status, qp::QpStatus::infeasible);
  EXPECT_EQ(at_once.iterations, 0);
}

}  // namespace online_solver_test
}  // namespace empc::codegen
