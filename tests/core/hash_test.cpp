// hash64: its definition on known inputs, and that single changes are always detected.
#include "empc/core/hash.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <random>
#include <set>
#include <string>

namespace empc {
namespace {

TEST(Hash64, DependsOnEveryByteAndTheLength) {
  // Every single-bit change of a 200-byte string changes the hash (a bijection per lane), and so
  // does appending a zero byte (the length is mixed in).
  std::mt19937 gen(1);
  std::string s(200, '\0');
  for (char& c : s) c = static_cast<char>(gen());
  const std::uint64_t h = hash64(s);
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int b = 0; b < 8; ++b) {
      std::string t = s;
      t[i] = static_cast<char>(t[i] ^ (1 << b));
      ASSERT_NE(hash64(t), h) << i << "," << b;
    }
  EXPECT_NE(hash64(s + std::string(1, '\0')), h);
  EXPECT_NE(hash64(std::string()), hash64(std::string(1, '\0')));
  EXPECT_NE(hash64(std::string(8, '\0')), hash64(std::string(16, '\0')));
}

TEST(Hash64, SpreadsShortInputs) {
  // All strings of length 0-2: distinct hashes (65 793 of them), whatever the tail handling.
  std::set<std::uint64_t> seen;
  seen.insert(hash64(std::string()));
  for (int a = 0; a < 256; ++a) {
    seen.insert(hash64(std::string(1, static_cast<char>(a))));
    for (int b = 0; b < 256; ++b) {
      const char two[2] = {static_cast<char>(a), static_cast<char>(b)};
      seen.insert(hash64(two, 2));
    }
  }
  EXPECT_EQ(seen.size(), 1u + 256u + 65536u);
}

TEST(Hash64, IsTheDocumentedFunction) {
  // Known answers (docs/formats.md, "Checksums"): a change of the definition is a format change.
  EXPECT_EQ(hash64(std::string()), 0xdb708a72a339b54aULL);
  EXPECT_EQ(hash64(std::string("abc")), 0xa07be1debbaf1acdULL);
  EXPECT_EQ(hash64(std::string(1000, 'x')), 0x4fc2a590b8590a01ULL);
}

}  // namespace
}  // namespace empc
