// empc verify: check a solution file against its QP by independent online solves.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "command.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/verify.hpp"
#include "empc/io/mpqp_json.hpp"
#include "empc/io/spec.hpp"
#include "empc/mpc/fingerprint.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/enumerate.hpp"

namespace empc::cli {
namespace {

using json = nlohmann::ordered_json;

struct VerifyOptions {
  std::string solution, problem;
  long samples = 10000;
  long facets = 1000;
  unsigned seed = 1;
  bool json = false;
  bool centres = false;
  bool enumerate = false;
  double enumerate_limit = 60.0;
  int threads = 0;
  std::vector<std::string> sets;
};

json counts_json(const explicit_::VerifyCounts& c) {
  return json{{"checked", c.checked},
              {"feasible", c.feasible},
              {"infeasible", c.infeasible},
              {"near_boundary", c.near_boundary},
              {"holes", c.holes},
              {"extra", c.extra},
              {"wrong", c.wrong},
              {"answered_near_boundary", c.answered_near_boundary},
              {"judged_near_boundary", c.judged_near_boundary},
              {"answered_within_tolerance", c.answered_within_tolerance}};
}

std::string counts_line(const char* what, const explicit_::VerifyCounts& c) {
  return fmt::format(
      "  {:<8} {:>8} checked: {} feasible, {} infeasible, {} within the boundary band{}; holes {}, "
      "extra {}, wrong {}{}\n",
      what, c.checked, c.feasible, c.infeasible, c.near_boundary,
      c.judged_near_boundary > 0 ? fmt::format(" ({} of them judged by their optimum)", c.judged_near_boundary) : "",
      c.holes, c.extra, c.wrong,
      c.answered_within_tolerance > 0
          ? fmt::format(" ({} infeasible answered within the point location's tolerance)", c.answered_within_tolerance)
          : "");
}

int run_verify(const VerifyOptions& o) {
  const explicit_::SolutionFile file = explicit_::load_solution(o.solution);
  std::string problem_path = o.problem;
  if (problem_path.empty()) {
    problem_path = file.source;
    if (problem_path.empty() || !std::filesystem::exists(problem_path))
      throw InputError(o.solution, "source",
                       fmt::format("the problem it was made from ('{}') is not there: give PROBLEM", file.source));
  }
  mpc::ParametricQp qp;
  std::vector<mpc::FingerprintPart> current;  // the problem's parts, of the kind the file records
  if (problem_path.ends_with(".json")) {
    if (!o.sets.empty()) throw Error("--set applies to TOML specs, not to mpQP files");
    qp = io::read_mpqp_json(problem_path);
    if (file.kind == "mpqp") current = mpc::fingerprint(qp);
  } else {
    const io::Spec spec = io::load_spec(problem_path, o.sets);
    qp = mpc::condense(spec.mpc).qp;
    if (file.kind == "mpc") current = mpc::fingerprint(spec.mpc);
  }
  // A solution checked against another problem than its own would fail for that reason alone.
  if (!file.problem.empty() && !current.empty())
    if (const std::string key = mpc::first_difference(file.problem, current); !key.empty())
      throw InputError(problem_path, key,
                       fmt::format("differs from the problem the solution {} was made for", o.solution));
  const auto& sol = file.solution;
  if (qp.n() != sol.n || qp.m() != sol.m || qp.p() != sol.p)
    throw InputError(problem_path, "",
                     fmt::format("its QP has n = {}, m = {}, p = {}, the solution {} has n = {}, m = {}, p = {}",
                                 qp.n(), qp.m(), qp.p(), o.solution, sol.n, sol.m, sol.p));

  explicit_::VerifySettings vs;
  vs.samples = o.samples;
  vs.facets = o.facets;
  vs.seed = o.seed;
  vs.centres = o.centres;
  vs.threads = o.threads;
  mpqp::Enumeration en;
  mpqp::ActiveSetComparison sets;
  if (o.enumerate) {
    mpqp::EnumerationSettings es;
    es.time_limit = o.enumerate_limit;
    en = mpqp::enumerate_regions(qp, es);
    for (const auto& r : en.regions) vs.points.push_back(r.center);
    std::vector<std::vector<int>> active;
    for (const auto& r : sol.regions) active.push_back(r.active_set);
    sets = mpqp::compare_active_sets(active, en);
  }
  bool shown = false;
  vs.progress = [&](long done, long total, double s) {
    shown = true;
    std::fprintf(stderr, "%sverify: %ld of %ld parameters, %.1f s%s", ::isatty(2) ? "\r" : "", done, total, s,
                 ::isatty(2) ? "" : "\n");
    std::fflush(stderr);
  };
  const explicit_::VerifyReport rep = explicit_::verify_solution(qp, sol, vs);
  if (shown && ::isatty(2)) std::fputc('\n', stderr);

  const bool complete_solution = mpqp::complete(sol.status);
  if (o.json) {
    json fails = json::array();
    for (const auto& f : rep.failures)
      fails.push_back({{"kind", f.kind},
                       {"where", f.where},
                       {"index", f.index},
                       {"theta", std::vector<double>(f.theta.data(), f.theta.data() + f.theta.size())},
                       {"margin", f.margin},
                       {"error", f.error},
                       {"region", f.region}});
    json j{{"solution", o.solution},
           {"problem", problem_path},
           {"status", std::string(mpqp::to_string(sol.status))},
           {"regions", sol.regions.size()},
           {"passed", rep.passed()},
           {"vacuous", rep.vacuous},
           {"samples", counts_json(rep.samples)},
           {"centres", counts_json(rep.centres)},
           {"points", counts_json(rep.points)},
           {"facets", counts_json(rep.facets)},
           {"max_error", rep.max_error},
           {"reference_disagreements", rep.reference_disagreements},
           {"reference_failures", rep.reference_failures},
           {"max_reference_gap", rep.max_reference_gap},
           {"seed", o.seed},
           {"seconds", rep.seconds},
           {"failures", fails}};
    if (o.enumerate)
      j["enumeration"] = {{"complete", en.complete},
                          {"regions", en.regions.size()},
                          {"sets_examined", en.sets_examined},
                          {"active_sets_in_both", sets.both},
                          {"active_sets_only_in_solution", sets.only_solution},
                          {"active_sets_only_in_enumeration", sets.only_enumeration},
                          {"seconds", en.seconds}};
    std::cout << j.dump(2) << "\n";
  } else {
    fmt::print("{}: {} ({} regions, status {})\n", o.solution, rep.passed() ? "passed" : "FAILED", sol.regions.size(),
               mpqp::to_string(sol.status));
    fmt::print("{}", counts_line("samples", rep.samples));
    if (o.facets > 0)
      fmt::print("{}  (both sides of the facets met by {} rays from region centres, at 5e-10 to 1e-6)\n",
                 counts_line("facets", rep.facets), o.facets);
    if (o.centres) fmt::print("{}", counts_line("centres", rep.centres));
    if (o.enumerate) {
      fmt::print("{}  (the Chebyshev centres of the {} regions of an exhaustive enumeration, {}, {:.1f} s)\n",
                 counts_line("points", rep.points), en.regions.size(), en.complete ? "complete" : "INCOMPLETE",
                 en.seconds);
      fmt::print("  active sets: {} in both, {} only in the solution, {} only in the enumeration{}\n", sets.both,
                 sets.only_solution, sets.only_enumeration,
                 sets.only_solution + sets.only_enumeration == 0 ? ""
                 : en.complete                                   ? " (the points above check the enumeration's regions)"
                                                                 : " (the enumeration stopped early)");
    }
    if (rep.vacuous)
      fmt::print(
          "  nothing was checked: no parameter was strictly feasible, and {} lay within {:.0e} of the "
          "feasible set's boundary with no optimum found to judge the law by\n",
          rep.samples.near_boundary + rep.centres.near_boundary + rep.points.near_boundary, vs.boundary);
    fmt::print("  largest law error {:.3g} (relative; tolerance {:.0e})\n", rep.max_error, vs.tolerance);
    fmt::print("  reference solvers: {} disagreements (largest gap {:.3g}), {} failures\n", rep.reference_disagreements,
               rep.max_reference_gap, rep.reference_failures);
    for (const auto& f : rep.failures)
      fmt::print("  {} at {} {}: theta = [{}], margin {:.3g}, region {}{}\n", f.kind, f.where, f.index,
                 fmt::join(std::vector<double>(f.theta.data(), f.theta.data() + f.theta.size()), ", "), f.margin,
                 f.region, f.kind == "wrong" ? fmt::format(", error {:.3g}", f.error) : "");
    fmt::print("  {:.1f} s\n", rep.seconds);
  }
  if (!complete_solution)
    fmt::print(stderr, "empc: {}: the solution is incomplete (status {}): holes are expected\n", o.solution,
               mpqp::to_string(sol.status));
  return rep.passed() ? 0 : 1;
}

const Command verify_command(45, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<VerifyOptions>();
  sub = app.add_subcommand("verify",
                           "Check a solution against its QP at random parameters by independent online solves; "
                           "exit status 1 on a hole, an extra region or a wrong law");
  sub->add_option("solution", o->solution, "Solution file")->required();
  sub->add_option("problem", o->problem,
                  "The spec (TOML) or mpQP file (JSON) it was made from (default: the source the solution names)");
  sub->add_option("--samples", o->samples, "Random parameters in the region of interest")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--facets", o->facets,
                  "Facet probes: parameters on both sides of the facets met by this many rays from region centres")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--seed", o->seed, "Seed of the samples and facet probes");
  sub->add_flag("--centres", o->centres, "Also check every region's Chebyshev centre");
  sub->add_flag("--enumerate", o->enumerate,
                "Also check the Chebyshev centres of the regions of an exhaustive enumeration of the active sets");
  sub->add_option("--enumerate-limit", o->enumerate_limit, "Seconds for the enumeration (it says when it stopped)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--threads", o->threads, "Worker threads (0: one per hardware thread); the report is the same")
      ->check(CLI::Range(0, 64));
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->add_option("--set", o->sets, "Override a spec entry: KEY=VALUE");
  return [o] { return run_verify(*o); };
});

}  // namespace
}  // namespace empc::cli
