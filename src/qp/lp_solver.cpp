// Small dense LPs  min c'x  s.t.  A x <= b  (x free) by a primal simplex on the inequality form.
//
// The basis is a set of nv rows whose matrix B (nv x nv) is nonsingular; x solves B x = rhs. Basis
// rows are constraint rows (held at equality) or "artificial" unit rows e_l, which only say "keep
// coordinate l fixed for now": they carry no bound, so they may be left in either direction and
// must have a zero multiplier at an optimum. Starting from an all-artificial basis at a feasible
// point avoids any need for a vertex to exist (A may be rank deficient). Multipliers are
// y = -B^{-T} c; a basis row j with y_j < 0 (or an artificial with y_j != 0) is released along
// d = +-B^{-1} e_j, the ratio test finds the blocking row that replaces it, and B^{-1} is updated by
// a rank-one (product form) update and refactored every few pivots.
//
// Rows are scaled to unit norm, so tolerances are distances. Pivoting uses Dantzig's rule with a
// Harris two-pass ratio test (large pivots); after a run of degenerate steps it switches to Bland's
// smallest-index rule, which cannot cycle.
//
// Phase I minimises t over  A x - t 1 <= b,  t >= 0  from x = 0; it stops as soon as t reaches 0,
// and its basis (minus the bound on t) starts Phase II. Phase I is skipped when a feasible start is
// known: the origin, a caller's point, or for the Chebyshev ball (x, r) = (0, min_i b_i / |a_i|).
//
// Speed (the mpQP solver calls this ~10^5 times on 7 x 50 problems): the scaled table is stored
// column-major without its zero rows, so the slack and ratio-test products are contiguous axpys;
// all work arrays live in a thread_local workspace (no allocation per call besides the result).
#include "empc/qp/lp_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "empc/core/error.hpp"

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

constexpr int kRefactorEvery = 24;
constexpr int kDegenerateBeforeBland = 30;

struct Simplex {
  // Problem: rows i < nrows of the column-major table P (column k at P + k * ld), first nv columns;
  // rhs bh; cost c (nv).
  const double* P = nullptr;
  int ld = 0, nv = 0, nrows = 0;
  const double* bh = nullptr;
  const double* c = nullptr;
  const LpSettings* settings = nullptr;
  int stop_row = -1;                                            // Phase I: stop once this row enters the basis
  double stop_cost = -std::numeric_limits<double>::infinity();  // stop once c'x <= this
  double cost_tol = 0.0;

  std::vector<int> basis;    // nv entries: row index >= 0, or -(l + 1) for the unit row e_l
  std::vector<double> Binv;  // column-major: column j = B^{-1} e_j
  std::vector<double> x, slack, alpha, d, rowwork, gj, rhs, brow;
  std::vector<char> in_basis;
  int iterations = 0;
  int since_refactor = 0;

  void init(int nv_, int nrows_) {
    nv = nv_;
    nrows = nrows_;
    basis.assign(static_cast<size_t>(nv), 0);
    Binv.assign(static_cast<size_t>(nv * nv), 0.0);
    x.assign(static_cast<size_t>(nv), 0.0);
    slack.assign(static_cast<size_t>(nrows), 0.0);
    alpha.assign(static_cast<size_t>(nrows), 0.0);
    d.assign(static_cast<size_t>(nv), 0.0);
    rowwork.assign(static_cast<size_t>(nv), 0.0);
    brow.assign(static_cast<size_t>(nv), 0.0);
    gj.assign(static_cast<size_t>(2 * nv * nv), 0.0);
    rhs.assign(static_cast<size_t>(nv), 0.0);
    in_basis.assign(static_cast<size_t>(nrows), 0);
    iterations = 0;
    since_refactor = 0;
    stop_row = -1;
    stop_cost = -std::numeric_limits<double>::infinity();
  }
  double a(int i, int k) const { return P[static_cast<size_t>(k) * static_cast<size_t>(ld) + static_cast<size_t>(i)]; }
  const double* col(int k) const { return P + static_cast<size_t>(k) * static_cast<size_t>(ld); }

