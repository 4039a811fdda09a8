// empc: the command-line front end. Every command only calls the library; misuse (bad spec,
// options or files) prints "empc: error: FILE: KEY: REASON" and exits with status 2.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <new>
#include <string>

#include "command.hpp"
#include "empc/core/error.hpp"
#include "empc/core/version.hpp"

namespace empc::cli {

std::vector<Registered>& registry() {
  static std::vector<Registered> commands;
  return commands;
}

Command::Command(int order, Setup setup) { registry().push_back({order, std::move(setup)}); }

void progress_line(long regions, long pending, double seconds) {
  const bool tty = ::isatty(2) != 0;
  std::fprintf(stderr, "%ssolve: %ld regions, %ld candidates left, %.0f regions/s, %.1f s%s", tty ? "\r" : "", regions,
               pending, seconds > 0 ? static_cast<double>(regions) / seconds : 0.0, seconds, tty ? "" : "\n");
  std::fflush(stderr);
}

void tree_progress_line(long nodes, long leaves, long pending, double seconds, double done) {
  const bool tty = ::isatty(2) != 0;
  // The leaves' share 2^-depth: an even tree's share of the work; the estimate is rough for an uneven one.
  const std::string eta =
      done > 0 && done < 1 ? fmt::format(", about {:.0f} s left", seconds * (1 - done) / done) : std::string();
  std::fprintf(stderr, "%stree: %ld nodes, %ld leaves, %ld %s left, %.1f %% done%s, %.1f s%s", tty ? "\r" : "", nodes,
               leaves, pending, pending == 1 ? "subtree" : "subtrees", 100 * done, eta.c_str(), seconds,
               tty ? "" : "\n");
  std::fflush(stderr);
}

void box_progress_line(long boxed, long regions, double seconds) {
  const bool tty = ::isatty(2) != 0;
  const double done = regions > 0 ? static_cast<double>(boxed) / static_cast<double>(regions) : 1.0;
  const std::string eta =
      done > 0 && done < 1 ? fmt::format(", about {:.0f} s left", seconds * (1 - done) / done) : std::string();
  std::fprintf(stderr, "%sbox tree: %ld of %ld regions boxed, %.1f %% done%s, %.1f s%s", tty ? "\r" : "", boxed,
               regions, 100 * done, eta.c_str(), seconds, tty ? "" : "\n");
  std::fflush(stderr);
}

}  // namespace empc::cli

int main(int argc, char** argv) {
  using namespace empc::cli;
  CLI::App app{"empc: explicit model predictive control"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "empc " + std::string(empc::kVersion));
  auto& commands = registry();
  std::sort(commands.begin(), commands.end(), [](const auto& a, const auto& b) { return a.order < b.order; });
  std::vector<std::pair<CLI::App*, Runner>> subs;
  for (auto& c : commands) {
    CLI::App* sub = nullptr;
    Runner run = c.setup(app, sub);
    subs.emplace_back(sub, std::move(run));
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    // One line, as every other misuse: the option and the reason.
    std::fprintf(stderr, "empc: error: %s (see --help)\n", e.what());
    return kMisuse;
  }
  try {
    for (auto& [sub, run] : subs)
      if (sub && *sub) return run();
  } catch (const empc::Error& e) {
    std::fprintf(stderr, "empc: error: %s\n", e.what());
    return kMisuse;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "empc: error: out of memory\n");
    return 1;
  }
  return 0;
}
