// The binary solution format's header, layout and block checksums (solution_formats.hpp).
#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>

#include "empc/core/error.hpp"
#include "empc/core/hash.hpp"
#include "solution_formats.hpp"
#include "solution_metadata.hpp"

namespace empc::explicit_::binary {
namespace {

static_assert(std::endian::native == std::endian::little, "the binary solution format is read and written natively");

// Header fields (byte offsets).
constexpr std::size_t kAtVersion = 8, kAtHeaderBytes = 12, kAtFileBytes = 16, kAtBlockBytes = 24, kAtTable = 32,
                      kAtTableSum = 40, kAtHeaderSum = 48, kAtRegions = 56, kAtRows = 64, kAtActives = 72, kAtN = 80,
                      kAtM = 84, kAtP = 88, kAtFlags = 92, kAtSections = 96;
constexpr std::size_t kAtProblem = kAtSections + 16 * kSections;
static_assert(kAtProblem + 8 <= kHeaderBytes);

template <class T>
void put(unsigned char* out, std::size_t at, T v) {
  std::memcpy(out + at, &v, sizeof v);
}
template <class T>
T get(const unsigned char* in, std::size_t at) {
  T v;
  std::memcpy(&v, in + at, sizeof v);
  return v;
}

// a * b + c, or an error when it exceeds 2^62 (a file that large is no solution file).
std::uint64_t checked(std::uint64_t a, std::uint64_t b, std::uint64_t c = 0) {
  constexpr std::uint64_t kLimit = std::uint64_t{1} << 62;
  if (a != 0 && b > kLimit / a) throw Error("binary solution: a size overflows");
  const std::uint64_t ab = a * b;
  if (ab > kLimit - c) throw Error("binary solution: a size overflows");
  return ab + c;
}

std::uint64_t align8(std::uint64_t x) { return checked(1, x, 7) & ~std::uint64_t{7}; }

std::uint64_t header_checksum(const unsigned char* header) {
  unsigned char copy[kHeaderBytes];
  std::memcpy(copy, header, kHeaderBytes);
  put<std::uint64_t>(copy, kAtHeaderSum, 0);
  return hash64(copy, kHeaderBytes);
}

}  // namespace

std::uint64_t problem_hash(const std::vector<mpc::FingerprintPart>& problem) {
  if (problem.empty()) return 0;
  std::vector<mpc::FingerprintPart> sorted = problem;
  std::sort(sorted.begin(), sorted.end(), [](const auto& a, const auto& b) { return a.key < b.key; });
  std::string text;
  for (const auto& part : sorted) text += part.key + "=" + part.hash + "\n";
  return hash64(text);
}

Layout make_layout(std::uint64_t meta_bytes, std::uint64_t regions, std::uint64_t rows, std::uint64_t actives,
                   std::uint32_t n, std::uint32_t m, std::uint32_t p, std::uint32_t flags) {
  Layout L;
  L.regions = regions, L.rows = rows, L.actives = actives, L.n = n, L.m = m, L.p = p, L.flags = flags;
  const bool duals = (flags & kFlagDuals) != 0;
  const std::array<std::uint64_t, kSections> bytes{meta_bytes,
                                                   checked(regions, 8, 8),
                                                   checked(regions, 8, 8),
                                                   checked(checked(rows, p), 8),
                                                   checked(rows, 8),
                                                   checked(rows, 4),
                                                   checked(actives, 4),
                                                   checked(checked(regions, n), checked(p, 8)),
                                                   checked(checked(regions, n), 8),
                                                   checked(checked(regions, p), 8),
                                                   checked(regions, 8),
                                                   duals ? checked(checked(actives, p), 8) : 0,
                                                   duals ? checked(actives, 8) : 0};
  std::uint64_t at = kHeaderBytes;
  for (int s = 0; s < kSections; ++s) {
    L.offset[s] = at;
    L.bytes[s] = bytes[s];
    at = align8(checked(1, at, bytes[s]));
  }
  L.table_offset = at;
  L.file_bytes = checked(L.blocks(), 8, L.table_offset);
  return L;
}

void write_header(const Layout& L, std::uint64_t table_checksum, unsigned char* out) {
  std::memset(out, 0, kHeaderBytes);
  std::memcpy(out, kMagic.data(), kMagic.size());
  put<std::uint32_t>(out, kAtVersion, kSolutionBinaryVersion);
  put<std::uint32_t>(out, kAtHeaderBytes, static_cast<std::uint32_t>(kHeaderBytes));
  put(out, kAtFileBytes, L.file_bytes);
  put(out, kAtBlockBytes, L.block_bytes);
  put(out, kAtTable, L.table_offset);
  put(out, kAtTableSum, table_checksum);
  put(out, kAtRegions, L.regions);
  put(out, kAtRows, L.rows);
  put(out, kAtActives, L.actives);
  put(out, kAtN, L.n);
  put(out, kAtM, L.m);
  put(out, kAtP, L.p);
  put(out, kAtFlags, L.flags);
  put(out, kAtProblem, L.problem);
  for (int s = 0; s < kSections; ++s) {
    put(out, kAtSections + 16 * static_cast<std::size_t>(s), L.offset[s]);
    put(out, kAtSections + 16 * static_cast<std::size_t>(s) + 8, L.bytes[s]);
  }
  put(out, kAtHeaderSum, header_checksum(out));
}

Layout read_layout(const unsigned char* data, std::size_t size, const std::string& path) {
  if (size < kMagic.size() || std::memcmp(data, kMagic.data(), kMagic.size()) != 0)
    throw InputError(path, "", "not a binary empc solution file");
  if (size < kHeaderBytes)
    throw InputError(path, "", fmt::format("truncated: {} bytes, shorter than the {}-byte header", size, kHeaderBytes));
  const auto version = get<std::uint32_t>(data, kAtVersion);
  if (version != kSolutionBinaryVersion)
    throw InputError(path, "version",
                     fmt::format("binary format version {} is not supported (this empc reads version {} and JSON "
                                 "version {})",
                                 version, kSolutionBinaryVersion, kSolutionJsonVersion));
  if (get<std::uint64_t>(data, kAtHeaderSum) != header_checksum(data))
    throw InputError(path, "checksum", "the header's checksum does not match: corrupted");
  const auto file_bytes = get<std::uint64_t>(data, kAtFileBytes);
  if (size < file_bytes) throw InputError(path, "", fmt::format("truncated: {} of {} bytes", size, file_bytes));
  if (size > file_bytes)
    throw InputError(path, "", fmt::format("{} unexpected bytes after the end of the file", size - file_bytes));
  const auto n = get<std::uint32_t>(data, kAtN), m = get<std::uint32_t>(data, kAtM), p = get<std::uint32_t>(data, kAtP),
             flags = get<std::uint32_t>(data, kAtFlags);
  if (n < 1 || n > kMaxVariables) throw InputError(path, "n", fmt::format("{} is out of range", n));
  if (m > kMaxConstraints) throw InputError(path, "m", fmt::format("{} is out of range", m));
  if (p < 1 || p > kMaxParameters) throw InputError(path, "p", fmt::format("{} is out of range", p));
  if ((flags & ~kFlagDuals) != 0) throw InputError(path, "flags", fmt::format("unknown flags {:#x}", flags));
  Layout L;
  try {
    L = make_layout(get<std::uint64_t>(data, kAtSections + 8), get<std::uint64_t>(data, kAtRegions),
                    get<std::uint64_t>(data, kAtRows), get<std::uint64_t>(data, kAtActives), n, m, p, flags);
  } catch (const Error&) {
    throw InputError(path, "", "the header's sizes overflow");
  }
  L.block_bytes = get<std::uint64_t>(data, kAtBlockBytes);
  L.problem = get<std::uint64_t>(data, kAtProblem);
  if (L.block_bytes != kBlockBytes)
    throw InputError(path, "block_bytes", fmt::format("{} (expected {})", L.block_bytes, kBlockBytes));
  bool canonical = L.file_bytes == file_bytes && get<std::uint64_t>(data, kAtTable) == L.table_offset &&
                   get<std::uint32_t>(data, kAtHeaderBytes) == kHeaderBytes;
  for (int s = 0; s < kSections; ++s)
    canonical = canonical && get<std::uint64_t>(data, kAtSections + 16 * static_cast<std::size_t>(s)) == L.offset[s] &&
                get<std::uint64_t>(data, kAtSections + 16 * static_cast<std::size_t>(s) + 8) == L.bytes[s];
  if (!canonical) throw InputError(path, "", "the header's sections do not match its sizes");
  if (hash64(data + L.table_offset, file_bytes - L.table_offset) != get<std::uint64_t>(data, kAtTableSum))
    throw InputError(path, "checksum", "the block table's checksum does not match: corrupted");
  return L;
}

void check_blocks(const unsigned char* data, const Layout& L, std::uint64_t first, std::uint64_t last,
                  const std::string& path) {
  for (std::uint64_t b = first; b < last; ++b) {
    const std::uint64_t begin = kHeaderBytes + b * L.block_bytes;
    const std::uint64_t end = std::min(begin + L.block_bytes, L.table_offset);
    if (hash64(data + begin, end - begin) != get<std::uint64_t>(data, L.table_offset + 8 * b)) {
      const auto section_of = [&](std::uint64_t at) {
        int k = kSections - 1;
        while (k > 0 && (L.offset[k] > at || L.bytes[k] == 0)) --k;
        return k;
      };
      const int s0 = section_of(begin), s1 = section_of(end - 1);
      throw InputError(path, "checksum",
                       fmt::format("block {} (bytes {}-{}, {}) does not match: corrupted", b, begin, end,
                                   s0 == s1 ? fmt::format("in the {} section", kSectionName[s0])
                                            : fmt::format("sections {} to {}", kSectionName[s0], kSectionName[s1])));
    }
  }
}

}  // namespace empc::explicit_::binary