  // out = P v (the first nv columns), contiguous column axpys.
  void times(const double* v, double* out) const {
    const double* c0 = col(0);
    const double v0 = v[0];
    for (int i = 0; i < nrows; ++i) out[i] = c0[i] * v0;
    for (int k = 1; k < nv; ++k) {
      const double* ck = col(k);
      const double vk = v[k];
      if (vk == 0.0) continue;
      for (int i = 0; i < nrows; ++i) out[i] += ck[i] * vk;
    }
  }

  void compute_slacks() {
    double* s = slack.data();
    times(x.data(), s);
    for (int i = 0; i < nrows; ++i) s[i] = bh[i] - s[i];
  }

  // Rebuilds B^{-1} from the basis and x from B x = rhs (rhs of a unit row: the current coordinate).
  bool refactor() {
    // Gauss-Jordan with partial pivoting on [B | I] (nv is tiny).
    const int w = 2 * nv;
    std::fill(gj.begin(), gj.end(), 0.0);
    for (int j = 0; j < nv; ++j) {
      double* g = &gj[static_cast<size_t>(j * w)];
      const int r = basis[static_cast<size_t>(j)];
      if (r >= 0) {
        for (int k = 0; k < nv; ++k) g[k] = a(r, k);
        rhs[static_cast<size_t>(j)] = bh[r];
      } else {
        g[-r - 1] = 1.0;
        rhs[static_cast<size_t>(j)] = x[static_cast<size_t>(-r - 1)];
      }
      g[nv + j] = 1.0;
    }
    for (int cc = 0; cc < nv; ++cc) {
      int piv = cc;
      double best = std::abs(gj[static_cast<size_t>(cc * w + cc)]);
      for (int r = cc + 1; r < nv; ++r) {
        const double v = std::abs(gj[static_cast<size_t>(r * w + cc)]);
        if (v > best) {
          best = v;
          piv = r;
        }
      }
      if (!(best > 1e-13)) return false;
      if (piv != cc)
        for (int k = 0; k < w; ++k)
          std::swap(gj[static_cast<size_t>(cc * w + k)], gj[static_cast<size_t>(piv * w + k)]);
      double* pr = &gj[static_cast<size_t>(cc * w)];
      const double inv = 1.0 / pr[cc];
      for (int k = cc; k < w; ++k) pr[k] *= inv;
      for (int r = 0; r < nv; ++r) {
        if (r == cc) continue;
        double* rr = &gj[static_cast<size_t>(r * w)];
        const double f = rr[cc];
        if (f == 0.0) continue;
        for (int k = cc; k < w; ++k) rr[k] -= f * pr[k];
      }
    }
    // inv(k, j) = gj(k, nv + j); Binv column j holds inv(:, j).
    for (int j = 0; j < nv; ++j)
      for (int k = 0; k < nv; ++k) Binv[static_cast<size_t>(j * nv + k)] = gj[static_cast<size_t>(k * w + nv + j)];
    bool finite = true;
    for (int k = 0; k < nv; ++k) {
      double v = 0.0;
      for (int j = 0; j < nv; ++j) v += gj[static_cast<size_t>(k * w + nv + j)] * rhs[static_cast<size_t>(j)];
      x[static_cast<size_t>(k)] = v;
      finite = finite && std::isfinite(v);
    }
    compute_slacks();
    for (int j = 0; j < nv; ++j) {
      const int r = basis[static_cast<size_t>(j)];
      if (r >= 0) slack[static_cast<size_t>(r)] = 0.0;
    }
    since_refactor = 0;
    return finite;
  }

  double multiplier(int j) const {  // y_j = -(B^{-1} e_j)' c
    const double* wj = &Binv[static_cast<size_t>(j * nv)];
    double s = 0.0;
    for (int k = 0; k < nv; ++k) s += wj[k] * c[k];
    return -s;
  }

