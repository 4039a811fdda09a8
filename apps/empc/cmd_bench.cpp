// empc bench: point-location figures of a solution file: regions, search tree, worst-case cost,
// footprint, and per-call timings of the sequential search, the tree and the neighbour walk on random
// parameters (uniform in the region of interest; unbounded coordinates over the regions' extent).
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include "command.hpp"
#include "law_options.hpp"
#include "empc/core/error.hpp"
#include "io/result_json.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/timing.hpp"

namespace empc::cli {
namespace {

using json = nlohmann::ordered_json;

struct BenchOptions {
  std::string path;
  long samples = 20000;
  unsigned seed = 1;
  LawOptions law;  // as empc codegen: the same defaults
  bool json = false;
};

int run_bench(const BenchOptions& o) {
  if (o.samples < 1) throw Error(fmt::format("--samples: expected a positive count, got {}", o.samples));
  check_law_options(o.law);
  const explicit_::SolutionFile file = explicit_::load_solution(o.path);
  const PreparedLaw prepared = prepare_law(file, o.path, o.law, true, true);
  const explicit_::ExplicitController& law = prepared.law;
  // The law before halving: the reference of the mismatch count when the benchmark runs on a half.
  const explicit_::ExplicitController& whole = prepared.whole;
  const bool symmetric = !prepared.halved.empty();
  const explicit_::TreeReport& tree_report = prepared.tree;
  const double tree_seconds = prepared.tree_seconds;
  const Index p = law.n_parameter();

  Vector lo, hi;
  explicit_::sampling_box(file.solution, lo, hi);
  std::mt19937_64 rng(o.seed);
  std::vector<Vector> iid, trajectory;
  for (long k = 0; k < o.samples; ++k) {
    Vector th(p);
    for (Index j = 0; j < p; ++j) th(j) = std::uniform_real_distribution<double>(lo(j), hi(j))(rng);
    iid.push_back(th);
  }
  // A random walk through the feasible set (steps of 3% of the box), as a closed loop would move.
  Vector th = Vector::Zero(p);
  for (const auto& x : iid)
    if (whole.locate_sequential(x.data()) >= 0) {
      th = x;
      break;
    }
  for (long tries = 0; static_cast<long>(trajectory.size()) < o.samples && tries < 20 * o.samples; ++tries) {
    Vector next = th;
    for (Index j = 0; j < p; ++j)
      next(j) =
          std::clamp(th(j) + 0.03 * (hi(j) - lo(j)) * std::uniform_real_distribution<double>(-1, 1)(rng), lo(j), hi(j));
    if (whole.locate_sequential(next.data()) < 0) continue;
    th = next;
    trajectory.push_back(th);
  }

  // Every sample answered alike by the sequential search, the tree and the walk (and, for a half, the whole
  // law): the walk of the trajectory starts in the region of the sample before, as a closed loop's would.
  long outside = 0, mismatches_iid = 0, mismatches_traj = 0;
  std::vector<double> a(static_cast<std::size_t>(law.n_output())), b(a.size()), c(a.size()), w(a.size());
  const auto agree = [&](const Vector& x, int& region) {
    const auto s1 = law.evaluate(x.data(), a.data()), s2 = law.evaluate_tree(x.data(), b.data()),
               s3 = law.evaluate_walk(x.data(), c.data(), region),
               s4 = symmetric ? whole.evaluate(x.data(), w.data()) : s1;  // a half: against the whole law
    if (!symmetric) w = a;
    bool same = s1 == s2 && s1 == s3 && s1 == s4;
    if (same && s1 == explicit_::EvalStatus::found)
      for (std::size_t i = 0; i < a.size(); ++i)
        same =
            same && std::abs(a[i] - b[i]) <= 1e-12 && std::abs(a[i] - c[i]) <= 1e-12 && std::abs(a[i] - w[i]) <= 1e-9;
    return std::pair(same, s1 == explicit_::EvalStatus::outside);
  };
  for (const auto& x : iid) {
    int region = -1;
    const auto [same, out] = agree(x, region);
    outside += out ? 1 : 0;
    mismatches_iid += same ? 0 : 1;
  }
  int walk_region = -1;
  for (const auto& x : trajectory) mismatches_traj += agree(x, walk_region).first ? 0 : 1;
  const long mismatches = mismatches_iid + mismatches_traj;

  const double overhead = explicit_::timer_overhead_ns();
  volatile double sink = 0;
  const int passes = 3;
  const auto n_iid = static_cast<long>(iid.size()), n_traj = static_cast<long>(trajectory.size());
  const auto seq = explicit_::time_calls(n_iid, passes, [&](long k) {
    sink = sink + static_cast<double>(law.evaluate(iid[static_cast<std::size_t>(k)].data(), a.data()));
  });
  const auto tree = explicit_::time_calls(n_iid, passes, [&](long k) {
    sink = sink + static_cast<double>(law.evaluate_tree(iid[static_cast<std::size_t>(k)].data(), a.data()));
  });
  const auto tree_traj = explicit_::time_calls(n_traj, passes, [&](long k) {
    sink = sink + static_cast<double>(law.evaluate_tree(trajectory[static_cast<std::size_t>(k)].data(), a.data()));
  });
  int region = -1;
  const auto walk = explicit_::time_calls(n_traj, passes, [&](long k) {
    sink =
        sink + static_cast<double>(law.evaluate_walk(trajectory[static_cast<std::size_t>(k)].data(), a.data(), region));
  });

  // The costliest paths of the tree, timed warm and after unrelated (uniform) parameters.
  const explicit_::WorstPathTiming worst = explicit_::time_worst_paths(law, iid);

  const auto& t = law.search_tree();
  const explicit_::Footprint fr = law.footprint(), ft = law.tree_footprint();
  json j{{"solution", o.path},
         {"regions", law.n_regions()},
         {"point_symmetric", symmetric},
         {"regions_whole", whole.n_regions()},
         {"regions_solution", prepared.solution_regions},
         {"merged", o.law.merge},
         {"parameters", p},
         {"outputs", law.n_output()},
         {"tree",
          {{"method", prepared.tree_method},
           {"method_option", o.law.tree_method},
           {"depth", law.tree_cost().depth},
           {"nodes", t.n_nodes()},
           {"leaves", t.n_leaves()},
           {"hyperplanes", t.hyperplanes.rows()},
           {"lattice_leaves", tree_report.lattice_leaves},
           {"build_seconds", tree_seconds},
           {"timed_out", tree_report.timed_out},
           {"region_leaves", tree_report.region_leaves},
           {"boxed_leaves", tree_report.boxed_leaves},
           {"lps", tree_report.lps}}},
         {"cost",
          {{"sequential", io::to_json(law.sequential_cost())},
           {"tree", io::to_json(law.tree_cost())},
           {"walk", io::to_json(law.walk_cost())}}},
         {"footprint_bytes",
          {{"regions_double", fr.bytes_double()},
           {"regions_float", fr.bytes_float()},
           {"tree_double", ft.bytes_double()},
           {"tree_float", ft.bytes_float()}}},
         {"samples",
          {{"iid", n_iid},
           {"iid_outside", outside},
           {"trajectory", n_traj},
           {"mismatches", mismatches},
           {"mismatches_iid", mismatches_iid},
           {"mismatches_trajectory", mismatches_traj}}},
         {"timer_overhead_ns", overhead},
         {"timing",
          {{"sequential", io::to_json(seq)},
           {"tree", io::to_json(tree)},
           {"tree_trajectory", io::to_json(tree_traj)},
           {"walk_trajectory", io::to_json(walk)},
           {"tree_worst_path_warm", io::to_json(worst.warm)},
           {"tree_worst_path_cold", io::to_json(worst.cold)}}},
         {"worst_path", {{"tests", worst.tests}, {"paths", worst.paths}}}};
  if (o.json) {
    std::cout << j.dump(2) << "\n";
    return mismatches == 0 ? 0 : 1;
  }
  std::cout << fmt::format("{}: {} regions{}, {} parameters, {} outputs\n", o.path, law.n_regions(),
                           symmetric ? fmt::format(" (point-symmetric half of {})", whole.n_regions()) : std::string(),
                           p, law.n_output());
  std::cout << fmt::format(
      "tree: depth {}, {} nodes, {} leaves ({} lattice), {} hyperplanes, built in {:.2f} s{}\n", law.tree_cost().depth,
      t.n_nodes(), t.n_leaves(), tree_report.lattice_leaves, t.hyperplanes.rows(), tree_seconds,
      tree_report.timed_out ? fmt::format(" (--time-limit reached: {} region leaves)", tree_report.region_leaves)
                            : std::string());
  for (const auto& [name, c] : {std::pair{"sequential", law.sequential_cost()}, std::pair{"tree", law.tree_cost()},
                                std::pair{"walk", law.walk_cost()}})
    std::cout << fmt::format("worst case {:<10}: {} half-space tests, {} multiply-adds\n", name, c.max_halfspace_tests,
                             c.max_multiply_adds);
  std::cout << fmt::format("footprint: regions {} B (double) / {} B (float), tree {} B / {} B\n", fr.bytes_double(),
                           fr.bytes_float(), ft.bytes_double(), ft.bytes_float());
  std::cout << fmt::format(
      "samples: {} uniform ({} outside), {} along a trajectory; mismatches {} ({} uniform, {} "
      "trajectory)\n",
      n_iid, outside, n_traj, mismatches, mismatches_iid, mismatches_traj);
  std::cout << fmt::format("timer overhead {:.0f} ns (included)\n{:<16} {:>10} {:>10} {:>10}\n", overhead, "method",
                           "median_ns", "p99_ns", "max_ns");
  for (const auto& [name, s] : {std::pair{"sequential", seq}, std::pair{"tree", tree},
                                std::pair{"tree (traj.)", tree_traj}, std::pair{"walk (traj.)", walk},
                                std::pair{"tree worst warm", worst.warm}, std::pair{"tree worst cold", worst.cold}})
    std::cout << fmt::format("{:<16} {:>10.0f} {:>10.0f} {:>10.0f}\n", name, s.median_ns, s.p99_ns, s.max_ns);
  if (worst.paths > 0)
    std::cout << fmt::format(
        "tree worst: the {} costliest paths to a law leaf ({} tests at most); warm: medians of each point "
        "repeated; cold: each call after a uniform parameter\n",
        worst.paths, worst.tests);
  else
    std::cout << "tree worst: no path to a law leaf (the tree has region leaves only), not timed\n";
  return mismatches == 0 ? 0 : 1;
}

const Command bench_command(70, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<BenchOptions>();
  sub = app.add_subcommand("bench", "Point-location benchmark of a solution: tree, worst-case cost, timings");
  sub->add_option("solution", o->path, "Solution file")->required();
  sub->add_option("--samples", o->samples, "Random parameters to time (default 20000)");
  sub->add_option("--seed", o->seed, "Seed of the random parameters (default 1)");
  add_law_options(sub, o->law);
  sub->add_flag("--json", o->json, "Print one JSON object");
  return [o] { return run_bench(*o); };
});

}  // namespace
}  // namespace empc::cli
