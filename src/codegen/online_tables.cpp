// The tables of the generated online MPC (online_tables.hpp): what qp::DualActiveSetSolver::setup
// computes from (H, A), computed the same way, and the parametric parts of the QP folded into the
// least-distance offsets and the output map, so that the generated code never forms f or b.
#include "codegen/online_tables.hpp"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "codegen/c_names.hpp"
#include "empc/core/error.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::codegen {

OnlineTolerances online_tolerances(RealType real) {
  const qp::QpSettings lib;
  if (real == RealType::float64)
    return {lib.primal_tolerance, lib.dual_tolerance, std::max(lib.pivot_tolerance, 1e-15), 1e-8};
  return {1e-5, 1e-6, 1e-4, 1e-3};
}

namespace online_tables_detail {

std::vector<double> row_of(const Matrix& X, Index i) {
  std::vector<double> r(static_cast<std::size_t>(X.cols()));
  for (Index j = 0; j < X.cols(); ++j) r[static_cast<std::size_t>(j)] = X(i, j);
  return r;
}

// [X_i x_i] of every row i in `rows`.
std::vector<std::vector<double>> affine_rows(const Matrix& X, const Vector& x, const std::vector<Index>& rows) {
  std::vector<std::vector<double>> out;
  for (const Index i : rows) {
    std::vector<double> r = row_of(X, i);
    r.push_back(x(i));
    out.push_back(std::move(r));
  }
  return out;
}

// Every number finite and, for float, within its range (c_literal throws otherwise), naming the table.
void check_table(const std::vector<std::vector<double>>& table, const char* name, bool as_float) {
  for (std::size_t i = 0; i < table.size(); ++i)
    for (std::size_t j = 0; j < table[i].size(); ++j) {
      try {
        (void)c_literal(table[i][j], as_float);
      } catch (const Error& e) {
        throw Error(fmt::format("online codegen: table {}[{}][{}]: {}", name, i, j, e.what()));
      }
    }
}

std::size_t workspace_bytes(const OnlineTables& t, std::size_t real) {
  const std::size_t n = static_cast<std::size_t>(t.n), m = static_cast<std::size_t>(t.m), cap = n + 1;
  std::size_t bytes = real * (m + n + 5 * cap + cap * cap) + 4 * (cap + 1) + m;
  const std::size_t align = std::max<std::size_t>(real, 4);
  return (bytes + align - 1) / align * align;
}

}  // namespace online_tables_detail

OnlineTables make_online_tables(const mpc::ParametricQp& qp, Index n_output, const OnlineCodegenSettings& settings) {
  using namespace online_tables_detail;
  require(detail::is_c_identifier(settings.prefix),
          fmt::format("online codegen: prefix '{}' is not a C identifier (letters, digits and _, not starting with a "
                      "digit, at most 40 characters, no C keyword)",
                      settings.prefix));
  require(settings.max_iterations >= 1,
          fmt::format("online codegen: max_iterations must be >= 1, got {}", settings.max_iterations));
  qp.validate();
  const qp::DualActiveSetSolver library(qp.H, qp.A);  // the library's own checks of H and A
  const Index n = qp.n(), p = qp.p();
  require(n_output >= 1 && n_output <= n,
          fmt::format("online codegen: n_output must be between 1 and {}, got {}", n, n_output));
  // As DualActiveSetSolver::setup: H = R'R, R^{-1} upper triangular, M = A R^{-1}.
  const Eigen::LLT<Matrix> llt(0.5 * (qp.H + qp.H.transpose()));
  const Matrix R = llt.matrixU();
  Matrix Rinv = R.triangularView<Eigen::Upper>().solve(Matrix::Identity(n, n));
  Rinv.triangularView<Eigen::StrictlyLower>().setZero();
  const Matrix AR = qp.m() > 0 ? Matrix(qp.A * Rinv) : Matrix(0, n);
  double max_norm = 0.0;
  for (Index i = 0; i < qp.m(); ++i) max_norm = std::max(max_norm, AR.row(i).norm());
  OnlineTables t;
  std::vector<Index> zero;
  Matrix Mn = Matrix::Zero(qp.m(), n);
  Vector inv_norm = Vector::Zero(qp.m());
  for (Index i = 0; i < qp.m(); ++i) {
    const double nrm = AR.row(i).norm();
    if (nrm == 0.0 || nrm <= 1e-14 * max_norm || qp.A.row(i).cwiseAbs().maxCoeff() == 0.0) {
      zero.push_back(i);
      continue;
    }
    t.rows.push_back(i);
    inv_norm(i) = 1.0 / nrm;
    for (Index j = 0; j < n; ++j) Mn(i, j) = AR(i, j) / nrm;
  }
  require(!t.rows.empty(), "online codegen: the QP has no constraint on its variables (nothing for a solver to do)");
  // v = R^{-T} (f + F theta) and d = b / |row| + M v, as affine maps of theta.
  const Matrix V = Rinv.transpose() * qp.F;
  const Vector v0 = Rinv.transpose() * qp.f;
  const Matrix D = inv_norm.asDiagonal() * qp.B + Mn * V;
  const Vector d0 = inv_norm.cwiseProduct(qp.b) + Mn * v0;
  // The first rows of z = R^{-1} (u - v): R^{-1} u - R^{-1} R^{-T} (f + F theta).
  const Matrix G = Rinv.topRows(n_output) * V;
  const Vector g0 = Rinv.topRows(n_output) * v0;
  t.n = n;
  t.m = static_cast<Index>(t.rows.size());
  t.p = p;
  t.q = n_output;
  for (const Index i : t.rows) t.M.push_back(row_of(Mn, i));
  t.d = affine_rows(D, d0, t.rows);
  for (Index i = 0; i < n_output; ++i) t.out_u.push_back(row_of(Rinv, i));
  std::vector<Index> outputs;
  for (Index i = 0; i < n_output; ++i) outputs.push_back(i);
  t.out_p = affine_rows(G, g0, outputs);
  t.zero_row_b = affine_rows(qp.B, qp.b, zero);
  const bool as_float = settings.real == RealType::float32;
  check_table(t.M, "M", as_float);
  check_table(t.d, "d", as_float);
  check_table(t.out_u, "out_u", as_float);
  check_table(t.out_p, "out_p", as_float);
  check_table(t.zero_row_b, "zero_row_b", as_float);
  for (Index j = 0; j < p; ++j) {
    const double lo = qp.theta_lb(j), hi = qp.theta_ub(j);
    t.example_param.push_back(std::isfinite(lo) && std::isfinite(hi) ? 0.5 * (lo + hi) : 0.0);
  }
  OnlineCodegenReport& r = t.report;
  r.n_parameter = p;
  r.n_output = n_output;
  r.n_variable = n;
  r.n_constraint = t.m;
  r.n_zero_rows = static_cast<Index>(zero.size());
  const std::size_t real = as_float ? 4 : 8;
  const auto cells = [](const std::vector<std::vector<double>>& x) {
    std::size_t c = 0;
    for (const auto& row : x) c += row.size();
    return c;
  };
  r.table_bytes = real * (cells(t.M) + cells(t.d) + cells(t.out_u) + cells(t.out_p) + cells(t.zero_row_b));
  r.workspace_bytes = workspace_bytes(t, real);
  const OnlineTolerances tol = online_tolerances(settings.real);
  r.primal_tolerance = tol.primal;
  r.dual_tolerance = tol.dual;
  r.pivot_tolerance = tol.pivot;
  r.accuracy = tol.accuracy;
  return t;
}

}  // namespace empc::codegen