  LpStatus run() {
    const double feas_tol = settings->feasibility_tolerance;
    bool bland = false;
    int degenerate = 0;
    const double inf = std::numeric_limits<double>::infinity();
    while (true) {
      if (since_refactor >= kRefactorEvery && !refactor()) return LpStatus::numerical_error;
      // Pricing: artificial rows with y != 0 first, then constraint rows with y < 0.
      int leave = -1;
      double best = 0.0, y_leave = 0.0;
      bool leave_artificial = false;
      for (int j = 0; j < nv; ++j) {
        const int r = basis[static_cast<size_t>(j)];
        const double y = multiplier(j);
        if (r < 0) {
          if (std::abs(y) > cost_tol && (!leave_artificial || std::abs(y) > best)) {
            leave = j;
            best = std::abs(y);
            y_leave = y;
            leave_artificial = true;
          }
        } else if (!leave_artificial && y < -cost_tol) {
          const bool better = bland ? (leave < 0 || r < basis[static_cast<size_t>(leave)]) : -y > best;
          if (better) {
            leave = j;
            best = -y;
            y_leave = y;
          }
        }
      }
      if (leave < 0) {
        if (since_refactor > 0) {  // confirm with a fresh factorisation
          if (!refactor()) return LpStatus::numerical_error;
          continue;
        }
        return LpStatus::optimal;
      }
      if (iterations >= settings->max_iterations) return LpStatus::iteration_limit;
      // Direction: constraint rows move into their interior (a_j'd = -1), unit rows downhill.
      const double sigma = leave_artificial ? (y_leave > 0 ? 1.0 : -1.0) : -1.0;
      const double* wl0 = &Binv[static_cast<size_t>(leave * nv)];
      double dnorm = 0.0;
      for (int k = 0; k < nv; ++k) {
        d[static_cast<size_t>(k)] = sigma * wl0[k];
        dnorm = std::max(dnorm, std::abs(wl0[k]));
      }
      const double ptol = settings->pivot_tolerance * std::max(1.0, dnorm);
      // Ratio test (Harris: the largest pivot among the rows that block within the tolerance).
      double* al = alpha.data();
      const double* sl = slack.data();
      const char* inb = in_basis.data();
      times(d.data(), al);
      double tmax = inf;
      if (bland) {
        for (int i = 0; i < nrows; ++i)
          if (al[i] > ptol && !inb[i]) tmax = std::min(tmax, std::max(sl[i], 0.0) / al[i]);
      } else {
        for (int i = 0; i < nrows; ++i)
          if (al[i] > ptol && !inb[i]) tmax = std::min(tmax, (std::max(sl[i], 0.0) + feas_tol) / al[i]);
      }
      if (!(tmax < inf)) return LpStatus::unbounded;
      int enter = -1;
      double pivot = 0.0, step = 0.0;
      const double tie = bland ? tmax + 1e-12 * (1.0 + tmax) : tmax;
      for (int i = 0; i < nrows; ++i) {
        const double s = al[i];
        if (s <= ptol || inb[i]) continue;
        const double ratio = std::max(sl[i], 0.0) / s;
        if (ratio > tie) continue;
        if (bland ? enter < 0 : s > pivot) {
          enter = i;
          pivot = s;
          step = ratio;
        }
      }
      if (enter < 0) return LpStatus::numerical_error;
      // Update x, slacks and B^{-1} (row `leave` of B becomes a_enter).
      for (int k = 0; k < nv; ++k) x[static_cast<size_t>(k)] += step * d[static_cast<size_t>(k)];
      double* slw = slack.data();
      for (int i = 0; i < nrows; ++i) slw[i] -= step * al[i];
      slw[enter] = 0.0;
      for (int k = 0; k < nv; ++k) brow[static_cast<size_t>(k)] = a(enter, k);
      for (int j = 0; j < nv; ++j) {  // rowwork_j = a' B^{-1} e_j
        const double* cj = &Binv[static_cast<size_t>(j * nv)];
        double s = 0.0;
        for (int k = 0; k < nv; ++k) s += brow[static_cast<size_t>(k)] * cj[k];
        rowwork[static_cast<size_t>(j)] = s;
      }
      const double piv = rowwork[static_cast<size_t>(leave)];
      if (std::abs(piv) <= 1e-300) return LpStatus::numerical_error;
      double* wl = &Binv[static_cast<size_t>(leave * nv)];
      const double ipiv = 1.0 / piv;
      for (int k = 0; k < nv; ++k) wl[k] *= ipiv;
      for (int j = 0; j < nv; ++j) {
        if (j == leave) continue;
        const double rj = rowwork[static_cast<size_t>(j)];
        if (rj == 0.0) continue;
        double* cj = &Binv[static_cast<size_t>(j * nv)];
        for (int k = 0; k < nv; ++k) cj[k] -= rj * wl[k];
      }
      const int old = basis[static_cast<size_t>(leave)];
      if (old >= 0) in_basis[static_cast<size_t>(old)] = 0;
      basis[static_cast<size_t>(leave)] = enter;
      in_basis[static_cast<size_t>(enter)] = 1;
      ++iterations;
      ++since_refactor;
      if (step <= 1e-12) {
        if (++degenerate > kDegenerateBeforeBland) bland = true;
      } else {
        degenerate = 0;
      }
      if (enter == stop_row) {
        if (!refactor()) return LpStatus::numerical_error;
        return LpStatus::optimal;
      }
      if (stop_cost > -std::numeric_limits<double>::infinity() && step > 0) {
        double cx = 0.0;
        for (int k = 0; k < nv; ++k) cx += c[k] * x[static_cast<size_t>(k)];
        if (cx <= stop_cost) return LpStatus::objective_limit;
      }
    }
  }
};

