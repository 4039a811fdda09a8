#pragma once
// Subcommands register themselves: each apps/empc/cmd_<name>.cpp defines one static
// `Command` object whose `setup` adds a CLI11 subcommand and returns the function that runs it.
// main() sets every registered command up, parses, and runs the chosen one; an empc::Error becomes
// "empc: error: ..." with exit status 2.
#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"

namespace empc::cli {

inline constexpr int kMisuse = 2;

using Runner = std::function<int()>;
/// Adds the subcommand to `app`; the returned runner is called when it was chosen.
using Setup = std::function<Runner(CLI::App& app, CLI::App*& sub)>;

struct Command {
  Command(int order, Setup setup);
};

struct Registered {
  int order;
  Setup setup;
};
std::vector<Registered>& registry();

/// The solution format of `--format TEXT` ("binary" or "json"), or the one the output's name asks for
/// when TEXT is empty; empc::Error naming the option otherwise.
inline explicit_::SolutionFormat solution_format_option(const std::string& text, const std::string& output) {
  if (text.empty()) return explicit_::solution_format_for(output);
  if (text != "json" && text != "binary") throw Error("--format: expected binary or json, got '" + text + "'");
  return explicit_::parse_solution_format(text);
}

/// The number in an option's text; empc::Error naming the option when it is not a finite number.
double parse_number(const std::string& option, const std::string& text);
/// The same, and positive (`unit` names it in the message).
double parse_positive(const std::string& option, const std::string& text, const char* unit);

/// Writes a progress line for long mpQP solves on stderr (rewritten in place on a terminal).
void progress_line(long regions, long pending, double seconds);
/// The same for long search-tree builds; `done` is the share of the tree finished (TreeSettings::progress),
/// from which the line estimates the time left.
void tree_progress_line(long nodes, long leaves, long pending, double seconds, double done);
/// The box tree's progress line (BoxTreeSettings::progress): the regions boxed, with an estimate of the time left.
void box_progress_line(long boxed, long regions, double seconds);

/// --symmetry auto|on|off (empc codegen, empc bench): replaces `law` by its point-symmetric half
/// (explicit_::symmetric_half) when the mode is auto or on and the law allows it, and returns what it
/// did ("" when it kept the whole law). Throws empc::Error for an unknown mode, and an InputError
/// naming `path` and --symmetry when the mode is on and the law cannot be halved.
std::string apply_symmetry_option(const std::string& mode, const std::string& path, explicit_::ExplicitController& law);

}  // namespace empc::cli
