// empc eval: evaluate a solution on parameter vectors read from stdin.
#include <CLI/CLI.hpp>
#include <fmt/format.h>
#include <fmt/ranges.h>

#include <cmath>
#include <algorithm>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "command.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/solution_view.hpp"

namespace empc::cli {
namespace {

// The law of a solution file: a binary file is evaluated in place (mapped, only the parts an
// evaluation needs are read), a JSON file is loaded whole.
class Law {
public:
  explicit Law(const std::string& path) {
    if (explicit_::is_binary_solution(first_bytes(path))) {
      view_.emplace(path);
    } else {
      file_ = explicit_::load_solution(path);
      law_.emplace(file_.solution, file_.n_output);
    }
  }
  const explicit_::SolutionFile& file() const { return view_ ? view_->metadata() : file_; }
  Index n_parameter() const { return file().solution.p; }
  Index n_output() const { return file().n_output; }
  explicit_::EvalStatus evaluate(const double* theta, double* out) const {
    return view_ ? view_->evaluate(theta, out) : law_->evaluate(theta, out);
  }

private:
  static std::string first_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::string head(8, '\0');
    in.read(head.data(), 8);
    head.resize(static_cast<std::size_t>(std::max<std::streamsize>(in.gcount(), 0)));
    return head;
  }
  std::optional<explicit_::SolutionView> view_;
  explicit_::SolutionFile file_;
  std::optional<explicit_::ExplicitController> law_;
};

int run_eval(const std::string& path, bool list_parameters) {
  const Law law(path);
  const explicit_::SolutionFile& file = law.file();
  const Index p = law.n_parameter();
  if (list_parameters) {
    for (Index j = 0; j < p; ++j)
      std::cout << (j < static_cast<Index>(file.solution.parameter_names.size()) ? file.solution.parameter_names[j]
                                                                                 : fmt::format("theta{}", j + 1))
                << "\n";
    return 0;
  }
  std::string line;
  std::vector<double> theta;
  Vector out(law.n_output());
  long lineno = 0;
  while (std::getline(std::cin, line)) {
    ++lineno;
    for (char& c : line)
      if (c == ',' || c == ';' || c == '\t') c = ' ';
    theta.clear();
    const char* s = line.c_str();
    while (*s) {
      while (*s == ' ' || *s == '\r') ++s;
      if (!*s) break;
      char* end = nullptr;
      const double v = std::strtod(s, &end);
      if (end == s)
        throw InputError("<stdin>", fmt::format("line {}", lineno), "not a number: '" + std::string(s) + "'");
      if (!std::isfinite(v)) throw InputError("<stdin>", fmt::format("line {}", lineno), "values must be finite");
      theta.push_back(v);
      s = end;
    }
    if (theta.empty()) continue;
    if (static_cast<Index>(theta.size()) != p)
      throw InputError("<stdin>", fmt::format("line {}", lineno),
                       fmt::format("expected {} values ({}), got {}", p, fmt::join(file.solution.parameter_names, ", "),
                                   theta.size()));
    if (law.evaluate(theta.data(), out.data()) == explicit_::EvalStatus::outside) {
      std::cout << "infeasible\n";
      continue;
    }
    for (Index i = 0; i < out.size(); ++i) std::cout << (i ? "," : "") << format_double(out(i));
    std::cout << "\n";
  }
  return 0;
}

const Command eval_command(40, [](CLI::App& app, CLI::App*& sub) -> Runner {
  auto path = std::make_shared<std::string>();
  auto list = std::make_shared<bool>(false);
  sub = app.add_subcommand("eval", "Evaluate a solution on parameter vectors read from stdin");
  sub->add_option("solution", *path, "Solution file (binary or JSON, as written by solve or design)")->required();
  sub->add_flag("--parameters", *list, "Print the solution's parameter names, one per line in input order, and exit");
  sub->footer(
      "Input (stdin): one parameter vector per line, its values separated by spaces, commas, semicolons or\n"
      "tabs, in the order of the solution's parameters (--parameters lists them). For an MPC spec the order\n"
      "is the states, then u_prev (the previous input, when du is limited), then the reference r; e.g. for\n"
      "the flexible joint: theta alpha dtheta dalpha u_prev r. Blank lines are skipped.\n"
      "Output (stdout): one line per vector, the law's inputs u0.. separated by commas, or 'infeasible' where\n"
      "no region holds the vector. A malformed line stops with 'empc: error: <stdin>: line N: ...', exit 2.\n");
  return [path, list] { return run_eval(*path, *list); };
});

}  // namespace
}  // namespace empc::cli