// Scaled problem and work arrays, reused across calls (one per thread).
struct Workspace {
  // Column-major table of the kept (nonzero) rows, ld = rows + 1: columns 0..nn-1 the scaled rows,
  // column nn the Phase I column (-1; the final row [0, -1] is t >= 0).
  std::vector<double> P, bh, scale, c, x0;
  std::vector<int> orig;  // kept row -> row of the caller's A
  std::vector<int> start_basis;
  Simplex s1, s2;
  int nn = 0, rows = 0, ld = 0;

  void reset(int nn_, int max_rows) {
    nn = nn_;
    rows = 0;
    ld = max_rows + 1;
    P.assign(static_cast<size_t>(ld) * static_cast<size_t>(nn + 1), 0.0);
    bh.assign(static_cast<size_t>(ld), 0.0);
    scale.assign(static_cast<size_t>(ld), 0.0);
    orig.assign(static_cast<size_t>(ld), -1);
  }
  double& at(int i, int k) { return P[static_cast<size_t>(k) * static_cast<size_t>(ld) + static_cast<size_t>(i)]; }
  // Finishes the table: the Phase I column and the t >= 0 row (index `rows`).
  void finish() {
    for (int i = 0; i < rows; ++i) at(i, nn) = -1.0;
    for (int k = 0; k < nn; ++k) at(rows, k) = 0.0;
    at(rows, nn) = -1.0;
    bh[static_cast<size_t>(rows)] = 0.0;
  }
};

Workspace& workspace() {
  thread_local Workspace w;
  return w;
}

