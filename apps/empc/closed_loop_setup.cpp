#include "closed_loop_setup.hpp"

#include <cmath>
#include <cstdio>

#include <fmt/format.h>

#include "empc/core/error.hpp"
#include "empc/io/setup.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::cli {

nlohmann::ordered_json metrics_json(const sim::Metrics& m) {
  using json = nlohmann::ordered_json;
  auto num = [](double x) { return std::isfinite(x) ? json(x) : json(nullptr); };
  return json{{"rise_time", num(m.rise_time)},
              {"settling_time", num(m.settling_time)},
              {"overshoot_percent", m.overshoot_percent},
              {"peak_abs_alpha", m.peak_abs_alpha},
              {"max_abs_u", m.max_abs_u},
              {"max_abs_du", m.max_abs_du},
              {"constraint_violations", m.constraint_violations},
              {"max_violation", m.max_violation},
              {"tracking_rms", m.tracking_rms},
              {"controller_failures", m.controller_failures}};
}

explicit_::SolutionFile explicit_solution(const io::Spec& spec, const std::string& solution_path) {
  const auto cm = mpc::condense(spec.mpc);
  if (!solution_path.empty()) {
    // A law made for another plant or parameter layout would be evaluated on the wrong parameters.
    explicit_::SolutionFile f = explicit_::load_solution(solution_path);
    if (f.kind != "mpc") return f;  // make_explicit_mpc names the problem
    const auto& a = f.layout;
    const auto& b = cm.layout;
    if (a.nx != b.nx || a.nu_prev != b.nu_prev || a.nr != b.nr || f.n_output != cm.nu)
      throw InputError(solution_path, "layout",
                       fmt::format("the solution was made for {} states, {} previous inputs, {} references and {} "
                                   "inputs; the spec {} has {}, {}, {} and {}",
                                   a.nx, a.nu_prev, a.nr, f.n_output, spec.path, b.nx, b.nu_prev, b.nr, cm.nu));
    if (std::abs(f.dt - spec.discrete.dt) > 1e-9 * spec.discrete.dt)
      throw InputError(solution_path, "dt",
                       fmt::format("the solution was made at dt = {} s, the spec {} samples at {} s (solve the spec "
                                   "at this sampling time, or pass --set model.dt={} / --period {})",
                                   f.dt, spec.path, spec.discrete.dt, f.dt, f.dt));
    return f;
  }
  mpqp::MpqpSettings s;
  s.time_limit = spec.explicit_solver.time_limit;
  s.region_limit = spec.explicit_solver.region_limit;
  explicit_::SolutionFile file = io::solution_file_for(spec, cm, mpqp::solve_mpqp(cm.qp, s));
  if (!mpqp::complete(file.solution.status))
    std::fprintf(stderr, "empc: warning: the explicit solution is incomplete (%s)\n",
                 std::string(mpqp::to_string(file.solution.status)).c_str());
  return file;
}

std::unique_ptr<sim::Controller> make_controller(const io::Spec& spec, const std::string& kind,
                                                 const std::string& solution_path) {
  if (kind == "lqr") return io::make_lqr(spec);
  if (kind == "mpc") return io::make_online_mpc(spec);
  return io::make_explicit_mpc(explicit_solution(spec, solution_path));
}

}  // namespace empc::cli
