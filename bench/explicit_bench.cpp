// Point location of the explicit law against the online QP, side by side on the same parameters.
//
//   empc_explicit_bench [--samples N] [--trajectories T] [--json FILE] [--merge] [--horizon N]... [--no-clamps]
//                       [--max-path-tests N]
//
// For FJ-4 and FJ-5 (or the horizons given, solved at startup; the controller gets the first move's
// input and move-rate bounds as exact clamps unless --no-clamps): sequential search, the search tree, the neighbour
// walk and the warm-started online QP (empc::qp::DualActiveSetSolver), per-call median / p99 / max in ns (steady_clock
// around every call; the timer's own cost is printed and included). Two parameter sets:
//   iid   uniform samples of the region of interest (velocities over the regions' extent), inside and
//         outside the feasible set (the QP is timed on the feasible ones, warm-started from the previous);
//   loop  parameters met along closed-loop trajectories (empc::sim, explicit controller on the linear
//         plant, random initial angles and random reference steps): the walk starts from the previous
//         region, the QP from the previous active set.
// The tree is also timed on the feasible iid parameters alone ("tree (in F)", those the QP gets) and on
// points of its costliest paths ("worst": warm, each point repeated; cold, after an iid parameter).
#include <fmt/format.h>

#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "empc/core/atomic_file.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/merge.hpp"
#include "empc/explicit/timing.hpp"
#include "io/result_json.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/qp/qp_solver.hpp"
#include "empc/sim/closed_loop.hpp"
#include "empc/sim/mpc_controllers.hpp"

