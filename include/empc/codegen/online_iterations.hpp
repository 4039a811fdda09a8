#pragma once
// The iteration count of the online MPC's dual active-set solver, measured (not certified) over
// parameters: random ones in the parameter box (the feasible ones count) and, optionally, given points
// such as the Chebyshev centres of an explicit partition's regions. A dual active-set method's count is
// not constant over a critical region (its sequence of working sets depends on theta), so the largest
// count seen bounds nothing beyond the parameters tried; a certificate needs a parametric execution of
// the solver over the parameter set (Arnstrom and Axehill, IEEE TAC 2022): certify_iterations
// (online_certify.hpp), not this.
#include <string>
#include <vector>

#include "empc/core/types.hpp"
#include "empc/mpc/parametric_qp.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::codegen {

struct IterationSettings {
  long samples = 10000;  ///< feasible random parameters wanted (>= 0)
  long max_draws = 0;    ///< random parameters drawn at most (0: 50 x samples)
  unsigned seed = 1;
  qp::QpSettings qp{};         ///< the solver's settings (max_iterations: the generated cap)
  std::vector<Vector> points;  ///< further parameters, each solved once (sizes checked)
  std::string points_label;    ///< what the points are, for the statement ("the Chebyshev centres of ...")
};

struct IterationMeasurement {
  bool measured = false;
  Vector box_lo, box_hi;  ///< the box sampled: the QP's parameter bounds, its feasible extent where unbounded
  long draws = 0;         ///< random parameters drawn
  long random_feasible = 0, random_infeasible = 0, random_failed = 0;  ///< failed: iteration limit, numerical error
  long points = 0, points_feasible = 0, points_failed = 0;
  int max_random = 0, max_points = 0;  ///< the largest count over the feasible ones of each kind
  Vector worst_parameter;              ///< a feasible parameter with the largest count (empty: none)
  std::vector<long> histogram;         ///< feasible parameters (both kinds) by iteration count
  std::string points_label;
  int max_iterations() const { return max_random > max_points ? max_random : max_points; }
  long feasible() const { return random_feasible + points_feasible; }
  /// One line: "measured, not certified: at most K iterations over N feasible parameters (...)".
  std::string statement() const;
};

/// Solves the QP at the sampled parameters with qp::DualActiveSetSolver (cold start, as the generated
/// code) and counts. Throws empc::Error on misuse (the QP does not validate, samples < 0, a point of the
/// wrong size or not finite, a parameter bound that is infinite where the feasible set is unbounded).
IterationMeasurement measure_iterations(const mpc::ParametricQp& qp, const IterationSettings& settings = {});

}  // namespace empc::codegen
