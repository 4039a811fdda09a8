// The JSON solution format (version 1): its text, and rejection of truncated, corrupted,
// wrong-version and malformed files with a clear error.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "explicit/solution_cases.hpp"

namespace empc::explicit_ {
namespace {

using namespace testing_solution;

TEST(SolutionJson, RoundTripIsExact) {
  const SolutionFile f = make_file(11);
  ASSERT_EQ(f.solution.status, mpqp::MpqpStatus::solved);
  ASSERT_GT(f.solution.regions.size(), 5u);
  TempDir dir;
  save_solution(dir.file("a.json"), f);
  const SolutionFile g = load_solution(dir.file("a.json"));
  expect_same_file(g, f);
  // Saving what was loaded gives the same bytes.
  EXPECT_EQ(serialize_solution(g), slurp(dir.file("a.json")));
  // The regions are written one by one; the payload is still the text of a single JSON dump (parsing
  // it and dumping it again changes nothing), with "regions" the last key.
  const std::string text = serialize_solution(f);
  const std::string payload = text.substr(text.find('\n') + 1);
  const auto tree = nlohmann::ordered_json::parse(payload);
  EXPECT_EQ(tree.dump(), payload);
  EXPECT_EQ(tree["regions"].size(), f.solution.regions.size());
  EXPECT_EQ(std::prev(tree.end()).key(), "regions");
}

TEST(SolutionJson, TruncatedFileIsRejectedAtEveryLength) {
  const std::string text = serialize_solution(make_file(3));
  const auto nl = text.find('\n');
  for (std::size_t len : {std::size_t{0}, std::size_t{5}, nl, nl + 1, nl + 2, text.size() / 2, text.size() - 1}) {
    SCOPED_TRACE(len);
    EXPECT_THROW((void)parse_solution(std::string_view(text).substr(0, len), "x.solution"), InputError);
  }
  expect_rejected(std::string_view(text).substr(0, text.size() - 10), "truncated");
  expect_rejected(text + "x", "1 unexpected bytes after the payload");
}

TEST(SolutionJson, FlippedByteFailsTheChecksum) {
  const std::string text = serialize_solution(make_file(4));
  const auto nl = text.find('\n');
  std::mt19937 gen(9);
  std::uniform_int_distribution<std::size_t> pos(nl + 1, text.size() - 1);
  for (int k = 0; k < 50; ++k) {
    std::string bad = text;
    const std::size_t i = pos(gen);
    bad[i] = static_cast<char>(bad[i] ^ (1 << (k % 8)));
    expect_rejected(bad, "corrupted", "checksum");
  }
}

TEST(SolutionJson, WrongVersionAndForeignFilesAreRejected) {
  const std::string text = serialize_solution(make_file(5));
  std::string v2 = text;
  const auto at = v2.find("\"version\":1");
  ASSERT_NE(at, std::string::npos);
  v2.replace(at, 11, "\"version\":2");
  expect_rejected(v2, "JSON format version 2 is not supported (this empc reads JSON version 1 and binary version 2)",
                  "version");
  expect_rejected("{\"format\":\"empc-solution\"}\n{}", "missing or not an integer", "version");
  expect_rejected("hello", "not an empc solution file");
  expect_rejected("name = \"spec\"\n[model]\n", "not an empc solution file");
  expect_rejected("{\"H\": [[1.0]]}\n", "not an empc solution file", "format");
  expect_rejected("{\"format\": 7}\n", "not an empc solution file", "format");
  expect_rejected("[1, 2]\n{}", "not an empc solution file", "format");
}

TEST(SolutionJson, InconsistentPayloadIsRejected) {
  // Valid checksums over a payload that is wrong: the reader checks the content, not only the hash.
  const SolutionFile good = make_file(6);
  SolutionFile f = good;
  f.layout.nx = 1;  // x and u_prev make 2 parameters, p is 3
  expect_rejected(serialize_solution(f), "make 2 parameters, but p is 3", "layout");
  f = good;
  f.layout.u_prev_offset = 3;  // outside theta
  expect_rejected(serialize_solution(f), "outside the 3 parameters", "layout");
  f = good;
  f.u_min = Vector::Zero(3);
  expect_rejected(serialize_solution(f), "expected 2 entries", "u_min");
  f = good;
  f.solution.diagnostics.regions += 1;
  expect_rejected(serialize_solution(f), "diagnostics.regions says", "regions");
  f = good;
  f.solution.regions[0].neighbours.push_back(0);
  expect_rejected(serialize_solution(f), "one per row of E", "regions[0].neighbours");
}

// The file text for `payload` with a correct header.
std::string with_header(const std::string& payload) {
  return fmt::format(
      "{{\"format\":\"empc-solution\",\"version\":{},\"bytes\":{},\"checksum\":\"fnv1a64:{:016x}\"}}\n{}",
      kSolutionJsonVersion, payload.size(), fnv1a64(payload), payload);
}

nlohmann::ordered_json payload_of(const std::string& text) {
  return nlohmann::ordered_json::parse(text.substr(text.find('\n') + 1));
}

TEST(SolutionJson, RegionsBeforeTheDimensionsLoadTheSame) {
  // The reader converts regions while parsing when n, m and p came first (as written here); a file
  // that gives them after the regions takes the other path and must load the same.
  const SolutionFile f = make_file(8);
  const std::string text = serialize_solution(f);
  const auto tree = payload_of(text);
  nlohmann::ordered_json moved;
  moved["regions"] = tree["regions"];
  for (const auto& [key, value] : tree.items())
    if (key != "regions") moved[key] = value;
  const SolutionFile a = parse_solution(text, "a.solution"),
                     b = parse_solution(with_header(moved.dump()), "b.solution");
  ASSERT_EQ(b.solution.regions.size(), a.solution.regions.size());
  EXPECT_EQ(serialize_solution(b), serialize_solution(a));
  // The neighbour check against the number of regions holds on both paths.
  for (const bool regions_first : {false, true}) {
    SCOPED_TRACE(regions_first);
    nlohmann::ordered_json bad = regions_first ? moved : tree;
    const auto last = static_cast<int>(f.solution.regions.size()) - 1;
    bad["regions"][1]["neighbours"][0] = last + 1;
    expect_rejected(with_header(bad.dump()), fmt::format("must be between -1 and {}", last),
                    "regions[1].neighbours[0]");
  }
}

TEST(SolutionJson, AwkwardNumbersAreWrittenAsJsonDumpsThemAndReadBackBitForBit) {
  // The regions' text is written without a JSON tree; it must be the text nlohmann's dump gives and
  // read back to the same bits: signed zeros, subnormals, extremes, integers, long fractions.
  SolutionFile f = make_file(12);
  ASSERT_GE(f.solution.regions.size(), 2U);
  auto& r = f.solution.regions[0];
  const std::vector<double> awkward{
      -0.0, 0.0,  5e-324, -2.2250738585072014e-308, 1e-300, 0.1, 1.0 / 3, 1e22, 1e300, -1.7976931348623157e308,
      42.0, -7.0, 1e-5,   123456789012345678.0};
  Index k = 0;
  for (Index i = 0; i < r.E.rows(); ++i)
    for (Index j = 0; j < r.E.cols(); ++j) r.E(i, j) = awkward[static_cast<std::size_t>(k++) % awkward.size()];
  for (Index i = 0; i < r.K.rows(); ++i)
    for (Index j = 0; j < r.K.cols(); ++j) r.K(i, j) = awkward[static_cast<std::size_t>(k++) % awkward.size()];
  r.k(0) = -0.0;
  r.center(0) = 5e-324;
  r.radius = 1e-300;
  const std::string text = serialize_solution(f);
  const std::string payload = text.substr(text.find('\n') + 1);
  EXPECT_EQ(nlohmann::ordered_json::parse(payload).dump(), payload);
  const SolutionFile g = parse_solution(text, "awkward.solution");
  const auto& s = g.solution.regions[0];
  auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; };
  for (Index i = 0; i < r.E.rows(); ++i)
    for (Index j = 0; j < r.E.cols(); ++j) EXPECT_TRUE(same_bits(s.E(i, j), r.E(i, j))) << i << "," << j;
  for (Index i = 0; i < r.K.rows(); ++i)
    for (Index j = 0; j < r.K.cols(); ++j) EXPECT_TRUE(same_bits(s.K(i, j), r.K(i, j))) << i << "," << j;
  EXPECT_TRUE(same_bits(s.k(0), -0.0));
  EXPECT_TRUE(same_bits(s.center(0), 5e-324));
  EXPECT_TRUE(same_bits(s.radius, 1e-300));
  EXPECT_EQ(serialize_solution(g), text);
}

TEST(SolutionJson, RegionsTwiceOrMalformedAreRejected) {
  const std::string text = serialize_solution(make_file(9));
  std::string payload = text.substr(text.find('\n') + 1);
  payload.insert(1, R"("regions":[],)");
  expect_rejected(with_header(payload), "appears more than once", "regions");
  auto tree = payload_of(text);
  tree["regions"][2] = 7;
  expect_rejected(with_header(tree.dump()), "expected a JSON object", "regions[2]");
  tree = payload_of(text);
  tree["regions"][0]["E"] = "x";
  expect_rejected(with_header(tree.dump()), "", "regions[0].E");
  tree = payload_of(text);
  tree["p"] = 4;  // the regions have 3 columns
  expect_rejected(with_header(tree.dump()), "", "regions[0].E[0]");
}

}  // namespace
}  // namespace empc::explicit_
