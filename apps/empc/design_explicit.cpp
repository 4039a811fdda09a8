// empc design, steps 6-8: the explicit MPC (regions, merging, footprint, worst-case evaluation against
// the sampling time), its closed loop on the nonlinear plant (the paper's Fig. 9-11) and a 2-D slice
// of its partition.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "command.hpp"
#include "core/json_util.hpp"
#include "design.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "io/result_json.hpp"
#include "empc/explicit/certify.hpp"
#include "empc/explicit/merge.hpp"
#include "empc/explicit/timing.hpp"
#include "empc/io/setup.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "empc/sim/mpc_controllers.hpp"

namespace empc::cli::design {
namespace {

// Half-space tests that the sequential search (ExplicitController::locate_sequential) makes for theta:
// every region before the one found is rejected at its first violated row.
long sequential_tests(const explicit_::ExplicitController& law, const double* theta) {
  const auto& E = law.E_table();
  const auto& e = law.e_table();
  const auto& start = law.start_table();
  const Index p = law.n_parameter();
  long tests = 0;
  for (Index r = 0; r < law.n_regions(); ++r) {
    bool in = true;
    for (Index i = start[static_cast<std::size_t>(r)]; i < start[static_cast<std::size_t>(r) + 1]; ++i) {
      ++tests;
      double v = 0;
      for (Index j = 0; j < p; ++j) v += E[static_cast<std::size_t>(i * p + j)] * theta[j];
      if (!(v <= e[static_cast<std::size_t>(i)] + law.tolerance())) {
        in = false;
        break;
      }
    }
    if (in) break;
  }
  return tests;
}

// The paper's region counts (YALMIP + MPT3, Section 4) for the flexible joint.
json paper_regions(const io::Spec& s, int N) {
  if (!s.flexible_joint) return nullptr;
  if (N == 4) return 1283;
  if (N == 5) return 4766;
  return nullptr;
}

}  // namespace

// ---- Step 6: explicit MPC ---------------------------------------------------------------------------

void step_explicit(Context& ctx) {
  json rows = json::array();
  for (int N : ctx.options.horizons) {
    ExplicitLaw L;
    L.horizon = N;
    std::vector<std::string> sets = ctx.options.sets;
    sets.push_back(fmt::format("mpc.horizon={}", N));
    L.spec = io::load_spec(ctx.options.spec, sets);
    const double dt = L.spec.discrete.dt;
    const mpc::CondensedMpc cm = mpc::condense(L.spec.mpc);
    mpqp::MpqpSettings ms;
    ms.time_limit = L.spec.explicit_solver.time_limit;
    ms.region_limit = L.spec.explicit_solver.region_limit;
    ms.progress = [N](long r, long p, double s) {
      std::fprintf(stderr, "      N = %d: ", N);
      progress_line(r, p, s);
      if (::isatty(2)) std::fputc('\n', stderr);
    };
    L.file = io::solution_file_for(L.spec, cm, mpqp::solve_mpqp(cm.qp, ms));
    const auto& sol = L.file.solution;
    const std::string sol_file = fmt::format("explicit_N{}.solution", N);
    explicit_::save_solution(ctx.path(sol_file), L.file);
    ctx.files.push_back(sol_file);
    L.law = explicit_::ExplicitController(sol, L.file.n_output);
    const auto& law = L.law;

    // Merging, with clipping to the input bounds when they are finite.
    explicit_::MergeSettings mset;
    if (L.file.u_min.size() == law.n_output() && L.file.u_max.size() == law.n_output() && L.file.u_min.allFinite() &&
        L.file.u_max.allFinite()) {
      mset.clip = true;
      mset.out_min = L.file.u_min;
      mset.out_max = L.file.u_max;
    }
    explicit_::MergeReport rep;
    const explicit_::ExplicitController merged = explicit_::merge_regions(law, mset, &rep);

    // Timings on random parameters of the region of interest (unbounded coordinates over the regions'
    // extent), one call per parameter. The sequential search's worst case is bounded by its cost
    // (every row of every region): the time per half-space test is measured on the costliest paths
    // found, the parameters with the most half-space tests among the random ones and points of the last
    // region (a full scan: every other region is rejected first), timed as the medians are: one call
    // per parameter, each after one of the random parameters (untimed), so that caches and branch
    // predictors are left as a stream of parameters leaves them.
    Vector lo, hi;
    explicit_::sampling_box(sol, lo, hi);
    const Index p = law.n_parameter();
    std::mt19937_64 rng(1);
    std::vector<Vector> samples;
    for (long k = 0; k < ctx.options.timing_samples; ++k) {
      Vector th(p);
      for (Index j = 0; j < p; ++j) th(j) = std::uniform_real_distribution<double>(lo(j), hi(j))(rng);
      samples.push_back(th);
    }
    long inside = 0, mismatches = 0;
    std::vector<double> a(static_cast<std::size_t>(law.n_output())), b(a.size());
    for (const auto& th : samples) {
      const auto s1 = law.evaluate(th.data(), a.data());
      const auto s2 = merged.evaluate(th.data(), b.data());
      inside += s1 == explicit_::EvalStatus::found;
      bool same = s1 == s2;
      if (same && s1 == explicit_::EvalStatus::found)
        for (std::size_t i = 0; i < a.size(); ++i) same = same && std::abs(a[i] - b[i]) <= 1e-8;
      mismatches += same ? 0 : 1;
    }
    volatile double sink = 0;
    const auto n = static_cast<long>(samples.size());
    auto at = [&](long k) { return samples[static_cast<std::size_t>(k)].data(); };
    const auto seq = explicit_::time_calls(n, 1, [&](long k) { sink = sink + double(law.evaluate(at(k), a.data())); });
    const auto seq_merged =
        explicit_::time_calls(n, 1, [&](long k) { sink = sink + double(merged.evaluate(at(k), a.data())); });
    const auto cost = law.sequential_cost(), cost_merged = merged.sequential_cost();
    json costliest = nullptr;
    double ns_per_test = 0;
    if (law.n_regions() > 0 && n > 0) {
      const auto& last_region = sol.regions.back();
      std::normal_distribution<double> gauss;
      std::vector<std::pair<long, Vector>> pool;  // (tests, parameter)
      for (const auto& th : samples) pool.emplace_back(sequential_tests(law, th.data()), th);
      for (long k = 0; k < std::min<long>(n, 256); ++k) {
        Vector d(p);
        for (Index j = 0; j < p; ++j) d(j) = gauss(rng);
        Vector th = last_region.center + (0.5 * last_region.radius / std::max(d.norm(), 1e-300)) * d;
        pool.emplace_back(sequential_tests(law, th.data()), std::move(th));
      }
      const std::size_t keep = std::min<std::size_t>(64, pool.size());
      std::partial_sort(pool.begin(), pool.begin() + static_cast<std::ptrdiff_t>(keep), pool.end(),
                        [](const auto& x, const auto& y) { return x.first > y.first; });
      const long fewest = pool[keep - 1].first, most = pool.front().first;
      std::vector<double> ns;
      ns.reserve(static_cast<std::size_t>(n));
      for (long k = 0; k < n; ++k) {
        sink = sink + double(law.evaluate(at(k), a.data()));  // an unrelated parameter first, untimed
        const Vector& th = pool[static_cast<std::size_t>(k) % keep].second;
        const auto t0 = std::chrono::steady_clock::now();
        sink = sink + double(law.evaluate(th.data(), a.data()));
        const auto t1 = std::chrono::steady_clock::now();
        ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
      }
      const explicit_::TimingReport st = explicit_::summarize_ns(ns);
      // the fewest tests among them: an upper estimate of the time per test
      ns_per_test = fewest > 0 ? st.median_ns / static_cast<double>(fewest) : 0.0;
      costliest = io::to_json(st);
      costliest["parameters"] = keep;
      costliest["halfspace_tests_min"] = fewest;
      costliest["halfspace_tests_max"] = most;
      costliest["ns_per_halfspace_test"] = ns_per_test;
    }
    const double bound_ns = ns_per_test * static_cast<double>(cost.max_halfspace_tests);
    const double bound_merged_ns = ns_per_test * static_cast<double>(cost_merged.max_halfspace_tests);
    const json paper = paper_regions(L.spec, N);
    json row{{"N", N},
             {"status", std::string(mpqp::to_string(sol.status))},
             {"complete", mpqp::complete(sol.status)},
             {"regions", law.n_regions()},
             {"paper_regions", paper},
             {"solve_seconds", sol.diagnostics.seconds},
             {"n", sol.n},
             {"m", sol.m},
             {"p", sol.p},
             {"parameter_names", sol.parameter_names},
             {"rows", law.n_rows()},
             {"active_sets_tried", sol.diagnostics.active_sets_tried},
             {"lps_solved", sol.diagnostics.lps_solved},
             {"solution", sol_file},
             {"merge",
              {{"clip", mset.clip},
               {"regions_before", rep.regions_before},
               {"regions_after", rep.regions_after},
               {"merges", rep.merges},
               {"clipped_merges", rep.clipped_merges},
               {"seconds", rep.seconds}}},
             {"footprint", {{"regions", io::to_json(law.footprint())}, {"merged", io::to_json(merged.footprint())}}},
             {"cost", {{"sequential", io::to_json(cost)}, {"merged_sequential", io::to_json(cost_merged)}}},
             {"timing",
              {{"sequential", io::to_json(seq)},
               {"sequential_costliest", costliest},
               {"merged_sequential", io::to_json(seq_merged)}}},
             {"samples", {{"total", n}, {"inside", inside}, {"merged_mismatches", mismatches}}}};
    row["real_time"] = {
        {"dt", dt},
        {"sequential_median_ns", seq.median_ns},
        {"sequential_p99_ns", seq.p99_ns},
        {"sequential_costliest_ns", costliest.is_null() ? json(nullptr) : costliest["median_ns"]},
        {"sequential_costliest_p99_ns", costliest.is_null() ? json(nullptr) : costliest["p99_ns"]},
        {"sequential_worst_case_ns", bound_ns},
        {"merged_sequential_worst_case_ns", bound_merged_ns},
        {"sequential_fits_in_dt", bound_ns * 1e-9 < dt},
        {"dt_over_worst_case", bound_ns > 0 ? dt / (bound_ns * 1e-9) : 0.0},
        {"multiply_adds_per_second_needed", static_cast<double>(cost.max_multiply_adds) / dt},
        {"paper_multiply_adds_estimate", paper.is_null() || law.n_regions() == 0
                                             ? json(nullptr)
                                             : json(static_cast<double>(cost.max_multiply_adds) * paper.get<double>() /
                                                    static_cast<double>(law.n_regions()))}};
    // Recursive feasibility on the nominal model (empc certify).
    if (mpqp::complete(sol.status)) {
      explicit_::CertifySettings cs;
      cs.qp = &cm.qp;  // the domain's boundary rows checked against the QP's feasible set
      const explicit_::CertifyReport cert = explicit_::certify(L.file, L.spec.discrete, cs);
      json witness = nullptr;
      if (!cert.listed.empty())
        witness = {
            {"region", cert.listed.front().region},
            {"theta", std::vector<double>(cert.listed.front().witness.data(),
                                          cert.listed.front().witness.data() + cert.listed.front().witness.size())},
            {"successor",
             std::vector<double>(cert.listed.front().successor.data(),
                                 cert.listed.front().successor.data() + cert.listed.front().successor.size())}};
      row["certificate"] = {{"certified", cert.certified},
                            {"leaving_regions", cert.leaving},
                            {"leaving_share", cert.leaving_share},
                            {"leaving_parameter_share", cert.leaving_parameter_share},
                            {"boundary_rows", cert.boundary_rows},
                            {"witness", witness},
                            {"feasible_set_invariant", cert.feasible_set_invariant},
                            {"terminal_set", L.spec.mpc.terminal_set}};
    } else {
      row["certificate"] = nullptr;
    }
    std::fprintf(stderr,
                 "      N = %d: %ld regions (%s) in %.2f s, merged to %ld in %.2f s, sequential worst case %.0f us\n",
                 N, static_cast<long>(law.n_regions()), std::string(mpqp::to_string(sol.status)).c_str(),
                 sol.diagnostics.seconds, rep.regions_after, rep.seconds, bound_ns * 1e-3);
    rows.push_back(row);
    ctx.laws.push_back(std::move(L));
  }
  ctx.summary["explicit"] = {{"timing_samples", ctx.options.timing_samples}, {"cases", rows}};
}

// ---- Step 7: closed loop with the explicit controller (Fig. 9-11) ------------------------------------

namespace {

// Largest |y_tracked - r| over a trace.
double max_tracking_error(const sim::Trace& tr, Index out) {
  double e = 0;
  for (std::size_t k = 0; k < tr.t.size(); ++k) e = std::max(e, std::abs(tr.y[k](out) - tr.r[k]));
  return e;
}

json loop_json(const io::Spec& limits, const Run& run, bool step, Index out) {
  json m = metrics_json(run.metrics);
  if (!step) {  // the step figures mean nothing for a ramp or a sine
    m["rise_time"] = nullptr;
    m["settling_time"] = nullptr;
    m["overshoot_percent"] = nullptr;
  }
  m["max_tracking_error"] = max_tracking_error(run.trace, out);
  return {{"metrics", m}, {"violations", violation_breakdown(limits, run.trace)}};
}

}  // namespace

void step_closed_loop(Context& ctx) {
  const io::Spec& s = ctx.spec;
  const std::string plant = s.flexible_joint ? "nonlinear" : "linear";
  const std::string sensor = s.flexible_joint ? "encoder" : "ideal";
  const Index out = s.mpc.tracked_outputs.empty() ? 0 : s.mpc.tracked_outputs.front();
  const sim::Reference spec_ref = sim::Reference::parse(s.simulation.reference);
  const double A = spec_ref.kind == sim::Reference::Kind::step ? spec_ref.amplitude : 0.5;
  struct Case {
    std::string name, reference;
    double duration;
  };
  const std::vector<Case> refs{{"step", fmt::format("step:{}", A), s.simulation.duration},
                               {"ramp", fmt::format("ramp:{}:0:{}", A, 1.6 * A), 4.0},
                               {"sine", fmt::format("sine:{}:0.2", A), 10.0}};

  // One run: writes the trace and returns its JSON; with `online` also runs the online QP on the same
  // loop and records the largest input difference (the explicit law must give the QP's inputs).
  // With `dlqr`, also the largest input difference from that DLQR run (the report says whether the two
  // coincide from it).
  auto loop = [&](const io::Spec& sc, sim::Controller& c, const Case& cs, const std::string& file, bool step,
                  const io::Spec* online, const sim::Trace* dlqr = nullptr, sim::Trace* keep = nullptr) {
    const Run r = run_loop(sc, s, c, cs.reference, cs.duration, plant, sensor, true);
    ctx.write_trace(file, r.trace);
    json j = loop_json(s, r, step, out);
    j["trace"] = file;
    if (keep) *keep = r.trace;
    if (dlqr) {
      double du = 0;
      for (std::size_t k = 0; k < std::min(r.trace.u.size(), dlqr->u.size()); ++k)
        du = std::max(du, (r.trace.u[k] - dlqr->u[k]).cwiseAbs().maxCoeff());
      j["dlqr_max_input_difference"] = du;
    }
    if (online) {
      j["compute"] = compute_times(r.trace);
      auto on = io::with_failure_policy(*online, io::make_online_mpc(*online));
      const Run ro = run_loop(*online, s, *on, cs.reference, cs.duration, plant, sensor, true);
      double du = 0;
      for (std::size_t k = 0; k < std::min(r.trace.u.size(), ro.trace.u.size()); ++k)
        du = std::max(du, (r.trace.u[k] - ro.trace.u[k]).cwiseAbs().maxCoeff());
      j["online_mpc_max_input_difference"] = du;
    }
    return j;
  };

  json cases = json::array();
  for (const Case& c : refs) {
    json runs = json::array();
    const bool step = c.name == "step";
    auto lqr = io::make_lqr(s);
    sim::Trace dlqr;
    json jl = loop(s, *lqr, c, fmt::format("closed_loop_{}_dlqr.csv", c.name), step, nullptr, nullptr, &dlqr);
    jl["controller"] = "dlqr";
    jl["label"] = "DLQR";
    runs.push_back(jl);
    for (const ExplicitLaw& L : ctx.laws) {
      auto ex = io::with_failure_policy(L.spec, io::make_explicit_mpc(L.file));
      json je = loop(L.spec, *ex, c, fmt::format("closed_loop_{}_N{}.csv", c.name, L.horizon), step, &L.spec, &dlqr);
      je["controller"] = "explicit";
      je["label"] = fmt::format("explicit MPC, N = {}", L.horizon);
      je["N"] = L.horizon;
      runs.push_back(je);
    }
    json cs{{"name", c.name}, {"reference", c.reference}, {"duration", c.duration}, {"runs", runs}};
    // What the plant and the sensor change: the last law on its own model (linear plant, ideal sensor),
    // and the largest difference of the tracked output from it.
    if ((plant != "linear" || sensor != "ideal") && !ctx.laws.empty()) {
      const ExplicitLaw& L = ctx.laws.back();
      auto ex = io::with_failure_policy(L.spec, io::make_explicit_mpc(L.file));
      const Run ideal = run_loop(L.spec, s, *ex, c.reference, c.duration, "linear", "ideal", true);
      const std::string file = fmt::format("closed_loop_{}_N{}_model.csv", c.name, L.horizon);
      ctx.write_trace(file, ideal.trace);
      json jm = loop_json(s, ideal, step, out);
      jm["trace"] = file;
      jm["N"] = L.horizon;
      jm["plant"] = "linear";
      jm["sensor"] = "ideal";
      jm["label"] = fmt::format("explicit MPC, N = {}, linear plant, ideal sensor", L.horizon);
      cs["model_run"] = jm;
    }
    cases.push_back(cs);
  }

  // The tuning of step 5 whose DLQR violates a limit shows what the constraints do: its explicit law
  // (first horizon of step 6) on the same plant, on step 5's reference.
  json constrained = nullptr;
  if (ctx.violating_Q.size() && !ctx.options.horizons.empty()) {
    const int N = ctx.options.horizons.front();
    std::vector<std::string> sets = ctx.options.sets;
    sets.push_back(fmt::format("mpc.horizon={}", N));
    io::Spec sq = io::load_spec(ctx.options.spec, sets);
    sq.mpc.Q = ctx.violating_Q;
    sq.mpc.P.resize(0, 0);
    const mpc::CondensedMpc cm = mpc::condense(sq.mpc);
    mpqp::MpqpSettings ms;
    ms.time_limit = sq.explicit_solver.time_limit;
    ms.region_limit = sq.explicit_solver.region_limit;
    const explicit_::SolutionFile file = io::solution_file_for(sq, cm, mpqp::solve_mpqp(cm.qp, ms));
    const Case c{"constrained_step", ctx.options.constraint_reference, s.simulation.duration};
    json runs = json::array();
    auto lqr = io::make_lqr(sq);
    json jl = loop(sq, *lqr, c, "closed_loop_constrained_step_dlqr.csv", true, nullptr);
    jl["controller"] = "dlqr";
    jl["label"] = "DLQR";
    runs.push_back(jl);
    auto ex = io::with_failure_policy(sq, io::make_explicit_mpc(file));
    json je = loop(sq, *ex, c, fmt::format("closed_loop_constrained_step_N{}.csv", N), true, &sq);
    je["controller"] = "explicit";
    je["label"] = fmt::format("explicit MPC, N = {}", N);
    je["N"] = N;
    runs.push_back(je);
    constrained = {{"name", c.name},
                   {"reference", c.reference},
                   {"duration", c.duration},
                   {"weight", ctx.violating_label},
                   {"role", ctx.violating_role},
                   {"N", N},
                   {"status", std::string(mpqp::to_string(file.solution.status))},
                   {"regions", file.solution.regions.size()},
                   {"solve_seconds", file.solution.diagnostics.seconds},
                   {"runs", runs}};
  }
  ctx.summary["closed_loop"] = {
      {"plant", plant}, {"sensor", sensor}, {"saturation", true}, {"cases", cases}, {"constrained", constrained}};
}

// ---- Step 8: a 2-D slice of the partition ----------------------------------------------------------

namespace {

using Polygon = std::vector<std::array<double, 2>>;

// Clips a convex polygon by a0 x + a1 y <= b (Sutherland-Hodgman for one half-plane).
Polygon clip(const Polygon& P, double a0, double a1, double b, double tol) {
  Polygon out;
  const std::size_t n = P.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& u = P[i];
    const auto& v = P[(i + 1) % n];
    const double su = a0 * u[0] + a1 * u[1] - b, sv = a0 * v[0] + a1 * v[1] - b;
    if (su <= tol) out.push_back(u);
    if ((su <= tol) != (sv <= tol)) {
      const double w = su / (su - sv);
      out.push_back({u[0] + w * (v[0] - u[0]), u[1] + w * (v[1] - u[1])});
    }
  }
  return out;
}

// Drops vertices within `tol` of their predecessor (clipping at a vertex repeats it), cyclically.
void drop_repeated(Polygon& P, double tol) {
  Polygon out;
  for (const auto& v : P)
    if (out.empty() || std::hypot(v[0] - out.back()[0], v[1] - out.back()[1]) > tol) out.push_back(v);
  while (out.size() > 1 && std::hypot(out.front()[0] - out.back()[0], out.front()[1] - out.back()[1]) <= tol)
    out.pop_back();
  P = std::move(out);
}

double area(const Polygon& P) {
  double s = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const auto& u = P[i];
    const auto& v = P[(i + 1) % P.size()];
    s += u[0] * v[1] - v[0] * u[1];
  }
  return 0.5 * std::abs(s);
}

