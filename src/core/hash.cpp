#include "empc/core/hash.hpp"

#include <cstring>

namespace empc {
namespace {

constexpr std::uint64_t kPrime = 0x9E3779B97F4A7C15ULL;  // odd: multiplication by it is a bijection
constexpr std::uint64_t kSeed[4] = {0x243F6A8885A308D3ULL, 0x13198A2E03707344ULL, 0xA4093822299F31D0ULL,
                                    0x082EFA98EC4E6C89ULL};

inline std::uint64_t rotl(std::uint64_t x, int r) { return (x << r) | (x >> (64 - r)); }
inline std::uint64_t step(std::uint64_t acc, std::uint64_t w) { return rotl(acc ^ w, 29) * kPrime; }

// The avalanche of MurmurHash3's finaliser: a bijection that spreads every bit over the word.
inline std::uint64_t mix(std::uint64_t x) {
  x ^= x >> 33;
  x *= 0xFF51AFD7ED558CCDULL;
  x ^= x >> 33;
  x *= 0xC4CEB9FE1A85EC53ULL;
  x ^= x >> 33;
  return x;
}

inline std::uint64_t load_le(const unsigned char* p) {
  std::uint64_t w = 0;
  for (int i = 7; i >= 0; --i) w = (w << 8) | p[i];
  return w;
}

}  // namespace

std::uint64_t hash64(const void* data, std::size_t bytes) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t lane[4] = {kSeed[0], kSeed[1], kSeed[2], kSeed[3]};
  const std::size_t words = bytes / 8;
  std::size_t w = 0;
  for (; w + 4 <= words; w += 4)
    for (int l = 0; l < 4; ++l) lane[l] = step(lane[l], load_le(p + 8 * (w + static_cast<std::size_t>(l))));
  for (int l = 0; w < words; ++w, ++l) lane[l] = step(lane[l], load_le(p + 8 * w));
  unsigned char tail[8] = {};
  if (bytes > 8 * words) std::memcpy(tail, p + 8 * words, bytes - 8 * words);
  lane[0] = step(lane[0], load_le(tail));
  // Each lane enters through a bijection of its own, so a change of one lane always changes the sum.
  std::uint64_t h = mix(bytes ^ kSeed[2]);
  for (int l = 0; l < 4; ++l) h = rotl(h, 17) ^ mix(lane[l] + static_cast<std::uint64_t>(l));
  return mix(h);
}

}  // namespace empc
