/* The online MPC of a generated controller (docs/codegen.md, "The online MPC"): a dual active-set
   solver of the condensed QP on its least-distance form, step for step the library's
   qp::DualActiveSetSolver (src/qp/qp_solver.cpp; Goldfarb and Idnani 1983, and the scheme of DAQP,
   Arnstrom, Bemporad and Axehill 2022). The generator copies the text below the line of dashes into
   <prefix>.c, after the tables, with
   * every #if / #else / #endif on a feature macro resolved and the directives dropped;
   * empc_ and EMPC_ at the start of a name replaced by the prefix and its macro spelling.
   Feature macro, 0 or 1:
     EMPC_ZERO_ROWS  the QP has constraint rows without variables (EMPC_N_ZERO_ROWS of them, the table
                     empc_zero_row_b): such a row only checks 0 <= b
   The header (<prefix>.h) defines the sizes, the tolerances, EMPC_MAX_ITERATIONS, the status codes, the
   types empc_real and empc_workspace; the tables are
     empc_M[EMPC_N_CONSTRAINT][EMPC_N_VARIABLE]     unit rows M = A R^{-1} / |A R^{-1}| (H = R'R)
     empc_d[EMPC_N_CONSTRAINT][EMPC_N_PARAMETER+1]  [D d0]: the offsets d = D param + d0 of M u <= d
     empc_out_u[EMPC_N_OUTPUT][EMPC_N_VARIABLE]     the first rows of R^{-1}
     empc_out_p[EMPC_N_OUTPUT][EMPC_N_PARAMETER+1]  [G g0]: u0 = out_u u - (G param + g0)
   As C99 it compiles after such a header and tables (tests/codegen/online_solver_test.cpp). The text
   below goes into generated files as it stands: no formatter touches it. */
/* clang-format off */
/* ------------------------------------------------------------------------------------------------ */
static empc_workspace empc_static_workspace;

/* Appends constraint k as the last row of the LDL' factor of M_W M_W':
   l = D^{-1} L^{-1} (M_W M_k'), delta = 1 - l' D l (delta near 0: k depends on the working set). */
static void empc_add_row(empc_workspace *w, int k) {
  const int s = w->n_working;
  const empc_real *mk = empc_M[k];
  empc_real *row = w->L[s];
  empc_real delta = (empc_real)1;
  int i, j, c;
  for (i = 0; i < s; ++i) {
    const empc_real *mi = empc_M[w->working[i]];
    empc_real g = (empc_real)0, l;
    for (j = 0; j < EMPC_N_VARIABLE; ++j) g += mi[j] * mk[j];
    for (c = 0; c < i; ++c) g -= w->L[i][c] * w->work[c];
    w->work[i] = g;
    l = g / w->D[i];
    row[i] = l;
    delta -= g * l;
  }
  row[s] = (empc_real)1;
  w->D[s] = delta;
  w->working[s] = k;
  w->lam[s] = (empc_real)0;
  w->in_working[k] = 1;
  ++w->n_working;
}

/* Removes working-set position pos: the trailing block becomes L22 D2 L22' + D_pos z z' (z: column pos
   of L below the diagonal), a positive rank-one update in place. */
static void empc_remove_at(empc_workspace *w, int pos) {
  const int s = w->n_working;
  empc_real alpha = w->D[pos] < (empc_real)0 ? (empc_real)0 : w->D[pos];
  empc_real *z = w->work;
  int r, c, i, t;
  w->in_working[w->working[pos]] = 0;
  for (r = pos + 1; r < s; ++r) {
    const empc_real *src = w->L[r];
    empc_real *dst = w->L[r - 1];
    z[r - pos - 1] = src[pos];
    for (c = 0; c < pos; ++c) dst[c] = src[c];
    for (c = pos + 1; c < r; ++c) dst[c - 1] = src[c];
    dst[r - 1] = (empc_real)1;
    w->D[r - 1] = w->D[r];
    w->working[r - 1] = w->working[r];
    w->lam[r - 1] = w->lam[r];
  }
  t = --w->n_working;
  for (i = pos; i < t && alpha > (empc_real)0; ++i) {
    const empc_real p = z[i - pos];
    empc_real dbar, beta;
    if (p == (empc_real)0) continue;
    dbar = w->D[i] + alpha * p * p;
    beta = p * alpha / dbar;
    alpha = w->D[i] * alpha / dbar;
    w->D[i] = dbar;
    for (r = i + 1; r < t; ++r) {
      z[r - pos] -= p * w->L[r][i];
      w->L[r][i] += beta * z[r - pos];
    }
  }
}

/* lam_star = -(M_W M_W')^{-1} d_W. */
static void empc_solve_multipliers(empc_workspace *w) {
  const int s = w->n_working;
  empc_real *y = w->lam_star;
  int i, c, r;
  for (i = 0; i < s; ++i) {
    empc_real v = -w->d[w->working[i]];
    for (c = 0; c < i; ++c) v -= w->L[i][c] * y[c];
    y[i] = v;
  }
  for (i = 0; i < s; ++i) y[i] /= w->D[i];
  for (i = s - 1; i >= 0; --i) {
    empc_real v = y[i];
    for (r = i + 1; r < s; ++r) v -= w->L[r][i] * y[r];
    y[i] = v;
  }
}

