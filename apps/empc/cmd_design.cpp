// empc design: the paper's design procedure on one spec (design::run_design), written to a folder.
// See docs/design.md.
#include <CLI/CLI.hpp>
#include <unistd.h>

#include <cstdio>
#include <memory>
#include <string>
#include <utility>

#include "command.hpp"
#include "empc/core/error.hpp"
#include "empc/design/design.hpp"

namespace empc::cli {
namespace {

struct DesignOptions {
  design::DesignSettings settings;
  std::string output;
  bool no_figures = false;
};

// DesignSettings::validate names the setting; the command names its option instead.
void validate_options(const design::DesignSettings& s) {
  try {
    s.validate();
  } catch (const Error& e) {
    const std::string what = e.what();
    for (const auto& [setting, option] :
         {std::pair{"horizons", "--horizons"}, std::pair{"timing_samples", "--timing-samples"},
          std::pair{"constraint_reference", "--constraint-reference"}}) {
      const std::string prefix = std::string(setting) + ":";
      if (what.rfind(prefix, 0) == 0) throw Error(option + what.substr(std::string(setting).size()));
    }
    throw;
  }
}

int run_design_command(DesignOptions& o) {
  design::DesignSettings& s = o.settings;
  s.output = o.output;
  s.draw_figures = !o.no_figures;
  s.step_progress = [](int k, int n, const std::string& title) {
    if (k == 0)
      std::fprintf(stderr, "[figures] %s ...\n", title.c_str());
    else
      std::fprintf(stderr, "[%d/%d] %s ...\n", k, n, title.c_str());
    std::fflush(stderr);
  };
  s.detail = [](const std::string& line) { std::fprintf(stderr, "      %s\n", line.c_str()); };
  s.solve_progress = [](int N, long regions, long pending, double seconds) {
    std::fprintf(stderr, "      N = %d: ", N);
    progress_line(regions, pending, seconds);
    if (::isatty(2)) std::fputc('\n', stderr);
  };
  validate_options(s);
  const design::DesignResult r = design::run_design(s);
  if (!r.figures.drawn && s.draw_figures)
    std::fprintf(stderr, "empc: warning: figures not drawn: %s\n", r.figures.note.c_str());
  std::fputs(r.summary_text().c_str(), stdout);
  return r.figures.failed ? 1 : 0;
}

const Command design_command(5, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<DesignOptions>();
  design::DesignSettings& s = o->settings;
  sub = app.add_subcommand("design", "Run the paper's design procedure on a spec and write a report to a folder");
  sub->add_option("spec", s.spec, "Problem spec (TOML)")->required();
  sub->add_option("-o,--output", o->output, "Folder to write (created when missing)")->required();
  sub->add_option("--horizons", s.horizons, "Explicit MPC horizons of step 6 (default: 4 5)")->delimiter(',');
  sub->add_option("--constraint-reference", s.constraint_reference,
                  "Step of step 5, large enough for the DLQR to violate a limit")
      ->capture_default_str();
  sub->add_option("--timing-samples", s.timing_samples, "Random parameters per evaluation timing (step 6)")
      ->capture_default_str();
  sub->add_flag("--no-figures", o->no_figures, "Skip drawing the PNG figures (figures.py is still written)");
  sub->add_option("--set", s.sets, "Override a spec entry: KEY=VALUE (TOML dotted key and value)");
  return [o] { return run_design_command(*o); };
});

}  // namespace
}  // namespace empc::cli
