#include "empc/mpqp/mpqp_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <limits>
#include <mutex>
#include <thread>

#include "core/huge_pages.hpp"
#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"
#include "empc/qp/qp_solver.hpp"
#include "empc/mpqp/feasible_extent.hpp"
#include "mpqp/active_set_pool.hpp"
#include "mpqp/ldp.hpp"
#include "mpqp/normalise.hpp"
#include "mpqp/work_pool.hpp"

namespace empc::mpqp {

std::string_view to_string(MpqpStatus status) {
  switch (status) {
    case MpqpStatus::solved: return "solved";
    case MpqpStatus::time_limit: return "time_limit";
    case MpqpStatus::region_limit: return "region_limit";
    case MpqpStatus::no_feasible_parameter: return "no_feasible_parameter";
    case MpqpStatus::numerical_error: return "numerical_error";
  }
  return "unknown";
}

namespace {

// Origin of a row of a candidate region's H-description.
enum class RowKind : int { parameter = 0, dual = 1, primal = 2 };

// The candidate region of an active set in normalised coordinates.
struct Candidate {
  // weakly_active: a multiplier is zero on the whole region (the set without it holds the same
  // region); equivalent: a constraint outside the set is active on the whole region and dependent on
  // the set's, and another basis of them is the lexicographically optimal one (see evaluate()).
  enum class Verdict {
    rejected,
    licq,
    lower_dimensional,
    weakly_active,
    equivalent,
    region
  } verdict = Verdict::rejected;
  Matrix g;  // rows x p
  Vector h;
  std::vector<RowKind> kind;
  std::vector<int> index;  // constraint index (dual/primal rows) or parameter row
  Matrix lam_t;            // k x p, lambda(t) = lam_t t + lam_c (normalised rows)
  Vector lam_c;
  Vector center;
  double radius = 0;
  // Constraints whose row in the region is constant and zero: a multiplier zero on the whole region,
  // or an inactive constraint active on the whole region. Their flips are always explored.
  std::vector<int> constant_touching;
};

// The per-thread part of the exploration: workspaces and counters.
struct Worker {
  LeastDistance ldp, clarkson_ldp;
  Matrix clarkson_g;
  std::vector<double> rows_g, clarkson_rows, clarkson_rhs;
  std::vector<std::pair<Index, Index>> same_pairs;
  std::vector<Index> row_order;
  std::vector<char> row_alive;  // buffers of minimal_rows()
  std::vector<int> row_same_as;
  std::vector<signed char> row_state;
  std::vector<char> row_touch;
  std::vector<double> row_probe;
  Vector row_slack, row_gd;
  std::vector<Index> touching;
  Vector clarkson_h;
  std::vector<double> simplex_work;  // buffers of the outer simplex in minimal_rows()
  Matrix simplex_v;
  Matrix simplex_products;
  std::vector<Index> simplex_cut;
  std::vector<double> simplex_f;
  Candidate cand;
  std::vector<int> as, keep, adjacent;
  Matrix gaa, gram_q, lam_t, gbuf, v_buf, y_buf, my_buf;  // buffers of evaluate()
  Vector lam_c, hbuf;
  Eigen::RowVectorXd grow;
  std::vector<char> in_set;
  MpqpReport diag;
};

// What examining one active set produced: its verdict, its region when it has one, and the
// constraints whose flip gives the sets it spawns.
struct Outcome {
  Candidate::Verdict verdict = Candidate::Verdict::rejected;
  bool has_region = false;
  CriticalRegion region;
  std::vector<RowKind> kinds;  // per row of region.E
  std::vector<int> idx;
  std::vector<int> flips;
};

class Explorer {
public:
  Explorer(const mpc::ParametricQp& qp, const MpqpSettings& s)
      : qp_(qp),
        s_(s),
        N_(normalise(qp)),
        llt_(qp.H),
        by_facets_(s.adjacency == Adjacency::facets && s.remove_redundant),
        uniform_scale_(N_.p > 0 && (N_.r.array() == N_.r(0)).all()) {
    g_.resize(qp.n(), qp.p() + 1);
    g_.leftCols(qp.p()) = qp.F;
    g_.col(qp.p()) = qp.f;
    llt_.matrixL().solveInPlace(g_);
  }

  ExplicitSolution run();

private:
  void process(Worker& w, const std::uint64_t* key, Outcome& out) const;
  void evaluate(Worker& w) const;
  bool lexicographically_optimal(Worker& w) const;
  void make_region(Worker& w, Outcome& out) const;
  void store_region(Worker& w, Outcome& out) const;
  void primal_law(const Matrix& Aa, const std::vector<int>& as, Matrix& K, Vector& k) const;
  std::vector<int> initial_active_set(bool& feasible);
  void minimal_rows(Worker& w) const;

