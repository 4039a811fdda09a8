// The solution file: exact round trip, rejection of truncated, corrupted, wrong-version and foreign
// files with a clear error, and atomic writes.
#include "empc/explicit/solution_file.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "support/random_mpqp.hpp"

namespace empc::explicit_ {
namespace {

namespace fs = std::filesystem;

class TempDir {
public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() /
            ("empc_solution_file_test_" + std::to_string(::getpid()) + "_" + std::to_string(counter++));
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::vector<std::string> listing() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(path_)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

private:
  fs::path path_;
};

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// A solved random mpQP wrapped as an "mpqp" solution file, and the same as "mpc" with a layout.
SolutionFile make_file(unsigned seed, int p = 3) {
  testing::RandomMpqpOptions o;
  o.n = 3;
  o.m = 8;
  o.p = p;
  const mpc::ParametricQp qp = testing::random_mpqp(seed, o);
  mpqp::MpqpSettings s;
  s.compute_duals = true;
  SolutionFile f;
  f.solution = mpqp::solve_mpqp(qp, s);
  f.kind = "mpc";
  f.source = "random.toml";
  f.name = "random \"quoted\" name\n\xc3\xa9";
  f.n_output = 2;
  f.output_names = {"u1", "u2"};
  f.layout.x_offset = 0;
  f.layout.nx = p - 1;
  f.layout.u_prev_offset = p - 1;
  f.layout.nu_prev = 1;
  f.u_min = Vector::Constant(2, -1.5);
  f.u_max = Vector::Constant(2, std::numeric_limits<double>::infinity());
  f.du_min = Vector::Constant(1, -0.25);
  f.du_max = Vector::Constant(1, std::numeric_limits<double>::infinity());
  f.dt = 0.1;
  return f;
}

// InputError with the file and a reason containing `what`.
void expect_rejected(std::string_view text, const std::string& what, const std::string& key = "") {
  try {
    (void)parse_solution(text, "x.solution");
    ADD_FAILURE() << "accepted; expected: " << what;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "x.solution");
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    if (!key.empty()) {
      EXPECT_EQ(e.key(), key) << e.what();
    }
  }
}

void expect_same_matrix(const Matrix& a, const Matrix& b, const std::string& what) {
  ASSERT_EQ(a.rows(), b.rows()) << what;
  ASSERT_EQ(a.cols(), b.cols()) << what;
  for (Index j = 0; j < a.cols(); ++j)
    for (Index i = 0; i < a.rows(); ++i)
      if (!(std::isnan(a(i, j)) && std::isnan(b(i, j)))) {
        ASSERT_EQ(a(i, j), b(i, j)) << what << "(" << i << "," << j << ")";
      }
}

TEST(SolutionFile, RoundTripIsExact) {
  const SolutionFile f = make_file(11);
  ASSERT_EQ(f.solution.status, mpqp::MpqpStatus::solved);
  ASSERT_GT(f.solution.regions.size(), 5u);
  TempDir dir;
  save_solution(dir.file("a.solution"), f);
  const SolutionFile g = load_solution(dir.file("a.solution"));
  EXPECT_EQ(g.kind, f.kind);
  EXPECT_EQ(g.source, f.source);
  EXPECT_EQ(g.name, f.name);
  EXPECT_EQ(g.n_output, f.n_output);
  EXPECT_EQ(g.output_names, f.output_names);
  EXPECT_EQ(g.layout.x_offset, f.layout.x_offset);
  EXPECT_EQ(g.layout.nx, f.layout.nx);
  EXPECT_EQ(g.layout.u_prev_offset, f.layout.u_prev_offset);
  EXPECT_EQ(g.layout.nu_prev, f.layout.nu_prev);
  EXPECT_EQ(g.layout.r_offset, f.layout.r_offset);
  EXPECT_EQ(g.layout.nr, f.layout.nr);
  expect_same_matrix(g.u_min, f.u_min, "u_min");
  expect_same_matrix(g.u_max, f.u_max, "u_max");  // +inf read back as +inf
  expect_same_matrix(g.du_min, f.du_min, "du_min");
  expect_same_matrix(g.du_max, f.du_max, "du_max");
  EXPECT_EQ(g.dt, f.dt);
  const auto &a = f.solution, &b = g.solution;
  EXPECT_EQ(b.status, a.status);
  EXPECT_EQ(b.n, a.n);
  EXPECT_EQ(b.m, a.m);
  EXPECT_EQ(b.p, a.p);
  EXPECT_EQ(b.parameter_names, a.parameter_names);
  expect_same_matrix(b.theta_lb, a.theta_lb, "theta_lb");
  expect_same_matrix(b.theta_ub, a.theta_ub, "theta_ub");
  EXPECT_EQ(b.diagnostics.regions, a.diagnostics.regions);
  EXPECT_EQ(b.diagnostics.active_sets_tried, a.diagnostics.active_sets_tried);
  EXPECT_EQ(b.diagnostics.seconds, a.diagnostics.seconds);
  ASSERT_EQ(b.regions.size(), a.regions.size());
  for (std::size_t r = 0; r < a.regions.size(); ++r) {
    const auto &x = a.regions[r], &y = b.regions[r];
    EXPECT_EQ(y.active_set, x.active_set);
    expect_same_matrix(y.E, x.E, "E");
    expect_same_matrix(y.e, x.e, "e");
    expect_same_matrix(y.K, x.K, "K");
    expect_same_matrix(y.k, x.k, "k");
    if (x.active_set.empty()) {  // no multipliers: stored as nothing, read back empty
      EXPECT_EQ(y.K_dual.size(), 0);
      EXPECT_EQ(x.K_dual.size(), 0);
    } else {
      expect_same_matrix(y.K_dual, x.K_dual, "K_dual");
      expect_same_matrix(y.k_dual, x.k_dual, "k_dual");
    }
    expect_same_matrix(y.center, x.center, "center");
    EXPECT_EQ(y.radius, x.radius);
    EXPECT_EQ(y.neighbours, x.neighbours);
  }
  // Saving what was loaded gives the same bytes.
  EXPECT_EQ(serialize_solution(g), slurp(dir.file("a.solution")));
  // The regions are written one by one; the payload is still the text of a single JSON dump (parsing
  // it and dumping it again changes nothing), with "regions" the last key.
  const std::string text = serialize_solution(f);
  const std::string payload = text.substr(text.find('\n') + 1);
  const auto tree = nlohmann::ordered_json::parse(payload);
  EXPECT_EQ(tree.dump(), payload);
  EXPECT_EQ(tree["regions"].size(), f.solution.regions.size());
  EXPECT_EQ(std::prev(tree.end()).key(), "regions");
}

TEST(SolutionFile, LoadedLawEvaluatesBitForBitEqual) {
  const SolutionFile f = make_file(23);
  TempDir dir;
  save_solution(dir.file("b.solution"), f);
  const SolutionFile g = load_solution(dir.file("b.solution"));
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

TEST(SolutionFile, TruncatedFileIsRejectedAtEveryLength) {
  const std::string text = serialize_solution(make_file(3));
  const auto nl = text.find('\n');
  for (std::size_t len : {std::size_t{0}, std::size_t{5}, nl, nl + 1, nl + 2, text.size() / 2, text.size() - 1}) {
    SCOPED_TRACE(len);
    EXPECT_THROW((void)parse_solution(std::string_view(text).substr(0, len), "x.solution"), InputError);
  }
  expect_rejected(std::string_view(text).substr(0, text.size() - 10), "truncated");
  expect_rejected(text + "x", "1 unexpected bytes after the payload");
}

TEST(SolutionFile, FlippedByteFailsTheChecksum) {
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

TEST(SolutionFile, WrongVersionAndForeignFilesAreRejected) {
  const std::string text = serialize_solution(make_file(5));
  std::string v2 = text;
  const auto at = v2.find("\"version\":1");
  ASSERT_NE(at, std::string::npos);
  v2.replace(at, 11, "\"version\":2");
  expect_rejected(v2, "format version 2 is not supported (this empc reads version 1)", "version");
  expect_rejected("{\"format\":\"empc-solution\"}\n{}", "missing or not an integer", "version");
  expect_rejected("hello", "not an empc solution file");
  expect_rejected("name = \"spec\"\n[model]\n", "not an empc solution file");
  expect_rejected("{\"H\": [[1.0]]}\n", "not an empc solution file", "format");
  expect_rejected("{\"format\": 7}\n", "not an empc solution file", "format");
  expect_rejected("[1, 2]\n{}", "not an empc solution file", "format");
}

TEST(SolutionFile, InconsistentPayloadIsRejected) {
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
      kSolutionFormatVersion, payload.size(), fnv1a64(payload), payload);
}

nlohmann::ordered_json payload_of(const std::string& text) {
  return nlohmann::ordered_json::parse(text.substr(text.find('\n') + 1));
}

TEST(SolutionFile, RegionsBeforeTheDimensionsLoadTheSame) {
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

TEST(SolutionFile, AwkwardNumbersAreWrittenAsJsonDumpsThemAndReadBackBitForBit) {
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

TEST(SolutionFile, RegionsTwiceOrMalformedAreRejected) {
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
  ASSERT_GT(serialize_solution(big).size(), old.size() + 1000);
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
  EXPECT_EQ(slurp(path), serialize_solution(second));
  EXPECT_EQ(dir.listing(), std::vector<std::string>{"d.solution"});
}

}  // namespace
}  // namespace empc::explicit_