// Two-phase solve of the workspace table with cost w.c. Phase II starts from x_start (assumed
// feasible: A x_start <= b within the tolerance) when given, else Phase I runs from the origin
// unless the origin is feasible. On return w.s2 holds the Phase II state (when Phase II ran).
LpStatus solve_table(Workspace& w, const LpSettings& settings, const double* x_start, double cost_scale,
                     int& iterations, bool& ran_phase2, std::vector<double>& x_out) {
  const int nn = w.nn, mm = w.rows;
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
      if (w.bh[static_cast<size_t>(i)] < -feas_tol) need_phase1 = true;
  }
  if (need_phase1) {
    // Phase I from x = 0, t = max violation, with the most violated row and unit rows as basis.
    Simplex& s = w.s1;
    s.P = w.P.data();
    s.ld = w.ld;
    s.bh = w.bh.data();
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
      if (-w.bh[static_cast<size_t>(i)] > tv) {
        tv = -w.bh[static_cast<size_t>(i)];
        worst = i;
      }
    for (int l = 0; l < nn; ++l) s.basis[static_cast<size_t>(l)] = -(l + 1);
    s.basis[static_cast<size_t>(nn)] = worst;
    s.in_basis[static_cast<size_t>(worst)] = 1;
    if (!s.refactor()) return LpStatus::numerical_error;
    const LpStatus st = s.run();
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
  Simplex& s2 = w.s2;
  s2.P = w.P.data();
  s2.ld = w.ld;
  s2.bh = w.bh.data();
  s2.settings = &settings;
  s2.init(nn, mm);
  s2.c = x_out.data();  // the caller passes the cost in x_out (size nn)
  s2.cost_tol = settings.optimality_tolerance * std::max(1.0, cost_scale);
  s2.iterations = iterations;
  for (int k = 0; k < nn; ++k) s2.x[static_cast<size_t>(k)] = w.x0[static_cast<size_t>(k)];
  for (int j = 0; j < nn; ++j) {
    const int r = w.start_basis[static_cast<size_t>(j)];
    s2.basis[static_cast<size_t>(j)] = r;
    if (r >= 0) s2.in_basis[static_cast<size_t>(r)] = 1;
  }
  if (!s2.refactor()) {
    // Should not happen (the Phase I basis minus the t bound is nonsingular); restart from unit rows.
    for (int j = 0; j < nn; ++j) {
      const int r = s2.basis[static_cast<size_t>(j)];
      if (r >= 0) s2.in_basis[static_cast<size_t>(r)] = 0;
      s2.basis[static_cast<size_t>(j)] = -(j + 1);
    }
    for (int k = 0; k < nn; ++k) s2.x[static_cast<size_t>(k)] = w.x0[static_cast<size_t>(k)];
    if (!s2.refactor()) return LpStatus::numerical_error;
  }
  ran_phase2 = true;
  s2.stop_cost = settings.objective_limit;
  const LpStatus st = s2.run();
  iterations = s2.iterations;
  return st;
}

void check_lp(const Vector& c, const Matrix& A, const Vector& b, const LpSettings& settings) {
  const Index n = c.size(), m = A.rows();
  if (n == 0) throw Error("c: expected a nonempty vector");
  if (A.cols() != n && m > 0)
    throw Error(fmt::format("A: expected {} columns (the size of c), got {}x{}", n, A.rows(), A.cols()));
  if (b.size() != m) throw Error(fmt::format("b: expected a vector of size {} (the rows of A), got {}", m, b.size()));
  if (!c.allFinite()) check_finite(c, "c");
  if (!A.allFinite()) check_finite(A, "A");
  if (!b.allFinite()) check_finite(b, "b");
  if (settings.max_iterations < 0) throw Error("settings.max_iterations: must be >= 0");
  if (std::isnan(settings.objective_limit)) throw Error("settings.objective_limit: must not be NaN");
}

