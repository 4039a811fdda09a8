#pragma once
// The memory this process may use: the machine's physical memory, or less when a control group
// (cgroup v2 `memory.max`, v1 `memory.limit_in_bytes`) caps it.
#include <cstdint>
#include <string_view>

namespace empc {

/// Bytes of physical memory available to the process (the smaller of the machine's and its control
/// group's limit); 0 when neither can be read.
std::int64_t usable_memory_bytes();

/// A control group's limit as its file holds it ("max" or a byte count, trailing newline allowed):
/// the bytes, or 0 for no limit or text that is not a limit.
std::int64_t parse_memory_limit(std::string_view text);

/// A size given in GiB (as spec files and command lines give memory limits), in bytes.
constexpr std::int64_t gib_bytes(double gib) { return static_cast<std::int64_t>(gib * 1073741824.0); }

}  // namespace empc
