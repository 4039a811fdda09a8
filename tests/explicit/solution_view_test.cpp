// The mapped binary solution: the same answers as the loaded law, a fraction of the file read, and
// corruption found where it is read.
#include "empc/explicit/solution_view.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "explicit/solution_cases.hpp"
#include "explicit/solution_formats.hpp"

namespace empc::explicit_ {
namespace {

using namespace testing_solution;

// A g x g grid of boxes over [0, g]^2 with the law z = (i + j theta1, j - i theta2, 1) in box (i, j), as an
// "mpqp" solution file: a partition of known answers and neighbours.
SolutionFile grid_file(int g) {
  SolutionFile f;
  f.kind = "mpqp";
  f.n_output = 3;
  auto& s = f.solution;
  s.status = mpqp::MpqpStatus::solved;
  s.n = 3, s.m = 4, s.p = 2;
  s.parameter_names = {"a", "b"};
  s.theta_lb = Vector::Zero(2);
  s.theta_ub = Vector::Constant(2, g);
  s.theta_A.resize(0, 2);
  f.layout.nx = 2;
  for (int i = 0; i < g; ++i)
    for (int j = 0; j < g; ++j) {
      mpqp::CriticalRegion r;
      r.E.resize(4, 2);
      r.E << 1, 0, -1, 0, 0, 1, 0, -1;
      r.e.resize(4);
      r.e << i + 1, -i, j + 1, -j;
      const int id = i * g + j;
      r.neighbours = {i + 1 < g ? id + g : -1, i > 0 ? id - g : -1, j + 1 < g ? id + 1 : -1, j > 0 ? id - 1 : -1};
      r.K.resize(3, 2);
      r.K << j, 0, 0, -i, 0, 0;
      r.k.resize(3);
      r.k << i, j, 1;
      r.center.resize(2);
      r.center << i + 0.5, j + 0.5;
      r.radius = 0.5;
      r.active_set = {id % 4};
      s.regions.push_back(std::move(r));
    }
  s.diagnostics.regions = static_cast<long>(s.regions.size());
  return f;
}

void write_bytes(const std::string& path, const std::string& bytes) { std::ofstream(path, std::ios::binary) << bytes; }

TEST(SolutionView, AnswersAsTheLoadedLaw) {
  for (const unsigned seed : {41u, 42u, 43u}) {
    SCOPED_TRACE(seed);
    const SolutionFile f = make_file(seed, 3);
    TempDir dir;
    save_solution(dir.file("a.solution"), f);
    const SolutionView view(dir.file("a.solution"));
    EXPECT_EQ(view.n_regions(), static_cast<Index>(f.solution.regions.size()));
    EXPECT_EQ(view.metadata().name, f.name);
    const ExplicitController law(f.solution, f.n_output);
    std::mt19937 gen(seed);
    std::uniform_real_distribution<double> u(-1.3, 1.3);  // outside the box too
    int found = 0, walked = 0;
    double theta[3], a[2], b[2];
    for (int k = 0; k < 4000; ++k) {
      for (double& t : theta) t = u(gen);
      const int r = view.locate(theta);
      ASSERT_EQ(r >= 0, law.locate_sequential(theta) >= 0) << k;
      if (r < 0) continue;
      ++found;
      walked += view.last_walk_steps() >= 0 ? 1 : 0;
      EXPECT_TRUE(law.contains_stored(r, theta));
      ASSERT_EQ(view.evaluate(theta, a), EvalStatus::found);
      law.apply_law(r, theta, b);
      for (int i = 0; i < 2; ++i) EXPECT_NEAR(a[i], b[i], 1e-12 * (1 + std::abs(b[i])));
    }
    EXPECT_GT(found, 1000);
    EXPECT_GT(walked, found * 9 / 10);  // the walk finds nearly all; the scan is the fallback
  }
}

// A parameter just past a facet of one box (within the tolerance) and inside the box beyond gets the
// law of the box it is inside, by the walk (from the box it is just past) and by the scan, as
// ExplicitController's searches give it: the laws of the grid's boxes differ across every facet.
TEST(SolutionView, TheRegionThatHoldsTheParameterWithinItsRowsAnswers) {
  const SolutionFile f = grid_file(3);
  TempDir dir;
  save_solution(dir.file("grid.solution"), f);
  const SolutionView view(dir.file("grid.solution"));
  const ExplicitController law(f.solution, f.n_output);
  const double inner[2] = {0.5, 0.5};       // box (0, 0), region 0
  const double past[2] = {1 + 5e-10, 0.5};  // inside box (1, 0), region 3; just past region 0's row
  ASSERT_EQ(view.containment(0, past), Containment::tolerated);
  ASSERT_EQ(view.containment(3, past), Containment::inside);
  ASSERT_EQ(view.locate(inner), 0);
  EXPECT_EQ(view.locate(past), 3);  // the walk from region 0
  EXPECT_EQ(view.last_walk_steps(), 1);
  EXPECT_EQ(law.locate_sequential(past), 3);
  double z[3];
  ASSERT_EQ(view.evaluate(past, z), EvalStatus::found);
  EXPECT_DOUBLE_EQ(z[0], 1.0);  // i + j theta1 with (i, j) = (1, 0), not 0
  EXPECT_DOUBLE_EQ(z[1], -0.5);
  // Just past the grid's outer facet theta1 <= 3 only: the region it is just past.
  const double out[2] = {3 + 5e-10, 0.5};
  EXPECT_EQ(view.locate(out), 6);
  EXPECT_EQ(law.locate_sequential(out), 6);
}

// In a crack between two regions (a gap narrower than the tolerance, where neither holds the parameter
// within its rows), the region it is least far past answers, by the walk's fallback and by the scan, as
// the sequential search gives it: the first region by index does not.
TEST(SolutionView, InACrackTheRegionLeastFarPastAnswers) {
  SolutionFile f = grid_file(3);
  f.solution.regions[3].e(1) = -(1 + 3e-10);  // box (1, 0) starts at theta1 = 1 + 3e-10
  TempDir dir;
  save_solution(dir.file("crack.solution"), f);
  const SolutionView view(dir.file("crack.solution"));
  const ExplicitController law(f.solution, f.n_output);
  const double crack[2] = {1 + 2e-10, 0.5};  // 2e-10 past region 0, 1e-10 short of region 3
  ASSERT_EQ(view.containment(0, crack), Containment::tolerated);
  ASSERT_EQ(view.containment(3, crack), Containment::tolerated);
  EXPECT_EQ(view.locate(crack), 3);
  EXPECT_EQ(law.locate_sequential(crack), 3);
  const double nearer[2] = {1 + 1e-10, 0.5};  // 1e-10 past region 0, 2e-10 short of region 3
  EXPECT_EQ(view.locate(nearer), 0);
  EXPECT_EQ(law.locate_sequential(nearer), 0);
}

TEST(SolutionView, ReadsAFractionOfALargeFile) {
  const int g = 300;
  const SolutionFile f = grid_file(g);
  TempDir dir;
  save_solution(dir.file("grid.solution"), f);
  const SolutionView view(dir.file("grid.solution"));
  ASSERT_GT(view.file_bytes(), 15'000'000u);
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(0.0, g);
  double theta[2], z[3];
  for (int k = 0; k < 5; ++k) {  // each reads its region's blocks (64 KiB each) of rows, law, neighbours
    theta[0] = u(gen), theta[1] = u(gen);
    ASSERT_EQ(view.evaluate(theta, z), EvalStatus::found);
    const double i = std::floor(theta[0]), j = std::floor(theta[1]);
    EXPECT_NEAR(z[0], i + j * theta[0], 1e-9);
    EXPECT_NEAR(z[1], j - i * theta[1], 1e-9);
    EXPECT_EQ(z[2], 1.0);
  }
  EXPECT_LT(view.bytes_checked(), view.file_bytes() / 4) << view.bytes_checked() << " of " << view.file_bytes();
  // The next parameter of a trajectory: one step from the previous answer's region (from the nearest
  // centre it would be none).
  theta[0] = 10.5, theta[1] = 10.5;
  ASSERT_EQ(view.evaluate(theta, z), EvalStatus::found);
  theta[0] = 11.5;
  ASSERT_EQ(view.evaluate(theta, z), EvalStatus::found);
  EXPECT_EQ(view.last_walk_steps(), 1);
  EXPECT_EQ(z[1], 10.0 - 11.0 * 10.5);
  // A parameter in no region is decided by the scan of every region.
  theta[0] = -1, theta[1] = 3;
  EXPECT_EQ(view.evaluate(theta, z), EvalStatus::outside);
}

TEST(SolutionView, CorruptionIsFoundWhereItIsRead) {
  const int g = 120;
  const SolutionFile f = grid_file(g);
  const std::string bytes = serialize_solution(f, SolutionFormat::binary);
  const binary::Layout L = binary::read_layout(reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size(), "x");
  TempDir dir;
  // A flipped bit in the law of the middle region (i, j) = (g/2, g/2): evaluations elsewhere answer, there
  // it is an error.
  std::string bad = bytes;
  const std::uint64_t middle = static_cast<std::uint64_t>(g / 2) * g + g / 2;
  bad[L.offset[binary::K] + 8 * (middle * 3 * 2) + 3] ^= 8;
  write_bytes(dir.file("k.solution"), bad);
  SolutionView opened(dir.file("k.solution"));
  const SolutionView view = std::move(opened);  // a moved view reads and reports as the original
  double theta[2] = {0.5, 0.5}, z[3];
  EXPECT_EQ(view.evaluate(theta, z), EvalStatus::found);
  theta[0] = g / 2 + 0.5, theta[1] = g / 2 + 0.5;
  try {
    (void)view.evaluate(theta, z);
    ADD_FAILURE() << "a corrupted law was applied";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir.file("k.solution"));
    EXPECT_NE(std::string(e.what()).find("corrupted"), std::string::npos) << e.what();
  }
  // A corrupted header or table is found when the file is opened.
  bad = bytes;
  bad[L.table_offset + 1] ^= 1;
  write_bytes(dir.file("t.solution"), bad);
  EXPECT_THROW(SolutionView{dir.file("t.solution")}, InputError);
  // A JSON file is for load_solution.
  save_solution(dir.file("g.json"), f);
  EXPECT_THROW(SolutionView{dir.file("g.json")}, InputError);
  EXPECT_THROW(SolutionView{dir.file("missing.solution")}, InputError);
}

}  // namespace
}  // namespace empc::explicit_
