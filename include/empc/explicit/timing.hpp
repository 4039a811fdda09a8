#pragma once
// Helpers shared by the explicit-law benchmark and `empc bench`: per-call timing statistics and the
// box that random parameters of a solution are drawn from.
#include <algorithm>
#include <chrono>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {

/// Median, 99th percentile and maximum of per-call times [ns] (the timer's own cost included).
struct TimingReport {
  long samples = 0;
  double median_ns = 0, p99_ns = 0, max_ns = 0, mean_ns = 0;
};

/// Statistics of `ns` (sorted in place).
TimingReport summarize_ns(std::vector<double>& ns);

/// Median cost of two back-to-back steady_clock reads [ns]: included in every per-call figure.
double timer_overhead_ns(int samples = 20000);

/// Times `call(k)` for k = 0 .. calls-1, one steady_clock pair per call; `passes` repetitions after one
/// warm-up pass.
template <class Call>
TimingReport time_calls(long calls, int passes, Call&& call) {
  std::vector<double> ns;
  ns.reserve(static_cast<std::size_t>(calls * passes));
  for (long k = 0; k < calls; ++k) call(k);
  for (int p = 0; p < passes; ++p)
    for (long k = 0; k < calls; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      call(k);
      const auto t1 = std::chrono::steady_clock::now();
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
    }
  return summarize_ns(ns);
}

/// A parameter that walks one of the costliest paths of the controller's tree: it reaches a law leaf
/// whose tests on the path plus checks are the most, and lies in the feasible set, so the evaluation
/// makes every one of those tests (the tree's stated worst case, tree_cost(), when it is the
/// costliest leaf).
struct WorstPath {
  Vector theta;
  long tests = 0;  ///< half-space tests the evaluation of theta makes
};

/// Points on the `count` costliest root-to-leaf paths of the installed tree (law leaves only; each the
/// Chebyshev centre of the leaf's cell cut by its checks), costliest first. Empty without a tree or
/// law leaves. Offline (LPs).
std::vector<WorstPath> costliest_paths(const ExplicitController& law, int count);

/// The tree timed on its costliest paths (evaluate_tree). `warm`: each point evaluated `calls` times
/// in a row, caches and branch predictors trained on it (the path's own cost); its statistics are
/// over the per-point medians (samples = points). `cold`: `calls` calls over the points in turn,
/// each after one of the `disturb` parameters (evaluated untimed), as a stream of unrelated
/// parameters would leave caches and predictors; per-call statistics. Both include the timer's cost.
struct WorstPathTiming {
  long tests = 0;  ///< half-space tests of the costliest path found
  int paths = 0;   ///< paths timed
  TimingReport warm, cold;
};
WorstPathTiming time_worst_paths(const ExplicitController& law, const std::vector<Vector>& disturb, int paths = 16,
                                 long calls = 2000);

/// Box to sample parameters of `solution` from: its region of interest, with every unbounded
/// coordinate replaced by the extent of the regions (exact, by LP over each region).
void sampling_box(const mpqp::ExplicitSolution& solution, Vector& lo, Vector& hi);

}  // namespace empc::explicit_
