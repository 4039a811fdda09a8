#pragma once
// Shared by the solution file tests: a solved random mpQP as a solution file, bitwise comparison of two
// files' contents, a temporary folder, and the check that bytes are rejected with a clear error.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/explicit/solution_file.hpp"
#include "support/random_mpqp.hpp"

namespace empc::explicit_::testing_solution {

namespace fs = std::filesystem;

class TempDir {
public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("empc_solution_file_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

private:
  fs::path path_;
};

inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A solved random mpQP wrapped as an "mpqp" solution file, and the same as "mpc" with a layout.
inline SolutionFile make_file(unsigned seed, int p = 3) {
  testing::RandomMpqpOptions o;
  o.n = 3;
  o.m = 8;
  o.p = p;
  const mpc::ParametricQp qp = testing::random_mpqp(seed, o);
  mpqp::MpqpSettings s;
  s.compute_duals = true;
  SolutionFile f;
  f.solution = mpqp::solve_mpqp(qp, s);
  f.kind = "mpc";
  f.source = "random.toml";
  f.name = "random \"quoted\" name\n\xc3\xa9";
  f.n_output = 2;
  f.output_names = {"u1", "u2"};
  f.layout.x_offset = 0;
  f.layout.nx = p - 1;
  f.layout.u_prev_offset = p - 1;
  f.layout.nu_prev = 1;
  f.u_min = Vector::Constant(2, -1.5);
  f.u_max = Vector::Constant(2, std::numeric_limits<double>::infinity());
  f.du_min = Vector::Constant(1, -0.25);
  f.du_max = Vector::Constant(1, std::numeric_limits<double>::infinity());
  f.dt = 0.1;
  return f;
}

// InputError with the file and a reason containing `what`.
inline void expect_rejected(std::string_view text, const std::string& what, const std::string& key = "") {
  try {
    (void)parse_solution(text, "x.solution");
    ADD_FAILURE() << "accepted; expected: " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "x.solution");
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    if (!key.empty()) {
      EXPECT_EQ(e.key(), key) << e.what();
    }
  }
}

inline void expect_same_matrix(const Matrix& a, const Matrix& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Index j = 0; j < a.cols(); ++j)
    for (Index i = 0; i < a.rows(); ++i)
      if (!(std::isnan(a(i, j)) && std::isnan(b(i, j)))) {
        ASSERT_EQ(a(i, j), b(i, j)) << what << "(" << i << "," << j << ")";
      }
}

// Every field of g equals f's, every number bit for bit (NaN as NaN).
inline void expect_same_file(const SolutionFile& g, const SolutionFile& f) {
  EXPECT_EQ(g.kind, f.kind);
  EXPECT_EQ(g.source, f.source);
  EXPECT_EQ(g.name, f.name);
  EXPECT_EQ(g.n_output, f.n_output);
  EXPECT_EQ(g.output_names, f.output_names);
  EXPECT_EQ(g.layout.x_offset, f.layout.x_offset);
  EXPECT_EQ(g.layout.nx, f.layout.nx);
  EXPECT_EQ(g.layout.u_prev_offset, f.layout.u_prev_offset);
  EXPECT_EQ(g.layout.nu_prev, f.layout.nu_prev);
  EXPECT_EQ(g.layout.r_offset, f.layout.r_offset);
  EXPECT_EQ(g.layout.nr, f.layout.nr);
  expect_same_matrix(g.u_min, f.u_min, "u_min");
  expect_same_matrix(g.u_max, f.u_max, "u_max");  // +inf read back as +inf
  expect_same_matrix(g.du_min, f.du_min, "du_min");
  expect_same_matrix(g.du_max, f.du_max, "du_max");
  EXPECT_EQ(g.dt, f.dt);
  const auto &a = f.solution, &b = g.solution;
  EXPECT_EQ(b.status, a.status);
  EXPECT_EQ(b.n, a.n);
  EXPECT_EQ(b.m, a.m);
  EXPECT_EQ(b.p, a.p);
  EXPECT_EQ(b.parameter_names, a.parameter_names);
  expect_same_matrix(b.theta_lb, a.theta_lb, "theta_lb");
  expect_same_matrix(b.theta_ub, a.theta_ub, "theta_ub");
  EXPECT_EQ(b.diagnostics.regions, a.diagnostics.regions);
  EXPECT_EQ(b.diagnostics.active_sets_tried, a.diagnostics.active_sets_tried);
  EXPECT_EQ(b.diagnostics.seconds, a.diagnostics.seconds);
  ASSERT_EQ(b.regions.size(), a.regions.size());
  for (std::size_t r = 0; r < a.regions.size(); ++r) {
    const auto &x = a.regions[r], &y = b.regions[r];
    EXPECT_EQ(y.active_set, x.active_set);
    expect_same_matrix(y.E, x.E, "E");
    expect_same_matrix(y.e, x.e, "e");
    expect_same_matrix(y.K, x.K, "K");
    expect_same_matrix(y.k, x.k, "k");
    if (x.active_set.empty()) {  // no multipliers: stored as nothing, read back empty
      EXPECT_EQ(y.K_dual.size(), 0);
      EXPECT_EQ(x.K_dual.size(), 0);
    } else {
      expect_same_matrix(y.K_dual, x.K_dual, "K_dual");
      expect_same_matrix(y.k_dual, x.k_dual, "k_dual");
    }
    expect_same_matrix(y.center, x.center, "center");
    EXPECT_EQ(y.radius, x.radius);
    EXPECT_EQ(y.neighbours, x.neighbours);
  }
}

}  // namespace empc::explicit_::testing_solution