  const mpc::ParametricQp& qp_;
  const MpqpSettings& s_;
  Normalised N_;
  Eigen::LLT<Matrix> llt_;
  Matrix g_;  // L^-1 [F f] (H = L L'): the linear term in y = L' z, for primal_law
  bool by_facets_;
  bool uniform_scale_;  // every parameter scaled by the same factor (balls in t are balls in theta)
  ExplicitSolution sol_;
};

// Examines the active set of mask `key`: verdict, region, and the sets it spawns (as flips).
void Explorer::process(Worker& w, const std::uint64_t* key, Outcome& out) const {
  const Index m = N_.m;
  auto has = [&](int i) { return (key[static_cast<std::size_t>(i) >> 6] >> (i & 63)) & 1U; };
  w.as.clear();
  for (int i = 0; i < static_cast<int>(m); ++i)
    if (has(i)) w.as.push_back(i);
  out.has_region = false;
  out.flips.clear();
  evaluate(w);
  using V = Candidate::Verdict;
  const Candidate& cand = w.cand;
  out.verdict = cand.verdict;
  if (cand.verdict == V::rejected) return;
  if (cand.verdict == V::licq) ++w.diag.licq_violations;
  // Adding a constraint antiparallel to an active one is never needed: the two have a common point
  // only where both are active, and their multipliers then only grow together (docs/mpqp.md).
  auto opposite_to_active = [&](int i) {
    for (int j : N_.opposite[static_cast<std::size_t>(i)])
      if (has(j)) return true;
    return false;
  };
  auto flip = [&](int i, bool primal) {
    if (!primal || !opposite_to_active(i)) out.flips.push_back(i);
  };
  const bool full_dimensional =
      cand.verdict == V::region || cand.verdict == V::weakly_active || cand.verdict == V::equivalent;
  if (full_dimensional && by_facets_) {
    // Every constraint whose row touches the region: dropping the multiplier rows, adding the
    // primal rows. Rows proved to stay clear of the region are the only ones left out.
    minimal_rows(w);
    if (cand.verdict == V::region) store_region(w, out);
    for (int q : w.adjacent) {
      const RowKind kind = cand.kind[static_cast<std::size_t>(q)];
      if (kind != RowKind::parameter) flip(cand.index[static_cast<std::size_t>(q)], kind == RowKind::primal);
    }
    for (int i : cand.constant_touching) flip(i, !has(i));
    return;
  }
  if (cand.verdict == V::region) {
    minimal_rows(w);
    store_region(w, out);
  }
  // Subsets: drop one constraint.
  for (int i : w.as) out.flips.push_back(i);
  if (cand.verdict == V::licq) return;
  // Supersets: add one constraint.
  for (int i : N_.candidates)
    if (!has(i)) flip(i, true);
}

void Explorer::evaluate(Worker& w) const {
  const std::vector<int>& as = w.as;
  Candidate& cand = w.cand;
  const Index k = static_cast<Index>(as.size()), p = N_.p, m = N_.m;
  ++w.diag.active_sets_tried;
  cand.verdict = Candidate::Verdict::rejected;
  if (k > N_.n) {
    cand.verdict = Candidate::Verdict::licq;
    return;
  }
  // Working buffers of the worker (sized once): no allocation for the many rejected candidates.
  Matrix& Gaa = w.gaa;
  if (Gaa.rows() < N_.n) {
    Gaa.resize(N_.n, N_.n);
    w.gram_q.resize(N_.n, N_.n);
    w.lam_t.resize(N_.n, p);
    w.lam_c.resize(N_.n);
  }
  // An orthogonal factor of the working rows, M_W = L Q' (Q: n x k orthonormal, L = R' lower), by
  // Gram-Schmidt with reorthogonalisation: its diagonal is each row's distance from the span of the
  // rows before it, accurate to rounding whatever the conditioning, and LICQ fails when one is not
  // above sqrt(licq_tolerance).
  Matrix& Q = w.gram_q;
  for (Index j = 0; j < k; ++j) {
    Q.col(j) = N_.M.row(as[static_cast<std::size_t>(j)]).transpose();
    for (Index c = 0; c < j; ++c) Gaa(j, c) = 0.0;
    for (int pass = 0; pass < 2; ++pass)
      for (Index c = 0; c < j; ++c) {
        const double r = Q.col(c).dot(Q.col(j));
        Gaa(j, c) += r;
        Q.col(j) -= r * Q.col(c);
      }
    const double d = Q.col(j).norm();
    if (!(d * d > s_.licq_tolerance)) {
      cand.verdict = Candidate::Verdict::licq;
      return;
    }
    Gaa(j, j) = d;
    Q.col(j) /= d;
  }
  // In y = L_H' z (H = L_H L_H') the working set's solution is y(t) = -g(t) + Q v(t) with
  // v = Q' g + L^-1 w (w: the working rows' right-hand sides over their norms), and its multipliers
  // (of the unit rows) lambda(t) = -L^-T v(t); every inactive row's slack is then computed from y(t)
  // itself, mu_i(t) = w_i(t) - m_i y(t). (Through the least-distance shift, mu = d_I + G_IW lambda,
  // the terms grow with the unconstrained optimum and the Gram matrix squares the conditioning: on
  // badly scaled problems the rows were off by 1e-6.)
  const auto Lk = Gaa.topLeftCorner(k, k).triangularView<Eigen::Lower>();
  Matrix& V = w.v_buf;
  V.resize(k, p + 1);
  for (Index a = 0; a < k; ++a) V.row(a) = N_.Bh.row(as[static_cast<std::size_t>(a)]);
  Lk.solveInPlace(V);
  V.noalias() += Q.leftCols(k).transpose() * N_.Gy;
  Matrix& Y = w.y_buf;
  Y.noalias() = Q.leftCols(k) * V;
  Y -= N_.Gy;
  Lk.transpose().solveInPlace(V);
  auto lam_t = w.lam_t.topRows(k);
  auto lam_c = w.lam_c.head(k);
  lam_t = -V.leftCols(p);
  lam_c = -V.col(p);
  Matrix& MY = w.my_buf;
  MY.noalias() = N_.M * Y;  // m x (p + 1): m_i y(t)

  const Index rows_max = N_.theta_rows.rows() + m;
  Matrix& gb = w.gbuf;
  Vector& hb = w.hbuf;
  if (gb.rows() < rows_max) {
    gb.resize(rows_max, p);
    hb.resize(rows_max);
  }
  cand.kind.clear();
  cand.index.clear();
  cand.constant_touching.clear();
  Index r = 0;
  bool weak = false;
  Eigen::RowVectorXd& gi = w.grow;
  gi.resize(p);
  auto push = [&](const Eigen::RowVectorXd& g, double h, RowKind kind, int index) -> bool {
    const double s = g.norm();
    if (s <= 1e-11) {
      if (h < -s_.feasibility_tolerance) return false;  // 0 <= h fails: empty
      if (kind != RowKind::parameter && h <= 1e-9) {
        if (kind == RowKind::dual) weak = true;  // multiplier identically zero
        cand.constant_touching.push_back(index);
      }
      return true;
    }
    gb.row(r) = g / s;
    hb(r) = h / s;
    cand.kind.push_back(kind);
    cand.index.push_back(index);
    ++r;
    return true;
  };
  for (Index i = 0; i < N_.theta_rows.rows(); ++i) {
    gi = N_.theta_rows.row(i);
    push(gi, N_.theta_rhs(i), RowKind::parameter, static_cast<int>(i));
  }
  // lambda_a(t) >= 0  <=>  -lam_t_a t <= lam_c_a
  for (Index a = 0; a < k; ++a) {
    gi = -lam_t.row(a);
    if (!push(gi, lam_c(a), RowKind::dual, as[static_cast<std::size_t>(a)])) return;
  }
  // mu_i(t) = w_i(t) - m_i y(t) >= 0 for the inactive rows
  std::vector<char>& in = w.in_set;
  in.assign(static_cast<std::size_t>(m), 0);
  for (int i : as) in[static_cast<std::size_t>(i)] = 1;
  for (int i : N_.candidates) {
    if (in[static_cast<std::size_t>(i)]) continue;
    gi = MY.row(i).head(p) - N_.Bh.row(i).head(p);
    if (!push(gi, N_.Bh(i, p) - MY(i, p), RowKind::primal, i)) return;
  }

  // Cheap emptiness test first (most candidates are empty), then the Chebyshev ball of the rest.
  ++w.diag.ldps_solved;
  if (!w.ldp.feasible(gb.topRows(r), hb.head(r), 1e-8)) return;
  cand.g = gb.topRows(r);
  cand.h = hb.head(r);
  cand.lam_t = lam_t;
  cand.lam_c = lam_c;
  // (started at the least-distance point, a point of the region: fewer pivots than from t = 0)
  const qp::ChebyshevBall ball = w.ldp.t().allFinite() ? qp::chebyshev_ball(cand.g, cand.h, w.ldp.t(), 1e3)
                                                       : qp::chebyshev_ball(cand.g, cand.h, 1e3);
  ++w.diag.lps_solved;
  if (ball.status != qp::LpStatus::optimal || ball.radius < -s_.feasibility_tolerance) return;
  ++w.diag.active_sets_accepted;
  cand.center = ball.center;
  cand.radius = ball.radius;
  if (ball.radius <= s_.region_tolerance) {
    cand.verdict = Candidate::Verdict::lower_dimensional;
    ++w.diag.lower_dimensional;
  } else if (weak) {
    cand.verdict = Candidate::Verdict::weakly_active;
    ++w.diag.weakly_active;
  } else if (!lexicographically_optimal(w)) {
    cand.verdict = Candidate::Verdict::equivalent;
    ++w.diag.equivalent_bases;
  } else {
    cand.verdict = Candidate::Verdict::region;
  }
}

// A constraint i outside the set that is active on the whole region (its row is constant zero) and
// linearly dependent on the set's rows, m_i = sum_a alpha_a m_a, makes the region's optimal
// multipliers non-unique: every basis of the set and such constraints with non-negative
// multipliers holds a region with the same law, and these regions overlap. Of them, the one kept is
// the optimal basis of the LP  min sum_j eps^j lambda_j  over those multipliers (eps -> 0, j the
// constraint index; bounded below, since lambda >= 0), which is unique for almost every parameter, so
// the kept regions partition their union: the basis is optimal when no such i lowers the objective by
// entering, i.e. when the reduced cost e_i - sum_a alpha_a e_a is lexicographically positive (its
// entry of least index is i itself, or -alpha_a > 0 at some a in the set).
bool Explorer::lexicographically_optimal(Worker& w) const {
  const std::vector<int>& as = w.as;
  const Index k = static_cast<Index>(as.size());
  if (k == 0) return true;
  const auto Lk = w.gaa.topLeftCorner(k, k).triangularView<Eigen::Lower>();
  for (int i : w.cand.constant_touching) {
    if (std::find(as.begin(), as.end(), i) != as.end()) continue;  // (a zero multiplier: weakly active)
    Vector alpha(k);
    for (Index a = 0; a < k; ++a) alpha(a) = N_.G(as[static_cast<std::size_t>(a)], i);
    Lk.solveInPlace(alpha);
    if (!(N_.G(i, i) - alpha.squaredNorm() <= s_.licq_tolerance)) continue;  // independent of the set
    Lk.transpose().solveInPlace(alpha);
    const double amax = alpha.cwiseAbs().maxCoeff();
    int lead = i;
    double entry = 1.0;
    for (Index a = 0; a < k; ++a)
      if (std::abs(alpha(a)) > 1e-9 * amax && as[static_cast<std::size_t>(a)] < lead) {
        lead = as[static_cast<std::size_t>(a)];
        entry = -alpha(a);
      }
    if (entry < 0) return false;
  }
  return true;
}

// out_i = g_i d for the n rows of p entries stored one after the other; the sums in the order of
// the entries, with p known at compile time for small p.
template <int P>
void row_products_fixed(const double* g, Index n, const double* d, double* out) {
  for (Index i = 0; i < n; ++i, g += P) {
    double v = 0.0;
    for (int c = 0; c < P; ++c) v += g[c] * d[c];
    out[i] = v;
  }
}

void row_products(const double* g, Index n, Index p, const double* d, double* out) {
  switch (p) {
    case 1: return row_products_fixed<1>(g, n, d, out);
    case 2: return row_products_fixed<2>(g, n, d, out);
    case 3: return row_products_fixed<3>(g, n, d, out);
    case 4: return row_products_fixed<4>(g, n, d, out);
    case 5: return row_products_fixed<5>(g, n, d, out);
    case 6: return row_products_fixed<6>(g, n, d, out);
    case 7: return row_products_fixed<7>(g, n, d, out);
    case 8: return row_products_fixed<8>(g, n, d, out);
    default:
      for (Index i = 0; i < n; ++i, g += p) {
        double v = 0.0;
        for (Index c = 0; c < p; ++c) v += g[c] * d[c];
        out[i] = v;
      }
  }
}

// The vertices of the simplex {s : g_q s <= h_q, q in T} bounded by p + 1 rows T (vertex m: every
// row of T but the m-th held with equality), as the columns of V (p x (p + 1)); false when the rows do
// not bound a simplex (a vertex would not satisfy the row it leaves out) or a vertex is inaccurate.
// One elimination serves all vertices: with M the (p + 1) x (p + 1) matrix of rows [g_q 1] and
// y = M^{-1} h = (y_s, y_a), vertex m is y_s + t W_m, W = M^{-1}, with t = -y_a / W(p, m): the
// step along column m of W changes equation m only and brings the last entry to zero.
// `buffer` holds the (p + 1) x (2p + 3) table [M | h | I], reduced to [I | y | W].
bool simplex_vertices(const Matrix& g, const Vector& h, const std::vector<Index>& T, std::vector<double>& buffer,
                      Matrix& V) {
  const Index p = g.cols(), q1 = p + 1, w = 2 * p + 3;
  buffer.assign(static_cast<std::size_t>(q1 * w), 0.0);  // row-major
  auto work = [&](Index r, Index c) -> double& { return buffer[static_cast<std::size_t>(r * w + c)]; };
  for (Index q = 0; q < q1; ++q) {
    const Index row = T[static_cast<std::size_t>(q)];
    for (Index c = 0; c < p; ++c) work(q, c) = g(row, c);
    work(q, p) = 1.0;
    work(q, q1) = h(row);
    work(q, q1 + 1 + q) = 1.0;
  }
  for (Index c = 0; c < q1; ++c) {
    Index piv = c;
    for (Index r = c + 1; r < q1; ++r)
      if (std::abs(work(r, c)) > std::abs(work(piv, c))) piv = r;
    if (!(std::abs(work(piv, c)) > 1e-12)) return false;
    if (piv != c) std::swap_ranges(&work(piv, 0), &work(piv, 0) + w, &work(c, 0));
    double* pc = &work(c, 0);
    const double inv = 1.0 / pc[c];
    for (Index k = c; k < w; ++k) pc[k] *= inv;
    for (Index r = 0; r < q1; ++r) {
      double* pr = &work(r, 0);
      const double f = pr[c];
      if (r == c || f == 0.0) continue;
      for (Index k = c; k < w; ++k) pr[k] -= f * pc[k];
    }
  }
  const double ya = work(p, q1);
  for (Index m = 0; m < q1; ++m) {
    const double wpm = work(p, q1 + 1 + m);
    // bounded: g_m v_m - h_m = t = -ya / W(p, m) < 0 (ya is about the radius, > 0)
    if (!(ya > 0 && wpm > 0)) return false;
    const double t = -ya / wpm;
    for (Index c = 0; c < p; ++c) V(c, m) = work(c, q1) + t * work(c, q1 + 1 + m);
  }
  // Accuracy: every vertex against the rows it holds with equality, and strictly inside the other.
  for (Index m = 0; m < q1; ++m) {
    const double vm = V.col(m).cwiseAbs().maxCoeff();
    if (!std::isfinite(vm)) return false;
    for (Index q = 0; q < q1; ++q) {
      const Index row = T[static_cast<std::size_t>(q)];
      double v = -h(row);
      for (Index c = 0; c < p; ++c) v += g(row, c) * V(c, m);
      if (q == m ? !(v < 0) : !(std::abs(v) <= 1e-12 * (1.0 + vm))) return false;
    }
  }
  return true;
}

// Keeps the rows of the candidate's description that are facets (non-redundant), deduplicated, in
// `keep`; `adjacent` receives the facets and the rows that coincide with one (duplicates): the rows
// across which the exploration looks for neighbours.
//
// Facets are found by ray shooting from the Chebyshev centre; every other row i is decided by
// Clarkson's scheme with least-distance problems instead of LPs: i is redundant when the known
// facets S and the reversed row {g_i s >= slack_i + delta} have no common point; otherwise the
// least-distance point s* either satisfies every row but i (a witness: i is a facet) or the ray from
// the centre to s* leaves the region through a new facet, which joins S, and i is tried again. The
// problems have |S| + 1 rows rather than all of them.
void Explorer::minimal_rows(Worker& w) const {
  const Candidate& cand = w.cand;
  std::vector<int>& keep = w.keep;
  std::vector<int>& adjacent = w.adjacent;
  const Index rows = cand.g.rows(), p = N_.p;
  std::vector<char>& alive = w.row_alive;
  alive.assign(static_cast<std::size_t>(rows), 1);
  std::vector<int>& same_as = w.row_same_as;  // a removed duplicate: the row it coincides with
  same_as.assign(static_cast<std::size_t>(rows), -1);
  // Exact duplicates first.
  auto same_normal = [&](Index i, Index j) {
    double d2 = 0;
    for (Index c = 0; c < p && d2 <= 1e-20; ++c) {
      const double d = cand.g(i, c) - cand.g(j, c);
      d2 += d * d;
    }
    return d2 <= 1e-20;
  };
  // Only rows whose first entries agree within 1e-10 can have the same normal: those pairs are found
  // by sorting on the first entry, then taken in the order (i, j < i) of the full comparison.
  std::vector<std::pair<Index, Index>>& pairs = w.same_pairs;
  std::vector<Index>& order = w.row_order;
  pairs.clear();
  order.resize(static_cast<std::size_t>(rows));
  for (Index i = 0; i < rows; ++i) order[static_cast<std::size_t>(i)] = i;
  auto first = [&](Index i) { return p > 0 ? cand.g(i, 0) : 0.0; };
  std::sort(order.begin(), order.end(), [&](Index a, Index b) { return first(a) < first(b); });
  for (std::size_t u = 0; u < order.size(); ++u)
    for (std::size_t v = u + 1; v < order.size() && first(order[v]) - first(order[u]) <= 1e-10; ++v) {
      const Index i = std::max(order[u], order[v]), j = std::min(order[u], order[v]);
      if (same_normal(i, j)) pairs.emplace_back(i, j);
    }
  std::sort(pairs.begin(), pairs.end());
  for (const auto& [i, j] : pairs)
    if (alive[static_cast<std::size_t>(i)] && alive[static_cast<std::size_t>(j)]) {
      const Index drop = cand.h(i) >= cand.h(j) ? i : j, stay = drop == i ? j : i;
      alive[static_cast<std::size_t>(drop)] = 0;
      if (std::abs(cand.h(i) - cand.h(j)) <= 1e-9 * std::max(1.0, std::abs(cand.h(stay))))
        same_as[static_cast<std::size_t>(drop)] = static_cast<int>(stay);
    }
  keep.clear();
  adjacent.clear();
  if (!s_.remove_redundant) {
    for (Index i = 0; i < rows; ++i)
      if (alive[static_cast<std::size_t>(i)]) keep.push_back(static_cast<int>(i));
    return;
  }
  // 0: undecided, 1: facet, -1: redundant.
  std::vector<signed char>& state = w.row_state;
  state.assign(static_cast<std::size_t>(rows), 0);
  for (Index i = 0; i < rows; ++i)
    if (!alive[static_cast<std::size_t>(i)]) state[static_cast<std::size_t>(i)] = -1;
  // A row that holds with a clear margin on a box holding every region is redundant: no problem to solve.
  for (Index i = 0; i < rows; ++i) {
    if (state[static_cast<std::size_t>(i)] != 0) continue;
    double sup = 0;
    for (Index j = 0; j < p; ++j) {
      const double gij = cand.g(i, j);
      sup += gij > 0 ? gij * N_.t_hi(j) : gij < 0 ? gij * N_.t_lo(j) : 0.0;
    }
    if (sup <= cand.h(i) - 1e-9) state[static_cast<std::size_t>(i)] = -1;
  }
  // Work relative to the centre: s = t - c, rows g_i s <= slack_i; the rows also one after the other
  // (row-major), for the products below and the least-distance problems.
  Vector& slack = w.row_slack;
  slack.noalias() = cand.g * cand.center;
  slack = cand.h - slack;
  Vector& gd = w.row_gd;
  gd.resize(rows);
  std::vector<double>& gr = w.rows_g;
  gr.resize(static_cast<std::size_t>(rows * p));
  for (Index i = 0; i < rows; ++i)
    for (Index c = 0; c < p; ++c) gr[static_cast<std::size_t>(i * p + c)] = cand.g(i, c);
  auto row_of = [&](Index i) { return &gr[static_cast<std::size_t>(i * p)]; };
  auto products = [&](const double* dir, double* out) { row_products(gr.data(), rows, p, dir, out); };
  // The row that the ray {lambda d, lambda > 0} leaves through first, when it does so by a clear margin.
  // (gd: the rows' products with the direction; the step to row i is slack_i / gd_i, and the two
  // smallest steps are kept as fractions, so the loop has no division.)
  auto exit_of = [&](const double* gd) -> Index {
    double best_num = 1.0, best_den = 0.0, second_num = 1.0, second_den = 0.0;  // 1/0: no row yet
    Index hit = -1;
    for (Index i = 0; i < rows; ++i) {
      if (state[static_cast<std::size_t>(i)] < 0 || gd[i] <= 1e-12) continue;
      const double num = slack(i), den = gd[i];
      if (num * best_den < best_num * den) {
        second_num = best_num, second_den = best_den;
        best_num = num, best_den = den, hit = i;
      } else if (num * second_den < second_num * den) {
        second_num = num, second_den = den;
      }
    }
    if (hit < 0) return -1;
    const double best = best_num / best_den;
    const double second = second_den > 0.0 ? second_num / second_den : std::numeric_limits<double>::infinity();
    return second - best > 1e-7 * std::max(1.0, best) ? hit : -1;
  };
  auto first_exit = [&](const Vector& dir) -> Index {
    products(dir.data(), gd.data());
    return exit_of(gd.data());
  };
  // Rays along the axes +-e_j: their products with the rows are the rows' columns, negated for -e_j
  // (random directions found few more facets than they cost).
  for (Index ray = 0; ray < 2 * p; ++ray) {
    const Index j = ray / 2;
    const double sign = ray % 2 ? -1.0 : 1.0;
    for (Index i = 0; i < rows; ++i) gd(i) = sign * cand.g(i, j);
    if (const Index hit = exit_of(gd.data()); hit >= 0) state[static_cast<std::size_t>(hit)] = 1;
  }
  // The outer simplex: when exactly p + 1 rows touch the Chebyshev ball (the usual case), they bound
  // a simplex that holds the region (its rows are some of the region's). A row that holds with a
  // margin at each of the simplex's p + 1 vertices holds on the whole simplex, so it is redundant:
  // no least-distance problem is needed for it.
  {
    std::vector<Index>& touching = w.touching;
    touching.clear();
    for (Index i = 0; i < rows && static_cast<Index>(touching.size()) <= p; ++i)
      if (alive[static_cast<std::size_t>(i)] && slack(i) - cand.radius <= 1e-10 * std::max(1.0, cand.radius))
        touching.push_back(i);
    if (static_cast<Index>(touching.size()) == p + 1 && cand.radius > 0) {
      Matrix& V = w.simplex_v;
      V.resize(p, p + 1);
      if (simplex_vertices(cand.g, slack, touching, w.simplex_work, V)) {
        const double vmax = V.cwiseAbs().maxCoeff();
        // VP(i, m) = g_i v_m: the rows' values at the vertices.
        Matrix& VP = w.simplex_products;
        VP.resize(rows, p + 1);
        for (Index m = 0; m <= p; ++m) {
          products(V.col(m).data(), VP.col(m).data());
          // (and the ray from the centre to the vertex: its exit row is a facet)
          if (const Index hit = exit_of(VP.col(m).data()); hit >= 0) state[static_cast<std::size_t>(hit)] = 1;
        }
        // The row most violated at each vertex (-1: the vertex is in the region).
        std::vector<Index>& cut = w.simplex_cut;
        cut.assign(static_cast<std::size_t>(p + 1), -1);
        for (Index m = 0; m <= p; ++m) {
          double worst = 0.0;
          for (Index i = 0; i < rows; ++i)
            if (alive[static_cast<std::size_t>(i)] && VP(i, m) - slack(i) > worst)
              worst = VP(i, m) - slack(i), cut[static_cast<std::size_t>(m)] = i;
        }
        const double margin = 1e-9 * (1.0 + vmax);
        std::vector<double>& f = w.simplex_f;
        f.resize(static_cast<std::size_t>(p + 1));
        for (Index i = 0; i < rows; ++i) {
          if (state[static_cast<std::size_t>(i)] != 0) continue;
          Index top = 0;
          for (Index m = 1; m <= p; ++m)
            if (VP(i, m) > VP(i, top)) top = m;
          if (VP(i, top) <= slack(i) - margin) {
            state[static_cast<std::size_t>(i)] = -1;
            continue;
          }
          // The simplex cut by the row j most violated at the vertex where row i is largest: its
          // vertices are the simplex's vertices on the right side of row j and the points where
          // row j crosses the edges between the two sides (every pair of a simplex's vertices is
          // an edge). Row i holds on it when it holds at all of them.
          const Index j = cut[static_cast<std::size_t>(top)];
          if (j < 0 || j == i) continue;
          for (Index m = 0; m <= p; ++m) f[static_cast<std::size_t>(m)] = VP(j, m) - slack(j);
          double best = -std::numeric_limits<double>::infinity();
          bool inside = false;
          for (Index l = 0; l <= p; ++l) {
            const double fl = f[static_cast<std::size_t>(l)];
            if (fl > 0) continue;
            inside = true;
            best = std::max(best, VP(i, l));
            for (Index k = 0; k <= p; ++k) {
              const double fk = f[static_cast<std::size_t>(k)];
              if (fk <= 0) continue;
              const double a = -fl / (fk - fl);
              best = std::max(best, VP(i, l) + a * (VP(i, k) - VP(i, l)));
            }
          }
          if (inside && best <= slack(i) - margin) state[static_cast<std::size_t>(i)] = -1;
        }
      }
    }
  }

  // A facet is a row that some point of the region without it exceeds by kMargin; such a witness is
  // found (and checked) with every other row satisfied within kTol, so a row that the others bound
  // exactly (it touches the region in a lower-dimensional face only) is redundant. A row touches the
  // region when it is not proved to stay kTouch clear of it: its constraint is flipped by the
  // exploration (process()), facet or not.
  constexpr double kMargin = 2e-9, kTol = 1e-12, kTouch = 1e-8;
  std::vector<char>& touch = w.row_touch;
  touch.assign(static_cast<std::size_t>(rows), 0);
  std::vector<double>& Gs = w.clarkson_rows;  // row-major
  std::vector<double>& hs = w.clarkson_rhs;
  Gs.resize(static_cast<std::size_t>((rows + 1) * p));
  hs.resize(static_cast<std::size_t>(rows + 1));
  // Least-distance test of row i against the rows with state >= `level` (1: the facets found so far,
  // 0: every row not known redundant): 1 when a point of theirs has g_i s >= slack_i + offset
  // (w.clarkson_ldp.t(), checked), -1 when none has, 0 when the solver could not tell.
  // The facets' rows stay in the buffer between tests (`facet_rows` of them; -1: to be copied again).
  Index facet_rows = -1;
  auto exceeds = [&](Index i, int level, double offset) -> int {
    Index q = 0;
    if (level == 1 && facet_rows >= 0) {
      q = facet_rows;  // (row i is undecided, so not among them)
    } else {
      for (Index j = 0; j < rows; ++j) {
        if (j == i || state[static_cast<std::size_t>(j)] < level) continue;
        std::copy_n(row_of(j), p, &Gs[static_cast<std::size_t>(q * p)]);
        hs[static_cast<std::size_t>(q)] = slack(j);
        ++q;
      }
      facet_rows = level == 1 ? q : -1;
    }
    for (Index c = 0; c < p; ++c) Gs[static_cast<std::size_t>(q * p + c)] = -row_of(i)[c];
    hs[static_cast<std::size_t>(q)] = -slack(i) - offset;
    ++q;
    ++w.diag.ldps_solved;
    // (the other rows hold at the centre, s = 0: their slacks are positive)
    if (!w.clarkson_ldp.feasible_rows(Gs.data(), q, static_cast<int>(p), hs.data(), kTol, static_cast<int>(q - 1)))
      return -1;
    if (w.clarkson_ldp.undecided()) return 0;
    const double* t = w.clarkson_ldp.t().data();
    double worst = -std::numeric_limits<double>::infinity();
    for (Index r = 0; r < q; ++r) {
      double v = -hs[static_cast<std::size_t>(r)];
      for (Index c = 0; c < p; ++c) v += Gs[static_cast<std::size_t>(r * p + c)] * t[c];
      worst = std::max(worst, v);
    }
    return worst <= 10 * kTol ? 1 : 0;  // (the solver stops within kTol)
  };
  // The reference when the least-distance test cannot tell: the LP  max g_i s  over the other rows.
  Matrix& A = w.clarkson_g;
  Vector& b = w.clarkson_h;
  A.resize(rows, p);
  b.resize(rows);
  auto lp_max = [&](Index i) {
    Index q = 0;
    for (Index j = 0; j < rows; ++j) {
      if (state[static_cast<std::size_t>(j)] < 0 && j != i) continue;
      A.row(q) = cand.g.row(j);
      b(q) = slack(j) + (j == i ? 1.0 : 0.0);
      ++q;
    }
    const qp::LpResult lp = qp::solve_lp(-cand.g.row(i).transpose(), A.topRows(q), b.head(q), Vector::Zero(p));
    ++w.diag.lps_solved;
    return lp.status == qp::LpStatus::optimal ? -lp.objective : std::numeric_limits<double>::infinity();
  };
  // (a new facet makes the facets' rows in the buffer stale)
  auto set_state = [&](Index i, signed char v) {
    state[static_cast<std::size_t>(i)] = v;
    if (v > 0) facet_rows = -1;
  };
  // Whether the point s satisfies every row not known redundant but i within `tol`.
  auto inside_but = [&](const double* s, Index i, double tol) {
    products(s, gd.data());
    for (Index j = 0; j < rows; ++j)
      if (j != i && state[static_cast<std::size_t>(j)] >= 0 && gd(j) > slack(j) + tol) return false;
    return true;
  };
  std::vector<double>& probe = w.row_probe;
  probe.resize(static_cast<std::size_t>(p));
  // Row i touches the region (or cannot be shown not to): facet or redundant? The point wit of the
  // region within kTouch of row i, moved 2 kTouch across it, is a witness when the other rows still
  // hold there; otherwise the facet test against every row decides.
  auto decide_touching = [&](Index i, const double* wit) {
    touch[static_cast<std::size_t>(i)] = 1;
    if (wit != nullptr) {
      for (Index c = 0; c < p; ++c) probe[static_cast<std::size_t>(c)] = wit[c] + 2 * kTouch * row_of(i)[c];
      if (inside_but(probe.data(), i, 10 * kTol)) {
        set_state(i, 1);
        return;
      }
    }
    const int full = exceeds(i, 0, kMargin);
    set_state(i, full > 0 || (full == 0 && lp_max(i) > slack(i) + kMargin) ? 1 : -1);
  };
  // Row i against every row not known redundant: clear of the region (redundant), or touching.
  auto decide_against_all = [&](Index i) {
    const int near = exceeds(i, 0, -kTouch);
    if (near < 0) {
      state[static_cast<std::size_t>(i)] = -1;
      return;
    }
    if (near > 0 && inside_but(w.clarkson_ldp.t().data(), i, 10 * kTol)) {
      decide_touching(i, w.clarkson_ldp.t().data());
    } else if (near == 0 && lp_max(i) < slack(i) - kTouch) {
      state[static_cast<std::size_t>(i)] = -1;
    } else {
      decide_touching(i, nullptr);
    }
  };
  for (Index i = 0; i < rows; ++i) {
    if (state[static_cast<std::size_t>(i)] != 0) continue;
    for (int round = 0;; ++round) {
      // The facets found so far and the row reversed, kTouch inside: no common point proves that the
      // row stays clear of the region (redundant, and no flip).
      const int verdict = exceeds(i, 1, -kTouch);
      if (verdict < 0) {
        state[static_cast<std::size_t>(i)] = -1;
        break;
      }
      if (verdict == 0 || round > rows) {
        decide_against_all(i);
        break;
      }
      const Vector& wit = w.clarkson_ldp.t();
      if (inside_but(wit.data(), i, 10 * kTol)) {
        decide_touching(i, wit.data());  // wit lies in the region, within kTouch of row i
        break;
      }
      // wit lies outside the region: the ray from the centre to it leaves through a facet.
      const Index hit = first_exit(wit);
      if (hit < 0 || hit == i || state[static_cast<std::size_t>(hit)] != 0) {
        decide_against_all(i);  // a tie or a numerical corner
        break;
      }
      set_state(hit, 1);
    }
  }
  for (Index i = 0; i < rows; ++i)
    if (state[static_cast<std::size_t>(i)] > 0) keep.push_back(static_cast<int>(i));
  for (Index i = 0; i < rows; ++i) {
    int root = static_cast<int>(i);
    for (int hops = 0; hops < rows && same_as[static_cast<std::size_t>(root)] >= 0; ++hops)
      root = same_as[static_cast<std::size_t>(root)];
    const auto ru = static_cast<std::size_t>(root);
    if (state[ru] > 0 || touch[ru] || touch[static_cast<std::size_t>(i)]) adjacent.push_back(static_cast<int>(i));
  }
}

// make_region, unless an entry of the region or its law is not finite: then the region is not stored
// and the failure is counted (the solve ends with status numerical_error).
void Explorer::store_region(Worker& w, Outcome& out) const {
  make_region(w, out);
  const CriticalRegion& r = out.region;
  if (r.E.allFinite() && r.e.allFinite() && r.K.allFinite() && r.k.allFinite() && r.center.allFinite() &&
      std::isfinite(r.radius))
    return;
  out.has_region = false;
  ++w.diag.non_finite_laws;
}

void Explorer::make_region(Worker& w, Outcome& out) const {
  const Candidate& cand = w.cand;
  const std::vector<int>& as = w.as;
  const std::vector<int>& keep = w.keep;
  const Index p = N_.p, n = N_.n, k = static_cast<Index>(as.size());
  CriticalRegion& reg = out.region;
  out.has_region = true;
  reg.active_set = as;
  reg.neighbours.clear();
  // Rows back in theta: g' t <= h with t = (theta - c) ./ r.
  reg.E.resize(static_cast<Index>(keep.size()), p);
  reg.e.resize(static_cast<Index>(keep.size()));
  out.kinds.clear();
  out.idx.clear();
  for (std::size_t q = 0; q < keep.size(); ++q) {
    const Index i = keep[q];
    Eigen::RowVectorXd g = cand.g.row(i).array() / N_.r.transpose().array();
    double h = cand.h(i) + g.dot(N_.c);
    const double s = g.norm();
    reg.E.row(static_cast<Index>(q)) = g / s;
    reg.e(static_cast<Index>(q)) = h / s;
    out.kinds.push_back(cand.kind[static_cast<std::size_t>(i)]);
    out.idx.push_back(cand.index[static_cast<std::size_t>(i)]);
  }
  // Laws in theta. lambda_QP,a = lambda_a / nu_a; lambda(t) = lam_t t + lam_c, t = Rinv (theta - c).
  Matrix Kl = cand.lam_t * N_.r.cwiseInverse().asDiagonal();
  Vector kl = cand.lam_c - Kl * N_.c;
  Matrix Aa(k, n);
  for (Index a = 0; a < k; ++a) {
    const int i = as[static_cast<std::size_t>(a)];
    Kl.row(a) /= N_.nu(i);
    kl(a) /= N_.nu(i);
    Aa.row(a) = qp_.A.row(i);
  }
  primal_law(Aa, as, reg.K, reg.k);
  if (s_.compute_duals) {
    reg.K_dual = Kl;
    reg.k_dual = kl;
  } else {
    reg.K_dual.resize(0, 0);
    reg.k_dual.resize(0);
  }
  if (uniform_scale_) {
    // theta = c + r t with the same r for every parameter maps balls to balls: the Chebyshev ball of
    // the candidate (in t) is the region's, no second LP.
    reg.center = N_.c + N_.r(0) * cand.center;
    reg.radius = N_.r(0) * cand.radius;
    return;
  }
  // (started at the candidate's centre, a point deep inside)
  const Vector start = N_.c + N_.r.cwiseProduct(cand.center);
  const qp::ChebyshevBall ball = qp::chebyshev_ball(reg.E, reg.e, start, 1e12);
  ++w.diag.lps_solved;
  if (ball.status == qp::LpStatus::optimal && ball.radius > 0) {
    reg.center = ball.center;
    reg.radius = ball.radius;
  } else {
    reg.center = N_.c + N_.r.cwiseProduct(cand.center);
    reg.radius = 0;
  }
}

// The primal law z(theta) = K theta + k of active set A from the KKT system
//   H z + A_A' lambda = -(F theta + f),   A_A z = b_A + B_A theta,
// by the null-space method with orthogonal bases (Nocedal and Wright, section 16.2) in y = L' z,
// H = L L': with M = A_A L^-T and M' = Q1 U (thin QR), y = -(I - Q1 Q1') g + Q1 U^-T w for
// g = L^-1 (F theta + f) and w = b_A + B_A theta. Its error grows with cond(M), where
// z = -H^-1 (F theta + f + A_A' lambda) from the multipliers grows with cond(M M') = cond(M)^2
// (an active set of n nearly dependent rows: 1e-7 instead of 1e-12).
void Explorer::primal_law(const Matrix& Aa, const std::vector<int>& as, Matrix& K, Vector& k) const {
  const Index n = N_.n, p = N_.p, na = Aa.rows();
  const auto L = llt_.matrixL();
  Matrix Y = g_;  // g's coefficients, then y's
  if (na > 0) {
    Matrix Mt = Aa.transpose();  // n x na
    L.solveInPlace(Mt);
    const Eigen::HouseholderQR<Matrix> qr(Mt);
    const Matrix Q1 = qr.householderQ() * Matrix::Identity(n, na);
    Matrix W(na, p + 1);
    for (Index a = 0; a < na; ++a) {
      const int i = as[static_cast<std::size_t>(a)];
      W.row(a).head(p) = qp_.B.row(i);
      W(a, p) = qp_.b(i);
    }
    // U^-T w, with U the upper triangle of the factor.
    qr.matrixQR().topLeftCorner(na, na).triangularView<Eigen::Upper>().transpose().solveInPlace(W);
    Y = -Y + Q1 * (Q1.transpose() * Y + W);
  } else {
    Y = -Y;
  }
  L.transpose().solveInPlace(Y);
  K = Y.leftCols(p);
  k = Y.col(p);
}

std::vector<int> Explorer::initial_active_set(bool& feasible) {
  // A point (t, z) with  A z - B diag(r) t <= b + B c  and t in the parameter set, as deep inside as
  // the Chebyshev ball of the joint polytope allows; then the QP at that parameter.
  const Index n = N_.n, p = N_.p, m = N_.m, q = N_.theta_rows.rows();
  Matrix J = Matrix::Zero(m + q, n + p);
  Vector h(m + q);
  J.topLeftCorner(m, n) = qp_.A;
  J.topRightCorner(m, p) = -qp_.B * N_.r.asDiagonal();
  h.head(m) = qp_.b + qp_.B * N_.c;
  J.bottomRightCorner(q, p) = N_.theta_rows;
  h.tail(q) = N_.theta_rhs;
  const qp::ChebyshevBall ball = qp::chebyshev_ball(J, h, 1e3);
  ++sol_.diagnostics.lps_solved;
  feasible = ball.status == qp::LpStatus::optimal && ball.radius >= -s_.feasibility_tolerance;
  if (!feasible) return {};
  const Vector theta = N_.c + N_.r.cwiseProduct(ball.center.tail(p));
  qp::DualActiveSetSolver solver(qp_.H, qp_.A);
  qp::QpResult res;
  solver.solve(qp_.f + qp_.F * theta, qp_.b + qp_.B * theta, res);
  if (res.status != qp::QpStatus::optimal) return {};
  std::vector<int> as;
  // (a duplicate in the solver's working set stands for the copy the exploration keeps)
  for (int i : res.active_set)
    if (N_.nu(i) != 0) as.push_back(N_.representative[static_cast<std::size_t>(i)]);
  std::sort(as.begin(), as.end());
  as.erase(std::unique(as.begin(), as.end()), as.end());
  return as;
}

ExplicitSolution Explorer::run() {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  sol_.n = N_.n;
  sol_.m = N_.m;
  sol_.p = N_.p;
  sol_.parameter_names = qp_.parameter_names;
  if (sol_.parameter_names.empty())
    for (Index j = 0; j < N_.p; ++j) sol_.parameter_names.push_back(fmt::format("theta{}", j + 1));
  sol_.theta_lb = qp_.theta_lb;
  sol_.theta_ub = qp_.theta_ub;
  sol_.theta_A = qp_.theta_A;
  sol_.theta_b = qp_.theta_b;
  sol_.status = MpqpStatus::solved;

  bool feasible = !N_.empty_parameter_set;
  std::vector<int> as0;
  if (feasible) as0 = initial_active_set(feasible);
  if (!feasible) {
    sol_.status = MpqpStatus::no_feasible_parameter;
    sol_.diagnostics.seconds = elapsed();
    return std::move(sol_);
  }

  const Index m = N_.m;
  ActiveSetPool seen(m);
  const std::size_t words = seen.words();
  std::vector<std::uint64_t> key(words, 0);
  for (int i : as0) key[static_cast<std::size_t>(i) >> 6] |= std::uint64_t{1} << (i & 63);
  // Level by level: every set of the frontier is examined (in parallel), then the outcomes are
  // merged in frontier order, so the result does not depend on the number of threads.
  std::vector<int> frontier{seen.insert(key.data()).first}, next;
  std::vector<std::vector<RowKind>> facet_kinds;
  std::vector<std::vector<int>> facet_idx;
  std::vector<int> region_set;  // id of each region's active set in `seen`
  const int threads = thread_count(s_.threads);
  std::vector<Worker> workers(static_cast<std::size_t>(threads));
  std::vector<Outcome> outcomes[2];       // two chunks: one examined while the other is merged
  std::vector<std::uint64_t> level_keys;  // the masks of the level being examined
  std::atomic<bool> out_of_time{false};
  WorkPool pool(threads);
  double next_report = 1.0;
  bool stop = false;
  while (!frontier.empty() && !stop) {
    const double t = elapsed();
    if (s_.time_limit > 0 && t > s_.time_limit) {
      sol_.status = MpqpStatus::time_limit;
      break;
    }
    if (s_.progress && t >= next_report) {
      s_.progress(static_cast<long>(sol_.regions.size()), static_cast<long>(frontier.size()), t);
      next_report = t + 1.0;
    }
    // The level in chunks: outcomes are merged chunk by chunk, in frontier order, so the memory held
    // by outcomes stays bounded however wide the level is, and the result is the same. The chunks
    // are pipelined: while the pool's threads examine chunk c + 1, this thread merges chunk c (the
    // merge is serial), then helps with the rest of chunk c + 1. The level's masks are copied first,
    // since the merge adds to `seen` while the workers read them.
    next.clear();
    level_keys.resize(frontier.size() * words);
    for (std::size_t j = 0; j < frontier.size(); ++j)
      std::copy_n(seen.get(frontier[j]), words, level_keys.begin() + static_cast<std::ptrdiff_t>(j * words));
    constexpr std::size_t kChunk = 4096;
    const std::size_t chunks = (frontier.size() + kChunk - 1) / kChunk;
    auto chunk_count = [&](std::size_t c) { return std::min(kChunk, frontier.size() - c * kChunk); };
    std::size_t job_base = 0;
    std::vector<Outcome>* job_out = nullptr;
    const std::function<void(int, std::size_t)> job = [&](int worker, std::size_t j) {
      if (out_of_time.load(std::memory_order_relaxed)) return;
      if (s_.time_limit > 0 && (j & 15) == 0 && elapsed() > s_.time_limit) {
        out_of_time.store(true);
        return;
      }
      process(workers[static_cast<std::size_t>(worker)], &level_keys[(job_base + j) * words], (*job_out)[j]);
    };
    auto launch = [&](std::size_t c) {
      std::vector<Outcome>& out = outcomes[c & 1];
      if (out.size() < chunk_count(c)) out.resize(chunk_count(c));
      job_base = c * kChunk;
      job_out = &out;
      pool.start(chunk_count(c), job);
    };
    launch(0);
    pool.finish();
    for (std::size_t c = 0; c < chunks; ++c) {
      if (out_of_time.load()) {  // chunk c was not examined completely
        sol_.status = MpqpStatus::time_limit;
        stop = true;
        break;
      }
      const bool ahead = c + 1 < chunks;
      if (ahead) launch(c + 1);
      const std::size_t base = c * kChunk, count = chunk_count(c);
      std::vector<Outcome>& outs = outcomes[c & 1];
      for (std::size_t j = 0; j < count && !stop; ++j) {
        Outcome& o = outs[j];
        if (o.has_region) {
          if (s_.region_limit > 0 && static_cast<long>(sol_.regions.size()) >= s_.region_limit) {
            sol_.status = MpqpStatus::region_limit;
            stop = true;
            break;
          }
          sol_.regions.push_back(std::move(o.region));
          region_set.push_back(frontier[base + j]);
          facet_kinds.push_back(std::move(o.kinds));
          facet_idx.push_back(std::move(o.idx));
          o.region = CriticalRegion{};
        }
        std::copy_n(&level_keys[(base + j) * words], words, key.begin());
        for (int i : o.flips) {
          key[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
          if (const auto [id, added] = seen.insert(key.data()); added) next.push_back(id);
          key[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
        }
      }
      if (ahead) pool.finish();  // (also when stopping: the threads must be done before leaving)
      if (stop) break;
      if (s_.progress && elapsed() >= next_report) {
        s_.progress(static_cast<long>(sol_.regions.size()),
                    static_cast<long>(frontier.size() - base - count + next.size()), elapsed());
        next_report = elapsed() + 1.0;
      }
    }
    if (stop) break;
    frontier.swap(next);
  }
  for (const Worker& w : workers) {
    auto& d = sol_.diagnostics;
    d.active_sets_tried += w.diag.active_sets_tried;
    d.active_sets_accepted += w.diag.active_sets_accepted;
    d.lower_dimensional += w.diag.lower_dimensional;
    d.licq_violations += w.diag.licq_violations;
    d.weakly_active += w.diag.weakly_active;
    d.equivalent_bases += w.diag.equivalent_bases;
    d.non_finite_laws += w.diag.non_finite_laws;
    d.lps_solved += w.diag.lps_solved;
    d.ldps_solved += w.diag.ldps_solved;
  }

  // Deterministic order: by active set (lexicographic on the sorted indices). The sets are copied
  // into one array of fixed-width rows first, padded with -1 (a prefix sorts first), so that the
  // sort does not chase every region's own vector.
  const std::size_t n_found = sol_.regions.size();
  std::size_t width = 1;
  for (const CriticalRegion& reg : sol_.regions) width = std::max(width, reg.active_set.size() + 1);
  std::vector<int> flat(n_found * width, -1);
  for (std::size_t r = 0; r < n_found; ++r)
    std::copy(sol_.regions[r].active_set.begin(), sol_.regions[r].active_set.end(),
              flat.begin() + static_cast<std::ptrdiff_t>(r * width));
  std::vector<std::size_t> order(n_found);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const int* x = &flat[a * width];
    const int* y = &flat[b * width];
    for (std::size_t c = 0; c < width; ++c)
      if (x[c] != y[c]) return x[c] < y[c];
    return false;
  });
  std::vector<CriticalRegion> regions;
  std::vector<std::vector<RowKind>> kinds;
  std::vector<std::vector<int>> idx;
  std::vector<int> sorted_set;                                                  // region r's active-set id in `seen`
  std::vector<int, detail::HugePageAllocator<int>> region_of(seen.size(), -1);  // active-set id -> region
  regions.reserve(n_found);
  kinds.reserve(n_found);
  idx.reserve(n_found);
  sorted_set.reserve(n_found);
  for (std::size_t i : order) {
    region_of[static_cast<std::size_t>(region_set[i])] = static_cast<int>(regions.size());
    regions.push_back(std::move(sol_.regions[i]));
    kinds.push_back(std::move(facet_kinds[i]));
    idx.push_back(std::move(facet_idx[i]));
    sorted_set.push_back(region_set[i]);
  }
  sol_.regions = std::move(regions);
  // Neighbours across the facets that the exploration knows: a dual row of constraint j leads to
  // AS \ {j}, a primal row of i to AS + {i} (flip the bit either way). Regions are independent: in
  // parallel, each worker with its own mask.
  const std::size_t n_regions = sol_.regions.size();
  std::vector<std::vector<std::uint64_t>> worker_keys(static_cast<std::size_t>(threads),
                                                      std::vector<std::uint64_t>(words));
  constexpr std::size_t kBlock = 1024;
  pool.run((n_regions + kBlock - 1) / kBlock, [&](int worker, std::size_t block) {
    std::vector<std::uint64_t>& mask = worker_keys[static_cast<std::size_t>(worker)];
    for (std::size_t r = block * kBlock; r < std::min(n_regions, (block + 1) * kBlock); ++r) {
      auto& reg = sol_.regions[r];
      reg.neighbours.assign(static_cast<std::size_t>(reg.E.rows()), -1);
      const std::uint64_t* base = seen.get(sorted_set[r]);
      std::copy(base, base + words, mask.begin());
      for (std::size_t q = 0; q < reg.neighbours.size(); ++q) {
        if (kinds[r][q] == RowKind::parameter) continue;
        const int i = idx[r][q];
        mask[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
        if (const int id = seen.find(mask.data()); id >= 0) reg.neighbours[q] = region_of[static_cast<std::size_t>(id)];
        mask[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
      }
    }
  });
  sol_.diagnostics.regions = static_cast<long>(sol_.regions.size());
  if (sol_.diagnostics.non_finite_laws > 0) sol_.status = MpqpStatus::numerical_error;
  sol_.diagnostics.seconds = elapsed();
  return std::move(sol_);
}

}  // namespace

ExplicitSolution solve_mpqp(const mpc::ParametricQp& problem, const MpqpSettings& settings) {
  problem.validate();
  for (Index j = 0; j < problem.p(); ++j)
    if (std::isfinite(problem.theta_lb(j)) &&
        problem.theta_ub(j) - problem.theta_lb(j) <= 1e-12 * std::max(1.0, std::abs(problem.theta_lb(j))))
      throw Error(
          fmt::format("theta_lb({0}) = theta_ub({0}): the region of interest is not full-dimensional "
                      "(substitute the fixed parameter into f and b)",
                      j));
  if (settings.time_limit < 0) throw Error("time_limit: must be non-negative");
  if (settings.region_limit < 0) throw Error("region_limit: must be non-negative");
  Explorer explorer(problem, settings);
  return explorer.run();
}

int find_region(const ExplicitSolution& solution, const Vector& theta, double tolerance) {
  for (std::size_t r = 0; r < solution.regions.size(); ++r) {
    const auto& reg = solution.regions[r];
    if (((reg.E * theta - reg.e).array() <= tolerance).all()) return static_cast<int>(r);
  }
  return -1;
}

}  // namespace empc::mpqp