/* u = -M_W' lam. */
static void empc_compute_primal(empc_workspace *w) {
  int i, j;
  for (j = 0; j < EMPC_N_VARIABLE; ++j) w->u[j] = (empc_real)0;
  for (i = 0; i < w->n_working; ++i) {
    const empc_real li = w->lam[i];
    const empc_real *mi;
    if (li == (empc_real)0) continue;
    mi = empc_M[w->working[i]];
    for (j = 0; j < EMPC_N_VARIABLE; ++j) w->u[j] -= li * mi[j];
  }
}

/* M_i u - d_i: how far u lies outside constraint i. */
static empc_real empc_violation(const empc_workspace *w, int i) {
  const empc_real *mi = empc_M[i];
  empc_real s = -w->d[i];
  int j;
  for (j = 0; j < EMPC_N_VARIABLE; ++j) s += mi[j] * w->u[j];
  return s;
}

/* d = D param + d0; 0 when every entry is finite and each row without variables holds. */
static int empc_offsets(const empc_real param[EMPC_N_PARAMETER], empc_workspace *w) {
  int i, j;
  for (j = 0; j < EMPC_N_PARAMETER; ++j)
    if (!(param[j] - param[j] == (empc_real)0)) return EMPC_NOT_FINITE;
  for (i = 0; i < EMPC_N_CONSTRAINT; ++i) {
    empc_real s = empc_d[i][EMPC_N_PARAMETER];
    for (j = 0; j < EMPC_N_PARAMETER; ++j) s += empc_d[i][j] * param[j];
    w->d[i] = s;
    w->in_working[i] = 0;
  }
#if EMPC_ZERO_ROWS
  for (i = 0; i < EMPC_N_ZERO_ROWS; ++i) {
    empc_real s = empc_zero_row_b[i][EMPC_N_PARAMETER];
    for (j = 0; j < EMPC_N_PARAMETER; ++j) s += empc_zero_row_b[i][j] * param[j];
    if (s < -(empc_real)EMPC_PRIMAL_TOLERANCE) return EMPC_INFEASIBLE;
  }
#endif
  return EMPC_FOUND;
}

/* The most violated constraint outside the working set (beyond the primal tolerance), or -1. */
static int empc_most_violated(const empc_workspace *w) {
  int i, k = -1;
  empc_real worst = (empc_real)EMPC_PRIMAL_TOLERANCE;
  if (w->n_working == 0) { /* u = 0 */
    for (i = 0; i < EMPC_N_CONSTRAINT; ++i)
      if (-w->d[i] > worst) {
        worst = -w->d[i];
        k = i;
      }
    return k;
  }
  for (i = 0; i < EMPC_N_CONSTRAINT; ++i) {
    empc_real s;
    if (w->in_working[i]) continue;
    s = empc_violation(w, i);
    if (s > worst) {
      worst = s;
      k = i;
    }
  }
  return k;
}

/* Whether the working rows hold with equality at u as far as the factor promises (on a nearly
   dependent working set they need not, and the answer is refused). */
static int empc_accurate(const empc_workspace *w) {
  empc_real unorm = (empc_real)1, s;
  int i, j;
  for (j = 0; j < EMPC_N_VARIABLE; ++j) {
    const empc_real a = w->u[j] < (empc_real)0 ? -w->u[j] : w->u[j];
    if (unorm < a) unorm = a;
  }
  for (i = 0; i < w->n_working; ++i) {
    s = empc_violation(w, w->working[i]);
    if (s < (empc_real)0) s = -s;
    if (!(s <= (empc_real)EMPC_ACCURACY * unorm)) return 0;
  }
  return 1;
}

/* The blocking position of the step from lam towards lam_star (lam_star must stay >= 0), or -1;
   *alpha: the step. */
static int empc_blocking(const empc_workspace *w, empc_real *alpha) {
  int i, block = -1;
  empc_real most_negative = (empc_real)0;
  for (i = 0; i < w->n_working; ++i) {
    const empc_real ls = w->lam_star[i];
    if (ls < -(empc_real)EMPC_DUAL_TOLERANCE) {
      const empc_real li = w->lam[i] < (empc_real)0 ? (empc_real)0 : w->lam[i];
      const empc_real ratio = li / (li - ls);
      if (block < 0 || ratio < *alpha || (ratio == *alpha && ls < most_negative)) {
        *alpha = ratio;
        block = i;
        most_negative = ls;
      }
    }
  }
  return block;
}

/* The last working row k depends on the others: the null-space direction p of the Gram matrix (p_k = 1,
   p_top = -L_top^{-T} l) and the first multiplier it drives to zero, or -1 (the dual is unbounded along
   p: infeasible); *alpha: the step. */