namespace {

using empc::Index;
using empc::Vector;
using empc::explicit_::EvalStatus;
using empc::explicit_::ExplicitController;
using empc::explicit_::TimingReport;
using json = nlohmann::ordered_json;
using empc::io::to_json;

// Closed-loop parameter sequences (one theta per control step).
std::vector<Vector> closed_loop_parameters(const empc::mpc::MpcProblem& problem, const empc::mpc::CondensedMpc& cm,
                                           const ExplicitController& law, int trajectories, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unif(-1.0, 1.0);
  std::vector<Vector> out;
  empc::sim::LinearPlant plant(problem.model);
  empc::sim::IdealSensor sensor;
  empc::sim::ExplicitMpcController controller(law, cm.layout, problem.u_min, problem.u_max);
  Vector theta(cm.layout.size());
  for (int t = 0; t < trajectories; ++t) {
    empc::sim::SimulationSettings s;
    s.duration = 3.0;
    s.dt = problem.model.dt;
    s.x0 = Vector::Zero(4);
    s.x0(0) = 0.5 * unif(rng);
    s.x0(1) = 0.05 * unif(rng);
    s.u_min = problem.u_min;
    s.u_max = problem.u_max;
    empc::sim::Reference ref;
    ref.kind = empc::sim::Reference::Kind::step;
    ref.amplitude = 0.8 * unif(rng);
    ref.start_time = 0.2 + 0.5 * (unif(rng) + 1.0);
    const empc::sim::Trace tr = empc::sim::simulate(plant, sensor, controller, ref, cm.layout.nr, s);
    for (std::size_t k = 0; k < tr.steps(); ++k) {
      const Vector u_prev = k == 0 ? Vector::Zero(1) : tr.u[k - 1];
      empc::sim::fill_parameter(cm.layout, tr.x_hat[k], u_prev, Vector::Constant(1, tr.r[k]), theta);
      out.push_back(theta);
    }
  }
  return out;
}

struct Row {
  std::string problem, set, method;
  TimingReport stats;
};

json run_problem(int N, long samples, int trajectories, bool merge, bool clamps, int max_path_tests,
                 std::vector<Row>& rows) {
  const empc::mpc::MpcProblem problem = empc::mpc::flexible_joint_benchmark(N);
  const empc::mpc::CondensedMpc cm = empc::mpc::condense(problem);
  const auto t0 = std::chrono::steady_clock::now();
  const empc::mpqp::ExplicitSolution sol = empc::mpqp::solve_mpqp(cm.qp);
  const auto t1 = std::chrono::steady_clock::now();
  ExplicitController law(sol, cm.nu);
  if (clamps) {
    // The first move's own constraints as exact clamps (what `empc codegen` and `empc bench` install).
    law.set_output_bounds(problem.u_min, problem.u_max);
    Vector e_uprev = Vector::Zero(cm.layout.size());
    e_uprev(cm.layout.u_prev_offset) = 1.0;
    law.set_output_limits({{0, e_uprev, problem.du_max(0), true}, {0, e_uprev, problem.du_min(0), false}});
  }
  empc::explicit_::TreeReport tree_report;
  empc::explicit_::TreeSettings tree_settings;
  tree_settings.max_path_tests = max_path_tests;
  law.set_search_tree(empc::explicit_::build_search_tree(law, tree_settings, &tree_report));
  const auto t2 = std::chrono::steady_clock::now();
  const std::string name = fmt::format("FJ-{}", N);
  json j;
  j["problem"] = name;
  j["regions"] = law.n_regions();
  j["mpqp_seconds"] = std::chrono::duration<double>(t1 - t0).count();
  j["tree_seconds"] = std::chrono::duration<double>(t2 - t1).count();
  j["tree"] = {{"nodes", law.search_tree().n_nodes()},
               {"laws", tree_report.laws},
               {"saturated_regions", tree_report.saturated_regions},
               {"law_change_planes", tree_report.law_change_planes},
               {"hoisted_tests", tree_report.hoisted_tests},
               {"checks_removed", tree_report.checks_removed},
               {"checks_pruned", tree_report.checks_pruned},
               {"check_splits", tree_report.check_splits},
               {"leaves", law.search_tree().n_leaves()},
               {"hyperplanes", law.search_tree().hyperplanes.rows()}};
  j["cost"] = {{"sequential", to_json(law.sequential_cost())},
               {"tree", to_json(law.tree_cost())},
               {"walk", to_json(law.walk_cost())}};
  j["footprint_bytes"] = {{"regions_double", law.footprint().bytes_double()},
                          {"regions_float", law.footprint().bytes_float()},
                          {"tree_double", law.tree_footprint().bytes_double()},
                          {"tree_float", law.tree_footprint().bytes_float()}};
  std::fprintf(stderr, "%s: %ld regions, mpQP %.2f s, tree %.2f s\n", name.c_str(), static_cast<long>(law.n_regions()),
               j["mpqp_seconds"].get<double>(), j["tree_seconds"].get<double>());
  if (merge) {
    empc::explicit_::MergeReport rep, rep_clip;
    const ExplicitController merged = empc::explicit_::merge_regions(law, {}, &rep);
    empc::explicit_::MergeSettings ms;
    ms.clip = true;
    ms.out_min = problem.u_min;
    ms.out_max = problem.u_max;
    ExplicitController clipped = empc::explicit_::merge_regions(law, ms, &rep_clip);
    empc::explicit_::install_search_tree(clipped);
    j["merge"] = {{"regions", rep.regions_after},
                  {"bytes_double", rep.after.bytes_double()},
                  {"bytes_float", rep.after.bytes_float()},
                  {"seconds", rep.seconds},
                  {"clipped_regions", rep_clip.regions_after},
                  {"clipped_bytes_double", rep_clip.after.bytes_double()},
                  {"clipped_bytes_float", rep_clip.after.bytes_float()},
                  {"clipped_seconds", rep_clip.seconds},
                  {"clipped_tree_cost", to_json(clipped.tree_cost())},
                  {"clipped_tree_nodes", clipped.search_tree().n_nodes()}};
  }

  // iid parameters
  Vector lo, hi;
  empc::explicit_::sampling_box(sol, lo, hi);
  std::mt19937_64 rng(1000 + static_cast<unsigned>(N));
  std::vector<Vector> iid;
  for (long k = 0; k < samples; ++k) {
    Vector th(lo.size());
    for (Index c = 0; c < th.size(); ++c) th(c) = std::uniform_real_distribution<double>(lo(c), hi(c))(rng);
    iid.push_back(th);
  }
  const std::vector<Vector> loop =
      closed_loop_parameters(problem, cm, law, trajectories, 2000 + static_cast<unsigned>(N));

  empc::qp::DualActiveSetSolver solver(cm.qp.H, cm.qp.A);
  empc::qp::QpResult qr;
  Vector f = cm.qp.f, b = cm.qp.b;
  std::vector<int> warm;
  warm.reserve(static_cast<std::size_t>(cm.qp.n() + 1));
  solver.solve(f, b, qr);
  std::vector<double> out(static_cast<std::size_t>(law.n_output()));
  volatile double sink = 0;
  long mismatches = 0, outside = 0;
  for (const auto& th : iid) {  // check agreement once (not timed)
    double a = 0, c = 0, d = 0;
    int reg = -1;
    const EvalStatus s1 = law.evaluate(th.data(), &a), s2 = law.evaluate_tree(th.data(), &c),
                     s3 = law.evaluate_walk(th.data(), &d, reg);
    outside += s1 == EvalStatus::outside;
    if (s1 != s2 || s1 != s3 || (s1 == EvalStatus::found && (std::abs(a - c) > 1e-12 || std::abs(a - d) > 1e-12)))
      ++mismatches;
  }
  j["iid_outside"] = outside;
  j["mismatches"] = mismatches;
  std::vector<Vector> feasible;
  for (const auto& th : iid)
    if (law.locate_sequential(th.data()) >= 0) feasible.push_back(th);

  const std::vector<const std::vector<Vector>*> sets{&iid, &loop};
  for (const auto* set : sets) {
    const std::string set_name = set == &iid ? "iid" : "loop";
    const auto& P = *set;
    const long n = static_cast<long>(P.size());
    const int passes = 3;
    rows.push_back({name, set_name, "sequential", empc::explicit_::time_calls(n, passes, [&](long k) {
                      sink =
                          sink + static_cast<double>(law.evaluate(P[static_cast<std::size_t>(k)].data(), out.data()));
                    })});
    rows.push_back({name, set_name, "tree", empc::explicit_::time_calls(n, passes, [&](long k) {
                      sink = sink +
                             static_cast<double>(law.evaluate_tree(P[static_cast<std::size_t>(k)].data(), out.data()));
                    })});
    if (set == &iid)  // on the parameters the QP is timed on
      rows.push_back({name, set_name, "tree (in F)",
                      empc::explicit_::time_calls(static_cast<long>(feasible.size()), passes, [&](long k) {
                        sink = sink + static_cast<double>(
                                          law.evaluate_tree(feasible[static_cast<std::size_t>(k)].data(), out.data()));
                      })});
    int region = -1;
    rows.push_back({name, set_name, "walk", empc::explicit_::time_calls(n, passes, [&](long k) {
                      sink = sink + static_cast<double>(
                                        law.evaluate_walk(P[static_cast<std::size_t>(k)].data(), out.data(), region));
                    })});
    const std::vector<Vector>& Q = set == &iid ? feasible : loop;
    rows.push_back(
        {name, set_name, "qp (warm)", empc::explicit_::time_calls(static_cast<long>(Q.size()), passes, [&](long k) {
           const Vector& th = Q[static_cast<std::size_t>(k)];
           f.noalias() = cm.qp.f + cm.qp.F * th;
           b.noalias() = cm.qp.b + cm.qp.B * th;
           solver.solve(f, b, qr, warm);
           warm.assign(qr.active_set.begin(), qr.active_set.end());
           sink = sink + qr.z(0);
         })});
  }
  // The costliest paths of the tree (its stated worst case), timed warm and after unrelated parameters.
  const empc::explicit_::WorstPathTiming worst = empc::explicit_::time_worst_paths(law, iid);
  j["worst_path"] = {{"tests", worst.tests}, {"paths", worst.paths}};
  rows.push_back({name, "worst", "tree (warm)", worst.warm});
  rows.push_back({name, "worst", "tree (cold)", worst.cold});
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  long samples = 20000;
  int trajectories = 60;
  bool merge = false, clamps = true;
  int max_path_tests = empc::explicit_::TreeSettings{}.max_path_tests;
  std::vector<int> horizons;
  std::string json_path;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--samples" && i + 1 < argc)
      samples = std::stol(argv[++i]);
    else if (a == "--trajectories" && i + 1 < argc)
      trajectories = std::stoi(argv[++i]);
    else if (a == "--json" && i + 1 < argc)
      json_path = argv[++i];
    else if (a == "--merge")
      merge = true;
    else if (a == "--max-path-tests" && i + 1 < argc && std::atoi(argv[i + 1]) >= 0)
      max_path_tests = std::atoi(argv[++i]);
    else if (a == "--no-clamps")
      clamps = false;
    else if (a == "--horizon" && i + 1 < argc && std::atoi(argv[i + 1]) >= 1)
      horizons.push_back(std::atoi(argv[++i]));
    else {
      std::fprintf(stderr,
                   "usage: %s [--samples N] [--trajectories T] [--json FILE] [--merge] [--horizon N]... "
                   "[--no-clamps] [--max-path-tests N]\n",
                   argv[0]);
      return 2;
    }
  }
  const double overhead = empc::explicit_::timer_overhead_ns();
  std::vector<Row> rows;
  json problems = json::array();
  if (horizons.empty()) horizons = {4, 5};
  for (int N : horizons) problems.push_back(run_problem(N, samples, trajectories, merge, clamps, max_path_tests, rows));
  std::printf("timer overhead (two steady_clock reads, median): %.0f ns, included below\n", overhead);
  for (const auto& p : problems) {
    std::printf(
        "%s: %d regions (%ld saturated at a clamp), %ld laws, tree %d nodes / %d leaves (built in %.2f s; %ld "
        "hoisted tests replace %ld leaf checks), depth %d; "
        "worst case: tree %ld "
        "half-space "
        "tests / %ld MACs, sequential %ld / %ld; footprint %ld B (double) + tree %ld B\n",
        p["problem"].get<std::string>().c_str(), p["regions"].get<int>(), p["tree"]["saturated_regions"].get<long>(),
        p["tree"]["laws"].get<long>(), p["tree"]["nodes"].get<int>(), p["tree"]["leaves"].get<int>(),
        p["tree_seconds"].get<double>(), p["tree"]["hoisted_tests"].get<long>(),
        p["tree"]["checks_removed"].get<long>(), p["cost"]["tree"]["depth"].get<int>(),
        p["cost"]["tree"]["max_halfspace_tests"].get<long>(), p["cost"]["tree"]["max_multiply_adds"].get<long>(),
        p["cost"]["sequential"]["max_halfspace_tests"].get<long>(),
        p["cost"]["sequential"]["max_multiply_adds"].get<long>(), p["footprint_bytes"]["regions_double"].get<long>(),
        p["footprint_bytes"]["tree_double"].get<long>());
    std::printf(
        "  %ld leaf checks pruned as implied, %ld nodes split checks; costliest paths timed (rows \"worst\"): %ld "
        "tests, %d paths\n",
        p["tree"]["checks_pruned"].get<long>(), p["tree"]["check_splits"].get<long>(),
        p["worst_path"]["tests"].get<long>(), p["worst_path"]["paths"].get<int>());
    if (p.contains("merge"))
      std::printf("  merged: %ld regions (%ld B double); with clipping: %ld regions (%ld B double)\n",
                  p["merge"]["regions"].get<long>(), p["merge"]["bytes_double"].get<long>(),
                  p["merge"]["clipped_regions"].get<long>(), p["merge"]["clipped_bytes_double"].get<long>());
  }
  std::printf("%-6s %-5s %-12s %8s %10s %10s %10s\n", "prob", "set", "method", "samples", "median_ns", "p99_ns",
              "max_ns");
  json timings = json::array();
  for (const auto& r : rows) {
    std::printf("%-6s %-5s %-12s %8ld %10.0f %10.0f %10.0f\n", r.problem.c_str(), r.set.c_str(), r.method.c_str(),
                r.stats.samples, r.stats.median_ns, r.stats.p99_ns, r.stats.max_ns);
    json t = to_json(r.stats);
    t["problem"] = r.problem;
    t["set"] = r.set;
    t["method"] = r.method;
    timings.push_back(t);
  }
  if (!json_path.empty()) {
    const json all = {{"timer_overhead_ns", overhead}, {"problems", problems}, {"timings", timings}};
    empc::write_file_atomic(json_path, all.dump(2) + "\n");
  }
  return 0;
}
