#pragma once
// Infinity and NaN, as the tests write them.
#include <limits>

namespace empc::testing {

inline constexpr double kInf = std::numeric_limits<double>::infinity();
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace empc::testing
