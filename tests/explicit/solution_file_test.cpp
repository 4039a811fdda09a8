// The solution file in either format: format choice, bitwise round trips, the same law after
// loading, and atomic writes.
#include <sys/resource.h>

#include <csignal>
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

TEST(SolutionFile, TheFormatFollowsTheName) {
  EXPECT_EQ(solution_format_for("a/b.json"), SolutionFormat::json);
  EXPECT_EQ(solution_format_for("b.solution"), SolutionFormat::binary);
  EXPECT_EQ(solution_format_for("json"), SolutionFormat::binary);
  EXPECT_EQ(solution_format_for("b.json.bin"), SolutionFormat::binary);
  EXPECT_EQ(parse_solution_format("json"), SolutionFormat::json);
  EXPECT_EQ(parse_solution_format("binary"), SolutionFormat::binary);
  EXPECT_THROW((void)parse_solution_format("text"), Error);
  const SolutionFile f = make_file(21);
  TempDir dir;
  save_solution(dir.file("x.json"), f);
  save_solution(dir.file("x.solution"), f);
  save_solution(dir.file("y.json"), f, SolutionFormat::binary);
  EXPECT_EQ(slurp(dir.file("x.json")), serialize_solution(f, SolutionFormat::json));
  EXPECT_EQ(slurp(dir.file("x.solution")), serialize_solution(f, SolutionFormat::binary));
  EXPECT_FALSE(is_binary_solution(slurp(dir.file("x.json"))));
  EXPECT_TRUE(is_binary_solution(slurp(dir.file("x.solution"))));
  EXPECT_TRUE(is_binary_solution(slurp(dir.file("y.json"))));  // an explicit format wins over the name
}

TEST(SolutionFile, EitherFormatRoundTripsBitForBit) {
  const SolutionFile f = make_file(11);
  ASSERT_GT(f.solution.regions.size(), 5u);
  for (const auto format : {SolutionFormat::json, SolutionFormat::binary}) {
    SCOPED_TRACE(to_string(format));
    const std::string bytes = serialize_solution(f, format);
    const SolutionFile g = parse_solution(bytes, "a.solution");
    expect_same_file(g, f);
    EXPECT_EQ(serialize_solution(g, format), bytes);  // saving what was loaded gives the same bytes
    // Converting to the other format and back changes nothing either.
    const auto other = format == SolutionFormat::json ? SolutionFormat::binary : SolutionFormat::json;
    EXPECT_EQ(serialize_solution(parse_solution(serialize_solution(g, other), "b"), format), bytes);
  }
}

TEST(SolutionFile, LoadedLawEvaluatesBitForBitEqual) {
  for (const char* name : {"b.json", "b.solution"}) {
    SCOPED_TRACE(name);
    const SolutionFile f = make_file(23);
    TempDir dir;
    save_solution(dir.file(name), f);
    const SolutionFile g = load_solution(dir.file(name));
    const ExplicitController before(f.solution, f.n_output), after(g.solution, g.n_output);
    std::mt19937 gen(5);
    std::uniform_real_distribution<double> u(-1.2, 1.2);  // a little outside the box too
    int found = 0;
    Vector theta(f.solution.p), y0, y1;
    for (int k = 0; k < 5000; ++k) {
      for (Index j = 0; j < theta.size(); ++j) theta(j) = u(gen);
      const EvalStatus s0 = before.evaluate(theta, y0), s1 = after.evaluate(theta, y1);
      ASSERT_EQ(s0, s1);
      ASSERT_EQ(before.locate_sequential(theta.data()), after.locate_sequential(theta.data()));
      if (s0 != EvalStatus::found) continue;
      ++found;
      for (Index i = 0; i < y0.size(); ++i) ASSERT_EQ(std::memcmp(&y0(i), &y1(i), sizeof(double)), 0);
    }
    EXPECT_GT(found, 1000);
  }
}

TEST(SolutionFile, FileNotFoundNamesThePath) {
  TempDir dir;
  try {
    (void)load_solution(dir.file("missing.solution"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.solution"), std::string::npos) << e.what();
  }
}

TEST(AtomicWrite, IntoAMissingFolderLeavesNothing) {
  TempDir dir;
  EXPECT_THROW(save_solution(dir.file("no/such/folder/x.solution"), make_file(7)), Error);
  EXPECT_TRUE(dir.listing().empty());
}

TEST(AtomicWrite, OverAFolderFailsAndLeavesTheFolder) {
  TempDir dir;
  fs::create_directory(dir.file("taken"));
  EXPECT_THROW(save_solution(dir.file("taken"), make_file(7)), Error);
  EXPECT_TRUE(fs::is_directory(dir.file("taken")));
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"taken"});
}

TEST(AtomicWrite, AFailedWriteLeavesTheOldFileIntact) {
  TempDir dir;
  const std::string path = dir.file("c.solution");
  save_solution(path, make_file(8, 2));
  const std::string old = slurp(path);
  const SolutionFile big = make_file(9, 4);
  ASSERT_GT(serialize_solution(big, SolutionFormat::binary).size(), old.size() + 1000);
  // Limit the file size so that writing the bigger file fails half way (EFBIG), even as root.
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  auto* previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = saved;
  small.rlim_cur = old.size() + 100;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  bool threw = false;
  try {
    save_solution(path, big);
  } catch (const Error& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, previous);
  EXPECT_TRUE(threw);
  EXPECT_EQ(slurp(path), old);
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"c.solution"}) << "no temporary file left behind";
  EXPECT_NO_THROW((void)load_solution(path));
}

TEST(AtomicWrite, ASuccessfulWriteReplacesTheFileAndLeavesNoTemporary) {
  TempDir dir;
  const std::string path = dir.file("d.solution");
  save_solution(path, make_file(10, 2));
  const SolutionFile second = make_file(12, 3);
  save_solution(path, second);
  EXPECT_EQ(slurp(path), serialize_solution(second, SolutionFormat::binary));
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"d.solution"});
}

}  // namespace
}  // namespace empc::explicit_
