#pragma once
// The multi-parametric QP solver: for every theta of the region of interest at once, the solution
// of  minimize 1/2 z'Hz + (f + F theta)'z  s.t.  A z <= b + B theta  as a partition of the feasible
// parameter set into critical regions {theta : E theta <= e}, each with its optimal active set and
// affine law z = K theta + k.
//
// Algorithm: combinatorial adjacency exploration of the optimal active sets (Arnstrom and Axehill,
// CDC 2024; Gupta et al., Automatica 2011; Ahmadi-Moshkenani, Johansen and Olaru, IEEE TAC 2018):
// starting from the optimal active set at one feasible parameter, each full-dimensional region
// spawns the active sets across its facets (one constraint added or removed); a set is accepted when
// its critical region is non-empty (a least-distance test), and stored when the region is
// full-dimensional (a Chebyshev ball), with its facets found by ray shooting and Clarkson's scheme.
// Sets that violate LICQ spawn only their subsets. The frontier is examined level by level on worker
// threads; the result does not depend on their number. See docs/mpqp.md.
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpqp {

/// Outcome of an mpQP solve. Values are stable.
enum class MpqpStatus : int {
  solved = 1,                  ///< every region found
  time_limit = 2,              ///< stopped at the time limit: the partition is incomplete
  region_limit = 3,            ///< stopped at the region limit: the partition is incomplete
  memory_limit = 4,            ///< stopped at the memory limit: the partition is incomplete
  no_feasible_parameter = -1,  ///< no parameter of the region of interest admits a feasible z
  /// a region's law or description was not finite (diagnostics.non_finite_laws), or no region was found
  /// although parameters are feasible; incomplete
  numerical_error = -2,
};

/// The largest condition number of H that solve_mpqp accepts: beyond it the laws and regions cannot be
/// computed to the accuracy the solution promises (1e-7 relative), and it throws instead.
inline constexpr double kMaxHessianCondition = 1e8;
std::string_view to_string(MpqpStatus status);
/// Whether the status means the partition covers the whole feasible set.
inline bool complete(MpqpStatus s) { return s == MpqpStatus::solved; }

/// Which candidates an accepted full-dimensional region spawns.
enum class Adjacency : int {
  facets = 0,      ///< the active sets across its facets: add a primal facet's constraint, drop a dual facet's
  exhaustive = 1,  ///< every active set that differs from it by one constraint
};

struct MpqpSettings {
  double time_limit = 0.0;  ///< seconds, 0: none
  int threads = 0;          ///< worker threads, 0: one per hardware thread; the result does not depend on it
  long region_limit = 0;    ///< 0: none
  /// Bytes the exploration may hold (its regions, the active sets met and the frontier, as counted
  /// from their sizes, so the stop is the same for any thread count); 0: half the memory usable by the
  /// process (empc::usable_memory_bytes), leaving room for writing the solution's file.
  std::int64_t memory_limit = 0;
  bool compute_duals = false;    ///< store the multipliers' affine law of each region
  bool remove_redundant = true;  ///< minimal H-representation of every region
  /// Both give the same partition; `facets` tries far fewer candidates. Without remove_redundant the
  /// facets are unknown and the exploration is exhaustive.
  Adjacency adjacency = Adjacency::facets;
  /// Chebyshev radius in the parameters at or below which a region counts as lower-dimensional and is
  /// not stored: half the point location's tolerance (1e-9), so that a sliver left out leaves a crack
  /// that the regions on either side hold within that tolerance.
  double region_tolerance = 5e-10;
  double feasibility_tolerance = 1e-9;  ///< radius below -this: the candidate region is empty
  double licq_tolerance = 1e-10;        ///< pivot (relative) below which an active set violates LICQ
  /// Called about once a second on long runs (regions, candidates left, elapsed seconds).
  std::function<void(long regions, long pending, double seconds)> progress;
};

struct CriticalRegion {
  Matrix E;  ///< rows x p, unit-norm rows; region = {theta : E theta <= e}
  Vector e;
  std::vector<int> active_set;  ///< sorted indices into the constraint rows of the ParametricQp
  Matrix K;                     ///< n x p, z = K theta + k on the region
  Vector k;
  Matrix K_dual;  ///< |active_set| x p, multipliers of the active constraints (when computed)
  Vector k_dual;
  Vector center;        ///< Chebyshev centre (original units)
  double radius = 0.0;  ///< Chebyshev radius (original units)
  /// For each row of E: index of the region across that facet when the exploration knows it, else -1.
  std::vector<int> neighbours;
};

struct MpqpReport {
  long regions = 0;               ///< full-dimensional critical regions stored
  long active_sets_tried = 0;     ///< candidate active sets examined
  long active_sets_accepted = 0;  ///< candidates whose region is non-empty (incl. lower-dimensional)
  long lower_dimensional = 0;     ///< accepted but not full-dimensional
  long licq_violations = 0;       ///< candidates violating LICQ (degenerate)
  long weakly_active = 0;         ///< regions skipped because an active multiplier is identically zero
  /// regions skipped because another basis of the same active constraints is the lexicographically
  /// optimal one (constraints active on the whole region and linearly dependent; docs/mpqp.md)
  long equivalent_bases = 0;
  /// regions not stored because an entry of their description or law was not finite (a numerical
  /// failure: the solve ends with status numerical_error, the partition may be incomplete)
  long non_finite_laws = 0;
  long lps_solved = 0;
  long ldps_solved = 0;  ///< least-distance emptiness tests
  double seconds = 0.0;  ///< wall time of the solve
};

/// MpqpReport's counters by name, in the order files and reports list them (then the seconds);
/// `optional`: absent from files written before the counter existed (read as 0).
struct ReportCounter {
  const char* name;
  long MpqpReport::*member;
  bool optional;
};
inline constexpr ReportCounter kReportCounters[] = {
    {"regions", &MpqpReport::regions, false},
    {"active_sets_tried", &MpqpReport::active_sets_tried, false},
    {"active_sets_accepted", &MpqpReport::active_sets_accepted, false},
    {"lower_dimensional", &MpqpReport::lower_dimensional, false},
    {"licq_violations", &MpqpReport::licq_violations, false},
    {"weakly_active", &MpqpReport::weakly_active, false},
    {"equivalent_bases", &MpqpReport::equivalent_bases, true},
    {"non_finite_laws", &MpqpReport::non_finite_laws, true},
    {"lps_solved", &MpqpReport::lps_solved, false},
    {"ldps_solved", &MpqpReport::ldps_solved, false},
};

struct ExplicitSolution {
  MpqpStatus status = MpqpStatus::numerical_error;
  Index n = 0, p = 0, m = 0;
  std::vector<std::string> parameter_names;
  Vector theta_lb, theta_ub;  ///< region of interest (as in the problem)
  Matrix theta_A;
  Vector theta_b;
  std::vector<CriticalRegion> regions;
  MpqpReport diagnostics;
};

/// Solves the mpQP. Throws empc::Error on an invalid problem (see ParametricQp::validate, and an H of
/// condition number above kMaxHessianCondition); every outcome (limits, no feasible parameter) is a status.
ExplicitSolution solve_mpqp(const mpc::ParametricQp& problem, const MpqpSettings& settings = {});

/// Index of the region holding theta (the first one found, within `tolerance`), or -1.
int find_region(const ExplicitSolution& solution, const Vector& theta, double tolerance = 1e-9);

}  // namespace empc::mpqp
