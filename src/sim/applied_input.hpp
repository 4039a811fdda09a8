#pragma once
// The input a closed loop applies from a controller's answer, shared by the offline simulation and
// the real-time loop: a wrong size is an error; a non-finite answer is a failure that holds the
// previous input; the result is clipped to the actuator limits. Allocates nothing unless it throws.
#include <fmt/format.h>

#include <algorithm>

#include "empc/core/error.hpp"
#include "empc/sim/closed_loop.hpp"
#include "empc/sim/controller.hpp"

namespace empc::sim {

inline ControlStatus applied_input(ControlStatus status, const Controller& controller, const Vector& u_prev,
                                   const SimulationSettings& settings, const char* caller, Vector& u) {
  const Index nu = u_prev.size();
  if (u.size() != nu)
    throw Error(
        fmt::format("{}: controller '{}' returned {} inputs, expected {}", caller, controller.name(), u.size(), nu));
  if (!u.allFinite()) {
    status = ControlStatus::failed;
    u = u_prev;
  }
  const bool has_min = settings.u_min.size() > 0, has_max = settings.u_max.size() > 0;
  for (Index i = 0; i < nu; ++i) {
    if (has_min) u[i] = std::max(u[i], settings.u_min[i]);
    if (has_max) u[i] = std::min(u[i], settings.u_max[i]);
  }
  return status;
}

}  // namespace empc::sim
