#include "empc/core/system_memory.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

namespace empc {
namespace {

TEST(SystemMemory, ControlGroupLimitsAreRead) {
  EXPECT_EQ(parse_memory_limit("8589934592\n"), 8589934592LL);
  EXPECT_EQ(parse_memory_limit("1024"), 1024);
  EXPECT_EQ(parse_memory_limit("max\n"), 0);  // no limit
  EXPECT_EQ(parse_memory_limit(""), 0);
  EXPECT_EQ(parse_memory_limit("12x"), 0);
  EXPECT_EQ(parse_memory_limit("99999999999999999999"), 0);  // (does not fit)
}

TEST(SystemMemory, UsableMemoryIsAtMostThePhysicalMemory) {
  const std::int64_t phys = static_cast<std::int64_t>(sysconf(_SC_PHYS_PAGES)) * sysconf(_SC_PAGESIZE);
  const std::int64_t usable = usable_memory_bytes();
  EXPECT_GT(usable, 0);
  EXPECT_LE(usable, phys);
}

TEST(SystemMemory, GibBytesIsTheBinaryGigabyte) {
  EXPECT_EQ(gib_bytes(1.0), std::int64_t{1} << 30);
  EXPECT_EQ(gib_bytes(0.5), std::int64_t{1} << 29);
  EXPECT_EQ(gib_bytes(0.0), 0);
  EXPECT_EQ(gib_bytes(24.0), std::int64_t{24} << 30);
}

}  // namespace
}  // namespace empc
