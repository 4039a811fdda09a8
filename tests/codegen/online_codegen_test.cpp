// The generated online MPC against the library's online QP (qp::DualActiveSetSolver on the condensed
// QP, cold-started): status, iteration count and u, in double and float; the iteration cap, infeasible
// and non-finite parameters; the files; misuse.
#include "empc/codegen/online_codegen.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <map>
#include <memory>

#include "codegen/online_support.hpp"
#include "empc/core/error.hpp"
#include "empc/core/version.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::codegen {
namespace online_codegen_test {

using testing::OnlineAnswer;

const mpc::CondensedMpc& fj(int horizon) {
  static std::map<int, std::unique_ptr<mpc::CondensedMpc>> cache;
  auto& slot = cache[horizon];
  if (!slot) slot = std::make_unique<mpc::CondensedMpc>(mpc::condense(mpc::flexible_joint_benchmark(horizon)));
  return *slot;
}

// `text` with each line break and the indentation after it made one space (a comment's wrapped text).
std::string joined_lines(const std::string& text) {
  std::string joined;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] == '\n') {
      joined += ' ';
      while (i + 1 < text.size() && text[i + 1] == ' ') ++i;
    } else {
      joined += text[i];
    }
  }
  return joined;
}

GeneratedOnlineCode generate(int horizon, RealType real, int max_iterations = 1000) {
  OnlineCodegenSettings o;
  o.prefix = fmt::format("fj{}_{}", horizon, to_string(real));
  o.real = real;
  o.max_iterations = max_iterations;
  o.source = fmt::format("FJ-{}", horizon);
  return generate_online_c(fj(horizon), o);
}

class OnlineCompiled : public ::testing::Test {
protected:
  void SetUp() override {
    if (!testing::have_program("cc")) GTEST_SKIP() << "no host C compiler (cc)";
  }
};

// Double: the same status and iteration count as the library at every parameter, u within 1e-9
// (absolute + relative), on 10^5 parameters (EMPC_ONLINE_SAMPLES=N for another count).
TEST_F(OnlineCompiled, Fj5DoubleMatchesTheLibrary) {
  const char* env = std::getenv("EMPC_ONLINE_SAMPLES");
  const std::size_t count = env ? static_cast<std::size_t>(std::atol(env)) : 100000;
  const auto& cm = fj(5);
  const auto thetas = testing::online_samples(cm.qp, count, 5);
  const auto code = generate(5, RealType::float64);
  const auto got = testing::compile_and_run_online(code, testing::temp_folder("online_fj5_double"), thetas);
  ASSERT_EQ(got.size(), thetas.size());
  const auto want = testing::library_answers(cm.qp, cm.nu, thetas);
  long found = 0, infeasible = 0;
  int max_iter = 0;
  double max_du = 0;
  for (std::size_t i = 0; i < thetas.size(); ++i) {
    ASSERT_EQ(got[i].status, want[i].status) << "sample " << i;
    EXPECT_EQ(got[i].iterations, want[i].iterations) << "sample " << i;
    if (want[i].status == 0) {
      ++found;
      max_iter = std::max(max_iter, want[i].iterations);
      const double du = (got[i].u - want[i].u).cwiseAbs().maxCoeff();
      max_du = std::max(max_du, du);
      EXPECT_LE(du, 1e-9 * (1.0 + want[i].u.cwiseAbs().maxCoeff())) << "sample " << i;
    } else {
      infeasible += want[i].status == 1;
      EXPECT_EQ(got[i].u, Vector::Constant(cm.nu, 99.0)) << "sample " << i;
    }
  }
  EXPECT_GT(found, static_cast<long>(count / 20));
  EXPECT_GT(infeasible, static_cast<long>(count / 20));
  std::cout << "[ online FJ-5 double ] " << thetas.size() << " parameters, " << found << " feasible, " << infeasible
            << " infeasible; max |du| " << max_du << ", max iterations " << max_iter << "\n";
}

