#include "io/result_json.hpp"

namespace empc::io {

nlohmann::ordered_json to_json(const explicit_::TimingReport& s) {
  return {{"samples", s.samples},
          {"median_ns", s.median_ns},
          {"p99_ns", s.p99_ns},
          {"max_ns", s.max_ns},
          {"mean_ns", s.mean_ns}};
}

nlohmann::ordered_json to_json(const explicit_::EvaluationCost& c) {
  return {{"depth", c.depth},
          {"max_halfspace_tests", c.max_halfspace_tests},
          {"max_multiply_adds", c.max_multiply_adds},
          {"law_multiply_adds", c.law_multiply_adds}};
}

nlohmann::ordered_json to_json(const explicit_::Footprint& f) {
  return {
      {"reals", f.reals}, {"indices", f.indices}, {"bytes_double", f.bytes_double()}, {"bytes_float", f.bytes_float()}};
}

}  // namespace empc::io
