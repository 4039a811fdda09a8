#pragma once
// An exhaustive enumeration of the optimal active sets of an mpQP, as a reference for the solver:
// every set of linearly independent constraints is tried, in a depth-first search by increasing
// index, with the pruning of Gupta, Bhartiya and Nataraj (Automatica 2011): when the constraints of
// a set cannot be active together at any feasible (z, theta), no superset can be either, and no
// superset of a dependent set is independent. For each set that survives, the KKT system is solved
// as an affine function of theta (LU with full pivoting of [H A_W'; A_W 0], independent of the
// solver's least-distance form), and its critical region is kept when its Chebyshev radius exceeds
// the tolerance, by the same definitions as the solver (docs/mpqp.md): duplicate constraints count
// once, a set with a multiplier that is zero on its whole region is left to its subset, and among
// sets that differ by constraints active on the whole region and dependent on the others only the
// lexicographically optimal basis counts. The enumeration is exponential in the worst case: it
// stops at its time limit and says so.
#include <vector>

#include "empc/core/types.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpqp {

struct EnumerationSettings {
  double time_limit = 60.0;        ///< seconds, 0: none
  double region_tolerance = 1e-7;  ///< Chebyshev radius (normalised parameters, as the solver's) of a region
};

struct EnumeratedRegion {
  std::vector<int> active_set;
  Vector center;        ///< Chebyshev centre (original parameters)
  double radius = 0.0;  ///< Chebyshev radius in normalised parameters
};

struct Enumeration {
  bool complete = false;                  ///< every independent set was examined (no time limit hit)
  std::vector<EnumeratedRegion> regions;  ///< sorted by active set
  long sets_examined = 0;
  long lps_solved = 0;
  double seconds = 0.0;
};

/// Throws empc::Error on an invalid problem (ParametricQp::validate).
Enumeration enumerate_regions(const mpc::ParametricQp& problem, const EnumerationSettings& settings = {});

/// The active sets of a solution's regions against an enumeration's: in both, in the solution alone,
/// in the enumeration alone (each distinct set counted once). Sets may differ legitimately for regions
/// near the full-dimensionality tolerance, where the two decide by different computations.
struct ActiveSetComparison {
  long both = 0, only_solution = 0, only_enumeration = 0;
};
ActiveSetComparison compare_active_sets(const std::vector<std::vector<int>>& solution_sets, const Enumeration& en);

}  // namespace empc::mpqp