// Whether (x, y) lies in the counter-clockwise convex polygon P or within `margin` of it (a negative
// margin: at least -margin inside every edge).
bool inside(const Polygon& P, double x, double y, double margin) {
  for (std::size_t k = 0; k < P.size(); ++k) {
    const auto& u = P[k];
    const auto& v = P[(k + 1) % P.size()];
    const double ex = v[0] - u[0], ey = v[1] - u[1], len = std::hypot(ex, ey);
    if (len == 0) continue;
    if ((ex * (y - u[1]) - ey * (x - u[0])) / len < -margin) return false;
  }
  return true;
}

// The slice of law L through parameters i (x axis) and j (y axis), the others fixed: velocities and
// u_prev at 0, r at the step amplitude (the parameter at the start of the step response).
json slice(Context& ctx, const ExplicitLaw& L, Index i, Index j) {
  const auto& sol = L.file.solution;
  const auto& layout = L.file.layout;
  const Index p = sol.p;
  Vector fixed = Vector::Zero(p);
  const sim::Reference ref = sim::Reference::parse(L.spec.simulation.reference);
  const double r = ref.kind == sim::Reference::Kind::step ? ref.amplitude : 0.0;
  if (layout.r_offset >= 0) fixed.segment(layout.r_offset, layout.nr).setConstant(r);
  Vector lo, hi;
  explicit_::sampling_box(sol, lo, hi);
  const double x0 = lo(i), x1 = hi(i), y0 = lo(j), y1 = hi(j);
  const double box_area = (x1 - x0) * (y1 - y0);
  const double scale = std::max(x1 - x0, y1 - y0);
  const Polygon box{{x0, y0}, {x1, y0}, {x1, y1}, {x0, y1}};  // counter-clockwise
  std::vector<Polygon> polys(sol.regions.size());
  std::string csv = "region,active_constraints,vertex,x,y\n";
  long count = 0;
  double total = 0;
  // When the plane lies in a facet shared by two regions (a row that does not depend on the plane's
  // coordinates, with b = 0), both contain it. The tie is broken by a symbolic perturbation of the fixed
  // parameters along `dir`: a region keeps the plane only if the perturbed plane lies inside it, which
  // holds for exactly one of the two (their facet rows are opposite).
  Vector dir = Vector::Zero(p);
  for (Index c = 0; c < p; ++c)
    if (c != i && c != j) dir(c) = 1.0 / (static_cast<double>(c) + 1.37);
  for (std::size_t k = 0; k < sol.regions.size(); ++k) {
    const auto& reg = sol.regions[k];
    Polygon P = box;
    for (Index row = 0; row < reg.E.rows() && P.size() >= 3; ++row) {
      const double a0 = reg.E(row, i), a1 = reg.E(row, j);
      double b = reg.e(row), slope = 0;
      for (Index c = 0; c < p; ++c)
        if (c != i && c != j) {
          b -= reg.E(row, c) * fixed(c);
          slope += reg.E(row, c) * dir(c);
        }
      if (std::hypot(a0, a1) < 1e-9) {
        if (b < -1e-9 || (b <= 1e-9 && slope >= 0)) P.clear();
        continue;
      }
      P = clip(P, a0, a1, b, 1e-12 * scale);
      drop_repeated(P, 1e-12 * scale);
    }
    if (P.size() < 3 || area(P) <= 1e-12 * box_area) continue;
    ++count;
    total += area(P);
    for (std::size_t v = 0; v < P.size(); ++v)
      csv +=
          fmt::format("{},{},{},{},{}\n", k, reg.active_set.size(), v, format_double(P[v][0]), format_double(P[v][1]));
    polys[k] = std::move(P);
  }
  const std::string xn = sol.parameter_names[static_cast<std::size_t>(i)];
  const std::string yn = sol.parameter_names[static_cast<std::size_t>(j)];
  const std::string file = fmt::format("slice_N{}_{}_{}.csv", L.horizon, xn, yn);
  ctx.write(file, csv);

  // Check against point location on a grid of cell centres: a parameter that the law finds lies in the
  // polygon of its region (or, on a facet shared with the region that was kept, in that region's polygon),
  // and one that it does not find lies in no polygon.
  const int G = 100;
  long found = 0, mismatches = 0;
  Vector th = fixed;
  for (int a = 0; a < G; ++a)
    for (int b = 0; b < G; ++b) {
      th(i) = x0 + (a + 0.5) * (x1 - x0) / G;
      th(j) = y0 + (b + 0.5) * (y1 - y0) / G;
      const int reg = L.law.locate_sequential(th.data());
      if (reg >= 0) {
        ++found;
        const auto& P = polys[static_cast<std::size_t>(reg)];
        bool ok = !P.empty() && inside(P, th(i), th(j), 1e-7 * scale);
        for (std::size_t k = 0; k < polys.size() && !ok; ++k)
          ok = !polys[k].empty() && inside(polys[k], th(i), th(j), 1e-7 * scale) &&
               L.law.contains(static_cast<int>(k), th.data());
        if (!ok) ++mismatches;
      } else {
        for (const auto& P : polys)
          if (!P.empty() && inside(P, th(i), th(j), -1e-7 * scale)) {
            ++mismatches;
            break;
          }
      }
    }
  json fixed_j = json::object();
  for (Index c = 0; c < p; ++c)
    if (c != i && c != j) fixed_j[sol.parameter_names[static_cast<std::size_t>(c)]] = fixed(c);
  return {{"N", L.horizon},
          {"x", xn},
          {"y", yn},
          {"fixed", fixed_j},
          {"box", {x0, x1, y0, y1}},
          {"polygons", count},
          {"regions", sol.regions.size()},
          {"area", total},
          {"box_area", box_area},
          {"area_fraction", box_area > 0 ? total / box_area : 0.0},
          {"grid", {{"points", G * G}, {"found", found}, {"mismatches", mismatches}}},
          {"file", file}};
}

}  // namespace

void step_slice(Context& ctx) {
  json rows = json::array();
  for (const ExplicitLaw& L : ctx.laws) {
    const Index x = L.file.layout.x_offset, nx = L.file.layout.nx;
    if (nx < 2) continue;
    rows.push_back(slice(ctx, L, x, x + 1));               // theta-alpha for the flexible joint
    if (nx >= 3) rows.push_back(slice(ctx, L, x, x + 2));  // theta-dtheta
  }
  ctx.summary["slice"] = {{"cases", rows}};
}

}  // namespace empc::cli::design
