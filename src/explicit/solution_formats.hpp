#pragma once
// The two solution file formats behind serialize_solution / parse_solution (solution_file.hpp), and
// the binary format's layout, which the mapped reader (solution_view.hpp) shares. Internal to the
// explicit stage; docs/formats.md describes both formats byte by byte.
#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "empc/explicit/solution_file.hpp"

namespace empc::explicit_ {

std::string serialize_solution_json(const SolutionFile& file);
SolutionFile parse_solution_json(std::string_view text, const std::string& path);
std::string serialize_solution_binary(const SolutionFile& file);
SolutionFile parse_solution_binary(std::string_view bytes, const std::string& path);

namespace binary {

inline constexpr std::array<char, 8> kMagic{'E', 'M', 'P', 'C', '-', 'S', 'O', 'L'};
inline constexpr std::uint64_t kHeaderBytes = 320;
inline constexpr std::uint64_t kBlockBytes = 64 * 1024;  ///< checksum block
inline constexpr std::uint32_t kFlagDuals = 1;           ///< the regions carry K_dual, k_dual

/// The sections, in file order; each starts 8-byte aligned right after the previous one.
enum Section : int { meta, row_start, active_start, E, e, neighbours, active, K, k, center, radius, K_dual, k_dual };
inline constexpr int kSections = 13;
/// The sections' names in error messages.
inline constexpr std::array<const char*, kSections> kSectionName{
    "metadata", "row starts", "active-set starts", "E",     "e",      "neighbours", "active sets",
    "K",        "k",          "centres",           "radii", "K_dual", "k_dual"};

/// The problem's hash in the header: hash64 of its fingerprint's "key=hash\n" lines in file order
/// (sorted by key), 0 when the file records none.
std::uint64_t problem_hash(const std::vector<mpc::FingerprintPart>& problem);

struct Layout {
  std::uint64_t file_bytes = 0, block_bytes = kBlockBytes, table_offset = 0;
  std::uint64_t problem = 0;                         ///< problem_hash of the metadata's problem
  std::uint64_t regions = 0, rows = 0, actives = 0;  ///< regions, rows of E over all, active-set entries over all
  std::uint32_t n = 0, m = 0, p = 0, flags = 0;
  std::array<std::uint64_t, kSections> offset{}, bytes{};
  std::uint64_t blocks() const { return (table_offset - kHeaderBytes + block_bytes - 1) / block_bytes; }
};

/// The canonical layout of the given sizes (offsets, the table, the file size); the metadata's
/// bytes as given. Throws empc::Error when a size overflows.
Layout make_layout(std::uint64_t meta_bytes, std::uint64_t regions, std::uint64_t rows, std::uint64_t actives,
                   std::uint32_t n, std::uint32_t m, std::uint32_t p, std::uint32_t flags);

/// The header's 320 bytes of `layout`, with its checksum and the table's.
void write_header(const Layout& layout, std::uint64_t table_checksum, unsigned char* out);

/// Reads and checks the header of a binary file of `size` bytes: magic, version, the header's checksum,
/// sizes in range, the canonical layout, the file's length and the block table's checksum. The blocks
/// themselves are not checked (check_blocks). Throws InputError naming `path` and the reason.
Layout read_layout(const unsigned char* data, std::size_t size, const std::string& path);

/// Checks the checksums of blocks [first, last) against the table; throws InputError naming the section.
void check_blocks(const unsigned char* data, const Layout& layout, std::uint64_t first, std::uint64_t last,
                  const std::string& path);

/// The block that holds byte `offset` of the file (offset >= kHeaderBytes).
inline std::uint64_t block_of(const Layout& layout, std::uint64_t offset) {
  return (offset - kHeaderBytes) / layout.block_bytes;
}

}  // namespace binary
}  // namespace empc::explicit_
