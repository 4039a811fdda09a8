#pragma once
// The extent of each parameter over the feasible set of an mpQP,
//   {(z, theta) : A z <= b + B theta, theta_lb <= theta <= theta_ub, theta_A theta <= theta_b},
// by two LPs per parameter (min and max of theta_j). The solver scales the parameters without a box
// by it and bounds its redundancy box with it; the verifier and the enumeration use it the same way.
#include <vector>

#include "empc/core/types.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpqp {

/// lo, hi: the extent of every parameter (entries -inf / +inf where an LP is unbounded or fails). With
/// `only_unbounded`, only the parameters without a finite box are computed (the others keep the box).
void feasible_extent(const mpc::ParametricQp& qp, Vector& lo, Vector& hi, bool only_unbounded = false);

}  // namespace empc::mpqp