LpResult solve_lp_impl(const Vector& c, const Matrix& A, const Vector& b, const Vector* x_start,
                       const LpSettings& settings) {
  const Index n = c.size(), m = A.rows();
  LpResult res;
  res.x = Vector::Zero(n);
  res.dual = Vector::Zero(m);
  const double feas_tol = settings.feasibility_tolerance;
  const int nn = static_cast<int>(n), mm = static_cast<int>(m);

  // Scaled rows A_i / |A_i| (zero rows checked against b and dropped).
  Workspace& w = workspace();
  w.reset(nn, mm);
  double max_norm = 0.0;
  for (int i = 0; i < mm; ++i) max_norm = std::max(max_norm, A.row(i).squaredNorm());
  max_norm = std::sqrt(max_norm);
  for (int i = 0; i < mm; ++i) {
    const double nrm = A.row(i).norm();
    if (nrm == 0.0 || nrm <= 1e-13 * max_norm) {
      if (b(i) < -feas_tol) {
        res.status = LpStatus::infeasible;
        return res;
      }
      continue;
    }
    const int r = w.rows++;
    const double inv = 1.0 / nrm;
    w.scale[static_cast<size_t>(r)] = inv;
    w.orig[static_cast<size_t>(r)] = i;
    for (int k = 0; k < nn; ++k) w.at(r, k) = A(i, k) * inv;
    w.bh[static_cast<size_t>(r)] = b(i) * inv;
  }
  w.finish();

  bool start_ok = false;
  if (x_start) {
    start_ok = true;
    for (int i = 0; i < w.rows && start_ok; ++i) {
      double s = w.bh[static_cast<size_t>(i)];
      for (int k = 0; k < nn; ++k) s -= w.at(i, k) * (*x_start)(k);
      if (s < -feas_tol) start_ok = false;
    }
  }
  thread_local std::vector<double> cost;
  cost.assign(c.data(), c.data() + nn);
  int iterations = 0;
  bool ran2 = false;
  const LpStatus st =
      solve_table(w, settings, start_ok ? x_start->data() : nullptr, c.cwiseAbs().maxCoeff(), iterations, ran2, cost);
  res.iterations = iterations;
  res.status = st;
  if (!ran2) {
    if (st == LpStatus::infeasible)
      for (int k = 0; k < nn; ++k) res.x(k) = cost[static_cast<size_t>(k)];
    return res;
  }
  const Simplex& s2 = w.s2;
  for (int k = 0; k < nn; ++k) res.x(k) = s2.x[static_cast<size_t>(k)];
  res.objective = c.dot(res.x);
  if (st == LpStatus::objective_limit && !(res.objective <= settings.objective_limit))
    res.status = LpStatus::numerical_error;  // the product-form x drifted: not a proven point
  if (st != LpStatus::optimal) return res;
  for (int j = 0; j < nn; ++j) {
    const int r = s2.basis[static_cast<size_t>(j)];
    if (r < 0) continue;
    const int i = w.orig[static_cast<size_t>(r)];
    res.dual(i) = std::max(0.0, s2.multiplier(j)) * w.scale[static_cast<size_t>(r)];
    res.basis.push_back(i);
  }
  std::sort(res.basis.begin(), res.basis.end());
  return res;
}

}  // namespace

LpResult solve_lp(const Vector& c, const Matrix& A, const Vector& b, const LpSettings& settings) {
  check_lp(c, A, b, settings);
  return solve_lp_impl(c, A, b, nullptr, settings);
}

LpResult solve_lp(const Vector& c, const Matrix& A, const Vector& b, const Vector& x_start,
                  const LpSettings& settings) {
  check_lp(c, A, b, settings);
  if (x_start.size() != c.size())
    throw Error(fmt::format("x_start: expected a vector of size {} (the size of c), got {}", c.size(), x_start.size()));
  if (!x_start.allFinite()) check_finite(x_start, "x_start");
  return solve_lp_impl(c, A, b, &x_start, settings);
}

namespace {
ChebyshevBall chebyshev_ball_from(const Matrix& A, const Vector& b, const Vector* x_start, double radius_cap,
                                  const LpSettings& settings);
}  // namespace

ChebyshevBall chebyshev_ball(const Matrix& A, const Vector& b, double radius_cap, const LpSettings& settings) {
  return chebyshev_ball_from(A, b, nullptr, radius_cap, settings);
}

ChebyshevBall chebyshev_ball(const Matrix& A, const Vector& b, const Vector& start, double radius_cap,
                             const LpSettings& settings) {
  if (start.size() != A.cols())
    throw Error(fmt::format("start: expected a vector of size {} (the columns of A), got {}", A.cols(), start.size()));
  if (!start.allFinite()) check_finite(start, "start");
  return chebyshev_ball_from(A, b, &start, radius_cap, settings);
}