static int empc_dependent_step(empc_workspace *w, empc_real *alpha) {
  const int s = w->n_working;
  const empc_real *lk = w->L[s - 1];
  int i, r, block = -1;
  for (i = s - 2; i >= 0; --i) {
    empc_real v = -lk[i];
    for (r = i + 1; r < s - 1; ++r) v -= w->L[r][i] * w->p[r];
    w->p[i] = v;
  }
  w->p[s - 1] = (empc_real)1;
  for (i = 0; i < s - 1; ++i) {
    if (w->p[i] < -(empc_real)EMPC_PIVOT_TOLERANCE) {
      const empc_real li = w->lam[i] < (empc_real)0 ? (empc_real)0 : w->lam[i];
      const empc_real ratio = li / -w->p[i];
      if (block < 0 || ratio < *alpha) {
        *alpha = ratio;
        block = i;
      }
    }
  }
  return block;
}

/* Drops the dependent last row k, removes position block, and adds k back with its multiplier;
   returns whether k still depends on the working set. */
static int empc_exchange(empc_workspace *w, int block) {
  const int k = w->working[w->n_working - 1];
  const empc_real lam_k = w->lam[w->n_working - 1];
  --w->n_working;
  w->in_working[k] = 0;
  empc_remove_at(w, block);
  empc_add_row(w, k);
  w->lam[w->n_working - 1] = lam_k;
  return w->n_working > EMPC_N_VARIABLE || !(w->D[w->n_working - 1] > (empc_real)EMPC_PIVOT_TOLERANCE);
}

/* The dual active-set iteration from the empty working set; the status, *iterations the working-set
   changes. On EMPC_FOUND w->u holds the least-distance solution. */
static int empc_iterate(empc_workspace *w, int *iterations) {
  int singular = 0, iter = 0, i;
  empc_real alpha = (empc_real)0;
  w->n_working = 0;
  for (;;) {
    if (!singular) {
      int block;
      empc_solve_multipliers(w);
      block = empc_blocking(w, &alpha);
      if (block < 0) {
        int k;
        for (i = 0; i < w->n_working; ++i) w->lam[i] = w->lam_star[i];
        empc_compute_primal(w);
        k = empc_most_violated(w);
        *iterations = iter;
        if (k < 0) return empc_accurate(w) ? EMPC_FOUND : EMPC_NUMERICAL_ERROR;
        if (iter >= EMPC_MAX_ITERATIONS) return EMPC_ITERATION_LIMIT;
        ++iter;
        singular = w->n_working == EMPC_N_VARIABLE; /* n independent rows: k depends on them */
        empc_add_row(w, k);
        if (!(w->D[w->n_working - 1] > (empc_real)EMPC_PIVOT_TOLERANCE)) singular = 1;
      } else {
        *iterations = iter;
        if (iter >= EMPC_MAX_ITERATIONS) return EMPC_ITERATION_LIMIT;
        ++iter;
        for (i = 0; i < w->n_working; ++i) w->lam[i] += alpha * (w->lam_star[i] - w->lam[i]);
        w->lam[block] = (empc_real)0;
        empc_remove_at(w, block);
      }
    } else {
      const int block = empc_dependent_step(w, &alpha);
      *iterations = iter;
      if (block < 0) return EMPC_INFEASIBLE;
      if (iter >= EMPC_MAX_ITERATIONS) return EMPC_ITERATION_LIMIT;
      ++iter;
      for (i = 0; i < w->n_working; ++i) w->lam[i] += alpha * w->p[i];
      w->lam[block] = (empc_real)0;
      singular = empc_exchange(w, block);
    }
  }
}

int empc_solve(const empc_real param[EMPC_N_PARAMETER], empc_real u[EMPC_N_OUTPUT], empc_workspace *w,
               int *iterations) {
  int status, iter = 0, i, j;
  w->n_working = 0;
  status = empc_offsets(param, w);
  if (status == EMPC_FOUND) status = empc_iterate(w, &iter);
  if (iterations) *iterations = iter;
  if (status != EMPC_FOUND) return status;
  /* u0 = R^{-1} (u - v), its first rows, with v = R^{-T} f folded into [G g0]. */
  for (i = 0; i < EMPC_N_OUTPUT; ++i) {
    empc_real s = (empc_real)0, t = empc_out_p[i][EMPC_N_PARAMETER];
    for (j = i; j < EMPC_N_VARIABLE; ++j) s += empc_out_u[i][j] * w->u[j];
    for (j = 0; j < EMPC_N_PARAMETER; ++j) t += empc_out_p[i][j] * param[j];
    u[i] = s - t;
  }
  return EMPC_FOUND;
}

int empc_evaluate(const empc_real param[EMPC_N_PARAMETER], empc_real u[EMPC_N_OUTPUT]) {
  return empc_solve(param, u, &empc_static_workspace, (int *)0);
}
