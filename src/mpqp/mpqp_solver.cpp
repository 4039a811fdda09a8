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
#include "mpqp/minimal_rows.hpp"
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
  LeastDistance ldp;
  MinimalRows facets;
  Candidate cand;
  std::vector<int> as;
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
  void minimal_rows(Worker& w) const {
    w.facets.find(w.cand.g, w.cand.h, w.cand.center, w.cand.radius, N_.t_lo, N_.t_hi, s_.remove_redundant, w.diag);
  }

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
    for (int q : w.facets.adjacent()) {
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
  const std::vector<int>& keep = w.facets.keep();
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
