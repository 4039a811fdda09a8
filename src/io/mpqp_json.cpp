#include "empc/io/mpqp_json.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <utility>
#include <vector>
#include <nlohmann/json.hpp>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "core/json_util.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::io {

namespace {

// The region of interest {theta_lb <= theta <= theta_ub, theta_A theta <= theta_b} must hold a ball of
// parameters: an empty or flat one is a mistake in the file, not an outcome of the solve.
void check_region_of_interest(const mpc::ParametricQp& qp, const JsonReader& r) {
  const Index p = qp.p();
  for (Index j = 0; j < p; ++j)
    if (std::isfinite(qp.theta_lb(j)) &&
        qp.theta_ub(j) - qp.theta_lb(j) <= 1e-12 * std::max(1.0, std::abs(qp.theta_lb(j))))
      r.fail("theta_ub", fmt::format("entry {0}: theta_ub - theta_lb = {1:.3g}, so the region of interest is not "
                                     "full-dimensional (substitute the fixed parameter into f and b)",
                                     j, qp.theta_ub(j) - qp.theta_lb(j)));
  if (qp.theta_A.rows() == 0) return;  // a box with lb < ub is never empty
  std::vector<std::pair<Vector, double>> rows;
  for (Index j = 0; j < p; ++j) {
    Vector e = Vector::Zero(p);
    e(j) = 1;
    if (std::isfinite(qp.theta_ub(j))) rows.emplace_back(e, qp.theta_ub(j));
    if (std::isfinite(qp.theta_lb(j))) rows.emplace_back(-e, -qp.theta_lb(j));
  }
  for (Index i = 0; i < qp.theta_A.rows(); ++i) rows.emplace_back(qp.theta_A.row(i).transpose(), qp.theta_b(i));
  Matrix G(static_cast<Index>(rows.size()), p);
  Vector h(static_cast<Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    G.row(static_cast<Index>(i)) = rows[i].first.transpose();
    h(static_cast<Index>(i)) = rows[i].second;
  }
  const qp::ChebyshevBall ball = qp::chebyshev_ball(G, h);
  if (ball.status == qp::LpStatus::infeasible || ball.radius < -1e-9)
    r.fail("theta_A", "the region of interest {theta_lb <= theta <= theta_ub, theta_A theta <= theta_b} is empty");
  if (ball.status == qp::LpStatus::optimal &&
      ball.radius <= 1e-9 * std::max(1.0, ball.center.lpNorm<Eigen::Infinity>()))
    r.fail("theta_A", fmt::format("the region of interest {{theta_lb <= theta <= theta_ub, theta_A theta <= theta_b}} "
                                  "has no interior (its largest ball has radius {:.3g}): it is not full-dimensional",
                                  ball.radius));
}

}  // namespace

mpc::ParametricQp parse_mpqp_json(std::string_view text, const std::string& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(path, fmt::format("byte {}", e.byte), "not valid JSON");
  } catch (const nlohmann::json::exception& e) {  // e.g. a number that overflows a double (1e999)
    throw InputError(path, "", fmt::format("not valid JSON: {}", e.what()));
  }
  const JsonReader r(j, path,
                     {"name", "H", "f", "F", "A", "b", "B", "theta_lb", "theta_ub", "theta_A", "theta_b",
                      "parameter_names", "format", "version"});
  mpc::ParametricQp qp;
  qp.name = r.string("name", "");
  qp.H = r.matrix("H", -1, -1);
  const Index n = qp.H.rows();
  if (n == 0 || qp.H.cols() != n) r.fail("H", fmt::format("must be square and non-empty, got {}x{}", n, qp.H.cols()));
  qp.f = r.vector("f", n, false);
  qp.F = r.matrix("F", n, -1);
  const Index p = qp.F.cols();
  if (p == 0) r.fail("F", "needs at least one column (parameter)");
  qp.A = r.matrix("A", -1, n);
  const Index m = qp.A.rows();
  qp.b = r.vector("b", m, false);
  qp.B = r.matrix("B", m, p);
  qp.theta_lb = r.vector("theta_lb", p, true, -std::numeric_limits<double>::infinity());
  qp.theta_ub = r.vector("theta_ub", p, true, std::numeric_limits<double>::infinity());
  for (Index i = 0; i < p; ++i)
    if (qp.theta_lb(i) > qp.theta_ub(i))
      r.fail("theta_lb", fmt::format("entry {} ({}) is greater than theta_ub ({})", i, qp.theta_lb(i), qp.theta_ub(i)));
  if (r.has("theta_A") || r.has("theta_b")) {
    qp.theta_A = r.matrix("theta_A", -1, p);
    qp.theta_b = r.vector("theta_b", qp.theta_A.rows(), false);
  } else {
    qp.theta_A.resize(0, p);
    qp.theta_b.resize(0);
  }
  qp.parameter_names = r.strings("parameter_names", p);
  check_region_of_interest(qp, r);
  if ((qp.H - qp.H.transpose()).cwiseAbs().maxCoeff() > 1e-9 * std::max(1.0, qp.H.cwiseAbs().maxCoeff()))
    r.fail("H", "must be symmetric");
  Eigen::LLT<Matrix> llt(qp.H);
  if (llt.info() != Eigen::Success) r.fail("H", "must be positive definite (Cholesky failed)");
  const Eigen::SelfAdjointEigenSolver<Matrix> es(qp.H, Eigen::EigenvaluesOnly);
  const double lo = es.eigenvalues().minCoeff(), hi = es.eigenvalues().maxCoeff();
  if (hi > mpqp::kMaxHessianCondition * lo)
    r.fail("H", fmt::format("condition number {:.3g} is above {:.0e}: the explicit solution cannot be computed to "
                            "its accuracy (rescale the decision variables, or regularise H)",
                            hi / lo, mpqp::kMaxHessianCondition));
  try {
    qp.validate();
  } catch (const Error& e) {
    throw InputError(path, "", e.what());
  }
  return qp;
}

mpc::ParametricQp read_mpqp_json(const std::string& path) {
  const std::string text = read_file(path);
  return parse_mpqp_json(text, path);
}

std::string mpqp_to_json(const mpc::ParametricQp& qp) {
  nlohmann::ordered_json j;
  if (!qp.name.empty()) j["name"] = qp.name;
  j["H"] = to_json(qp.H);
  j["f"] = to_json(qp.f);
  j["F"] = to_json(qp.F);
  j["A"] = to_json(qp.A);
  j["b"] = to_json(qp.b);
  j["B"] = to_json(qp.B);
  j["theta_lb"] = to_json(qp.theta_lb);
  j["theta_ub"] = to_json(qp.theta_ub);
  if (qp.theta_A.rows() > 0) {
    j["theta_A"] = to_json(qp.theta_A);
    j["theta_b"] = to_json(qp.theta_b);
  }
  if (!qp.parameter_names.empty()) j["parameter_names"] = qp.parameter_names;
  return j.dump() + "\n";
}

void write_mpqp_json(const std::string& path, const mpc::ParametricQp& qp) {
  write_file_atomic(path, mpqp_to_json(qp));
}

}  // namespace empc::io
