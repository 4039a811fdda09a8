#pragma once
// The policy on failure of an MPC controller (`mpc.on_failure`, docs/spec.md), applied by
// sim::BackupController (backup_controller.hpp): hold the previous input, the saturated DLQR, or the
// online MPC with every state and output bound softened.
#include <string_view>

namespace empc::sim {

enum class FailurePolicy : int { hold = 0, lqr = 1, soft = 2 };
/// "hold", "lqr" or "soft".
std::string_view to_string(FailurePolicy policy);

}  // namespace empc::sim
