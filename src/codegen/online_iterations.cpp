// The measured iteration count of the online MPC's solver (online_iterations.hpp).
#include "empc/codegen/online_iterations.hpp"

#include "codegen/online_tables.hpp"

#include <fmt/format.h>

#include <cmath>
#include <random>

#include "empc/core/error.hpp"
#include "empc/mpqp/feasible_extent.hpp"

namespace empc::codegen {

void parameter_box(const mpc::ParametricQp& qp, Vector& lo, Vector& hi, const char* who) {
  mpqp::feasible_extent(qp, lo, hi, true);
  for (Index j = 0; j < qp.p(); ++j) {
    const std::string name = j < static_cast<Index>(qp.parameter_names.size())
                                 ? qp.parameter_names[static_cast<std::size_t>(j)]
                                 : std::string("unnamed");
    require(std::isfinite(lo(j)) && std::isfinite(hi(j)),
            fmt::format("{}: parameter {} ({}) is unbounded over the feasible set: no box to sample", who, j, name));
  }
}

namespace online_iterations_detail {

// Solves at theta and counts; returns the status.
struct Solve {
  Solve(const mpc::ParametricQp& problem, const qp::QpSettings& settings, IterationMeasurement& out)
      : qp(problem), solver(problem.H, problem.A, settings), f(problem.n()), b(problem.m()), m(out) {}
  const mpc::ParametricQp& qp;
  qp::DualActiveSetSolver solver;
  qp::QpResult result;
  Vector f, b;
  IterationMeasurement& m;

  qp::QpStatus operator()(const Vector& theta, int& iterations) {
    f.noalias() = qp.F * theta;
    f += qp.f;
    b.noalias() = qp.B * theta;
    b += qp.b;
    const qp::QpStatus st = solver.solve(f, b, result);
    iterations = result.iterations;
    if (st == qp::QpStatus::optimal) {
      if (static_cast<std::size_t>(iterations) >= m.histogram.size())
        m.histogram.resize(static_cast<std::size_t>(iterations) + 1, 0);
      ++m.histogram[static_cast<std::size_t>(iterations)];
      if (iterations > m.max_iterations() || m.worst_parameter.size() == 0) m.worst_parameter = theta;
    }
    return st;
  }
};

bool in_parameter_set(const mpc::ParametricQp& qp, const Vector& theta) {
  if (qp.theta_A.rows() == 0) return true;
  return ((qp.theta_A * theta - qp.theta_b).array() <= 0.0).all();
}

}  // namespace online_iterations_detail

std::string IterationMeasurement::statement() const {
  if (!measured) return "not measured";
  if (feasible() == 0) return fmt::format("not measured: no feasible parameter among the {} tried", draws + points);
  std::string over =
      fmt::format("{} random feasible parameters of {} drawn in the parameter box", random_feasible, draws);
  if (points > 0)
    over += fmt::format(", {} feasible of the {} {}", points_feasible, points,
                        points_label.empty() ? std::string("given parameters") : points_label);
  std::string failed;
  if (random_failed + points_failed > 0)
    failed = fmt::format("; {} parameters ended without an answer (iteration limit or numerical error)",
                         random_failed + points_failed);
  return fmt::format("measured, not certified: at most {} iterations over {} feasible parameters ({}){}",
                     max_iterations(), feasible(), over, failed);
}

IterationMeasurement measure_iterations(const mpc::ParametricQp& qp, const IterationSettings& settings) {
  using namespace online_iterations_detail;
  qp.validate();
  require(settings.samples >= 0, fmt::format("measure_iterations: samples must be >= 0, got {}", settings.samples));
  require(settings.max_draws >= 0,
          fmt::format("measure_iterations: max_draws must be >= 0, got {}", settings.max_draws));
  for (std::size_t i = 0; i < settings.points.size(); ++i) {
    require(settings.points[i].size() == qp.p(),
            fmt::format("measure_iterations: point {} has {} entries, the QP {} parameters", i,
                        settings.points[i].size(), qp.p()));
    require(settings.points[i].allFinite(), fmt::format("measure_iterations: point {} is not finite", i));
  }
  IterationMeasurement m;
  m.measured = true;
  m.points_label = settings.points_label;
  parameter_box(qp, m.box_lo, m.box_hi, "measure_iterations");
  Solve solve(qp, settings.qp, m);
  int iterations = 0;
  for (const Vector& theta : settings.points) {
    ++m.points;
    const qp::QpStatus st = solve(theta, iterations);
    if (st == qp::QpStatus::optimal) {
      ++m.points_feasible;
      m.max_points = std::max(m.max_points, iterations);
    } else if (st != qp::QpStatus::infeasible) {
      ++m.points_failed;
    }
  }
  const long max_draws = settings.max_draws > 0 ? settings.max_draws : 50 * settings.samples;
  std::mt19937_64 gen(settings.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  Vector theta(qp.p());
  while (m.random_feasible < settings.samples && m.draws < max_draws) {
    for (Index j = 0; j < qp.p(); ++j) theta(j) = m.box_lo(j) + (m.box_hi(j) - m.box_lo(j)) * unit(gen);
    ++m.draws;
    if (!in_parameter_set(qp, theta)) continue;
    const qp::QpStatus st = solve(theta, iterations);
    if (st == qp::QpStatus::optimal) {
      ++m.random_feasible;
      m.max_random = std::max(m.max_random, iterations);
    } else if (st == qp::QpStatus::infeasible) {
      ++m.random_infeasible;
    } else {
      ++m.random_failed;
    }
  }
  return m;
}

}  // namespace empc::codegen
