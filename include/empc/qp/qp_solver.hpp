#pragma once
// Dense, strictly convex QP solver: a dual active-set method on the least-distance form
//   minimize 1/2 z'Hz + f'z   subject to   A z <= b.
// With H = R'R (Cholesky) and u = R z + R^{-T} f the problem becomes the least-distance problem
//   minimize 1/2 |u|^2   subject to   M u <= d,   M = A R^{-1},  d = b + M R^{-T} f,
// which a dual active-set method solves by adding the most violated constraint and dropping
// blocking ones, with a recursively updated LDL' factor of M_W M_W' over the working set W
// (Goldfarb and Idnani 1983; Arnstrom, Bemporad and Axehill 2022, DAQP).
//
// setup() does the O(n^3) work that depends on H and A only; solve() takes new (f, b) and does not
// allocate, which is what online MPC and the mpQP solver need.
#include <span>
#include <string_view>
#include <vector>

#include "empc/core/types.hpp"

namespace empc::qp {

/// Outcome of a QP solve. Values are stable (positive: success, negative: failure).
enum class QpStatus : int {
  optimal = 1,
  infeasible = -1,       ///< the constraints admit no point (a certificate was found)
  iteration_limit = -2,  ///< settings.max_iterations reached
  numerical_error = -3,  ///< a factorisation broke down
  not_setup = -4,        ///< solve() called before setup()
};
std::string_view to_string(QpStatus status);

struct QpSettings {
  int max_iterations = 1000;
  double primal_tolerance = 1e-10;  ///< a constraint counts as violated above this (in d-units)
  double dual_tolerance = 1e-14;    ///< a multiplier counts as negative below -this
  double pivot_tolerance = 1e-10;   ///< a constraint counts as linearly dependent on W below this
};

struct QpResult {
  QpStatus status = QpStatus::not_setup;
  Vector z;                     ///< primal solution (n)
  Vector lambda;                ///< multipliers of A z <= b (m), zero off the active set
  std::vector<int> active_set;  ///< indices of the constraints in the final working set, sorted
  int iterations = 0;           ///< number of working-set changes
  double objective = 0.0;       ///< 1/2 z'Hz + f'z
};

class DualActiveSetSolver {
public:
  DualActiveSetSolver() = default;
  DualActiveSetSolver(const Matrix& H, const Matrix& A, const QpSettings& settings = {});

  /// Factors H (throws empc::Error if H is not symmetric positive definite, sizes disagree or an
  /// entry is not finite) and precomputes the least-distance data. Zero rows of A are allowed.
  void setup(const Matrix& H, const Matrix& A, const QpSettings& settings = {});

  /// Solves for (f, b). `warm_start` is an optional initial working set (indices into the rows of
  /// A; dependent or infeasible entries are dropped). Writes into `result`, which is resized on
  /// the first call only: later calls of the same sizes do not allocate.
  QpStatus solve(const Vector& f, const Vector& b, QpResult& result, std::span<const int> warm_start = {});

  Index n() const { return n_; }
  Index m() const { return m_; }
  const QpSettings& settings() const { return settings_; }

private:
  void add_row(int k);       // appends row k to the LDL' factor (D of the new row may be ~0)
  void remove_at(int pos);   // removes working-set position pos, downdating the factor
  void solve_multipliers();  // lam_star_ = -(M_W M_W')^{-1} d_W
  void compute_primal();     // u_ = -M_W' lam_
  void write_result(const Vector& f, QpResult& result, QpStatus status);

  QpSettings settings_{};
  Index n_ = 0, m_ = 0;
  int cap_ = 0;  // n + 1: the largest working set (n independent rows plus one dependent candidate)
  bool ready_ = false;
  Matrix H_;                      // the Hessian (for the objective)
  std::vector<double> Rinv_;      // R^{-1}, n x n row-major, upper triangular (H = R'R)
  std::vector<double> M_;         // rows of A R^{-1} scaled to unit norm, m x n row-major
  std::vector<double> inv_norm_;  // 1 / |row of A R^{-1}| (0 for zero rows)
  std::vector<char> zero_row_;    // rows of A that are zero
  // Workspaces (sized in setup)
  std::vector<double> v_, d_, u_, lam_, lam_star_, p_, work_;
  std::vector<double> L_, D_;  // LDL' of M_W M_W' (unit lower L, cap x cap row-major)
  std::vector<int> W_;         // working set in factor order
  int nW_ = 0;
  std::vector<char> in_W_;
};

/// One-shot convenience wrapper (allocates).
QpResult solve_qp(const Matrix& H, const Vector& f, const Matrix& A, const Vector& b, const QpSettings& settings = {});

}  // namespace empc::qp
