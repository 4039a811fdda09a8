#pragma once
// Small dense linear programs  minimize c'x  subject to  A x <= b  (x free), as the mpQP solver
// needs them: feasibility, Chebyshev balls, redundancy tests. Dense, deterministic, with an
// anti-cycling rule so degenerate vertices cannot make it loop.
#include <limits>
#include <memory>
#include <string_view>
#include <vector>

#include "empc/core/types.hpp"

namespace empc::qp {

/// Outcome of an LP solve. Values are stable (positive: success, negative: failure).
enum class LpStatus : int {
  optimal = 1,
  infeasible = -1,
  unbounded = -2,
  iteration_limit = -3,
  numerical_error = -4,
  /// Stopped at a feasible x with c'x <= LpSettings::objective_limit (not necessarily optimal).
  objective_limit = 2,
};
std::string_view to_string(LpStatus status);

struct LpSettings {
  int max_iterations = 10000;
  double feasibility_tolerance = 1e-9;  ///< a row counts as violated above this
  double optimality_tolerance = 1e-9;   ///< reduced-cost tolerance
  double pivot_tolerance = 1e-11;
  /// Stop as soon as a feasible x reaches c'x <= this (status objective_limit): for questions such as
  /// "does the set reach beyond a plane?", which the first such point answers.
  double objective_limit = -std::numeric_limits<double>::infinity();
  /// false: LpResult::dual is left empty (callers that never read it save its allocation when their
  /// tables' row counts vary).
  bool duals = true;
};

struct LpResult {
  LpStatus status = LpStatus::numerical_error;
  Vector x;                ///< primal solution (n)
  double objective = 0.0;  ///< c'x
  Vector dual;             ///< multipliers y >= 0 with c + A'y = 0 at an optimum (m; none without LpSettings::duals)
  std::vector<int> basis;  ///< rows of A in the optimal basis: n of them when the optimum is a vertex
  int iterations = 0;
};

/// Solves min c'x s.t. A x <= b with x free. Throws empc::Error on size mismatch or non-finite data.
LpResult solve_lp(const Vector& c, const Matrix& A, const Vector& b, const LpSettings& settings = {});

/// As above, started from a point the caller believes feasible (e.g. a Chebyshev centre): when
/// A x_start <= b holds within the feasibility tolerance, Phase I is skipped; otherwise the solve
/// proceeds as without it. Throws empc::Error when x_start has the wrong size or is not finite.
LpResult solve_lp(const Vector& c, const Matrix& A, const Vector& b, const Vector& x_start,
                  const LpSettings& settings = {});

namespace detail {
struct Table;
}

/// The constraints A x <= b of an LP, checked and scaled once, for many solves that differ in cost or
/// start (the search tree's builder asks many questions of one polytope). Copies share the table.
class LpTable {
public:
  LpTable() = default;
  /// Throws empc::Error on non-finite data, a size mismatch or no columns.
  LpTable(const Matrix& A, const Vector& b);
  bool empty() const { return table_ == nullptr; }
  Index rows() const;  ///< of A
  Index cols() const;
  const detail::Table& data() const { return *table_; }

private:
  std::shared_ptr<const detail::Table> table_;
};

/// solve_lp(c, A, b, x_start, settings) of the table's A and b, with the same result, written into
/// `out`, whose buffers are reused (no allocation once they have their sizes). Returns out.status.
/// Throws empc::Error on an empty table, or a cost or start of the wrong size or not finite.
LpStatus solve_lp(const LpTable& table, const Eigen::Ref<const Vector>& c, const Eigen::Ref<const Vector>& x_start,
                  LpResult& out, const LpSettings& settings = {});

/// The same, with Phase II started at the vertex of `start_basis` (rows of A, as in LpResult::basis of
/// an earlier solve over the same table) when that vertex is feasible and its basis nonsingular; else
/// as above, from x_start. With fewer rows than columns (an earlier optimum that was not a vertex) the
/// start is the point on those rows whose remaining coordinates are x_start's: that optimum itself
/// when x_start is its LpResult::x.
LpStatus solve_lp(const LpTable& table, const Eigen::Ref<const Vector>& c, const Eigen::Ref<const Vector>& x_start,
                  const std::vector<int>& start_basis, LpResult& out, const LpSettings& settings = {});

struct ChebyshevBall {
  LpStatus status = LpStatus::numerical_error;
  Vector center;
  double radius = 0.0;  ///< may be <= 0: the set is empty (< 0) or not full-dimensional (~0)
  int iterations = 0;   ///< simplex pivots
};

/// Largest ball {x : |x - center| <= radius} inside {x : A x <= b}: maximise r subject to
/// a_i'x + |a_i| r <= b_i and r <= radius_cap. Zero rows of A are checked against b directly.
/// status infeasible means r could not even reach -radius_cap.
ChebyshevBall chebyshev_ball(const Matrix& A, const Vector& b, double radius_cap = 1e6,
                             const LpSettings& settings = {});
/// The same, with the simplex started at the point `start` (any point; one inside or near the set
/// saves pivots). The answer is the same ball when the optimum is unique.
ChebyshevBall chebyshev_ball(const Matrix& A, const Vector& b, const Vector& start, double radius_cap,
                             const LpSettings& settings = {});

}  // namespace empc::qp