namespace {
ChebyshevBall chebyshev_ball_from(const Matrix& A, const Vector& b, const Vector* x_start, double radius_cap,
                                  const LpSettings& settings) {
  const Index n = A.cols(), m = A.rows();
  if (n == 0) throw Error("A: expected at least one column");
  if (b.size() != m) throw Error(fmt::format("b: expected a vector of size {} (the rows of A), got {}", m, b.size()));
  if (!(radius_cap > 0) || !std::isfinite(radius_cap)) throw Error("radius_cap: must be positive and finite");
  if (!A.allFinite()) check_finite(A, "A");
  if (!b.allFinite()) check_finite(b, "b");
  if (settings.max_iterations < 0) throw Error("settings.max_iterations: must be >= 0");
  ChebyshevBall ball;
  ball.center = Vector::Zero(n);
  const double feas_tol = settings.feasibility_tolerance;
  // Variables (x, r): a_i'x + |a_i| r <= b_i, r <= cap, -r <= cap; maximise r. Row i scaled by
  // 1 / (sqrt 2 |a_i|) (unit norm); zero rows of A are checked against b and dropped.
  const int nn = static_cast<int>(n) + 1, mm = static_cast<int>(m);
  Workspace& w = workspace();
  w.reset(nn, mm + 2);
  double max_norm = 1.0 / std::sqrt(2.0);  // the cap rows, relative to the factor sqrt 2 below
  for (int i = 0; i < mm; ++i) max_norm = std::max(max_norm, A.row(i).squaredNorm());
  max_norm = std::sqrt(max_norm);
  double r0 = radius_cap;
  for (int i = 0; i < mm; ++i) {
    const double nrm = A.row(i).norm();
    if (nrm == 0.0 || nrm <= 1e-13 * max_norm) {
      if (b(i) < -feas_tol) {
        ball.status = LpStatus::infeasible;
        ball.radius = -std::numeric_limits<double>::infinity();
        return ball;
      }
      continue;
    }
    const int r = w.rows++;
    const double inv = 1.0 / (std::sqrt(2.0) * nrm);
    for (int k = 0; k + 1 < nn; ++k) w.at(r, k) = A(i, k) * inv;
    w.at(r, nn - 1) = std::sqrt(0.5);
    w.bh[static_cast<size_t>(r)] = b(i) * inv;
    const double ri = (x_start ? b(i) - A.row(i).dot(*x_start) : b(i)) / nrm;  // the radius row i allows at the start
    r0 = std::min(r0, ri);
  }
  for (const double sign : {1.0, -1.0}) {
    const int r = w.rows++;
    for (int k = 0; k + 1 < nn; ++k) w.at(r, k) = 0.0;
    w.at(r, nn - 1) = sign;
    w.bh[static_cast<size_t>(r)] = radius_cap;
  }
  w.finish();
  // Feasible start (x, r) = (start or 0, r0) unless r0 < -cap (then Phase I from the origin).
  thread_local std::vector<double> start, cost;
  start.assign(static_cast<size_t>(nn), 0.0);
  if (x_start)
    for (int k = 0; k + 1 < nn; ++k) start[static_cast<size_t>(k)] = (*x_start)(k);
  start[static_cast<size_t>(nn - 1)] = r0;
  const bool start_ok = r0 >= -radius_cap;
  cost.assign(static_cast<size_t>(nn), 0.0);
  cost[static_cast<size_t>(nn - 1)] = -1.0;
  int iterations = 0;
  bool ran2 = false;
  const LpStatus st = solve_table(w, settings, start_ok ? start.data() : nullptr, 1.0, iterations, ran2, cost);
  ball.status = st;
  ball.iterations = iterations;
  if (st == LpStatus::optimal) {
    for (int k = 0; k + 1 < nn; ++k) ball.center(k) = w.s2.x[static_cast<size_t>(k)];
    ball.radius = w.s2.x[static_cast<size_t>(nn - 1)];
  } else if (st == LpStatus::infeasible) {
    ball.radius = -std::numeric_limits<double>::infinity();
  }
  return ball;
}
}  // namespace

}  // namespace empc::qp
