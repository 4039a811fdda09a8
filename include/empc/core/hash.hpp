#pragma once
// hash64: a fast 64-bit checksum of a byte string, for detecting corrupted files (not a cryptographic
// hash). The bytes are read as little-endian 64-bit words in four interleaved lanes; each lane takes a
// word w as  acc = rotl(acc ^ w, 29) * P  (P odd, so every step is a bijection of acc): a change of
// any single word always changes its lane and therefore the result. The 0-7 trailing bytes form one
// last word (zero padded), and the length is mixed in, so strings that differ only in trailing zero
// bytes differ too. The exact definition is in docs/formats.md ("Checksums").
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace empc {

std::uint64_t hash64(const void* data, std::size_t bytes);
inline std::uint64_t hash64(std::string_view bytes) { return hash64(bytes.data(), bytes.size()); }

}  // namespace empc
