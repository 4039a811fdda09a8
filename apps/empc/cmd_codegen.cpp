// empc codegen: a self-contained C99 controller folder from a solution file (with the observer of an
// offset-free MPC next to it).
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <unistd.h>

#include "command.hpp"
#include "empc/codegen/codegen.hpp"
#include "empc/codegen/observer_codegen.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/merge.hpp"
#include "empc/explicit/solution_file.hpp"

namespace empc::cli {
namespace {

struct CodegenCliOptions {
  std::string solution, output, prefix = "empc_controller", real = "float", index = "auto", tree = "bst",
                                symmetry = "auto";
  double tolerance = -1.0;
  int max_path_tests = explicit_::TreeSettings{}.max_path_tests;
  int lattice_laws = explicit_::TreeSettings{}.max_lattice_laws;
  bool merge = false;
};

int run_codegen(const CodegenCliOptions& o) {
  codegen::CodegenSettings opt;
  opt.prefix = o.prefix;
  opt.real = codegen::parse_real_type(o.real);
  opt.index = codegen::parse_index_type(o.index);
  opt.tolerance = o.tolerance;
  opt.source = o.solution;
  require(o.tree == "bst" || o.tree == "sequential",
          fmt::format("--tree: expected bst or sequential, got '{}'", o.tree));
  require(o.lattice_laws >= 1 && o.lattice_laws <= explicit_::SearchTree::kMaxLatticeLaws,
          fmt::format("--lattice-laws: expected 1 (off) to {}, got {}", explicit_::SearchTree::kMaxLatticeLaws,
                      o.lattice_laws));
  require(o.max_path_tests >= 0,
          fmt::format("--max-path-tests: expected 0 (off) or a positive count, got {}", o.max_path_tests));
  const explicit_::SolutionFile file = explicit_::load_solution(o.solution);
  // An offset-free MPC's law takes the observer's estimate: its code goes next to the law's (generated
  // first, so that misuse stops before any file is written).
  std::optional<codegen::GeneratedObserver> observer;
  if (!file.observer.empty()) observer = codegen::generate_observer_c(file.observer, file.layout, opt);
  opt.parameter_names = file.solution.parameter_names;
  opt.output_names = file.output_names;
  explicit_::ExplicitController law(file.solution, file.n_output);
  explicit_::install_mpc_limits(file, law);  // exact clamps: smaller trees
  const Index regions_before = law.n_regions();
  if (o.merge) {
    explicit_::MergeSettings ms;
    if (file.u_min.size() == law.n_output() && file.u_max.size() == law.n_output() && file.u_min.allFinite() &&
        file.u_max.allFinite()) {
      ms.clip = true;
      ms.out_min = file.u_min;
      ms.out_max = file.u_max;
    }
    law = explicit_::merge_regions(law, ms);
  }
  const Index merged_regions = law.n_regions();
  // Point symmetry (an odd law): store one half, mirror theta online.
  const std::string halved = apply_symmetry_option(o.symmetry, o.solution, law);
  bool tree_progress = false;
  explicit_::TreeSettings tree_settings;
  tree_settings.max_path_tests = o.max_path_tests;
  tree_settings.max_lattice_laws = o.lattice_laws;
  tree_settings.progress = [&](long n, long l, long pending, double t) {
    tree_progress = true;
    tree_progress_line(n, l, pending, t);
  };
  if (o.tree == "bst") explicit_::install_search_tree(law, tree_settings);
  if (tree_progress && ::isatty(2)) std::fputc('\n', stderr);
  // One account of the region counts, the same in the banner, the header and this line: the solution's
  // regions, the law made from them (merged, halved) and what its tables hold.
  std::vector<std::string> steps;
  if (o.merge) steps.push_back(fmt::format("merged to {}", merged_regions));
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
                           "Generate a C99 controller (header, source, CMakeLists.txt, main.c; for an offset-free MPC "
                           "also its observer)");
  sub->add_option("solution", o->solution, "Solution file (from empc solve)")->required();
  sub->add_option("-o,--output", o->output, "Folder to write (created when missing)")->required();
  sub->add_option("--prefix", o->prefix, "C prefix of functions, types and macros")->capture_default_str();
  sub->add_option("--real", o->real, "Real type: float or double")->capture_default_str();
  sub->add_option("--index", o->index,
                  "Index type of the tables: auto (the narrowest unsigned type per table), int8, int16, int32, uint8, "
                  "uint16 or uint32")
      ->capture_default_str();
  sub->add_option("--tree", o->tree, "Point location: bst (binary search tree) or sequential")->capture_default_str();
  sub->add_option("--tolerance", o->tolerance, "Half-space tolerance (default: 1e-9 double, 1e-5 float)");
  sub->add_option("--lattice-laws", o->lattice_laws,
                  "Tree leaves that stand for a subtree as a max-min of at most this many laws (one output; 1: "
                  "off, at most 16)")
      ->capture_default_str();
  sub->add_option("--max-path-tests", o->max_path_tests,
                  "Split the checks of tree leaves whose path makes more half-space tests than this (0: off)")
      ->capture_default_str();
  sub->add_flag("--merge", o->merge, "Merge regions with equal (clamped) laws first");
  sub->add_option("--symmetry", o->symmetry,
                  "Point symmetry u(-theta) = -u(theta): auto (store one half when the law has it), on (required), "
                  "off")
      ->capture_default_str();
  return [o] { return run_codegen(*o); };
});

}  // namespace
}  // namespace empc::cli
