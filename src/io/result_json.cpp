#include "io/result_json.hpp"

#include <cmath>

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

nlohmann::ordered_json to_json(const sim::Metrics& m) {
  using json = nlohmann::ordered_json;
  auto num = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  json limits = json::array();
  for (const auto& l : m.limits)
    limits.push_back({{"name", l.name},
                      {"kind", l.kind},
                      {"soft", l.soft},
                      {"lower", num(l.lower)},
                      {"upper", num(l.upper)},
                      {"count", l.count},
                      {"max_excess", l.max_excess},
                      {"first_time", num(l.first_time)}});
  return json{{"rise_time", num(m.rise_time)},
              {"settling_time", num(m.settling_time)},
              {"overshoot_percent", m.overshoot_percent},
              {"peak_abs_alpha", m.peak_abs_alpha},
              {"max_abs_u", m.max_abs_u},
              {"max_abs_du", m.max_abs_du},
              {"constraint_violations", m.constraint_violations},
              {"max_violation", m.max_violation},
              {"first_violation_time", num(m.first_violation_time)},
              {"soft_violations", m.soft_violations},
              {"max_soft_violation", m.max_soft_violation},
              {"limits", limits},
              {"tracking_rms", m.tracking_rms},
              {"controller_failures", m.controller_failures},
              {"first_failure_time", num(m.first_failure_time)},
              {"failed", m.failed()}};
}

}  // namespace empc::io
