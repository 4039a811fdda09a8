#pragma once
// Helpers of the online codegen tests: the library's answer (qp::DualActiveSetSolver on the condensed
// QP, cold-started), compiling and running a generated online MPC on the host, sampling parameters.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "codegen/codegen_support.hpp"
#include "empc/codegen/online_codegen.hpp"
#include "empc/mpc/parametric_qp.hpp"
#include "empc/mpqp/feasible_extent.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::codegen::testing {

struct OnlineAnswer {
  int status = -1;  ///< OnlineStatus values
  int iterations = -1;
  Vector u;  ///< as written (the driver's sentinel 99 where untouched)
};

/// The generated code's status for a library status.
inline int online_status(qp::QpStatus st) {
  switch (st) {
    case qp::QpStatus::optimal: return 0;
    case qp::QpStatus::infeasible: return 1;
    case qp::QpStatus::iteration_limit: return 2;
    case qp::QpStatus::numerical_error: return 3;
    case qp::QpStatus::not_setup: return -1;
  }
  return -1;
}

/// The library's online solve of qp at each theta (cold start), u = z.head(q) where optimal.
inline std::vector<OnlineAnswer> library_answers(const mpc::ParametricQp& qp, Index q,
                                                 const std::vector<Vector>& thetas,
                                                 const qp::QpSettings& settings = {}) {
  qp::DualActiveSetSolver solver(qp.H, qp.A, settings);
  qp::QpResult res;
  std::vector<OnlineAnswer> out;
  for (const Vector& t : thetas) {
    const Vector f = qp.F * t + qp.f, b = qp.B * t + qp.b;
    OnlineAnswer a;
    a.status = online_status(solver.solve(f, b, res));
    a.iterations = res.iterations;
    a.u = a.status == 0 ? Vector(res.z.head(q)) : Vector::Constant(q, 99.0);
    out.push_back(a);
  }
  return out;
}

/// The driver: reads parameter vectors from argv[1], writes "status iterations u..." lines to argv[2]
/// (u starts at 99 for every parameter: what the solver leaves untouched stays 99).
inline std::string online_driver_source(const std::string& prefix) {
  std::string P = prefix;
  for (char& c : P) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  const std::string src = R"(#include <stdio.h>
#include "@p.h"
int main(int argc, char **argv) {
  FILE *in, *out;
  @p_real theta[@P_N_PARAMETER], u[@P_N_OUTPUT];
  @p_workspace work;
  double v;
  int i, status, iterations, done = 0;
  if (argc != 3) return 2;
  in = fopen(argv[1], "r");
  out = fopen(argv[2], "w");
  if (!in || !out) return 2;
  while (!done) {
    for (i = 0; i < @P_N_PARAMETER; ++i) {
      if (fscanf(in, "%lf", &v) != 1) {
        done = 1;
        break;
      }
      theta[i] = (@p_real)v;
    }
    if (done) break;
    for (i = 0; i < @P_N_OUTPUT; ++i) u[i] = (@p_real)99;
    iterations = -1;
    status = @p_solve(theta, u, &work, &iterations);
    fprintf(out, "%d %d", status, iterations);
    for (i = 0; i < @P_N_OUTPUT; ++i) fprintf(out, " %.17g", (double)u[i]);
    fprintf(out, "\n");
  }
  fclose(in);
  return fclose(out) == 0 ? 0 : 3;
}
)";
  return with_prefix(src, prefix, P);
}

/// Text of parameter vectors, one a line, that reads back exactly.
inline std::string parameter_text(const std::vector<Vector>& thetas) {
  std::string input;
  for (const Vector& t : thetas) {
    for (Index j = 0; j < t.size(); ++j) {
      if (j) input += ' ';
      input += format_double(t(j));
    }
    input += '\n';
  }
  return input;
}

/// Parses the driver's "status iterations u..." lines.
inline std::vector<OnlineAnswer> parse_online_answers(const std::string& path, Index q) {
  std::ifstream in(path);
  std::vector<OnlineAnswer> res;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    OnlineAnswer a;
    ls >> a.status >> a.iterations;
    a.u.resize(q);
    for (Index i = 0; i < q; ++i) {
      std::string tok;
      ls >> tok;
      a.u(i) = std::strtod(tok.c_str(), nullptr);
    }
    res.push_back(a);
  }
  return res;
}

/// Writes the code and the driver into `dir`, compiles them with the host C compiler in strict C99
/// (`defines`: extra -D flags), runs the driver on `thetas`. Fails the test (returns empty) on errors.
inline std::vector<OnlineAnswer> compile_and_run_online(const GeneratedOnlineCode& code, const std::string& dir,
                                                        const std::vector<Vector>& thetas,
                                                        const std::string& defines = "") {
  write_generated(dir, code);
  const std::string& prefix = code.code.prefix;
  write_file_atomic(dir + "/driver.c", online_driver_source(prefix));
  const std::string exe = dir + "/driver";
  const std::string cmd = "cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 " + defines + " -I" + dir + " " + dir + "/" +
                          prefix + ".c " + dir + "/driver.c -o " + exe;
  if (run_logged(cmd, dir + "/cc.log") != 0) {
    ADD_FAILURE() << "compiling the generated code failed:\n" << read_file(dir + "/cc.log");
    return {};
  }
  write_file_atomic(dir + "/theta.txt", parameter_text(thetas));
  if (run(exe + " " + dir + "/theta.txt " + dir + "/u.txt") != 0) {
    ADD_FAILURE() << "the driver failed";
    return {};
  }
  auto res = parse_online_answers(dir + "/u.txt", code.report.n_output);
  EXPECT_EQ(res.size(), thetas.size());
  return res;
}

/// Uniform samples in the QP's parameter box (its feasible extent where unbounded) enlarged by 15 % on
/// each side, so that part of them lie outside the feasible set.
inline std::vector<Vector> online_samples(const mpc::ParametricQp& qp, std::size_t count, unsigned seed) {
  Vector lo, hi;
  mpqp::feasible_extent(qp, lo, hi, true);
  const Vector w = hi - lo;
  return sample_box(lo - 0.15 * w, hi + 0.15 * w, count, seed);
}

}  // namespace empc::codegen::testing
