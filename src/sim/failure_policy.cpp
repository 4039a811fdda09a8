#include "empc/sim/failure_policy.hpp"

namespace empc::sim {

std::string_view to_string(FailurePolicy policy) {
  switch (policy) {
    case FailurePolicy::hold: return "hold";
    case FailurePolicy::lqr: return "lqr";
    case FailurePolicy::soft: return "soft";
  }
  return "unknown";
}

}  // namespace empc::sim
