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
//   * extra: infeasible, but a region holds theta within its rows (one that holds it only within the
//     point location's tolerance, just past its facet on the feasible set's boundary, answers by
//     design and is counted apart);
//   * wrong: |z_law - z_qp| > tolerance * max(1, |z_qp|) (infinity norms), at a feasible parameter or
//     at one in the boundary band whose optimum the references find with its KKT conditions holding
//     (e.g. where the feasible set of z is one point).
// Optionally every region's Chebyshev centre is checked as well (its law, and that the QP is
// feasible there), and so are extra points given by the caller (e.g. the centres of an exhaustive
// enumeration's regions, mpqp/enumerate.hpp). Facet probes check where uniform samples almost never
// land: a ray from a random region's centre in a random direction meets a facet a'theta = b of that
// region (unit a), and the parameters q + d a for d in kFacetOffsets, on both sides of it and within
// the point location's tolerance, are checked too (those outside the region of interest are left out). The samples are
// drawn from the seed before the work is shared out, so the report does not depend on the number of threads.
#include <functional>
#include <string>
#include <vector>

#include "empc/mpc/parametric_qp.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {

/// The offsets of a facet probe's parameters from the facet, along its outward unit normal: inside the
/// region (negative), on the facet, and beyond it, within and past the point location's tolerance (1e-9).
inline constexpr double kFacetOffsets[] = {-1e-6, -1e-8, -5e-10, 0.0, 5e-10, 1e-8, 1e-6};

struct VerifySettings {
  long samples = 10000;  ///< random parameters in the region of interest
  unsigned seed = 1;
  double tolerance = 1e-7;     ///< relative law error above which an answer is wrong
  double boundary = 1e-7;      ///< |LP margin| at or below this: near the feasible set's boundary, counted apart
  bool centres = false;        ///< also check every region's Chebyshev centre
  long facets = 0;             ///< facet probes (each gives up to kFacetOffsets.size() parameters)
  std::vector<Vector> points;  ///< further parameters to check (counted as `points`)
  int threads = 0;             ///< 0: one per hardware thread; the report does not depend on it
  /// Called about once a second: parameters checked so far, of how many, seconds.
  std::function<void(long done, long total, double seconds)> progress;
};

/// One parameter at which the solution failed.
struct VerifyFailure {
  std::string kind;   ///< "hole", "extra", "wrong"
  std::string where;  ///< "sample", "centre" (of region `region`), "point" (index `index`) or "facet" (probe `index`)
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
  /// Of the near-boundary points, those whose law was judged: a region answered and the QP's optimum
  /// was found with its KKT conditions holding (a wrong law there counts in `wrong`).
  long judged_near_boundary = 0;
  /// Infeasible parameters that a region answered holding them only within the tolerance (not extra).
  long answered_within_tolerance = 0;
};

struct VerifyReport {
  VerifyCounts samples;    ///< the random parameters
  VerifyCounts centres;    ///< the regions' Chebyshev centres (VerifySettings::centres)
  VerifyCounts points;     ///< VerifySettings::points
  VerifyCounts facets;     ///< the facet probes' parameters (VerifySettings::facets)
  double max_error = 0.0;  ///< largest relative law error where a region answered at a feasible parameter
  /// Feasible parameters where the two QP solvers disagree by more than the tolerance (the one with
  /// the smaller KKT residual is the reference then) or where neither reached the optimum.
  long reference_disagreements = 0;
  long reference_failures = 0;
  double max_reference_gap = 0.0;
  std::vector<VerifyFailure> failures;  ///< the first few of each kind and place
  Vector sample_lb, sample_ub;          ///< the box the samples were drawn from
  double seconds = 0.0;
  /// The solution has regions, yet no parameter was judged (none feasible, none in the boundary band
  /// with a law judged) and some lay in the boundary band: nothing was checked, which is not a pass.
  bool vacuous = false;
  long failures_total() const;
  bool passed() const { return failures_total() == 0 && !vacuous; }
};

/// Checks `solution` against `problem` (the QP it was computed from; sizes must agree, else
/// empc::Error). The law compared is the whole of z.
VerifyReport verify_solution(const mpc::ParametricQp& problem, const mpqp::ExplicitSolution& solution,
                             const VerifySettings& settings = {});

}  // namespace empc::explicit_