// Float (the Cortex-M4F's type): the library's status except next to the feasible set's boundary (at most
// 0.5 % of the parameters), u within 1e-4 where both answer (3e-5 of the input range 3.3; the tolerance's
// reasons in docs/codegen.md, "Float").
TEST_F(OnlineCompiled, Fj5FloatWithinItsTolerance) {
  const auto& cm = fj(5);
  auto thetas = testing::online_samples(cm.qp, 10000, 6);
  for (Vector& t : thetas)
    for (Index j = 0; j < t.size(); ++j) t(j) = static_cast<double>(static_cast<float>(t(j)));
  const auto code = generate(5, RealType::float32);
  const auto got = testing::compile_and_run_online(code, testing::temp_folder("online_fj5_float"), thetas);
  ASSERT_EQ(got.size(), thetas.size());
  const auto want = testing::library_answers(cm.qp, cm.nu, thetas);
  long both = 0, differ = 0, iter_differ = 0;
  double max_du = 0;
  for (std::size_t i = 0; i < thetas.size(); ++i) {
    if (got[i].status != want[i].status) {
      ++differ;
      // Next to the boundary the two may disagree on feasibility; never on anything else.
      EXPECT_TRUE(got[i].status <= 1 && want[i].status <= 1)
          << "sample " << i << ": " << got[i].status << " vs " << want[i].status;
      continue;
    }
    iter_differ += got[i].iterations != want[i].iterations;
    if (want[i].status != 0) continue;
    ++both;
    max_du = std::max(max_du, (got[i].u - want[i].u).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(max_du, 1e-4);
  EXPECT_LE(differ, static_cast<long>(thetas.size() / 200));
  EXPECT_GT(both, static_cast<long>(thetas.size() / 20));
  std::cout << "[ online FJ-5 float ] " << thetas.size() << " parameters, " << both << " feasible in both, " << differ
            << " with another status, " << iter_differ << " with another iteration count; max |du| " << max_du << "\n";
}

// A cap of one working-set change: the iteration-limit status wherever the library needs more, u
// untouched. With the default cap, a parameter far outside the feasible set gives the infeasible
// status and a NaN the not-finite one, u untouched.
TEST_F(OnlineCompiled, IterationCapInfeasibleAndNotFinite) {
  const auto& cm = fj(5);
  const auto thetas = testing::online_samples(cm.qp, 400, 7);
  const auto code = generate(5, RealType::float64, 1);
  EXPECT_NE(code.code.header.find("#define FJ5_DOUBLE_MAX_ITERATIONS 1\n"), std::string::npos);
  const auto got = testing::compile_and_run_online(code, testing::temp_folder("online_cap"), thetas);
  ASSERT_EQ(got.size(), thetas.size());
  qp::QpSettings one;
  one.max_iterations = 1;
  const auto capped = testing::library_answers(cm.qp, cm.nu, thetas, one);
  const auto full = testing::library_answers(cm.qp, cm.nu, thetas);
  long limited = 0;
  for (std::size_t i = 0; i < thetas.size(); ++i) {
    EXPECT_EQ(got[i].status, capped[i].status) << "sample " << i;
    EXPECT_LE(got[i].iterations, 1);
    if (full[i].status == 0 && full[i].iterations > 1) {
      EXPECT_EQ(got[i].status, 2) << "sample " << i;
      ++limited;
    }
    if (got[i].status != 0) {
      EXPECT_EQ(got[i].u, Vector::Constant(cm.nu, 99.0)) << "sample " << i;
    }
  }
  EXPECT_GT(limited, 10);
  Vector far = Vector::Zero(cm.qp.p());
  far(2) = 1e3;  // dtheta far beyond what the angle bounds allow
  Vector nan = Vector::Zero(cm.qp.p());
  nan(0) = std::nan("");
  const auto odd =
      testing::compile_and_run_online(generate(5, RealType::float64), testing::temp_folder("online_odd"), {far, nan});
  ASSERT_EQ(odd.size(), 2u);
  EXPECT_EQ(odd[0].status, 1);  // infeasible, as the library says:
  EXPECT_EQ(testing::library_answers(cm.qp, cm.nu, {far})[0].status, 1);
  EXPECT_EQ(odd[1].status, 4);  // not finite
  EXPECT_EQ(odd[1].iterations, 0);
  for (const auto& a : odd) EXPECT_EQ(a.u, Vector::Constant(cm.nu, 99.0));
}

// The example builds (cc, and the folder's CMakeLists.txt) and answers at the middle of the bounds,
// where the joint rests: u = 0.
TEST_F(OnlineCompiled, ExampleAndCMakeBuild) {
  const auto code = generate(3, RealType::float64);
  const std::string dir = testing::temp_folder("online_example");
  write_generated(dir, code);
  ASSERT_EQ(testing::run_logged("cc -std=c99 -Wall -Wextra -Werror -pedantic " + dir + "/fj3_double.c " + dir +
                                    "/main.c -o " + dir + "/example",
                                dir + "/cc.log"),
            0)
      << read_file(dir + "/cc.log");
  ASSERT_EQ(testing::run_logged(dir + "/example", dir + "/out.txt"), 0) << read_file(dir + "/out.txt");
  const std::string out = read_file(dir + "/out.txt");
  EXPECT_NE(out.find("u[0] = 0"), std::string::npos) << out;
  EXPECT_NE(out.find("iterations"), std::string::npos) << out;
  if (testing::have_program("cmake")) {
    ASSERT_EQ(testing::run_logged("cmake -S " + dir + " -B " + dir + "/build && cmake --build " + dir + "/build",
                                  dir + "/cmake.log"),
              0)
        << read_file(dir + "/cmake.log");
  }
}

TEST(OnlineGenerate, FilesSizesAndBanner) {
  IterationMeasurement m;
  m.measured = true;
  m.random_feasible = 10;
  m.draws = 40;
  m.max_random = 7;
  m.histogram = {0, 0, 3, 7};
  OnlineCodegenSettings o;
  o.prefix = "ctl";
  o.source = "fj4.toml";
  const auto code = generate_online_c(fj(4), o, &m);
  const auto& r = code.report;
  EXPECT_EQ(r.n_parameter, 6);
  EXPECT_EQ(r.n_output, 1);
  EXPECT_EQ(r.n_variable, 4);
  EXPECT_EQ(r.n_constraint + r.n_zero_rows, fj(4).qp.m());
  // M (m x n), [D d0] (m x 7), out_u (1 x n), out_p (1 x 7), doubles.
  EXPECT_EQ(r.table_bytes, 8u * static_cast<std::size_t>(r.n_constraint * (4 + 7) + 4 + 7 + r.n_zero_rows * 7));
  const std::string first = fmt::format("/* generated by empc {} from fj4.toml: the online MPC", kVersion);
  for (const std::string* f : {&code.code.header, &code.code.source, &code.code.example_main})
    EXPECT_EQ(f->rfind(first, 0), 0u) << f->substr(0, 200);
  EXPECT_EQ(code.code.cmake.rfind("# generated by empc", 0), 0u);
  const std::string& h = code.code.header;
  for (const char* s : {"#define CTL_N_PARAMETER 6", "#define CTL_N_OUTPUT 1", "#define CTL_N_VARIABLE 4",
                        "#define CTL_MAX_ITERATIONS 1000", "#define CTL_MEASURED_ITERATIONS 7",
                        "measured, not certified: at most 7 iterations over 10 feasible parameters",
                        "int ctl_evaluate(const ctl_real param[CTL_N_PARAMETER], ctl_real u[CTL_N_OUTPUT]);",
                        "typedef double ctl_real;", "} ctl_workspace;", "#define CTL_INFEASIBLE 1",
                        "param = [theta, alpha, dtheta, dalpha, u_prev, r]"})
    EXPECT_NE(h.find(s), std::string::npos) << s;
  const std::string joined = joined_lines(h);
  EXPECT_NE(joined.find("Feasible parameters by count: 2: 3, 3: 7. */"), std::string::npos) << h.substr(0, 1200);
  // The solver's text, specialised: no template names, no feature directive left.
  EXPECT_EQ(code.code.source.find("empc_"), std::string::npos);
  EXPECT_EQ(code.code.source.find("#if"), std::string::npos);
  EXPECT_NE(code.code.source.find("int ctl_solve("), std::string::npos);
  EXPECT_EQ(h.find("CERTIFIED_ITERATIONS"), std::string::npos);
  // With a certificate: its bound as a macro and its statement; a failed one only its statement.
  IterationCertificate cert;
  cert.certified = true;
  cert.max_iterations = 9;
  const auto with = generate_online_c(fj(4), o, &m, &cert);
  EXPECT_NE(with.code.header.find("#define CTL_CERTIFIED_ITERATIONS 9 "), std::string::npos);
  EXPECT_NE(joined_lines(with.code.header)
                .find("Iterations (working-set changes): certificate: certified in exact arithmetic: at most 9 "
                      "iterations"),
            std::string::npos)
      << with.code.header.substr(0, 1000);
  cert.certified = false;
  cert.reason = "more than 10 pieces";
  const auto failed = generate_online_c(fj(4), o, &m, &cert);
  EXPECT_EQ(failed.code.header.find("CERTIFIED_ITERATIONS"), std::string::npos);
  EXPECT_NE(joined_lines(failed.code.header).find("certificate: not certified: more than 10 pieces. Sample:"),
            std::string::npos);
  // Without a measurement the header says so.
  const auto plain = generate_online_c(fj(4), o);
  EXPECT_NE(joined_lines(plain.code.header).find("Iterations (working-set changes): not measured; no bound"),
            std::string::npos);
  EXPECT_EQ(plain.code.header.find("MEASURED_ITERATIONS"), std::string::npos);
}

TEST(OnlineGenerate, Misuse) {
  const auto& cm = fj(3);
  const auto error_of = [&](auto&& f) -> std::string {
    try {
      f();
    } catch (const Error& e) {
      return e.what();
    }
    return "";
  };
  OnlineCodegenSettings o;
  o.prefix = "3x";
  EXPECT_NE(error_of([&] { generate_online_c(cm, o); }).find("not a C identifier"), std::string::npos);
  o.prefix = "ok";
  o.max_iterations = 0;
  EXPECT_NE(error_of([&] { generate_online_c(cm, o); }).find("max_iterations must be >= 1"), std::string::npos);
  o.max_iterations = 10;
  EXPECT_NE(error_of([&] { generate_online_c(cm.qp, 0, o); }).find("n_output must be between 1 and"),
            std::string::npos);
  mpc::ParametricQp big = cm.qp;
  big.b(0) = 1e300;
  o.real = RealType::float32;
  EXPECT_NE(error_of([&] { generate_online_c(big, 1, o); }).find("outside the range of float"), std::string::npos);
  mpc::ParametricQp none = cm.qp;
  none.A.setZero();
  o.real = RealType::float64;
  EXPECT_NE(error_of([&] { generate_online_c(none, 1, o); }).find("no constraint on its variables"), std::string::npos);
}

}  // namespace online_codegen_test
}  // namespace empc::codegen
