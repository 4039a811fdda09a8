// Solution files at scale: size per region, load, write and mapped-evaluation times.
//   empc_solution_file_bench FILE... [--evals K] [--json-size] [--out FILE.json]
// For each solution file (either format): its binary size per region; the time to load it whole
// (load_solution, best of 3, the file in the page cache); to serialize it as binary and to write that
// atomically (with fsync) next to it; to open it mapped (SolutionView) and evaluate K parameters (the
// centres of K regions drawn at random); the bytes the view checked. --json-size also serializes it as
// JSON text for its size and time.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "empc/core/atomic_file.hpp"
#include "empc/core/hash.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/solution_view.hpp"

namespace {

namespace ex = empc::explicit_;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

nlohmann::ordered_json bench_file(const std::string& path, int evals, bool json_size) {
  nlohmann::ordered_json j;
  j["file"] = path;
  ex::SolutionFile f = ex::load_solution(path);  // warms the page cache
  double load = 1e300;
  for (int k = 0; k < 3; ++k) {
    f = ex::SolutionFile{};  // freeing the previous copy is not part of the load
    const auto t0 = Clock::now();
    f = ex::load_solution(path);
    load = std::min(load, since(t0));
  }
  const auto regions = static_cast<double>(f.solution.regions.size());
  j["regions"] = f.solution.regions.size();
  j["n"] = f.solution.n;
  j["p"] = f.solution.p;
  j["load_seconds"] = load;
  auto t0 = Clock::now();
  const std::string bin = ex::serialize_solution(f, ex::SolutionFormat::binary);
  j["serialize_binary_seconds"] = since(t0);
  j["binary_bytes"] = bin.size();
  j["binary_bytes_per_region"] = static_cast<double>(bin.size()) / regions;
  const std::string copy = path + ".bench.solution";
  t0 = Clock::now();
  empc::write_file_atomic(copy, bin);
  j["write_binary_seconds"] = since(t0);
  t0 = Clock::now();
  const std::uint64_t h = empc::hash64(bin);
  const double hs = since(t0);
  j["hash_gb_per_second"] = static_cast<double>(bin.size()) / hs / 1e9;
  j["hash"] = fmt::format("{:016x}", h);
  if (json_size) {
    t0 = Clock::now();
    const std::string text = ex::serialize_solution(f, ex::SolutionFormat::json);
    j["serialize_json_seconds"] = since(t0);
    j["json_bytes"] = text.size();
    j["json_bytes_per_region"] = static_cast<double>(text.size()) / regions;
  }
  std::mt19937 gen(1);
  std::uniform_int_distribution<std::size_t> pick(0, f.solution.regions.size() - 1);
  std::vector<std::vector<double>> thetas;
  for (int k = 0; k < evals; ++k) {
    const auto& c = f.solution.regions[pick(gen)].center;
    thetas.emplace_back(c.data(), c.data() + c.size());
  }
  const Eigen::Index q = f.n_output;
  f = ex::SolutionFile{};  // the view works on its own
  t0 = Clock::now();
  const ex::SolutionView view(copy);
  j["view_open_seconds"] = since(t0);
  std::vector<double> out(static_cast<std::size_t>(q));
  std::vector<double> times;
  long found = 0, walked = 0, steps = 0;
  for (const auto& th : thetas) {
    t0 = Clock::now();
    found += view.evaluate(th.data(), out.data()) == ex::EvalStatus::found ? 1 : 0;
    times.push_back(since(t0));
    walked += view.last_walk_steps() >= 0 ? 1 : 0;
    steps += std::max(view.last_walk_steps(), 0);
  }
  j["view_evals"] = evals;
  j["view_found"] = found;
  j["view_walked"] = walked;
  j["view_mean_walk_steps"] = walked > 0 ? static_cast<double>(steps) / static_cast<double>(walked) : 0.0;
  j["view_first_eval_seconds"] = times.empty() ? 0.0 : times.front();
  j["view_max_eval_seconds"] = times.empty() ? 0.0 : *std::max_element(times.begin(), times.end());
  j["view_bytes_checked"] = view.bytes_checked();
  j["view_share_checked"] = static_cast<double>(view.bytes_checked()) / static_cast<double>(view.file_bytes());
  std::filesystem::remove(copy);
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> files;
  int evals = 10;
  bool json_size = false;
  std::string out;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--evals" && i + 1 < argc)
      evals = std::max(1, std::atoi(argv[++i]));
    else if (a == "--json-size")
      json_size = true;
    else if (a == "--out" && i + 1 < argc)
      out = argv[++i];
    else if (!a.empty() && a[0] != '-')
      files.push_back(a);
    else {
      std::fprintf(stderr, "usage: %s FILE... [--evals K] [--json-size] [--out FILE.json]\n", argv[0]);
      return 2;
    }
  }
  if (files.empty()) {
    std::fprintf(stderr, "usage: %s FILE... [--evals K] [--json-size] [--out FILE.json]\n", argv[0]);
    return 2;
  }
  nlohmann::ordered_json all = nlohmann::ordered_json::array();
  for (const auto& f : files) {
    all.push_back(bench_file(f, evals, json_size));
    std::printf("%s\n", all.back().dump(2).c_str());
    std::fflush(stdout);
  }
  if (!out.empty()) std::ofstream(out) << all.dump(2) << "\n";
  return 0;
}
