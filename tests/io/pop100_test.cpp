#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/verify.hpp"
#include "empc/io/mpqp_json.hpp"
#include "empc/mpqp/enumerate.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/mpc/fingerprint.hpp"

namespace empc::explicit_ {
namespace {

// The public POP100 set (../shared/benchmarks/pop100): every problem of fewer than 20 000 regions,
// its solution file read back in both formats, verified at 1000 parameters and at every region's centre,
// and against an exhaustive enumeration
// where one finishes within a second. (Skipped when the set is not there.)
class Pop100 : public ::testing::TestWithParam<int> {};

std::string pop100_file(int k) {
  char name[16];
  std::snprintf(name, sizeof name, "%03d.json", k);
  return std::string(EMPC_SHARED_DIR) + "/benchmarks/pop100/" + name;
}

TEST_P(Pop100, SolvedAndVerified) {
  const std::string path = pop100_file(GetParam());
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is not there";
  const auto qp = io::read_mpqp_json(path);
  mpqp::MpqpSettings ms;
  ms.region_limit = 20000;
  const auto sol = mpqp::solve_mpqp(qp, ms);
  if (sol.status == mpqp::MpqpStatus::region_limit) GTEST_SKIP() << path << " has 20 000 regions or more";
  ASSERT_EQ(sol.status, mpqp::MpqpStatus::solved);
  // Its solution file reads back bit for bit in either format: binary -> JSON -> binary, the same bytes.
  SolutionFile file;
  file.solution = sol;
  file.kind = "mpqp";
  file.source = path;
  file.n_output = qp.n();
  file.problem = mpc::fingerprint(qp);
  const std::string binary = serialize_solution(file, SolutionFormat::binary);
  const SolutionFile as_json = parse_solution(serialize_solution(parse_solution(binary, path)), path);
  EXPECT_EQ(serialize_solution(as_json, SolutionFormat::binary), binary) << path;
  VerifySettings s;
  s.samples = 1000;
  s.centres = true;
  const auto rep = verify_solution(qp, sol, s);
  EXPECT_TRUE(rep.passed()) << path << ": holes " << rep.samples.holes << ", extra " << rep.samples.extra << ", wrong "
                            << rep.samples.wrong << "/" << rep.centres.wrong << ", centre infeasible "
                            << rep.centres.infeasible;
  EXPECT_EQ(rep.centres.infeasible, 0) << path;
  EXPECT_EQ(rep.reference_failures, 0) << path;
  // Where an exhaustive enumeration finishes within a second, its regions are the solver's, active set
  // for active set (up to slivers of radius 1e-5 or less, in either), and its regions' centres pass.
  mpqp::EnumerationSettings es;
  es.time_limit = 1.0;
  const mpqp::Enumeration en = mpqp::enumerate_regions(qp, es);
  if (!en.complete) return;
  std::map<std::vector<int>, double> solver;
  for (const auto& r : sol.regions) solver[r.active_set] = r.radius;
  std::set<std::vector<int>> enumerated;
  for (const auto& r : en.regions) enumerated.insert(r.active_set);
  long missing = 0, unknown = 0;
  for (const auto& r : en.regions) missing += !solver.count(r.active_set) && r.radius > 1e-5;
  for (const auto& r : sol.regions) unknown += !enumerated.count(r.active_set) && r.radius > 1e-5;
  EXPECT_EQ(missing, 0) << path;
  EXPECT_EQ(unknown, 0) << path;  // (the solver also keeps slivers of radius down to 5e-10, the enumeration not)
  VerifySettings at;
  at.samples = 0;
  for (const auto& r : en.regions) at.points.push_back(r.center);
  const auto cen = verify_solution(qp, sol, at);
  EXPECT_EQ(cen.points.holes + cen.points.wrong, 0) << path;
}

INSTANTIATE_TEST_SUITE_P(Set, Pop100, ::testing::Range(1, 101));

}  // namespace
}  // namespace empc::explicit_
