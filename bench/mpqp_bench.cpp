// Benchmarks of the explicit (multi-parametric) QP solver.
//
//   empc_mpqp_bench pop100 DIR [--time-limit S] [--threads T] [--verify K] [--enumerate S] [--json]
//       solves every *.json mpQP of DIR (the POP100 set: /work/shared/benchmarks/pop100) with a time
//       limit of S seconds each (default 100) and prints a Markdown table (file, n, m, p, regions,
//       seconds, status) and the total time.
//   empc_mpqp_bench fj [NMAX] [--repeat K] [--threads T] [--verify K] [--enumerate S] [--json]
//       solves FJ-N = condense(flexible_joint_benchmark(N)) for N = 1..NMAX (default 8) and prints
//       regions, solve time (median of K runs, default 1), regions per second, active sets tried and
//       LPs solved.
// --threads T: worker threads of the solver (default 0: one per hardware thread).
// --verify K: also checks each solution at K random parameters (explicit_::verify_solution, seed 1)
//       and adds the columns holes / extra / wrong (and the seconds the check took, not in the solve time).
// --enumerate S: also enumerates the optimal active sets exhaustively (mpqp::enumerate_regions, at
//       most S seconds) and, where the enumeration finishes, checks the solution at the Chebyshev centre
//       of each of its regions and compares the region counts: columns enumerated regions (or
//       "stopped"), holes / wrong at their centres, and whether the active sets are the same.
// --json adds one JSON object per line (after the table) for scripts.
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include <map>

#include "empc/explicit/verify.hpp"
#include "empc/mpqp/enumerate.hpp"
#include "empc/io/mpqp_json.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace {

int usage() {
  fmt::print(stderr,
             "usage: empc_mpqp_bench pop100 DIR [--time-limit S] [--threads T] [--verify K] [--enumerate S] [--json]\n"
             "       empc_mpqp_bench fj [NMAX] [--repeat K] [--threads T] [--verify K] [--enumerate S] [--json]\n");
  return 2;
}

// The verification columns: holes / extra / wrong at `samples` random parameters, and its seconds.
struct Checked {
  std::string cells = "";  // " | h / e / w | s" or empty
  std::string json = "";
  bool passed = true;
};

Checked check(const empc::mpc::ParametricQp& qp, const empc::mpqp::ExplicitSolution& sol, long samples,
              double enumerate) {
  Checked c;
  if (enumerate > 0) {
    empc::mpqp::EnumerationSettings es;
    es.time_limit = enumerate;
    const auto en = empc::mpqp::enumerate_regions(qp, es);
    if (!en.complete) {
      c.cells += fmt::format(" | stopped ({:.0f} s) | | ", en.seconds);
      c.json += fmt::format(R"(,"enumeration":"stopped","enumeration_seconds":{:.1f})", en.seconds);
    } else {
      empc::explicit_::VerifySettings vs;
      vs.samples = 0;
      for (const auto& r : en.regions) vs.points.push_back(r.center);
      const auto rep = empc::explicit_::verify_solution(qp, sol, vs);
      std::map<std::vector<int>, int> solver;
      for (const auto& r : sol.regions) solver[r.active_set] = 1;
      long same = 0;
      for (const auto& r : en.regions) same += solver.count(r.active_set);
      const bool equal = same == static_cast<long>(en.regions.size()) && same == static_cast<long>(sol.regions.size());
      c.cells += fmt::format(" | {} | {} / {} | {}", en.regions.size(), rep.points.holes, rep.points.wrong,
                             equal ? "same" : fmt::format("{} in common", same));
      c.json += fmt::format(R"(,"enumerated":{},"centre_holes":{},"centre_wrong":{},"same_sets":{})", en.regions.size(),
                            rep.points.holes, rep.points.wrong, equal);
      c.passed = c.passed && rep.passed();
    }
  }
  if (samples <= 0) return c;
  empc::explicit_::VerifySettings vs;
  vs.samples = samples;
  const auto rep = empc::explicit_::verify_solution(qp, sol, vs);
  const auto& k = rep.samples;
  c.cells += fmt::format(" | {} / {} / {} | {:.1f}", k.holes, k.extra, k.wrong, rep.seconds);
  c.json += fmt::format(
      R"(,"verified":{},"feasible":{},"holes":{},"extra":{},"wrong":{},"max_error":{:.3g},"verify_seconds":{:.3f})",
      samples, k.feasible, k.holes, k.extra, k.wrong, rep.max_error, rep.seconds);
  c.passed = c.passed && rep.passed();
  return c;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

int run_pop100(const std::string& dir, double time_limit, int threads, long verify, double enumerate, bool json) {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.is_regular_file() && e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    fmt::print(stderr, "no .json files in {}\n", dir);
    return 1;
  }
  empc::mpqp::MpqpSettings settings;
  settings.time_limit = time_limit;
  settings.threads = threads;
  fmt::print("| file | n | m | p | regions | seconds | status |{}{}\n|---|---:|---:|---:|---:|---:|---|{}{}\n",
             enumerate > 0 ? " enumerated | holes / wrong at its centres | active sets |" : "",
             verify > 0 ? fmt::format(" holes / extra / wrong ({} parameters) | verify s |", verify) : "",
             enumerate > 0 ? "---:|---:|---|" : "", verify > 0 ? "---:|---:|" : "");
  std::vector<std::string> lines;
  double total = 0.0;
  long total_regions = 0, not_solved = 0, failed = 0;
  for (const auto& f : files) {
    const auto qp = empc::io::read_mpqp_json(f.string());
    const auto t0 = std::chrono::steady_clock::now();
    const auto sol = empc::mpqp::solve_mpqp(qp, settings);
    const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    total += sec;
    total_regions += static_cast<long>(sol.regions.size());
    if (!empc::mpqp::complete(sol.status)) ++not_solved;
    const std::string status(empc::mpqp::to_string(sol.status));
    const Checked c = check(qp, sol, verify, enumerate);
    if (!c.passed) ++failed;
    fmt::print("| {} | {} | {} | {} | {} | {:.3f} | {}{} |\n", f.filename().string(), qp.n(), qp.m(), qp.p(),
               sol.regions.size(), sec, status, c.cells);
    std::fflush(stdout);
    lines.push_back(fmt::format(R"({{"file":"{}","n":{},"m":{},"p":{},"regions":{},"seconds":{:.6f},"status":"{}"{}}})",
                                f.filename().string(), qp.n(), qp.m(), qp.p(), sol.regions.size(), sec, status,
                                c.json));
  }
  fmt::print("\nTotal: {} problems, {} regions, {:.3f} s; not solved completely: {}{}\n", files.size(), total_regions,
             total, not_solved, verify > 0 ? fmt::format("; failing verification: {}", failed) : "");
  if (json)
    for (const auto& l : lines) fmt::print("{}\n", l);
  return 0;
}

