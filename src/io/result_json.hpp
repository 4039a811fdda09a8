#pragma once
// The JSON of the result types, written the same way by every front end (empc bench, empc run,
// empc simulate, empc design, the benchmarks; internal: the public headers do not expose nlohmann).
#include <nlohmann/json.hpp>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/timing.hpp"
#include "empc/sim/closed_loop.hpp"

namespace empc::io {

/// samples, median_ns, p99_ns, max_ns, mean_ns.
nlohmann::ordered_json to_json(const explicit_::TimingReport& s);
/// depth, max_halfspace_tests, max_multiply_adds, law_multiply_adds.
nlohmann::ordered_json to_json(const explicit_::EvaluationCost& c);
/// reals, indices, bytes_double, bytes_float.
nlohmann::ordered_json to_json(const explicit_::Footprint& f);
/// The closed-loop metrics, each limit's counts, and `failed` (non-finite values as null).
nlohmann::ordered_json to_json(const sim::Metrics& m);

}  // namespace empc::io
