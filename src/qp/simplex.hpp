#pragma once
// The primal simplex behind solve_lp and chebyshev_ball (lp_solver.hpp), internal to the library.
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
// Speed (the mpQP solver and the search tree's builder call this 10^5-10^7 times on problems of 6-8
// columns and 10-50 rows): the scaled table is stored column-major without its zero rows, so the
// slack and ratio-test products are contiguous axpys; all work arrays live in a thread_local
// workspace; a table (LpTable) can be scaled once for many solves.
#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "empc/qp/lp_solver.hpp"

namespace empc::qp::detail {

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
    // The caller sets the basis; refactor() writes B^{-1}, the slacks and its own scratch before any
    // use, the pivots write theirs: only x (Phase I starts at the origin) and in_basis start zeroed.
    basis.assign(static_cast<size_t>(nv), 0);
    Binv.resize(static_cast<size_t>(nv * nv));
    x.assign(static_cast<size_t>(nv), 0.0);
    slack.resize(static_cast<size_t>(nrows));
    alpha.resize(static_cast<size_t>(nrows));
    d.resize(static_cast<size_t>(nv));
    rowwork.resize(static_cast<size_t>(nv));
    brow.resize(static_cast<size_t>(nv));
    gj.resize(static_cast<size_t>(2 * nv * nv));
    rhs.resize(static_cast<size_t>(nv));
    in_basis.assign(static_cast<size_t>(nrows), 0);
    iterations = 0;
    since_refactor = 0;
    stop_row = -1;
    stop_cost = -std::numeric_limits<double>::infinity();
  }
  double a(int i, int k) const { return P[static_cast<size_t>(k) * static_cast<size_t>(ld) + static_cast<size_t>(i)]; }
  const double* col(int k) const { return P + static_cast<size_t>(k) * static_cast<size_t>(ld); }

  // Each kernel below is compiled for a fixed number of columns NV (2..8: the loops over columns
  // unrolled, the same operations in the same order) and for any (NV = 0).

  // out = P v (the first nv columns), contiguous column axpys.
  template <int NV = 0>
  void times(const double* v, double* out) const {
    const int nv = NV > 0 ? NV : this->nv;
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

  template <int NV = 0>
  void compute_slacks() {
    double* s = slack.data();
    times<NV>(x.data(), s);
    for (int i = 0; i < nrows; ++i) s[i] = bh[i] - s[i];
  }

  // Rebuilds B^{-1} from the basis and x from B x = rhs (rhs of a unit row: the current coordinate).
  template <int NV = 0>
  bool refactor() {
    const int nv = NV > 0 ? NV : this->nv;
    if (unit_basis<NV>()) return unit_refactor<NV>();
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
    compute_slacks<NV>();
    for (int j = 0; j < nv; ++j) {
      const int r = basis[static_cast<size_t>(j)];
      if (r >= 0) slack[static_cast<size_t>(r)] = 0.0;
    }
    since_refactor = 0;
    return finite;
  }

  // The basis of the start: unit row e_j in place j for every j, so B = I.
  template <int NV = 0>
  bool unit_basis() const {
    const int nv = NV > 0 ? NV : this->nv;
    for (int j = 0; j < nv; ++j)
      if (basis[static_cast<size_t>(j)] != -(j + 1)) return false;
    return true;
  }
  // refactor() of the unit basis: B^{-1} = I and x as it is (Gauss-Jordan gives exactly these).
  template <int NV = 0>
  bool unit_refactor() {
    const int nv = NV > 0 ? NV : this->nv;
    std::fill(Binv.begin(), Binv.end(), 0.0);
    bool finite = true;
    for (int j = 0; j < nv; ++j) {
      Binv[static_cast<size_t>(j * nv + j)] = 1.0;
      finite = finite && std::isfinite(x[static_cast<size_t>(j)]);
    }
    compute_slacks<NV>();
    since_refactor = 0;
    return finite;
  }

  template <int NV = 0>
  double multiplier(int j) const {  // y_j = -(B^{-1} e_j)' c
    const int nv = NV > 0 ? NV : this->nv;
    const double* wj = &Binv[static_cast<size_t>(j * nv)];
    double s = 0.0;
    for (int k = 0; k < nv; ++k) s += wj[k] * c[k];
    return -s;
  }

  template <int NV = 0>
  LpStatus run() {
    const int nv = NV > 0 ? NV : this->nv;
    const double feas_tol = settings->feasibility_tolerance;
    bool bland = false;
    int degenerate = 0;
    const double inf = std::numeric_limits<double>::infinity();
    while (true) {
      if (since_refactor >= kRefactorEvery && !refactor<NV>()) return LpStatus::numerical_error;
      // Pricing: artificial rows with y != 0 first, then constraint rows with y < 0.
      int leave = -1;
      double best = 0.0, y_leave = 0.0;
      bool leave_artificial = false;
      for (int j = 0; j < nv; ++j) {
        const int r = basis[static_cast<size_t>(j)];
        const double y = multiplier<NV>(j);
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
          if (!refactor<NV>()) return LpStatus::numerical_error;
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
      times<NV>(d.data(), al);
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
        if (!refactor<NV>()) return LpStatus::numerical_error;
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

/// s.refactor() and s.run() with the kernels of s.nv columns.
bool refactor_fixed(Simplex& s);
LpStatus run_fixed(Simplex& s);

// The scaled problem: the column-major table of the kept (nonzero) rows, ld = max rows + 1: columns
// 0..nn-1 the scaled rows, column nn the Phase I column (-1; the final row [0, -1] is t >= 0).
struct Table {
  std::vector<double> P, bh, scale;
  std::vector<int> orig;  // kept row -> row of the caller's A
  int nn = 0, rows = 0, ld = 0;
  int m = 0;                                                    // the caller's rows
  double zero_row_b = std::numeric_limits<double>::infinity();  // the least b of a dropped zero row

  void reset(int nn_, int max_rows) {
    nn = nn_;
    rows = 0;
    m = max_rows;
    zero_row_b = std::numeric_limits<double>::infinity();
    ld = max_rows + 1;
    // Only the kept rows and the row of t >= 0 are ever read, and scale_rows() and finish() write them.
    P.resize(static_cast<size_t>(ld) * static_cast<size_t>(nn + 1));
    bh.resize(static_cast<size_t>(ld));
    scale.resize(static_cast<size_t>(ld));
    orig.resize(static_cast<size_t>(ld));
  }
  double& at(int i, int k) { return P[static_cast<size_t>(k) * static_cast<size_t>(ld) + static_cast<size_t>(i)]; }
  double at(int i, int k) const { return P[static_cast<size_t>(k) * static_cast<size_t>(ld) + static_cast<size_t>(i)]; }
  // Finishes the table: the Phase I column and the t >= 0 row (index `rows`).
  void finish() {
    for (int i = 0; i < rows; ++i) at(i, nn) = -1.0;
    for (int k = 0; k < nn; ++k) at(rows, k) = 0.0;
    at(rows, nn) = -1.0;
    bh[static_cast<size_t>(rows)] = 0.0;
  }
};

/// The squared norms of A's rows in `sq`, summed column by column (contiguous; each row's sum in the
/// order k = 0, 1, ..., as A.row(i).squaredNorm() sums it).
void row_squared_norms(const Matrix& A, std::vector<double>& sq);

/// Fills `t` with the rows of A x <= b scaled to unit norm; zero rows (relative to the largest) are
/// dropped, the least of their b kept (below minus the tolerance, A x <= b is infeasible).
void scale_rows(const Matrix& A, const Vector& b, Table& t);

// Work arrays, reused across calls (one per thread), and the table of a one-off solve.
struct Workspace {
  Table table;
  std::vector<double> c, x0, start_slack;
  std::vector<int> start_basis;
  Simplex s1, s2;
};

Workspace& workspace();

/// Two-phase solve of table `t` with the cost in x_out (size t.nn). Phase II starts from x_start
/// (assumed feasible: A x_start <= b within the tolerance) when given, else Phase I runs from the
/// origin unless the origin is feasible. On return w.s2 holds the Phase II state (when Phase II ran);
/// x_out holds Phase I's point when it proved the problem infeasible.
LpStatus solve_table(const Table& t, Workspace& w, const LpSettings& settings, const double* x_start, double cost_scale,
                     int& iterations, bool& ran_phase2, std::vector<double>& x_out);

/// Phase II from the point of `basis` (`rows` rows of the caller's A, 1 <= rows <= nv) when that basis
/// is nonsingular and its point feasible (within the tolerance): then true, with the status in
/// `status` and w.s2 as solve_table leaves it. Otherwise false, and nothing solved. With rows < nv the
/// basis is completed by unit rows, which hold the coordinates that the rows leave free at x_start's
/// (needed then): the point on the rows' face that an earlier solve ended at, when x_start is it.
bool solve_table_from_basis(const Table& t, Workspace& w, const LpSettings& settings, const int* basis, int rows,
                            const double* x_start, double cost_scale, int& iterations, std::vector<double>& cost,
                            LpStatus& status);

}  // namespace empc::qp::detail
