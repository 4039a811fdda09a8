// The binary solution format (version 2): its layout, and rejection of truncated, corrupted,
// wrong-version and inconsistent files with a clear error.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/core/hash.hpp"
#include "empc/explicit/solution_file.hpp"
#include "explicit/solution_cases.hpp"
#include "explicit/solution_formats.hpp"

namespace empc::explicit_ {
namespace {

using namespace testing_solution;

std::string binary_of(const SolutionFile& f) { return serialize_solution(f, SolutionFormat::binary); }

template <class T>
T field(const std::string& bytes, std::size_t at) {
  T v;
  std::memcpy(&v, bytes.data() + at, sizeof v);
  return v;
}

// Recomputes the block table and the header's checksums after an edit of the sections, so that the
// reader's checks of the content itself are reached.
void reseal(std::string& bytes, const binary::Layout& L) {
  auto* d = reinterpret_cast<unsigned char*>(bytes.data());
  for (std::uint64_t b = 0; b < L.blocks(); ++b) {
    const std::uint64_t begin = binary::kHeaderBytes + b * L.block_bytes;
    const std::uint64_t sum = hash64(d + begin, std::min(L.block_bytes, L.table_offset - begin));
    std::memcpy(d + L.table_offset + 8 * b, &sum, 8);
  }
  binary::write_header(L, hash64(d + L.table_offset, L.file_bytes - L.table_offset), d);
}

TEST(SolutionBinary, LayoutIsTheDocumentedOne) {
  const SolutionFile f = make_file(31);
  const std::string bytes = binary_of(f);
  ASSERT_TRUE(is_binary_solution(bytes));
  EXPECT_EQ(bytes.substr(0, 8), "EMPC-SOL");
  EXPECT_EQ(field<std::uint32_t>(bytes, 8), 2u);
  EXPECT_EQ(field<std::uint32_t>(bytes, 12), 320u);
  EXPECT_EQ(field<std::uint64_t>(bytes, 16), bytes.size());
  const auto& s = f.solution;
  EXPECT_EQ(field<std::uint64_t>(bytes, 56), s.regions.size());
  std::uint64_t rows = 0;
  for (const auto& r : s.regions) rows += static_cast<std::uint64_t>(r.E.rows());
  EXPECT_EQ(field<std::uint64_t>(bytes, 64), rows);
  EXPECT_EQ(field<std::uint32_t>(bytes, 80), static_cast<std::uint32_t>(s.n));
  EXPECT_EQ(field<std::uint32_t>(bytes, 88), static_cast<std::uint32_t>(s.p));
  EXPECT_EQ(field<std::uint32_t>(bytes, 92), 1u);   // the random files carry the multipliers
  EXPECT_EQ(field<std::uint64_t>(bytes, 304), 0u);  // no problem recorded
  SolutionFile with_problem = f;
  with_problem.problem = {{"qp.H", "fnv1a64:0123456789abcdef"}, {"qp.A", "fnv1a64:fedcba9876543210"}};
  EXPECT_EQ(field<std::uint64_t>(binary_of(with_problem), 304),
            hash64("qp.A=fnv1a64:fedcba9876543210\nqp.H=fnv1a64:0123456789abcdef\n"));
  const binary::Layout L = binary::read_layout(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), "x");
  // Region 1's rows, law and neighbours at the offsets the header gives, row-major doubles.
  const auto& r1 = s.regions[1];
  const auto row0 = field<std::uint64_t>(bytes, L.offset[binary::row_start] + 8);
  EXPECT_EQ(row0, static_cast<std::uint64_t>(s.regions[0].E.rows()));
  for (Index i = 0; i < r1.E.rows(); ++i)
    for (Index j = 0; j < s.p; ++j)
      EXPECT_EQ(field<double>(bytes, L.offset[binary::E] + 8 * ((row0 + i) * s.p + j)), r1.E(i, j));
  for (Index i = 0; i < s.n; ++i)
    for (Index j = 0; j < s.p; ++j)
      EXPECT_EQ(field<double>(bytes, L.offset[binary::K] + 8 * ((s.n + i) * s.p + j)), r1.K(i, j));
  EXPECT_EQ(field<std::int32_t>(bytes, L.offset[binary::neighbours] + 4 * row0), r1.neighbours[0]);
  EXPECT_EQ(field<double>(bytes, L.offset[binary::radius] + 8), r1.radius);
  for (int k = 0; k < binary::kSections; ++k) EXPECT_EQ(L.offset[k] % 8, 0u) << k;
  // Doubles as written: 8 bytes each, no more than the data and their indices.
  const std::uint64_t doubles = rows * (s.p + 1) + s.regions.size() * ((s.n + 1) * s.p + s.n + 1);
  EXPECT_GT(bytes.size(), 8 * doubles);
}

TEST(SolutionBinary, TruncatedFileIsRejectedAtEveryBoundary) {
  const std::string bytes = binary_of(make_file(3));
  const binary::Layout L = binary::read_layout(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), "x");
  std::vector<std::size_t> cuts{0, 4, 8, 100, 319, 320, L.table_offset, bytes.size() - 8, bytes.size() - 1};
  for (int k = 0; k < binary::kSections; ++k) cuts.push_back(L.offset[k] + 3);
  for (std::size_t len : cuts) {
    SCOPED_TRACE(len);
    EXPECT_THROW((void)parse_solution(std::string_view(bytes).substr(0, len), "x.solution"), InputError);
  }
  expect_rejected(std::string_view(bytes).substr(0, bytes.size() - 10), "truncated");
  expect_rejected(bytes + "x", "1 unexpected bytes after the end");
}

