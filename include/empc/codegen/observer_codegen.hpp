#pragma once
// C99 code of the observer of offset-free MPC (docs/codegen.md, "Offset-free MPC: the observer"): the
// estimate z = [x_hat; d_hat] of the augmented model (mpc/disturbance.hpp), updated once per sample
// exactly as sim::DisturbanceObserver does, and the law's parameter theta assembled from it in the
// layout of the condensed MPC (mpc::ParameterLayout). Two files, `<prefix>_observer.h` and
// `<prefix>_observer.c`, next to the controller's `<prefix>.h` / `<prefix>.c`: no allocation, no
// recursion, no header but its own, the matrices `static const` (flash), numbers printed so that they
// read back exactly.
#include <cstddef>
#include <string>
#include <vector>

#include "empc/codegen/codegen.hpp"
#include "empc/mpc/disturbance.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::codegen {

struct GeneratedObserver {
  std::string prefix;
  std::string header, source;  ///< <prefix>_observer.h, <prefix>_observer.c
  Index nx = 0, nd = 0, ny = 0, nu = 0;
  Index n_theta = 0;            ///< entries of theta (the layout's size, the law's N_PARAMETER)
  std::size_t table_bytes = 0;  ///< bytes of the static const matrices A, B, C, L
};

/// Generates the observer `observer` whose estimate feeds theta in `layout` (from mpc::condense or a
/// solution file). Uses the prefix, the real type and the source of `options` (the index type and the
/// tolerance do not apply). Throws empc::Error on misuse: an empty observer (no disturbance), sizes
/// that disagree with each other or with the layout, a layout whose parts do not tile theta, an invalid
/// prefix, non-finite numbers (or finite doubles that overflow float).
GeneratedObserver generate_observer_c(const mpc::AugmentedObserver& observer, const mpc::ParameterLayout& layout,
                                      const CodegenSettings& options = {});

/// Writes `<prefix>_observer.h` and `<prefix>_observer.c` into `folder` (created when missing), each
/// atomically. Returns their paths.
std::vector<std::string> write_generated_observer(const std::string& folder, const GeneratedObserver& code);

}  // namespace empc::codegen
