#pragma once
// Helpers of the codegen tests: a search tree built independently of the explicit stage (a k-d tree
// over the regions' bounding boxes), compiling and running generated C, sampling parameters.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "empc/codegen/codegen.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/qp/lp_solver.hpp"
#include "support/facet_distance.hpp"

namespace empc::codegen::testing {

/// Bounding box of every region (LPs), enlarged by `pad`; unbounded directions are +-inf.
inline void region_boxes(const mpqp::ExplicitSolution& s, double pad, std::vector<Vector>& lo,
                         std::vector<Vector>& hi) {
  const Index p = s.p;
  lo.assign(s.regions.size(), Vector());
  hi.assign(s.regions.size(), Vector());
  for (std::size_t r = 0; r < s.regions.size(); ++r) {
    const auto& reg = s.regions[r];
    lo[r] = Vector::Constant(p, -std::numeric_limits<double>::infinity());
    hi[r] = Vector::Constant(p, std::numeric_limits<double>::infinity());
    for (Index j = 0; j < p; ++j) {
      for (int sign : {1, -1}) {
        Vector c = Vector::Zero(p);
        c(j) = sign;
        const qp::LpResult lp = qp::solve_lp(c, reg.E, reg.e);
        if (lp.status != qp::LpStatus::optimal) continue;  // unbounded: keep inf
        if (sign > 0)
          lo[r](j) = lp.x(j) - pad;
        else
          hi[r](j) = lp.x(j) + pad;
      }
    }
  }
}

/// A k-d tree over the regions' bounding boxes: every node splits at the median of its candidates'
/// Chebyshev centres along the dimension where they spread most; a region is listed on each side its
/// box reaches. Correct by construction (a region only leaves a cell it cannot meet).
inline explicit_::SearchTree box_tree(const mpqp::ExplicitSolution& s, int max_depth, std::size_t leaf_size) {
  std::vector<Vector> lo, hi;
  region_boxes(s, 1e-6, lo, hi);
  explicit_::SearchTree t;
  t.p = s.p;
  std::vector<Vector> planes;
  std::vector<double> offsets;
  // Returns the child code of the subtree built for `cand`.
  auto build = [&](auto&& self, const std::vector<int>& cand, int depth) -> int {
    auto make_leaf = [&] {
      t.leaf_regions.push_back(cand);
      return -static_cast<int>(t.leaf_regions.size());
    };
    if (cand.size() <= leaf_size || depth >= max_depth) return make_leaf();
    Index best_j = -1;
    double best_spread = 0;
    for (Index j = 0; j < s.p; ++j) {
      double a = std::numeric_limits<double>::infinity(), b = -a;
      for (int r : cand) {
        a = std::min(a, s.regions[static_cast<std::size_t>(r)].center(j));
        b = std::max(b, s.regions[static_cast<std::size_t>(r)].center(j));
      }
      if (b - a > best_spread) best_spread = b - a, best_j = j;
    }
    if (best_j < 0) return make_leaf();
    std::vector<double> c;
    for (int r : cand) c.push_back(s.regions[static_cast<std::size_t>(r)].center(best_j));
    std::nth_element(c.begin(), c.begin() + static_cast<std::ptrdiff_t>(c.size() / 2), c.end());
    const double split = c[c.size() / 2];
    std::vector<int> yes, no;
    for (int r : cand) {
      if (lo[static_cast<std::size_t>(r)](best_j) <= split) yes.push_back(r);
      if (hi[static_cast<std::size_t>(r)](best_j) >= split) no.push_back(r);
    }
    if (yes.size() == cand.size() && no.size() == cand.size()) return make_leaf();
    const int node = static_cast<int>(t.node_hyperplane.size());
    Vector a = Vector::Zero(s.p);
    a(best_j) = 1.0;
    planes.push_back(a);
    offsets.push_back(split);
    t.node_hyperplane.push_back(static_cast<int>(planes.size()) - 1);
    t.node_true.push_back(0);
    t.node_false.push_back(0);
    const int ct = self(self, yes, depth + 1);
    const int cf = self(self, no, depth + 1);
    t.node_true[static_cast<std::size_t>(node)] = ct;
    t.node_false[static_cast<std::size_t>(node)] = cf;
    return node;
  };
  std::vector<int> all(s.regions.size());
  for (std::size_t r = 0; r < all.size(); ++r) all[r] = static_cast<int>(r);
  const int root = build(build, all, 0);
  if (root < 0) t.single_leaf = -(root + 1);
  t.hyperplanes.resize(static_cast<Index>(planes.size()), s.p);
  t.offsets.resize(static_cast<Index>(planes.size()));
  for (std::size_t i = 0; i < planes.size(); ++i) {
    t.hyperplanes.row(static_cast<Index>(i)) = planes[i].transpose();
    t.offsets(static_cast<Index>(i)) = offsets[i];
  }
  return t;
}

/// A fresh empty folder under the system temp folder.
inline std::string temp_folder(const std::string& name) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("empc_codegen_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir.string();
}

inline int run(const std::string& command) { return std::system((command + " > /dev/null 2>&1").c_str()); }

inline int run_logged(const std::string& command, const std::string& log) {
  return std::system((command + " > " + log + " 2>&1").c_str());
}

inline bool have_program(const std::string& name) { return run("command -v " + name) == 0; }

/// `src` with @p replaced by `prefix` and @P by `macro` (a C program written for any prefix).
inline std::string with_prefix(const std::string& src, const std::string& prefix, const std::string& macro) {
  std::string outs;
  for (std::size_t i = 0; i < src.size(); ++i) {
    if (src[i] == '@' && i + 1 < src.size() && (src[i + 1] == 'p' || src[i + 1] == 'P')) {
      outs += src[i + 1] == 'p' ? prefix : macro;
      ++i;
    } else {
      outs += src[i];
    }
  }
  return outs;
}

/// The driver program: reads parameter vectors from argv[1], writes "status u..." lines to argv[2].
inline std::string driver_source(const std::string& prefix) {
  std::string P = prefix;
  for (char& c : P) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  std::string src = R"(#include <stdio.h>
#include "@p.h"
int main(int argc, char **argv) {
  FILE *in, *out;
  @p_real theta[@P_N_PARAMETER], u[@P_N_OUTPUT];
  double v;
  int i, status, done = 0;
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
    status = @p_evaluate(theta, u);
    fprintf(out, "%d", status);
    if (status == @P_FOUND)
      for (i = 0; i < @P_N_OUTPUT; ++i) fprintf(out, " %.17g", (double)u[i]);
    fprintf(out, "\n");
  }
  fclose(in);
  return fclose(out) == 0 ? 0 : 3;
}
)";
  return with_prefix(src, prefix, P);
}

