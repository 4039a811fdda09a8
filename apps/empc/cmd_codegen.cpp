// empc codegen: a self-contained C99 controller folder from a solution file (with the observer of an
// offset-free MPC next to it), or with --controller mpc the online MPC of a spec (codegen_online.hpp).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "codegen_online.hpp"
#include "command.hpp"
#include "law_options.hpp"
#include "empc/codegen/codegen.hpp"
#include "empc/codegen/observer_codegen.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"

namespace empc::cli {
namespace {

struct CodegenCliOptions {
  std::string solution, output, prefix = "empc_controller", real = "float", index = "auto", tree = "bst";
  double tolerance = -1.0;
  LawOptions law;
  std::string controller = "explicit";
  OnlineCodegenCliOptions online;
};

// The options that belong to one controller only, given for the other: misuse.
void check_controller_options(const CodegenCliOptions& o, const CLI::App& sub) {
  require(o.controller == "explicit" || o.controller == "mpc",
          fmt::format("--controller: expected explicit or mpc, got '{}'", o.controller));
  const bool online = o.controller == "mpc";
  const std::vector<std::string> explicit_only = {"--index", "--tree",     "--tolerance",  "--lattice-laws",
                                                  "--merge", "--symmetry", "--time-limit", "--max-path-tests"};
  const std::vector<std::string> online_only = {"--max-iterations", "--samples",       "--partition", "--set",
                                                "--certify",        "--certify-pieces"};
  for (const auto& name : online ? explicit_only : online_only)
    if (sub.count(name) > 0)
      throw Error(fmt::format("{} applies to --controller {}, not to --controller {}", name,
                              online ? "explicit" : "mpc", o.controller));
}

int run_codegen(const CodegenCliOptions& o) {
  codegen::CodegenSettings opt;
  opt.prefix = o.prefix;
  opt.real = codegen::parse_real_type(o.real);
  opt.index = codegen::parse_index_type(o.index);
  opt.tolerance = o.tolerance;
  opt.source = o.solution;
  require(o.tree == "bst" || o.tree == "sequential",
          fmt::format("--tree: expected bst or sequential, got '{}'", o.tree));
  check_law_options(o.law);
  const explicit_::SolutionFile file = explicit_::load_solution(o.solution);
  // An offset-free MPC's law takes the observer's estimate: its code goes next to the law's (generated
  // first, so that misuse stops before any file is written).
  std::optional<codegen::GeneratedObserver> observer;
  if (!file.observer.empty()) observer = codegen::generate_observer_c(file.observer, file.layout, opt);
  opt.parameter_names = file.solution.parameter_names;
  opt.output_names = file.output_names;
  const PreparedLaw prepared = prepare_law(file, o.solution, o.law, o.tree == "bst");
  const explicit_::ExplicitController& law = prepared.law;
  const Index regions_before = prepared.solution_regions, merged_regions = prepared.merged_regions;
  const std::string& halved = prepared.halved;
  // One account of the region counts, the same in the banner, the header and this line: the solution's
  // regions, the law made from them (merged, halved) and what its tables hold.
  std::vector<std::string> steps;
  if (o.law.merge) steps.push_back(fmt::format("merged to {}", merged_regions));
  if (!halved.empty()) steps.push_back(halved);
  opt.provenance = steps.empty()
                       ? std::string()
                       : fmt::format("made from a solution of {} regions: {}", regions_before, fmt::join(steps, "; "));
  const codegen::GeneratedCode code = codegen::generate_c(law, opt);
  codegen::write_generated(o.output, code);
  const auto& s = code.stats;
  fmt::print(
      "{}/{}.h, {}.c, CMakeLists.txt, main.c: a law of {} regions{}; in the tables {} regions ({} of the law's, {} "
      "pseudo-regions for law leaves), {} distinct laws, {} hyperplanes, tree depth {} ({} nodes, {} leaves, at most "
      "{} regions per leaf, {} lattice leaves), {} {} / {} index tables: {} bytes\n",
      o.output, code.prefix, code.prefix, s.n_law_regions, opt.provenance.empty() ? "" : " (" + opt.provenance + ")",
      s.n_regions, s.n_kept_regions, s.n_pseudo_regions, s.n_laws, s.n_hyperplanes, s.tree_depth, s.n_nodes, s.n_leaves,
      s.max_leaf_regions, s.n_lattice_regions, codegen::to_string(opt.real), "reals", codegen::to_string(opt.index),
      s.table_bytes);
  if (observer) {
    codegen::write_generated_observer(o.output, *observer);
    fmt::print(
        "{}/{}_observer.h, {}_observer.c: the observer of offset-free MPC ({} states, {} disturbances, {} measured "
        "outputs); per sample {}_observer_update, {}_observer_parameter, then {}_evaluate\n",
        o.output, code.prefix, code.prefix, observer->nx, observer->nd, observer->ny, code.prefix, code.prefix,
        code.prefix);
  }
  return 0;
}

const Command codegen_command(60, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<CodegenCliOptions>();
  sub = app.add_subcommand("codegen",
                           "Generate a C99 controller (header, source, CMakeLists.txt, main.c): the explicit law of a "
                           "solution (for an offset-free MPC also its observer), or with --controller mpc the online "
                           "MPC of a spec");
  sub->add_option("solution", o->solution, "Solution file (from empc solve); with --controller mpc the MPC spec (TOML)")
      ->required();
  sub->add_option("--controller", o->controller,
                  "explicit (the law of a solution file) or mpc (the online MPC of a spec: its QP solver in C)")
      ->capture_default_str();
  sub->add_option("-o,--output", o->output, "Folder to write (created when missing)")->required();
  sub->add_option("--prefix", o->prefix, "C prefix of functions, types and macros")->capture_default_str();
  sub->add_option("--real", o->real, "Real type: float or double")->capture_default_str();
  sub->add_option("--index", o->index,
                  "Index type of the tables: auto (the narrowest unsigned type per table), int8, int16, int32, uint8, "
                  "uint16 or uint32")
      ->capture_default_str();
  sub->add_option("--tree", o->tree, "Point location: bst (binary search tree) or sequential")->capture_default_str();
  sub->add_option("--tolerance", o->tolerance, "Half-space tolerance (default: 1e-9 double, 1e-5 float)");
  add_law_options(sub, o->law);
  sub->add_option("--max-iterations", o->online.max_iterations,
                  "mpc: the cap on the solver's working-set changes (<PREFIX>_MAX_ITERATIONS)")
      ->capture_default_str();
  sub->add_option("--samples", o->online.samples,
                  "mpc: random feasible parameters over which the iteration count is measured")
      ->capture_default_str();
  sub->add_option("--partition", o->online.partition,
                  "mpc: a solution file of the same spec; the iteration count is measured at its regions' Chebyshev "
                  "centres too");
  sub->add_option("--set", o->online.sets, "mpc: override a spec entry, KEY=VALUE (repeatable)");
  sub->add_flag("--certify", o->online.certify,
                "mpc: certify the iteration count over the parameter box (a parametric execution of the solver)");
  sub->add_option("--certify-pieces", o->online.certify_pieces, "mpc: the certificate's budget of pieces")
      ->capture_default_str();
  return [o, sub] {
    check_controller_options(*o, *sub);
    if (o->controller == "explicit") return run_codegen(*o);
    OnlineCodegenCliOptions online = o->online;
    online.spec = o->solution;
    online.output = o->output;
    online.prefix = o->prefix;
    online.real = o->real;
    return run_online_codegen(online);
  };
});

}  // namespace
}  // namespace empc::cli
