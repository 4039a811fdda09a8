// The simplex's tables, workspace and two-phase solve (simplex.hpp).
#include "qp/simplex.hpp"

#include <cmath>
#include <type_traits>

namespace empc::qp::detail {

Workspace& workspace() {
  thread_local Workspace w;
  return w;
}

namespace {

// f(std::integral_constant<int, nv>) for the kernels' fixed sizes 2..8, else f(... 0) (any size).
template <class F>
auto with_columns(int nv, F&& f) {
  switch (nv) {
    case 2: return f(std::integral_constant<int, 2>{});
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 5: return f(std::integral_constant<int, 5>{});
    case 6: return f(std::integral_constant<int, 6>{});
    case 7: return f(std::integral_constant<int, 7>{});
    case 8: return f(std::integral_constant<int, 8>{});
    default: return f(std::integral_constant<int, 0>{});
  }
}

// w.s2 set up for Phase II over table t (its basis, point and cost still to be set).
Simplex& phase2_of(const Table& t, Workspace& w, const LpSettings& settings) {
  Simplex& s2 = w.s2;
  s2.P = t.P.data();
  s2.ld = t.ld;
  s2.bh = t.bh.data();
  s2.settings = &settings;
  s2.init(t.nn, t.rows);
  return s2;
}

}  // namespace

bool refactor_fixed(Simplex& s) {
  return with_columns(s.nv, [&](auto n) { return s.refactor<decltype(n)::value>(); });
}

LpStatus run_fixed(Simplex& s) {
  return with_columns(s.nv, [&](auto n) { return s.run<decltype(n)::value>(); });
}

void row_squared_norms(const Matrix& A, std::vector<double>& sq) {
  const auto mm = static_cast<size_t>(A.rows());
  sq.assign(mm, 0.0);
  for (Index k = 0; k < A.cols(); ++k) {
    const double* col = A.data() + static_cast<size_t>(k) * mm;
    for (size_t i = 0; i < mm; ++i) sq[i] += col[i] * col[i];
  }
}

void scale_rows(const Matrix& A, const Vector& b, Table& t) {
  const int nn = static_cast<int>(A.cols()), mm = static_cast<int>(A.rows());
  t.reset(nn, mm);
  thread_local std::vector<double> sq;
  row_squared_norms(A, sq);
  double max_norm = 0.0;
  for (int i = 0; i < mm; ++i) max_norm = std::max(max_norm, sq[static_cast<size_t>(i)]);
  max_norm = std::sqrt(max_norm);
  for (int i = 0; i < mm; ++i) {
    const double nrm = std::sqrt(sq[static_cast<size_t>(i)]);
    if (nrm == 0.0 || nrm <= 1e-13 * max_norm) {
      t.zero_row_b = std::min(t.zero_row_b, b(i));
      continue;
    }
    const int r = t.rows++;
    const double inv = 1.0 / nrm;
    t.scale[static_cast<size_t>(r)] = inv;
    t.orig[static_cast<size_t>(r)] = i;
    for (int k = 0; k < nn; ++k) t.at(r, k) = A(i, k) * inv;
    t.bh[static_cast<size_t>(r)] = b(i) * inv;
  }
  t.finish();
}

LpStatus solve_table(const Table& t, Workspace& w, const LpSettings& settings, const double* x_start, double cost_scale,
                     int& iterations, bool& ran_phase2, std::vector<double>& x_out) {
  const int nn = t.nn, mm = t.rows;
  const double feas_tol = settings.feasibility_tolerance;
  ran_phase2 = false;
  iterations = 0;
  w.x0.assign(static_cast<size_t>(nn), 0.0);
  w.start_basis.resize(static_cast<size_t>(nn));
  for (int l = 0; l < nn; ++l) w.start_basis[static_cast<size_t>(l)] = -(l + 1);
  bool need_phase1 = false;
  if (x_start) {
    for (int k = 0; k < nn; ++k) w.x0[static_cast<size_t>(k)] = x_start[k];
  } else {
    for (int i = 0; i < mm; ++i)
      if (t.bh[static_cast<size_t>(i)] < -feas_tol) need_phase1 = true;
  }
  if (need_phase1) {
    // Phase I from x = 0, t = max violation, with the most violated row and unit rows as basis.
    Simplex& s = w.s1;
    s.P = t.P.data();
    s.ld = t.ld;
    s.bh = t.bh.data();
    s.settings = &settings;
    s.init(nn + 1, mm + 1);
    w.c.assign(static_cast<size_t>(nn + 1), 0.0);
    w.c[static_cast<size_t>(nn)] = 1.0;
    s.c = w.c.data();
    s.cost_tol = settings.optimality_tolerance;
    s.stop_row = mm;
    int worst = -1;
    double tv = 0.0;
    for (int i = 0; i < mm; ++i)
      if (-t.bh[static_cast<size_t>(i)] > tv) {
        tv = -t.bh[static_cast<size_t>(i)];
        worst = i;
      }
    for (int l = 0; l < nn; ++l) s.basis[static_cast<size_t>(l)] = -(l + 1);
    s.basis[static_cast<size_t>(nn)] = worst;
    s.in_basis[static_cast<size_t>(worst)] = 1;
    if (!refactor_fixed(s)) return LpStatus::numerical_error;
    const LpStatus st = run_fixed(s);
    iterations = s.iterations;
    if (st != LpStatus::optimal) return st == LpStatus::unbounded ? LpStatus::numerical_error : st;
    if (s.x[static_cast<size_t>(nn)] > feas_tol) {
      x_out.assign(s.x.begin(), s.x.begin() + nn);
      return LpStatus::infeasible;
    }
    for (int k = 0; k < nn; ++k) w.x0[static_cast<size_t>(k)] = s.x[static_cast<size_t>(k)];
    if (s.in_basis[static_cast<size_t>(mm)]) {
      int l = 0;
      for (int j = 0; j < nn + 1; ++j)
        if (s.basis[static_cast<size_t>(j)] != mm)
          w.start_basis[static_cast<size_t>(l++)] = s.basis[static_cast<size_t>(j)];
    }
  }

  // Phase II (the cost is w.c[0..nn), set by the caller before; Phase I used w.c, so restore).
  Simplex& s2 = phase2_of(t, w, settings);
  s2.c = x_out.data();  // the caller passes the cost in x_out (size nn)
  s2.cost_tol = settings.optimality_tolerance * std::max(1.0, cost_scale);
  s2.iterations = iterations;
  for (int k = 0; k < nn; ++k) s2.x[static_cast<size_t>(k)] = w.x0[static_cast<size_t>(k)];
  for (int j = 0; j < nn; ++j) {
    const int r = w.start_basis[static_cast<size_t>(j)];
    s2.basis[static_cast<size_t>(j)] = r;
    if (r >= 0) s2.in_basis[static_cast<size_t>(r)] = 1;
  }
  if (!refactor_fixed(s2)) {
    // Should not happen (the Phase I basis minus the t bound is nonsingular); restart from unit rows.
    for (int j = 0; j < nn; ++j) {
      const int r = s2.basis[static_cast<size_t>(j)];
      if (r >= 0) s2.in_basis[static_cast<size_t>(r)] = 0;
      s2.basis[static_cast<size_t>(j)] = -(j + 1);
    }
    for (int k = 0; k < nn; ++k) s2.x[static_cast<size_t>(k)] = w.x0[static_cast<size_t>(k)];
    if (!refactor_fixed(s2)) return LpStatus::numerical_error;
  }
  ran_phase2 = true;
  s2.stop_cost = settings.objective_limit;
  const LpStatus st = run_fixed(s2);
  iterations = s2.iterations;
  return st;
}

bool solve_table_from_basis(const Table& t, Workspace& w, const LpSettings& settings, const int* basis, int rows,
                            const double* x_start, double cost_scale, int& iterations, std::vector<double>& cost,
                            LpStatus& status) {
  const int nn = t.nn, mm = t.rows;
  if (rows < 1 || rows > nn || (rows < nn && !x_start)) return false;
  Simplex& s2 = phase2_of(t, w, settings);
  for (int j = 0; j < rows; ++j) {
    // basis[j]: a row of the caller's A; its row in the table (rows are kept in order).
    const auto it = std::lower_bound(t.orig.begin(), t.orig.begin() + mm, basis[j]);
    if (it == t.orig.begin() + mm || *it != basis[j]) return false;
    const int r = static_cast<int>(it - t.orig.begin());
    if (s2.in_basis[static_cast<size_t>(r)]) return false;
    s2.basis[static_cast<size_t>(j)] = r;
    s2.in_basis[static_cast<size_t>(r)] = 1;
  }
  if (rows < nn) {
    // Unit rows for the coordinates that the rows leave free: elimination with the largest entry of
    // each row as its pivot (the rows' columns taken in turn); a row (nearly) dependent on the
    // earlier ones fails. The unit rows hold those coordinates at x_start's.
    std::vector<double>& g = s2.gj;  // scratch (refactor() rewrites it)
    thread_local std::vector<char> pivot;
    pivot.assign(static_cast<size_t>(nn), 0);
    for (int j = 0; j < rows; ++j)
      for (int k = 0; k < nn; ++k) g[static_cast<size_t>(j * nn + k)] = s2.a(s2.basis[static_cast<size_t>(j)], k);
    for (int j = 0; j < rows; ++j) {
      double* gj = &g[static_cast<size_t>(j * nn)];
      int col = -1;
      for (int k = 0; k < nn; ++k)
        if (!pivot[static_cast<size_t>(k)] && (col < 0 || std::abs(gj[k]) > std::abs(gj[col]))) col = k;
      if (col < 0 || !(std::abs(gj[col]) > 1e-9)) return false;
      pivot[static_cast<size_t>(col)] = 1;
      for (int i = j + 1; i < rows; ++i) {
        double* gi = &g[static_cast<size_t>(i * nn)];
        const double f = gi[col] / gj[col];
        for (int k = 0; k < nn; ++k) gi[k] -= f * gj[k];
      }
    }
    int j = rows;
    for (int k = 0; k < nn; ++k)
      if (!pivot[static_cast<size_t>(k)]) s2.basis[static_cast<size_t>(j++)] = -(k + 1);
    for (int k = 0; k < nn; ++k) s2.x[static_cast<size_t>(k)] = x_start[k];
  }
  if (!refactor_fixed(s2)) return false;
  const double feas_tol = settings.feasibility_tolerance;
  for (int i = 0; i < mm; ++i)
    if (s2.slack[static_cast<size_t>(i)] < -feas_tol) return false;
  s2.c = cost.data();
  s2.cost_tol = settings.optimality_tolerance * std::max(1.0, cost_scale);
  s2.stop_cost = settings.objective_limit;
  status = run_fixed(s2);
  iterations = s2.iterations;
  return true;
}

}  // namespace empc::qp::detail