struct CResult {
  int status = 0;
  Vector u;
};

/// Writes the code and the driver into `dir`, compiles them with the host C compiler in strict C99,
/// runs the driver on `thetas` and returns its answers. Fails the test (and returns empty) on errors.
inline std::vector<CResult> compile_and_run(const GeneratedCode& code, const std::string& dir,
                                            const std::vector<Vector>& thetas) {
  write_generated(dir, code);
  write_file_atomic(dir + "/driver.c", driver_source(code.prefix));
  const std::string exe = dir + "/driver";
  const std::string cmd = "cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -I" + dir + " " + dir + "/" + code.prefix +
                          ".c " + dir + "/driver.c -o " + exe;
  if (run_logged(cmd, dir + "/cc.log") != 0) {
    ADD_FAILURE() << "compiling the generated code failed:\n" << read_file(dir + "/cc.log");
    return {};
  }
  std::string input;
  for (const Vector& t : thetas) {
    for (Index j = 0; j < t.size(); ++j) {
      if (j) input += ' ';
      input += format_double(t(j));
    }
    input += "\n";
  }
  write_file_atomic(dir + "/theta.txt", input);
  if (run(exe + " " + dir + "/theta.txt " + dir + "/u.txt") != 0) {
    ADD_FAILURE() << "the driver failed";
    return {};
  }
  std::ifstream in(dir + "/u.txt");
  std::vector<CResult> res;
  std::string line;
  const Index q = code.stats.n_output;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    CResult r;
    ls >> r.status;
    if (r.status == 0) {
      r.u.resize(q);
      for (Index i = 0; i < q; ++i) {
        std::string tok;
        ls >> tok;
        r.u(i) = std::strtod(tok.c_str(), nullptr);
      }
    }
    res.push_back(r);
  }
  EXPECT_EQ(res.size(), thetas.size());
  return res;
}

/// Uniform samples in the box [lo, hi].
inline std::vector<Vector> sample_box(const Vector& lo, const Vector& hi, std::size_t count, unsigned seed) {
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  std::vector<Vector> out(count, Vector(lo.size()));
  for (auto& t : out)
    for (Index j = 0; j < lo.size(); ++j) t(j) = lo(j) + (hi(j) - lo(j)) * unif(gen);
  return out;
}

using empc::testing::facet_distance;  // support/facet_distance.hpp

}  // namespace empc::codegen::testing
