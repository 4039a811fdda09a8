#pragma once
// A certified bound on the iteration count of the online MPC's dual active-set solver over the whole
// parameter box: a parametric execution of the solver (the idea of Arnstrom and Axehill, "A unifying
// complexity certification framework for active-set methods for convex quadratic programming", IEEE
// TAC 2022). Each piece of the parameter box is a polyhedron on which the solver takes the same
// working-set changes; a piece splits where the solver's next decision depends on theta: which
// constraint is the most violated, whether a multiplier blocks, which one. For a fixed working set the
// multipliers and the least-distance point are affine in theta, so most decisions split a piece by
// half-spaces. The choice among several blocking multipliers compares ratios of affine functions (not a
// half-space); there every multiplier that can block somewhere in the piece is followed, so the
// execution explored contains the solver's, and the largest count found bounds its count from above
// (possibly not tightly).
//
// What it certifies: in exact arithmetic, with the solver's tolerances, for every parameter of the box
// outside pieces thinner than `min_radius` (Chebyshev radius), the solver stops after at most
// `max_iterations` working-set changes. The floating-point solver follows the same decisions except
// within rounding of a piece's boundary.
#include <string>

#include "empc/core/types.hpp"
#include "empc/mpc/parametric_qp.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::codegen {

struct CertifySettings {
  qp::QpSettings qp{};       ///< the solver's tolerances; max_iterations: the depth explored at most
  long max_pieces = 200000;  ///< pieces explored at most (more: not certified)
  double min_radius = 1e-9;  ///< pieces whose Chebyshev ball is not larger are not explored
};

struct IterationCertificate {
  bool certified = false;
  int max_iterations = 0;      ///< the bound (when certified): no parameter of the box needs more
  long pieces = 0;             ///< pieces explored (nodes of the execution tree)
  long final_pieces = 0;       ///< pieces where the solver stops (optimal, infeasible)
  long over_approximated = 0;  ///< blocking choices followed for every candidate (see above)
  long pruned = 0;             ///< paths dropped because they settle at a working set twice (no execution does)
  long lps = 0;
  double seconds = 0.0;
  std::string reason;  ///< why not certified ("" when certified)
  Vector box_lo, box_hi;
  /// A point deep inside each final piece (its Chebyshev centre, `final_radius` its ball's radius) and
  /// the piece's count: the solver at the point takes that many iterations, or fewer where the piece
  /// was reached by an over-approximated choice.
  std::vector<Vector> final_centres;
  std::vector<double> final_radius;
  std::vector<int> final_iterations;
  /// When not certified by the cap: the working sets of the path that reached it (for diagnosis).
  std::vector<std::vector<int>> capped_path;
  /// One line: "certified in exact arithmetic: at most K iterations over the parameter box (...)", or
  /// "not certified: ...".
  std::string statement() const;
};

/// Explores the solver's execution on `qp` over its parameter box (the feasible extent where a bound is
/// infinite). Throws empc::Error on misuse (the QP does not validate, a parameter is unbounded over the
/// feasible set, settings out of range).
IterationCertificate certify_iterations(const mpc::ParametricQp& qp, const CertifySettings& settings = {});

}  // namespace empc::codegen