TEST(SolutionBinary, EveryFlippedByteIsDetected) {
  // One flipped bit in each byte of the file, header, sections and table alike: never accepted.
  const std::string bytes = binary_of(make_file(4, 2));
  ASSERT_LT(bytes.size(), 40000u);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    std::string bad = bytes;
    bad[i] = static_cast<char>(bad[i] ^ (1 << (i % 8)));
    try {
      (void)parse_solution(bad, "x.solution");
      ADD_FAILURE() << "byte " << i << " flipped and accepted";
      return;
    } catch (const InputError& e) {
      ASSERT_EQ(e.file(), "x.solution");
    }
  }
  // Where the flip lands in the sections, the message says which block and section.
  std::string bad = bytes;
  const binary::Layout L = binary::read_layout(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), "x");
  bad[L.offset[binary::K] + 5] ^= 1;
  expect_rejected(bad, "does not match: corrupted", "checksum");
}

TEST(SolutionBinary, WrongVersionAndForeignFilesAreRejected) {
  const SolutionFile f = make_file(5);
  std::string bytes = binary_of(f);
  std::string v3 = bytes;
  v3[8] = 3;
  expect_rejected(v3, "binary format version 3 is not supported (this empc reads version 2 and JSON version 1)",
                  "version");
  expect_rejected("EMPC-SOL", "truncated");
  expect_rejected("EMPC-SOX and more", "not an empc solution file");
  std::string header_flip = bytes;
  header_flip[60] ^= 4;  // the region count
  expect_rejected(header_flip, "header's checksum", "checksum");
}

TEST(SolutionBinary, InconsistentContentUnderValidChecksumsIsRejected) {
  const SolutionFile f = make_file(6);
  const std::string good = binary_of(f);
  const binary::Layout L = binary::read_layout(reinterpret_cast<const unsigned char*>(good.data()), good.size(), "x");
  const auto edit = [&](std::uint64_t at, const void* value, std::size_t size) {
    std::string bad = good;
    std::memcpy(bad.data() + at, value, size);
    reseal(bad, L);
    return bad;
  };
  const std::int32_t big = static_cast<std::int32_t>(f.solution.regions.size());
  expect_rejected(edit(L.offset[binary::neighbours], &big, 4), "must be between -1 and", "regions[0].neighbours[0]");
  const std::int32_t m = static_cast<std::int32_t>(f.solution.m);
  std::size_t with_active = 0;  // the region of the first active-set entry
  while (f.solution.regions[with_active].active_set.empty()) ++with_active;
  expect_rejected(edit(L.offset[binary::active], &m, 4), "is not between 0 and",
                  "regions[" + std::to_string(with_active) + "].active_set");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  expect_rejected(edit(L.offset[binary::E] + 8, &nan, 8), "not a finite number", "regions[0].E");
  expect_rejected(edit(L.offset[binary::k], &inf, 8), "not a finite number", "regions[0].k");
  const std::uint64_t past = L.rows + 1;
  expect_rejected(edit(L.offset[binary::row_start] + 8, &past, 8), "out of order", "row starts");
  // The metadata is the JSON of solution_metadata: one of its keys changed is read as JSON is.
  std::string meta = good.substr(L.offset[binary::meta], L.bytes[binary::meta]);
  const auto at = meta.find("\"kind\":\"mpc\"");
  ASSERT_NE(at, std::string::npos);
  meta.replace(at, 12, "\"kind\":\"mpx\"");
  expect_rejected(edit(L.offset[binary::meta], meta.data(), meta.size()), "must be \"mpc\" or \"mpqp\"", "kind");
  std::string junk(L.bytes[binary::meta], ' ');
  expect_rejected(edit(L.offset[binary::meta], junk.data(), junk.size()), "metadata is not valid JSON");
}

TEST(SolutionBinary, ARegionWithoutRowsRoundTrips) {
  // A region without rows (the whole space) has empty E and e: nothing to copy, nothing out of bounds.
  SolutionFile f = make_file(8);
  auto& r = f.solution.regions[0];
  r.E.resize(0, f.solution.p);
  r.e.resize(0);
  r.neighbours.clear();
  const std::string bytes = binary_of(f);
  const SolutionFile g = parse_solution(bytes, "x");
  expect_same_file(g, f);
  EXPECT_EQ(binary_of(g), bytes);
}

TEST(SolutionBinary, PartialMultipliersAreRefusedNotDropped) {
  SolutionFile f = make_file(7);
  for (auto& r : f.solution.regions)
    if (!r.active_set.empty()) {
      r.K_dual.resize(0, 0);
      r.k_dual.resize(0);
      break;
    }
  EXPECT_THROW((void)binary_of(f), Error);
  EXPECT_NO_THROW((void)serialize_solution(f, SolutionFormat::json));
  for (auto& r : f.solution.regions) r.K_dual.resize(0, 0), r.k_dual.resize(0);
  const SolutionFile g = parse_solution(binary_of(f), "x");
  EXPECT_EQ(field<std::uint32_t>(binary_of(f), 92), 0u);
  expect_same_file(g, f);
}

}  // namespace
}  // namespace empc::explicit_
