// empc design: report.md from the summary (tables of each step and the figures, linked relatively).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "design/context.hpp"

namespace empc::design {
namespace {

// A number with `digits` significant digits, "-" for null.
std::string num(const json& v, int digits = 3) {
  if (v.is_null()) return "-";
  if (v.is_number_integer()) return std::to_string(v.get<long>());
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
  if (v.is_string()) return v.get<std::string>();
  return fmt::format("{:.{}g}", v.get<double>(), digits);
}

// Microseconds from nanoseconds.
std::string us(const json& ns) { return ns.is_null() ? "-" : fmt::format("{:.1f}", ns.get<double>() * 1e-3); }

std::string row(const std::vector<std::string>& cells) { return fmt::format("| {} |\n", fmt::join(cells, " | ")); }

std::string header(const std::vector<std::string>& cells) {
  const std::vector<std::string> rule(cells.size(), "---");
  return fmt::format("{}{}", row(cells), row(rule));
}

std::string violations(const json& v) {
  std::vector<std::string> parts;
  for (const auto& [k, n] : v.items())
    if (n.get<long>() > 0) parts.push_back(fmt::format("{} {}", k, n.get<long>()));
  return parts.empty() ? "none" : fmt::format("{}", fmt::join(parts, ", "));
}

std::string matrix_text(const json& m) {
  std::string s;
  for (const auto& r : m) {
    std::vector<std::string> cells;
    for (const auto& x : r) cells.push_back(fmt::format("{:>12.6g}", x.get<double>()));
    s += fmt::format("{}\n", fmt::join(cells, " "));
  }
  return s;
}

std::string eigen_text(const json& ev) {
  std::vector<std::string> parts;
  for (const auto& z : ev) {
    const double re = z[0].get<double>(), im = z[1].get<double>();
    parts.push_back(im == 0 ? fmt::format("{:.5g}", re)
                            : fmt::format("{:.5g} {} {:.5g}j", re, im < 0 ? '-' : '+', std::abs(im)));
  }
  return fmt::format("{}", fmt::join(parts, ", "));
}

std::string figure(const std::string& file, const std::string& alt) { return fmt::format("\n![{}]({})\n", alt, file); }

// Section 1. Model.
void section_model(const json& s, std::string& r) {
  const json& m = s["model"];
  r += "\n## 1. Model\n\n";
  if (!m["continuous"].is_null()) {
    r += fmt::format("Continuous model `dx/dt = A x + B u` (states {}):\n\n", fmt::join(m["states"], ", "));
    r +=
        fmt::format("```\nA =\n{}B =\n{}```\n\n", matrix_text(m["continuous"]["A"]), matrix_text(m["continuous"]["B"]));
    r += fmt::format("Eigenvalues: {}.\n", eigen_text(m["continuous"]["eigenvalues"]));
    for (const auto& mode : m["continuous"]["oscillatory_modes"])
      r += fmt::format(
          "Oscillatory mode: {:.4g} rad/s ({:.3g} Hz), damping ratio {:.3g}, {:.3g} samples per period "
          "at dt.\n",
          mode["natural_frequency_rad_s"].get<double>(), mode["frequency_hz"].get<double>(),
          mode["damping"].get<double>(), mode["samples_per_period"].get<double>());
  }
  r += fmt::format("\nZero-order hold at dt = {} s:\n\n```\nAd =\n{}Bd =\n{}```\n\n", num(m["discrete"]["dt"], 6),
                   matrix_text(m["discrete"]["A"]), matrix_text(m["discrete"]["B"]));
  r += fmt::format("Eigenvalues: {} (spectral radius {}), controllability rank {} of {}.\n",
                   eigen_text(m["discrete"]["eigenvalues"]), num(m["discrete"]["spectral_radius"], 6),
                   num(m["discrete"]["controllability_rank"]), m["states"].size());
  r += figure("model_poles.png", "poles");
}

// Section 2. DLQR tuning.
void section_dlqr(const json& s, std::string& r) {
  const json& d = s["dlqr"];
  r += fmt::format(
      "\n## 2. DLQR tuning (paper Fig. 3 and 4)\n\nR = 1, {} for {} s at dt = {} s, linear plant, no "
      "saturation.\n\n",
      d["reference"].get<std::string>(), num(d["duration"]), num(d["dt"]));
  r +=
      header({"Q", "K", "rise [s]", "settling [s]", "overshoot [%]", "peak abs alpha", "max abs u", "limits exceeded"});
  auto dlqr_row = [&](const json& c, const std::string& label) {
    const json& mm = c["metrics"];
    std::vector<std::string> k;
    if (c.contains("K"))
      for (const auto& x : c["K"][0]) k.push_back(fmt::format("{:.4g}", x.get<double>()));
    r += row({label, k.empty() ? "-" : fmt::format("[{}]", fmt::join(k, ", ")), num(mm["rise_time"]),
              num(mm["settling_time"]), num(mm["overshoot_percent"]), num(mm["peak_abs_alpha"]), num(mm["max_abs_u"]),
              c.contains("violations") ? violations(c["violations"]) : "-"});
  };
  for (const auto& c : d["cases"]) dlqr_row(c, c["label"].get<std::string>());
  if (!d["paper_dt"].is_null()) dlqr_row(d["paper_dt"], d["paper_dt"]["label"].get<std::string>());
  r += "\nThe paper reports about 10 % overshoot and 1 s settling for Q = C'C at its 2 ms sampling time (Fig. 3) "
       "and chooses Q = diag(10, 1, 1, 1) (Eq. 13).\n";
  r += figure("dlqr_tuning.png", "DLQR tuning");
}

// Section 3. Horizon choice.
void section_horizon(const json& s, std::string& r) {
  const json& h = s["horizon"];
  r += fmt::format(
      "\n## 3. Horizon choice (paper Fig. 5)\n\nUnconstrained MPC with the spec's Q and R against the "
      "DLQR, {}, dt = {} s. With the DARE's terminal weight (Eq. 14) the unconstrained MPC **is** the "
      "DLQR for every N (largest relative gain distance {}), so the horizon study uses P = Q:\n\n",
      h["reference"].get<std::string>(), num(h["dt"]), num(h["dare_terminal_max_gain_distance"], 2));
  r += header({"N", "N dt [s]", "gain distance", "max response distance [rad]", "rise [s]", "settling [s]",
               "closed-loop spectral radius"});
  for (const auto& c : h["cases"])
    r += row({num(c["N"]), num(c["prediction_time"]), num(c["gain_distance"]), num(c["response_distance_max"]),
              num(c["metrics"]["rise_time"]), num(c["metrics"]["settling_time"]),
              num(c["closed_loop_spectral_radius"], 5)});
  r += fmt::format("\nDLQR: rise {} s, settling {} s. Gain distance: |K_N - K_LQR| / |K_LQR| over the states.\n",
                   num(h["dlqr"]["metrics"]["rise_time"]), num(h["dlqr"]["metrics"]["settling_time"]));
  r += figure("horizon.png", "horizon");
}

// Section 4. Sampling time.
void section_sampling_time(const json& s, std::string& r) {
  const json& t = s["sampling_time"];
  r += "\n## 4. Sampling time (paper Fig. 6)\n\n";
  if (t.contains("skipped")) {
    r += fmt::format("Skipped: {}.\n", t["skipped"].get<std::string>());
  } else {
    r += fmt::format(
        "The same prediction time N dt at two sampling times, unconstrained MPC with P = Q, {}. t10 and "
        "t50: first time at 10 % and 50 % of the step.\n\n",
        t["reference"].get<std::string>());
    r += header({"controller", "dt [s]", "N", "N dt [s]", "t10 [s]", "t50 [s]", "rise [s]", "settling [s]"});
    for (const auto& c : t["cases"])
      r += row({"MPC", num(c["dt"]), num(c["N"]), num(c["prediction_time"]), num(c["t10"]), num(c["t50"]),
                num(c["metrics"]["rise_time"]), num(c["metrics"]["settling_time"])});
    for (const auto& c : t["dlqr"])
      r += row({"DLQR", num(c["dt"]), "-", "-", num(c["t10"]), num(c["t50"]), num(c["metrics"]["rise_time"]),
                num(c["metrics"]["settling_time"])});
  }
  r += figure("sampling_time.png", "sampling time");
}

// Section 5. Constraints.
void section_constraints(const json& s, std::string& r) {
  const json& c5 = s["constraints"];
  r += fmt::format(
      "\n## 5. Constraints (paper Fig. 7)\n\nConstrained MPC (online QP, the spec's limits and horizon, "
      "P from the DARE) against the DLQR on {}, linear plant, input saturated at the actuator limits. "
      "Samples beyond a limit:\n\n",
      c5["reference"].get<std::string>());
  r += header({"Q", "DLQR overshoot [%]", "DLQR limits exceeded", "MPC overshoot [%]", "MPC limits exceeded",
               "MPC rise [s]", "DLQR rise [s]", "QP median / max [us]"});
  for (const auto& c : c5["cases"])
    r += row({c["label"].get<std::string>(), num(c["dlqr"]["metrics"]["overshoot_percent"]),
              violations(c["dlqr"]["violations"]), num(c["mpc"]["metrics"]["overshoot_percent"]),
              violations(c["mpc"]["violations"]), num(c["mpc"]["metrics"]["rise_time"]),
              num(c["dlqr"]["metrics"]["rise_time"]),
              fmt::format("{} / {}", us(c["mpc"]["compute"]["median_ns"]), us(c["mpc"]["compute"]["max_ns"]))});
  if (c5["selected"].is_null()) {
    r += "\nNo tuning makes the DLQR exceed a limit on this step: try a larger `--constraint-reference`.\n";
  } else {
    const json& c = c5["cases"][c5["selected"].get<std::size_t>()];
    const int mpc_violations = c["mpc"]["metrics"]["constraint_violations"].get<int>();
    const int mpc_failures = c["mpc"]["metrics"]["controller_failures"].get<int>();
    r += fmt::format("\nThe figure shows {}: the DLQR exceeds a limit ({}), the MPC {}.\n",
                     c["label"].get<std::string>(), violations(c["dlqr"]["violations"]),
                     mpc_violations == 0 && mpc_failures == 0
                         ? std::string("none")
                         : fmt::format("too: {} samples beyond a hard limit ({}) and {} failed steps", mpc_violations,
                                       violations(c["mpc"]["violations"]), mpc_failures));
    r += "\nThe same MPC for N = 1..10:\n\n";
    r += header({"N", "peak tracked output", "settling [s]", "limits exceeded", "infeasible steps"});
    for (const auto& x : c5["horizon_sweep"])
      r += row({num(x["N"]), num(x["peak_tracked_output"], 5), num(x["metrics"]["settling_time"]),
                violations(x["violations"]), num(x["metrics"]["controller_failures"])});
  }
  r += figure("constraints.png", "constraints");
}

// Section 6. Explicit MPC.
void section_explicit(const json& s, std::string& r) {
  const json& e = s["explicit"];
  r += "\n## 6. Explicit MPC\n\n";
  r += header({"N", "status", "regions", "paper", "solve [s]", "merged", "merge [s]", "tables (double)", "rows"});
  for (const auto& c : e["cases"])
    r += row({num(c["N"]), c["status"].get<std::string>(), num(c["regions"]), num(c["paper_regions"]),
              num(c["solve_seconds"]), num(c["merge"]["regions_after"]), num(c["merge"]["seconds"]),
              fmt::format("{:.0f} KiB", c["footprint"]["regions"]["bytes_double"].get<double>() / 1024),
              num(c["rows"])});
  r += fmt::format(
      "\nEvaluation by sequential search (the paper's method), {} random parameters of the region of "
      "interest; the worst-case bound is the cost model (every row of every region tested) times the "
      "time per half-space test measured on the costliest paths found (the 64 parameters with the most "
      "half-space tests among the random ones and points of the last region), timed as the medians are: "
      "one call per parameter, each after a random parameter:\n\n",
      num(e["timing_samples"]));
  r += header({"N", "max half-space tests", "max multiply-adds", "median [us]", "costliest [us]",
               "worst-case bound [us]", "dt [ms]", "dt / bound", "multiply-adds/s needed"});
  for (const auto& c : e["cases"]) {
    const json& rt = c["real_time"];
    r += row({num(c["N"]), num(c["cost"]["sequential"]["max_halfspace_tests"]),
              num(c["cost"]["sequential"]["max_multiply_adds"]), us(rt["sequential_median_ns"]),
              us(rt["sequential_costliest_ns"]), us(rt["sequential_worst_case_ns"]),
              fmt::format("{:g}", rt["dt"].get<double>() * 1e3), num(rt["dt_over_worst_case"]),
              num(rt["multiply_adds_per_second_needed"])});
  }
  for (const auto& c : e["cases"])
    if (!c["real_time"]["paper_multiply_adds_estimate"].is_null())
      r += fmt::format(
          "\nN = {}: the paper's {} regions, at this formulation's rows per region, would cost about "
          "{:.3g} multiply-adds per evaluation in the worst case ({:.3g} per second at dt).",
          c["N"].get<int>(), c["paper_regions"].get<long>(),
          c["real_time"]["paper_multiply_adds_estimate"].get<double>(),
          c["real_time"]["paper_multiply_adds_estimate"].get<double>() / c["real_time"]["dt"].get<double>());
  {
    // what the table says about the sampling time: the smallest margin over the horizons
    double margin = std::numeric_limits<double>::infinity();
    for (const auto& c : e["cases"])
      if (c["real_time"]["dt_over_worst_case"].is_number())
        margin = std::min(margin, c["real_time"]["dt_over_worst_case"].get<double>());
    if (std::isfinite(margin))
      r += fmt::format(
          "\n\nOn this machine the sequential search's worst case {} (the smallest dt / bound above is {}); "
          "the paper's (Simulink embedded function, Real-Time Workshop) did not fit for N = 5.\n",
          margin >= 10  ? "fits in the sampling time with a margin of ten or more"
          : margin >= 1 ? "fits in the sampling time"
                        : "does not fit in the sampling time",
          num(margin));
  }
  {
    // The explicit table against the online solver on a 128 KiB target, and where the latter takes over.
    r += "\nOn a microcontroller with 128 KiB for the controller's tables (float, as `empc codegen` emits them: "
         "the explicit law with its clamps, its point-symmetric half when the law is odd and its search tree; "
         "the online MPC's condensed QP and dual active-set solver, `empc codegen SPEC --controller mpc`; the "
         "code adds a few KiB to either):\n\n";
    r += header({"N", "explicit tables", "tree nodes", "worst case (half-space tests)", "online tables",
                 "online workspace (RAM)", "explicit fits"});
    for (const auto& c : e["cases"]) {
      const json& t = c["target"];
      r += row({num(c["N"]), fmt::format("{:.1f} KiB", t["explicit"]["table_bytes"].get<double>() / 1024),
                t["explicit"]["tree_timed_out"].get<bool>()
                    ? num(t["explicit"]["tree_nodes"]) + " (build stopped at its time limit: region leaves)"
                    : num(t["explicit"]["tree_nodes"]),
                num(t["explicit"]["worst_halfspace_tests"]),
                fmt::format("{:.1f} KiB", t["online"]["table_bytes"].get<double>() / 1024),
                fmt::format("{} B", t["online"]["workspace_bytes"].get<long>()),
                t["explicit"]["fits"].get<bool>() ? "yes" : "no"});
    }
    if (!e["cases"].empty() && e["explicit_exceeds_target_from_N"].is_null()) {
      r += fmt::format(
          "\nThe explicit table fits for every horizon designed here (up to N = {}); at longer horizons, once it "
          "does not, the online C takes over (its tables grow with the horizon's square, not with the "
          "regions).\n",
          e["cases"].back()["N"].get<int>());
    } else if (!e["cases"].empty()) {
      r += fmt::format(
          "\nFrom N = {} the explicit table no longer fits in 128 KiB: there the online C takes over ({:.1f} KiB "
          "of tables at that horizon).\n",
          e["explicit_exceeds_target_from_N"].get<int>(), [&] {
            for (const auto& c : e["cases"])
              if (c["N"] == e["explicit_exceeds_target_from_N"])
                return c["target"]["online"]["table_bytes"].get<double>() / 1024;
            return 0.0;
          }());
    }
  }
  {
    // Recursive feasibility of each law (empc certify), and the smallest horizon that has it.
    r += "\nRecursive feasibility on the nominal model (`empc certify`: does every region's next step stay in the "
         "law's domain?):\n\n";
    r += header(
        {"N", "certified", "regions that can leave", "their share of the domain", "parameters whose next step leaves"});
    int smallest = -1;
    for (const auto& c : e["cases"]) {
      const json& ct = c["certificate"];
      if (ct.is_null()) {
        r += row({num(c["N"]), "- (incomplete)", "-", "-", "-"});
        continue;
      }
      if (ct["certified"].get<bool>() && smallest < 0) smallest = c["N"].get<int>();
      r += row({num(c["N"]), ct["certified"].get<bool>() ? "yes" : "no", num(ct["leaving_regions"]),
                fmt::format("{:.1f} %", 100.0 * ct["leaving_share"].get<double>()),
                fmt::format("{:.1f} %", 100.0 * ct["leaving_parameter_share"].get<double>())});
    }
    bool invariant = false, with_set = false;
    for (const auto& c : e["cases"])
      if (!c["certificate"].is_null()) {
        invariant = invariant || c["certificate"].value("feasible_set_invariant", false);
        with_set = with_set || c["certificate"].value("terminal_set", std::string("none")) != "none";
      }
    if (smallest >= 0)
      r += fmt::format("\nThe smallest horizon studied whose law is certified: N = {}.\n", smallest);
    else if (invariant)
      r += "\nNone of the horizons studied is certified, but from some of them the next step leaves only the "
           "region of interest's box: the MPC is recursively feasible there, and a wider `mpc.region` would let "
           "the explicit law cover its successors.\n";
    else if (with_set)
      r += "\nNone of the horizons studied is certified, although the MPC has the LQR's terminal set, which "
           "on the nominal model keeps the next step feasible: check the solution (`empc verify`).\n";
    else
      r += "\nNone of the horizons studied is certified: near the feasible set's boundary the next step can "
           "leave it (without a terminal constraint the MPC is not recursively feasible there); the tables of "
           "step 7 show whether the closed loops reach those states. `mpc.terminal_set = \"lqr\"` adds the "
           "LQR's admissible set as terminal constraint, which makes the MPC recursively feasible at the price "
           "of a smaller feasible set (`docs/mpc.md`).\n";
  }
  r += figure("explicit.png", "explicit MPC");
}

// Section 7. Closed loop.
void section_closed_loop(const json& s, std::string& r) {
  const json& cl = s["closed_loop"];
  r += fmt::format(
      "\n## 7. Closed loop (paper Fig. 9-11)\n\nThe explicit laws of step 6 on the {} plant with the {} "
      "sensor, input saturated, against the DLQR with the same Q and R; \"QP difference\": the largest "
      "|u_explicit - u_online QP| on the same loop.\n\n",
      cl["plant"].get<std::string>(), cl["sensor"].get<std::string>());
  auto loop_table = [&](const json& c) {
    r += fmt::format("**{}** (`{}`, {} s)\n\n", c["name"].get<std::string>(), c["reference"].get<std::string>(),
                     num(c["duration"]));
    r += header({"controller", "rise [s]", "settling [s]", "overshoot [%]", "RMS error", "max error", "peak abs alpha",
                 "max abs du", "limits exceeded", "failures", "QP difference"});
    for (const auto& run : c["runs"]) {
      const json& mm = run["metrics"];
      r +=
          row({run["label"].get<std::string>(), num(mm["rise_time"]), num(mm["settling_time"]),
               num(mm["overshoot_percent"]), num(mm["tracking_rms"]), num(mm["max_tracking_error"]),
               num(mm["peak_abs_alpha"]), num(mm["max_abs_du"]), violations(run["violations"]),
               num(mm["controller_failures"]),
               run.contains("online_mpc_max_input_difference") ? num(run["online_mpc_max_input_difference"], 2) : "-"});
    }
    r += "\n";
  };
  for (const auto& c : cl["cases"]) loop_table(c);
  r += figure("closed_loop_step.png", "step");
  r += figure("closed_loop_ramp.png", "ramp");
  r += figure("closed_loop_sine.png", "sine");
  {
    // What the runs above show, from their numbers.
    long fails = 0, hard = 0;
    double diff = 0, umax = 0;
    for (const auto& c : cl["cases"])
      for (const auto& run : c["runs"]) {
        fails += run["metrics"]["controller_failures"].get<long>();
        hard += run["metrics"]["constraint_violations"].get<long>();
        umax = std::max(umax, run["metrics"]["max_abs_u"].get<double>());
        if (run.contains("dlqr_max_input_difference"))
          diff = std::max(diff, run["dlqr_max_input_difference"].get<double>());
      }
    if (fails > 0 || hard > 0)
      r += fmt::format(
          "\nOn these references the controllers failed at {} steps and exceeded a hard limit at {} "
          "samples in all (the tables above say which and where).\n",
          fails, hard);
    else if (diff <= 1e-6 * (1.0 + umax))
      r += fmt::format(
          "\nWith the spec's weights no limit is reached on these references: the explicit MPC and the "
          "DLQR give the same inputs (largest difference {}).\n",
          num(diff, 2));
    else
      r += fmt::format(
          "\nWith the spec's weights the limits are reached on these references: the explicit MPC's "
          "inputs differ from the DLQR's by up to {}, with no failure and no limit exceeded.\n",
          num(diff, 2));
  }
  if (!cl["constrained"].is_null()) {
    const json& c = cl["constrained"];
    r += fmt::format(
        "\nWith {} (step 5) the limits matter: its explicit law for N = {} ({} regions, {} s) on the same "
        "plant:\n\n",
        c["weight"].get<std::string>(), num(c["N"]), num(c["regions"]), num(c["solve_seconds"]));
    loop_table(c);
    r += figure("closed_loop_constrained_step.png", "constrained step");
  }
}

// Section 8. Partition slices.
void section_slice(const json& s, std::string& r) {
  const json& sl = s["slice"];
  r += "\n## 8. Partition slices\n\nEach region {E theta <= e} restricted to a plane (the other parameters fixed) "
       "and clipped to the region of interest: exact polygons (CSV: region, active constraints, vertex, x, y). The "
       "grid check locates 100 x 100 points by sequential search and tests that each found point lies in its "
       "region's polygon and each infeasible one in none.\n\n";
  r +=
      header({"N", "plane", "fixed", "polygons", "regions", "feasible share", "grid found", "grid mismatches", "file"});
  for (const auto& c : sl["cases"]) {
    std::vector<std::string> fixed;
    for (const auto& [k, v] : c["fixed"].items()) fixed.push_back(fmt::format("{} = {:g}", k, v.get<double>()));
    r += row({num(c["N"]), fmt::format("{}-{}", c["x"].get<std::string>(), c["y"].get<std::string>()),
              fmt::format("{}", fmt::join(fixed, ", ")), num(c["polygons"]), num(c["regions"]),
              num(c["area_fraction"], 4), num(c["grid"]["found"]), num(c["grid"]["mismatches"]),
              fmt::format("`{}`", c["file"].get<std::string>())});
  }
  r += figure("partition_slice.png", "partition slices");
}

// Section 9. Offset-free tracking.
void section_offset_free(const json& s, std::string& r) {
  if (s.contains("offset_free")) {
    const json& of = s["offset_free"];
    const json& pl = of["plant"];
    std::vector<std::string> effects;
    if (pl["friction"]["coulomb"].get<double>() > 0 || pl["friction"]["viscous"].get<double>() > 0)
      effects.push_back(fmt::format("hub friction {} N m (Coulomb, tanh of width {} rad/s) and {} N m s/rad (viscous)",
                                    num(pl["friction"]["coulomb"]), num(pl["friction"]["velocity"]),
                                    num(pl["friction"]["viscous"])));
    for (const auto& [k, v] : pl["mismatch"].items())
      if (v.get<double>() != 1.0) effects.push_back(fmt::format("{} {} times the model's", k, num(v)));
    for (const auto& d : pl["input_disturbance"])
      if (d.get<double>() != 0.0) effects.push_back(fmt::format("a constant input disturbance of {}", num(d)));
    r += fmt::format(
        "\n## 9. Offset-free tracking\n\nThe {} plant with {}{} (sensor: {}). The explicit MPC of step 6 (N = {}) "
        "against the offset-free explicit MPC of the same horizon: an input disturbance d in the prediction "
        "model, estimated with [x; d] by a Kalman observer (error dynamics' spectral radius {}; rank [A - I, B; C, "
        "0] = {} of {} required), d a parameter of the law: {} regions over {} parameters (standard: {}), solved "
        "in {} s ({}). The error is the mean |{} - r| over the last second.\n\n",
        pl["kind"].get<std::string>(),
        effects.empty() ? std::string("nothing added") : fmt::format("{}", fmt::join(effects, ", ")),
        pl["from_spec"].get<bool>() ? " (from the spec)" : " (the step's defaults)", of["sensor"].get<std::string>(),
        num(of["N"]), num(of["observer_error_radius"], 3), num(of["rank"]), num(of["rank_required"]),
        num(of["regions"]), num(of["parameters"]), num(of["regions_standard"]), num(of["solve_seconds"], 2),
        of["status"].get<std::string>(),
        s["trace_columns"]["outputs"][s["trace_columns"]["tracked_output"].get<std::size_t>()].get<std::string>());
    r += header({"reference", "controller", "error", "violating samples", "controller failures",
                 "largest input difference to the online QP"});
    for (const auto& c : of["cases"])
      for (const auto& run : c["runs"])
        r += row({c["reference"].get<std::string>(), run["label"].get<std::string>(), num(run["final_error"], 3),
                  num(run["metrics"]["constraint_violations"]), num(run["metrics"]["controller_failures"]),
                  run.contains("online_mpc_max_input_difference") ? num(run["online_mpc_max_input_difference"], 2)
                                                                  : std::string("-")});
    r += figure("offset_free.png", "offset-free tracking");
  }
}

}  // namespace

std::string report_markdown(const Context& ctx) {
  const json& s = ctx.summary;
  std::string r;
  r += fmt::format("# Design report: {}\n\n",
                   s.value("name", std::string()).empty() ? ctx.settings.spec : s["name"].get<std::string>());
  r += fmt::format("Spec `{}`", ctx.settings.spec);
  if (!ctx.settings.sets.empty()) r += fmt::format(" with `--set {}`", fmt::join(ctx.settings.sets, "`, `--set "));
  r += fmt::format(
      ", sampling time {} s, spec horizon N = {}. Written by `empc design` in {:.1f} s; every number "
      "below is in `summary.json`. The procedure and the comparison with the paper are described in "
      "`docs/design.md` of the empc sources.\n\n",
      num(s["dt"], 6), num(s["horizon_spec"]), s["seconds"].get<double>());
  const json& fig = s["figures"];
  if (!fig.value("drawn", false))
    r += fmt::format(
        "**The figures were not drawn: {}.** Draw them with `python3 figures.py .` in this folder "
        "(numpy and matplotlib needed); the links below point to them.\n\n",
        fig.value("note", std::string("unknown reason")));
  r += header({"step", "seconds"});
  for (const auto& st : s["steps"]) r += row({st["step"].get<std::string>(), num(st["seconds"], 3)});
  section_model(s, r);
  section_dlqr(s, r);
  section_horizon(s, r);
  section_sampling_time(s, r);
  section_constraints(s, r);
  section_explicit(s, r);
  section_closed_loop(s, r);
  section_slice(s, r);
  section_offset_free(s, r);

  r += "\n## Files\n\n";
  for (const auto& f : ctx.files) r += fmt::format("`{}` ", f);
  r += "`report.md`\n\nRedraw the figures with `python3 figures.py .` in this folder.\n";
  return r;
}

}  // namespace empc::design
