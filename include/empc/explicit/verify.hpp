#pragma once
// An independent check of an explicit solution against the QP it solves: parameters are drawn in the
// region of interest; at each one, feasibility is decided by the LP margin
//   t*(theta) = min t  subject to  a_i'z / |a_i| - t <= (b + B theta)_i / |a_i|,  t >= -1,
// (strictly feasible when t* < -boundary, infeasible when t* > boundary, and counted apart in
// between), the QP is solved online by the dual active-set solver and, as a second opinion, by the
// primal active-set method started at the margin LP's point (primal_active_set.hpp), and the
// solution's answer
// (the region that holds theta, as `empc eval` finds it, and its law) is compared with them:
//   * hole: strictly feasible, but no region holds theta;
//   * extra: infeasible, but a region holds theta;
//   * wrong: |z_law - z_qp| > tolerance * max(1, |z_qp|) (infinity norms).
// Optionally every region's Chebyshev centre is checked as well (its law, and that the QP is
// feasible there), and so are extra points given by the caller (e.g. the centres of an exhaustive
// enumeration's regions, mpqp/enumerate.hpp). The samples are drawn from the seed before the work is
// shared out, so the report does not depend on the number of threads.
#include <functional>
#include <string>
#include <vector>

#include "empc/mpc/parametric_qp.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {

struct VerifySettings {
  long samples = 10000;  ///< random parameters in the region of interest
  unsigned seed = 1;
  double tolerance = 1e-7;     ///< relative law error above which an answer is wrong
  double boundary = 1e-7;      ///< |LP margin| at or below this: near the feasible set's boundary, counted apart
  bool centres = false;        ///< also check every region's Chebyshev centre
  std::vector<Vector> points;  ///< further parameters to check (counted as `points`)
  int threads = 0;             ///< 0: one per hardware thread; the report does not depend on it
  /// Called about once a second: parameters checked so far, of how many, seconds.
  std::function<void(long done, long total, double seconds)> progress;
};

/// One parameter at which the solution failed.
struct VerifyFailure {
  std::string kind;   ///< "hole", "extra", "wrong"
  std::string where;  ///< "sample", "centre" (of region `region`) or "point" (index `index`)
  long index = 0;
  Vector theta;
  double margin = 0.0;  ///< the LP margin t*
  double error = 0.0;   ///< relative law error ("wrong")
  int region = -1;      ///< the region that answered (-1: none)
};

struct VerifyCounts {
  long checked = 0;
  long feasible = 0;       ///< margin < -boundary
  long infeasible = 0;     ///< margin > boundary
  long near_boundary = 0;  ///< |margin| <= boundary (not judged)
  long holes = 0, extra = 0, wrong = 0;
  long answered_near_boundary = 0;  ///< of the near-boundary points, those a region answered
};

struct VerifyReport {
  VerifyCounts samples;    ///< the random parameters
  VerifyCounts centres;    ///< the regions' Chebyshev centres (VerifySettings::centres)
  VerifyCounts points;     ///< VerifySettings::points
  double max_error = 0.0;  ///< largest relative law error where a region answered at a feasible parameter
  /// Feasible parameters where the two QP solvers disagree by more than the tolerance (the one with
  /// the smaller KKT residual is the reference then) or where neither reached the optimum.
  long reference_disagreements = 0;
  long reference_failures = 0;
  double max_reference_gap = 0.0;
  std::vector<VerifyFailure> failures;  ///< the first few of each kind and place
  Vector sample_lb, sample_ub;          ///< the box the samples were drawn from
  double seconds = 0.0;
  /// The solution has regions, yet no parameter was judged feasible and some lay in the boundary band:
  /// nothing was checked, which is not a pass.
  bool vacuous = false;
  long failures_total() const;
  bool passed() const { return failures_total() == 0 && !vacuous; }
};

/// Checks `solution` against `problem` (the QP it was computed from; sizes must agree, else
/// empc::Error). The law compared is the whole of z.
VerifyReport verify_solution(const mpc::ParametricQp& problem, const mpqp::ExplicitSolution& solution,
                             const VerifySettings& settings = {});

}  // namespace empc::explicit_