int run_fj(int nmax, int repeat, int threads, long verify, double enumerate, bool json) {
  empc::mpqp::MpqpSettings settings;
  settings.threads = threads;
  fmt::print("| N | n | m | regions | seconds (median of {}) | regions/s | active sets tried | LPs | status |{}{}\n",
             repeat, enumerate > 0 ? " enumerated | holes / wrong at its centres | active sets |" : "",
             verify > 0 ? fmt::format(" holes / extra / wrong ({} parameters) | verify s |", verify) : "");
  fmt::print("|---:|---:|---:|---:|---:|---:|---:|---:|---|{}{}\n", enumerate > 0 ? "---:|---:|---|" : "",
             verify > 0 ? "---:|---:|" : "");
  std::vector<std::string> lines;
  for (int N = 1; N <= nmax; ++N) {
    const auto cm = empc::mpc::condense(empc::mpc::flexible_joint_benchmark(N));
    std::vector<double> times;
    empc::mpqp::ExplicitSolution sol;
    for (int r = 0; r < repeat; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      sol = empc::mpqp::solve_mpqp(cm.qp, settings);
      times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    }
    const double sec = median(times);
    const auto& d = sol.diagnostics;
    const std::string status(empc::mpqp::to_string(sol.status));
    const Checked c = check(cm.qp, sol, verify, enumerate);
    fmt::print("| {} | {} | {} | {} | {:.4f} | {:.0f} | {} | {} | {}{} |\n", N, cm.qp.n(), cm.qp.m(),
               sol.regions.size(), sec, static_cast<double>(sol.regions.size()) / sec, d.active_sets_tried,
               d.lps_solved, status, c.cells);
    std::fflush(stdout);
    lines.push_back(fmt::format(
        R"({{"N":{},"n":{},"m":{},"regions":{},"seconds":{:.6f},"active_sets_tried":{},"lps":{},"status":"{}"{}}})", N,
        cm.qp.n(), cm.qp.m(), sol.regions.size(), sec, d.active_sets_tried, d.lps_solved, status, c.json));
  }
  if (json)
    for (const auto& l : lines) fmt::print("{}\n", l);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string mode = argv[1];
  bool json = false;
  int repeat = 1;
  double time_limit = 100.0;
  int threads = 0;
  long verify = 0;
  double enumerate = 0.0;
  std::vector<std::string> positional;
  for (int i = 2; i < argc; ++i) {
    if (std::strcmp(argv[i], "--json") == 0) {
      json = true;
    } else if (std::strcmp(argv[i], "--repeat") == 0 && i + 1 < argc) {
      repeat = std::max(1, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
      threads = std::max(0, std::atoi(argv[++i]));
    } else if (std::strcmp(argv[i], "--enumerate") == 0 && i + 1 < argc) {
      enumerate = std::max(0.0, std::atof(argv[++i]));
    } else if (std::strcmp(argv[i], "--verify") == 0 && i + 1 < argc) {
      verify = std::max(0L, std::atol(argv[++i]));
    } else if (std::strcmp(argv[i], "--time-limit") == 0 && i + 1 < argc) {
      time_limit = std::atof(argv[++i]);
    } else if (argv[i][0] == '-') {
      return usage();
    } else {
      positional.emplace_back(argv[i]);
    }
  }
  try {
    if (mode == "pop100") {
      if (positional.size() != 1) return usage();
      return run_pop100(positional[0], time_limit, threads, verify, enumerate, json);
    }
    if (mode == "fj") {
      if (positional.size() > 1) return usage();
      const int nmax = positional.empty() ? 8 : std::atoi(positional[0].c_str());
      if (nmax < 1) return usage();
      return run_fj(nmax, repeat, threads, verify, enumerate, json);
    }
  } catch (const std::exception& e) {
    fmt::print(stderr, "error: {}\n", e.what());
    return 1;
  }
  return usage();
}
