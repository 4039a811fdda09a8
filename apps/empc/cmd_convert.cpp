// empc convert: a solution file in the other format (binary <-> JSON text), the same content.
#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <memory>
#include <string>

#include "command.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/solution_file.hpp"

namespace empc::cli {
namespace {

struct ConvertOptions {
  std::string input, output, format;
};

int run_convert(const ConvertOptions& o) {
  const auto format = solution_format_option(o.format, o.output);
  const explicit_::SolutionFile file = explicit_::load_solution(o.input);
  explicit_::save_solution(o.output, file, format);
  fmt::print("{}: {} regions written as {}\n", o.output, file.solution.regions.size(), explicit_::to_string(format));
  return 0;
}

const Command convert_command(42, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto o = std::make_shared<ConvertOptions>();
  sub = app.add_subcommand("convert", "Write a solution file in the other format (binary or JSON text)");
  sub->add_option("input", o->input, "Solution file to read (either format)")->required();
  sub->add_option("output", o->output, "Solution file to write")->required();
  sub->add_option("--format", o->format, "binary or json (default: json for a name ending in .json, binary otherwise)");
  return [o] { return run_convert(*o); };
});

}  // namespace
}  // namespace empc::cli
