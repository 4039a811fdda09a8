// The summary lines of a design run (what `empc design` prints), from the numbers of its summary.
#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>

#include "empc/design/design.hpp"

namespace empc::design {

using json = nlohmann::ordered_json;

namespace {

template <typename... Args>
void append(std::string& out, fmt::format_string<Args...> f, Args&&... args) {
  fmt::format_to(std::back_inserter(out), f, std::forward<Args>(args)...);
}

}  // namespace

std::string DesignResult::summary_text() const {
  const json s = json::parse(summary_json);
  std::string out;
  const std::string name = s["name"].get<std::string>();
  append(out, "design of {} ({}), dt = {} s, written to {}\n", name.empty() ? "(unnamed)" : name,
         s["spec"].get<std::string>(), s["dt"].get<double>(), folder.string());
  for (const auto& c : s["dlqr"]["cases"]) {
    const json& rise = c["metrics"]["rise_time"];
    append(out, "  DLQR {}: overshoot {:.2f} %, rise {} s\n", c["label"].get<std::string>(),
           c["metrics"]["overshoot_percent"].get<double>(),
           rise.is_null() ? std::string("-") : fmt::format("{:.3g}", rise.get<double>()));
  }
  const auto& h = s["horizon"]["cases"];
  if (!h.empty())
    append(out, "  unconstrained MPC (P = Q) gain distance to DLQR: N = 1 {:.3g}, N = 10 {:.3g}\n",
           h.front()["gain_distance"].get<double>(), h.back()["gain_distance"].get<double>());
  const auto& con = s["constraints"];
  if (!con["selected"].is_null()) {
    const auto& c = con["cases"][con["selected"].get<std::size_t>()];
    append(out, "  constraints ({}, {}): DLQR {} violating samples, MPC {}\n", con["reference"].get<std::string>(),
           c["label"].get<std::string>(), c["dlqr"]["metrics"]["constraint_violations"].get<int>(),
           c["mpc_violations"].get<int>());
  } else {
    append(out, "  constraints ({}): DLQR violates no limit with any of the tunings\n",
           con["reference"].get<std::string>());
  }
  for (const auto& c : s["explicit"]["cases"])
    append(
        out,
        "  explicit N = {}: {} regions (paper {}) in {:.2f} s, merged {}, sequential search worst case {:.0f} us for "
        "dt = {} ms\n",
        c["N"].get<int>(), c["regions"].get<long>(),
        c["paper_regions"].is_null() ? std::string("-") : c["paper_regions"].dump(), c["solve_seconds"].get<double>(),
        c["merge"]["regions_after"].get<long>(), c["real_time"]["sequential_worst_case_ns"].get<double>() * 1e-3,
        c["real_time"]["dt"].get<double>() * 1e3);
  long violations = 0, failures = 0;
  for (const auto& c : s["closed_loop"]["cases"])
    for (const auto& r : c["runs"])
      if (r["controller"] == "explicit") {
        violations += r["metrics"]["constraint_violations"].get<long>();
        failures += r["metrics"]["controller_failures"].get<long>();
      }
  append(out, "  explicit closed loops ({} plant, {} sensor): {} violating samples, {} controller failures\n",
         s["closed_loop"]["plant"].get<std::string>(), s["closed_loop"]["sensor"].get<std::string>(), violations,
         failures);
  if (s.contains("offset_free")) {
    const auto& of = s["offset_free"];
    for (const auto& c : of["cases"]) {
      if (c["name"] != "step") continue;
      double standard = NAN, offset_free = NAN;
      long violations = 0;
      for (const auto& r : c["runs"]) {
        if (r["controller"] == "explicit") standard = r["final_error"].get<double>();
        if (r["controller"] == "offset_free") {
          offset_free = r["final_error"].get<double>();
          violations = r["metrics"]["constraint_violations"].get<long>();
        }
      }
      append(out,
             "  offset-free (N = {}, {} regions; {} plant with the model's errors of step 9): step error {:.3g} "
             "(explicit MPC {:.3g}), {} violating samples\n",
             of["N"].get<int>(), of["regions"].get<long>(), of["plant"]["kind"].get<std::string>(), offset_free,
             standard, violations);
    }
  }
  append(out, "  {} files in {:.1f} s; report: {}\n", files.size(), seconds, (folder / "report.md").string());
  return out;
}

}  // namespace empc::design
