// Small dense LPs  min c'x  s.t.  A x <= b  (x free): the entry points, which check and scale the
// problem and hand it to the primal simplex (simplex.hpp, where the method is described).
#include "empc/qp/lp_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "empc/core/error.hpp"
#include "qp/simplex.hpp"

namespace empc::qp {

std::string_view to_string(LpStatus status) {
  switch (status) {
    case LpStatus::optimal: return "optimal";
    case LpStatus::infeasible: return "infeasible";
    case LpStatus::unbounded: return "unbounded";
    case LpStatus::iteration_limit: return "iteration limit";
    case LpStatus::numerical_error: return "numerical error";
    case LpStatus::objective_limit: return "objective limit reached";
  }
  return "unknown";
}

namespace {

void check_rows(const Matrix& A, const Vector& b) {
  if (b.size() != A.rows())
    throw Error(fmt::format("b: expected a vector of size {} (the rows of A), got {}", A.rows(), b.size()));
  if (!A.allFinite()) check_finite(A, "A");
  if (!b.allFinite()) check_finite(b, "b");
}

void check_settings(const LpSettings& settings) {
  if (settings.max_iterations < 0) throw Error("settings.max_iterations: must be >= 0");
  if (std::isnan(settings.objective_limit)) throw Error("settings.objective_limit: must not be NaN");
}

void check_cost(const Eigen::Ref<const Vector>& c, Index cols, Index rows) {
  const Index n = c.size();
  if (n == 0) throw Error("c: expected a nonempty vector");
  if (cols != n && rows > 0)
    throw Error(fmt::format("A: expected {} columns (the size of c), got {}x{}", n, rows, cols));
  if (!c.allFinite()) check_finite(Vector(c), "c");
}

void check_start(const Eigen::Ref<const Vector>& x_start, Index n) {
  if (x_start.size() != n)
    throw Error(fmt::format("x_start: expected a vector of size {} (the size of c), got {}", n, x_start.size()));
  if (!x_start.allFinite()) check_finite(Vector(x_start), "x_start");
}

// The solve of a scaled table t (its columns: the size of c), the result in `res`.
void solve_scaled(const detail::Table& t, const Eigen::Ref<const Vector>& c, const double* x_start,
                  const LpSettings& settings, LpResult& res, const std::vector<int>* start_basis = nullptr) {
  const Index n = c.size(), m = t.m;
  res.x.setZero(n);
  if (settings.duals)
    res.dual.setZero(m);
  else
    res.dual.resize(0);
  res.basis.clear();
  res.objective = 0.0;
  res.iterations = 0;
  const double feas_tol = settings.feasibility_tolerance;
  const int nn = static_cast<int>(n);
  if (t.zero_row_b < -feas_tol) {  // a zero row of A with b < 0
    res.status = LpStatus::infeasible;
    return;
  }
  detail::Workspace& w = detail::workspace();
  thread_local std::vector<double> cost;
  cost.assign(c.data(), c.data() + nn);
  int iterations = 0;
  bool ran2 = false;
  LpStatus st = LpStatus::numerical_error;
  if (start_basis && !start_basis->empty() &&
      detail::solve_table_from_basis(t, w, settings, start_basis->data(), static_cast<int>(start_basis->size()),
                                     x_start, c.cwiseAbs().maxCoeff(), iterations, cost, st))
    ran2 = true;
  bool start_ok = false;
  if (!ran2 && x_start) {  // the slacks b - A x_start, column by column (each row's sum in the same order)
    std::vector<double>& sl = w.start_slack;
    sl.assign(t.bh.begin(), t.bh.begin() + t.rows);
    for (int k = 0; k < nn; ++k) {
      const double* col = t.P.data() + static_cast<size_t>(k) * static_cast<size_t>(t.ld);
      const double xk = x_start[k];
      for (int i = 0; i < t.rows; ++i) sl[static_cast<size_t>(i)] -= col[i] * xk;
    }
    start_ok = std::all_of(sl.begin(), sl.end(), [&](double v) { return v >= -feas_tol; });
  }
  if (!ran2)
    st = detail::solve_table(t, w, settings, start_ok ? x_start : nullptr, c.cwiseAbs().maxCoeff(), iterations, ran2,
                             cost);
  res.iterations = iterations;
  res.status = st;
  if (!ran2) {
    if (st == LpStatus::infeasible)
      for (int k = 0; k < nn; ++k) res.x(k) = cost[static_cast<size_t>(k)];
    return;
  }
  const detail::Simplex& s2 = w.s2;
  for (int k = 0; k < nn; ++k) res.x(k) = s2.x[static_cast<size_t>(k)];
  res.objective = c.dot(res.x);
  if (st == LpStatus::objective_limit && !(res.objective <= settings.objective_limit))
    res.status = LpStatus::numerical_error;  // the product-form x drifted: not a proven point
  if (st != LpStatus::optimal) return;
  for (int j = 0; j < nn; ++j) {
    const int r = s2.basis[static_cast<size_t>(j)];
    if (r < 0) continue;
    const int i = t.orig[static_cast<size_t>(r)];
    if (settings.duals) res.dual(i) = std::max(0.0, s2.multiplier(j)) * t.scale[static_cast<size_t>(r)];
    res.basis.push_back(i);
  }
  std::sort(res.basis.begin(), res.basis.end());
}

LpResult solve_once(const Vector& c, const Matrix& A, const Vector& b, const Vector* x_start,
                    const LpSettings& settings) {
  detail::Workspace& w = detail::workspace();
  detail::scale_rows(A, b, w.table);
  LpResult res;
  solve_scaled(w.table, c, x_start ? x_start->data() : nullptr, settings, res);
  return res;
}

}  // namespace

LpResult solve_lp(const Vector& c, const Matrix& A, const Vector& b, const LpSettings& settings) {
  check_cost(c, A.cols(), A.rows());
  check_rows(A, b);
  check_settings(settings);
  return solve_once(c, A, b, nullptr, settings);
}

LpResult solve_lp(const Vector& c, const Matrix& A, const Vector& b, const Vector& x_start,
                  const LpSettings& settings) {
  check_cost(c, A.cols(), A.rows());
  check_rows(A, b);
  check_settings(settings);
  check_start(x_start, c.size());
  return solve_once(c, A, b, &x_start, settings);
}

LpTable::LpTable(const Matrix& A, const Vector& b) {
  if (A.cols() == 0) throw Error("A: expected at least one column");
  check_rows(A, b);
  auto t = std::make_shared<detail::Table>();
  detail::scale_rows(A, b, *t);
  table_ = std::move(t);
}

Index LpTable::rows() const { return table_ ? table_->m : 0; }
Index LpTable::cols() const { return table_ ? table_->nn : 0; }

namespace {

LpStatus solve_table_lp(const LpTable& table, const Eigen::Ref<const Vector>& c,
                        const Eigen::Ref<const Vector>& x_start, const std::vector<int>* start_basis, LpResult& out,
                        const LpSettings& settings) {
  if (table.empty()) throw Error("table: empty (no constraints were given)");
  if (c.size() != table.cols())
    throw Error(
        fmt::format("c: expected a vector of size {} (the columns of the table), got {}", table.cols(), c.size()));
  check_cost(c, table.cols(), table.rows());
  check_settings(settings);
  check_start(x_start, c.size());
  solve_scaled(table.data(), c, x_start.data(), settings, out, start_basis);
  return out.status;
}

}  // namespace

LpStatus solve_lp(const LpTable& table, const Eigen::Ref<const Vector>& c, const Eigen::Ref<const Vector>& x_start,
                  LpResult& out, const LpSettings& settings) {
  return solve_table_lp(table, c, x_start, nullptr, out, settings);
}

LpStatus solve_lp(const LpTable& table, const Eigen::Ref<const Vector>& c, const Eigen::Ref<const Vector>& x_start,
                  const std::vector<int>& start_basis, LpResult& out, const LpSettings& settings) {
  return solve_table_lp(table, c, x_start, &start_basis, out, settings);
}

}  // namespace empc::qp
