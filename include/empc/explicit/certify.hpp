#pragma once
// Recursive feasibility of an explicit MPC law on its nominal model: from every parameter of its
// domain, does the next step's parameter lie in the domain again? With the law's first move
// u0 = K_u theta + k_u on region R, the successor of theta = (x, u_prev, r) is
//   theta+ = (A x + B u0, u0, r),
// (offset-free laws, theta = (x, u_prev, r, d): theta+ = (A x + B u0 + Bd d, u0, r, d), Bd from the
// observer's augmented model: the nominal model with its constant disturbance), affine on R. The domain D (the union of
// the regions: the feasible set within the region of interest) is convex; its H-representation is the set of region
// rows with no region beyond them (with the QP given: rows that support the QP's feasible set, by LP; else: a point
// just past an interior point of the facet lies in no region), deduplicated. The law is certified when, for every
// region and every such row, the LP  max_{theta in R} g'theta+  stays within the row; otherwise the report lists the
// regions from which the next step can leave, with a witness parameter and its successor, and the share of the domain
// they cover (estimated on random parameters).
#include <string>
#include <vector>

#include "empc/explicit/solution_file.hpp"
#include "empc/model/lti.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::explicit_ {

struct CertifySettings {
  double tolerance = 1e-7;  ///< a successor beyond a boundary row by more than this leaves the domain
  long samples = 20000;     ///< random parameters of the region of interest for the share of the domain
  unsigned seed = 1;
  std::size_t max_listed = 20;  ///< regions listed in the report (all are counted)
  /// The law's QP (optional). With it, a region row with no region beyond it is taken as a boundary
  /// row of the domain only when the LP  max g'theta  over the QP's feasible set within the region of
  /// interest stays within the row (a supporting half-space), instead of when no region holds points
  /// just past its facet: a facet a few 1e-8 wide near the domain's edge can pass that test without
  /// bounding the domain, and then every successor across it counts as leaving.
  const mpc::ParametricQp* qp = nullptr;
};

struct LeavingRegion {
  int region = -1;
  double excess = 0.0;              ///< the largest distance beyond a boundary row of a successor of the region
  int boundary_row = -1;            ///< index into CertifyReport::boundary
  bool region_of_interest = false;  ///< that row bounds the region of interest, not the feasible set
  Vector witness;                   ///< a parameter of the region whose successor leaves
  Vector successor;                 ///< its successor
};

struct CertifyReport {
  bool certified = false;
  /// No region's next step leaves through a feasible-set row (those that leave cross only the region
  /// of interest's bounds): the MPC is recursively feasible there, the explicit law's domain is not
  /// invariant (widen the region of interest, or bound the states it leaves in the problem).
  bool feasible_set_invariant = false;
  long regions = 0;
  long boundary_rows = 0;  ///< the domain's H-representation
  long lps = 0;
  long leaving = 0;  ///< regions from which the next step can leave the domain
  /// of them, those whose successors stay within the feasible set's rows and leave only the region of
  /// interest (where the explicit law ends, though the MPC may still be feasible there)
  long leaving_roi_only = 0;
  std::vector<LeavingRegion> listed;     ///< the first max_listed of them, worst first
  double leaving_share = 0.0;            ///< share of the domain's random parameters that lie in such a region
  double leaving_parameter_share = 0.0;  ///< share of them whose own next step (by the law) leaves the domain
  long samples_in_domain = 0;
  Matrix boundary;  ///< rows g' of the domain's boundary (unit), with
  Vector boundary_rhs;
  std::vector<char> boundary_roi;  ///< per row: it bounds the region of interest (a box or theta_A row)
  double seconds = 0.0;
};

/// Certifies the law of an MPC solution file (kind "mpc", its solution complete) against the discrete
/// model it was made for (`model`: x+ = A x + B u). Throws empc::Error when the file is not an MPC
/// law, the model's sizes disagree with its layout, or the solution is incomplete.
CertifyReport certify(const SolutionFile& file, const model::DiscreteLti& model, const CertifySettings& settings = {});

}  // namespace empc::explicit_
