#pragma once
// empc codegen --controller mpc: the online MPC of a spec as generated C (docs/codegen.md, "The online
// MPC"), with its measured iteration count.
#include <string>
#include <vector>

namespace empc::cli {

struct OnlineCodegenCliOptions {
  std::string spec, output, prefix, real;
  std::vector<std::string> sets;  ///< --set KEY=VALUE overrides of the spec
  int max_iterations = 1000;
  long samples = 10000;          ///< random feasible parameters for the measured iteration count
  std::string partition;         ///< a solution file of the same spec: its regions' Chebyshev centres are measured too
  bool certify = false;          ///< also certify the count (codegen::certify_iterations)
  long certify_pieces = 200000;  ///< its budget of pieces
};

/// Checks the options, condenses the spec, measures, writes the folder and prints what it wrote.
int run_online_codegen(const OnlineCodegenCliOptions& o);

}  // namespace empc::cli
