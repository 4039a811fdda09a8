#pragma once
// The identity of an MPC problem (or of an mpQP), part by part: a 64-bit FNV-1a hash of the exact values (and sizes)
// of each part, named by its spec key (`model.A`, `mpc.Q`, `mpc.u_max`, ...). A solution file records
// it, so that a law is not run against a spec whose model, weights, limits, horizon or blocking
// differ from those it was computed for.
#include <string>
#include <vector>

#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpc {

struct FingerprintPart {
  std::string key;   ///< spec key, e.g. "mpc.Q"
  std::string hash;  ///< "fnv1a64:<16 hex digits>"
  bool operator==(const FingerprintPart&) const = default;
};

/// The parts: model.A, model.B, model.C, model.D, model.dt, mpc.horizon, mpc.Q, mpc.R, mpc.terminal,
/// mpc.track, mpc.u_min, mpc.u_max, mpc.du_min, mpc.du_max, mpc.x_min, mpc.x_max, mpc.y_min,
/// mpc.y_max, mpc.soft (which bounds and the weights), mpc.move_blocks, mpc.region (the region of
/// interest).
std::vector<FingerprintPart> fingerprint(const MpcProblem& problem);

/// The parts of an mpQP (a solution made from an mpQP file records them): qp.H, qp.f, qp.F, qp.A, qp.b,
/// qp.B, qp.theta_lb, qp.theta_ub, qp.theta_A, qp.theta_b (names and the problem's name excluded).
std::vector<FingerprintPart> fingerprint(const ParametricQp& qp);

/// The key of the first part whose hash differs between `recorded` and `current` (a part missing from
/// `recorded` counts as different); "" when every part agrees.
std::string first_difference(const std::vector<FingerprintPart>& recorded, const std::vector<FingerprintPart>& current);

}  // namespace empc::mpc
