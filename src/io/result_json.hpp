#pragma once
// The JSON of the explicit law's result types, written the same way by every front end (empc bench,
// empc design, the benchmarks; internal: the public headers do not expose nlohmann).
#include <nlohmann/json.hpp>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/timing.hpp"

namespace empc::io {

/// samples, median_ns, p99_ns, max_ns, mean_ns.
nlohmann::ordered_json to_json(const explicit_::TimingReport& s);
/// depth, max_halfspace_tests, max_multiply_adds, law_multiply_adds.
nlohmann::ordered_json to_json(const explicit_::EvaluationCost& c);
/// reals, indices, bytes_double, bytes_float.
nlohmann::ordered_json to_json(const explicit_::Footprint& f);

}  // namespace empc::io
