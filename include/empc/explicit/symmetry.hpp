#pragma once
// Point symmetry of a piecewise-affine law, to halve its tables (offline).
//
// An mpQP whose data are unchanged by (theta, z) -> (-theta, -z) (no linear cost term, constraints
// and region of interest symmetric about the origin, as for an MPC problem with symmetric bounds and
// no offset) has an odd solution, z(-theta) = -z(theta): the mirror image -R of a critical region R
// is a critical region whose law is -z(-theta) (the same K, the opposite k). Such a law needs only
// the regions of one half {c'theta <= 0}: a parameter with c'theta > 0 is mirrored, located and
// evaluated at -theta, and the output negated (the symmetry group {I, -I} of Danielson and Borrelli,
// "Memory reduction for explicit MPC via symmetry"; docs/codegen.md).
//
// symmetric_half checks the symmetry on the regions themselves (every region's mirror image is a
// region with the mirrored law, and the output clamps are odd), chooses the half's boundary c among
// the coordinate axes and a few deterministic random directions (the one cutting the fewest
// regions), cuts the regions that straddle it, and returns the controller of that half with the
// mirror installed (ExplicitController::set_mirror). It answers like the original everywhere.
#include <string>

#include "empc/explicit/explicit_controller.hpp"

namespace empc::explicit_ {

struct SymmetrySettings {
  double tolerance = 1e-7;     ///< rows, laws and the mirrored centres must agree within this (relative)
  int random_directions = 48;  ///< candidate half boundaries besides the p coordinate axes
  unsigned seed = 1;           ///< of the random directions (the result is deterministic)
};

struct SymmetryReport {
  bool symmetric = false;
  std::string reason;  ///< why not, when not symmetric
  Vector normal;       ///< c of the half c'theta <= 0 that is kept
  long regions_before = 0, regions_after = 0;
  long cut_regions = 0;  ///< regions straddling the boundary, stored as their part in the half
  long lps = 0;
  double seconds = 0.0;
};

/// Whether `law` is odd as described above (every region paired with its mirror image, odd clamps);
/// `reason` (optional) says why not. Needs a point inside every region (one LP each).
bool is_point_symmetric(const ExplicitController& law, std::string* reason = nullptr,
                        const SymmetrySettings& settings = {});

/// The controller of one half of a point-symmetric `law` (see the file comment), with its clamps,
/// completeness flag and tolerance. Throws empc::Error saying why when `law` is not point symmetric.
/// Neighbours across facets are kept where both sides are stored. The search tree is not copied:
/// build one for the result.
ExplicitController symmetric_half(const ExplicitController& law, const SymmetrySettings& settings = {},
                                  SymmetryReport* report = nullptr);

}  // namespace empc::explicit_
