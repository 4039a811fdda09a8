// empc certify: recursive feasibility of an explicit MPC law on its nominal model.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "closed_loop_setup.hpp"
#include "command.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/certify.hpp"
#include "empc/io/spec.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::cli {
namespace {

using json = nlohmann::ordered_json;

struct CertifyOptions {
  std::string input, solution;
  bool json = false;
  std::vector<std::string> sets;
};

std::vector<double> values(const Vector& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

int run_certify(const CertifyOptions& o) {
  // A spec (solved now, or with --solution), or a solution file whose source spec is there.
  std::string spec_path = o.input, solution_path = o.solution;
  if (!o.input.ends_with(".toml")) {
    if (!o.solution.empty()) throw Error("--solution applies when the input is a spec");
    solution_path = o.input;
    spec_path = explicit_::load_solution(o.input).source;
    if (spec_path.empty() || !std::filesystem::exists(spec_path))
      throw InputError(
          o.input, "source",
          fmt::format("the spec it was made from ('{}') is not there: pass the spec and --solution", spec_path));
  }
  const io::Spec spec = io::load_spec(spec_path, o.sets);
  const explicit_::SolutionFile file = explicit_solution(spec, solution_path);  // (checks it is the spec's law)
  const mpc::CondensedMpc cm = mpc::condense(spec.mpc);
  explicit_::CertifySettings settings;
  settings.qp = &cm.qp;  // the domain's boundary rows checked against the QP's feasible set
  const explicit_::CertifyReport rep = explicit_::certify(file, spec.discrete, settings);
  const auto& names = file.solution.parameter_names;
  if (o.json) {
    json listed = json::array();
    for (const auto& l : rep.listed)
      listed.push_back({{"region", l.region},
                        {"excess", l.excess},
                        {"boundary_row", l.boundary_row},
                        {"region_of_interest", l.region_of_interest},
                        {"witness", values(l.witness)},
                        {"successor", values(l.successor)}});
    json j{{"spec", spec_path},
           {"regions", rep.regions},
           {"certified", rep.certified},
           {"feasible_set_invariant", rep.feasible_set_invariant},
           {"boundary_rows", rep.boundary_rows},
           {"leaving_regions", rep.leaving},
           {"leaving_region_of_interest_only", rep.leaving_roi_only},
           {"leaving_share", rep.leaving_share},
           {"leaving_parameter_share", rep.leaving_parameter_share},
           {"samples_in_domain", rep.samples_in_domain},
           {"parameter_names", names},
           {"listed", listed},
           {"lps", rep.lps},
           {"seconds", rep.seconds}};
    std::cout << j.dump(2) << "\n";
  } else if (rep.certified) {
    fmt::print(
        "certified: from every one of the {} regions the next step stays in the law's domain ({} boundary "
        "rows, {} LPs, {:.2f} s)\n",
        rep.regions, rep.boundary_rows, rep.lps, rep.seconds);
  } else {
    fmt::print(
        "NOT certified: from {} of the {} regions the next step can leave the law's domain ({} of them only "
        "through the region of interest's bounds); they cover about {:.1f} % of it, and from {:.1f} % of its "
        "parameters the next step does leave ({} random parameters in the domain); {} boundary rows, {:.2f} s\n",
        rep.leaving, rep.regions, rep.leaving_roi_only, 100.0 * rep.leaving_share, 100.0 * rep.leaving_parameter_share,
        rep.samples_in_domain, rep.boundary_rows, rep.seconds);
    if (rep.feasible_set_invariant)
      fmt::print(
          "  every one of them leaves only through the region of interest's bounds: from the whole domain the "
          "next step stays feasible (the MPC is recursively feasible there), but it can leave the box the "
          "explicit law covers (widen mpc.region, or bound those states in the problem)\n");
    fmt::print("  parameters: [{}]\n", fmt::join(names, ", "));
    for (const auto& l : rep.listed)
      fmt::print("  region {}: leaves {} by {:.3g}, e.g. from [{:.4g}] to [{:.4g}]\n", l.region,
                 l.region_of_interest ? "the region of interest" : "the feasible set", l.excess,
                 fmt::join(values(l.witness), ", "), fmt::join(values(l.successor), ", "));
  }
  return rep.certified ? 0 : 1;
}

const Command certify_command(47, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<CertifyOptions>();
  sub = app.add_subcommand("certify",
                           "Recursive feasibility on the nominal model: does every region's next step stay in the "
                           "law's domain? Exit status 1 when not");
  sub->add_option("input", o->input,
                  "Spec (TOML; solved now unless --solution) or solution file (its spec must be there)")
      ->required();
  sub->add_option("--solution", o->solution, "Solution file of the spec (checked to be the spec's law)");
  sub->add_flag("--json", o->json, "Print one JSON object on stdout");
  sub->add_option("--set", o->sets, "Override a spec entry: KEY=VALUE");
  return [o] { return run_certify(*o); };
});

}  // namespace
}  // namespace empc::cli
