// One active set: its candidate region (the KKT system of the working set, the law, the region's
// rows, the Chebyshev ball) and verdict, and the critical region in the original parameters.
#include <algorithm>
#include <cmath>

#include "empc/qp/lp_solver.hpp"
#include "mpqp/explorer.hpp"

namespace empc::mpqp {

// The candidate region of the active set w.as in w.cand, with its verdict.
void Explorer::evaluate(Worker& w) const {
  Candidate& cand = w.cand;
  const Index k = static_cast<Index>(w.as.size());
  ++w.diag.active_sets_tried;
  cand.verdict = Candidate::Verdict::rejected;
  if (k > N_.n || !factor_working_rows(w)) {
    cand.verdict = Candidate::Verdict::licq;
    return;
  }
  solve_working_set(w);
  bool weak = false;
  const Index r = region_rows(w, weak);
  if (r < 0) return;
  const Matrix& gb = w.gbuf;
  const Vector& hb = w.hbuf;
  // Cheap emptiness test first (most candidates are empty), then the Chebyshev ball of the rest.
  ++w.diag.ldps_solved;
  if (!w.ldp.feasible(gb.topRows(r), hb.head(r), 1e-8)) return;
  cand.g = gb.topRows(r);
  cand.h = hb.head(r);
  cand.lam_t = w.lam_t.topRows(k);
  cand.lam_c = w.lam_c.head(k);
  // (started at the least-distance point, a point of the region: fewer pivots than from t = 0)
  const qp::ChebyshevBall ball = w.ldp.t().allFinite() ? qp::chebyshev_ball(cand.g, cand.h, w.ldp.t(), 1e3)
                                                       : qp::chebyshev_ball(cand.g, cand.h, 1e3);
  ++w.diag.lps_solved;
  if (ball.status != qp::LpStatus::optimal || ball.radius < -s_.feasibility_tolerance) return;
  ++w.diag.active_sets_accepted;
  cand.center = ball.center;
  cand.radius = ball.radius;
  // Thin when its ball in theta is at most region_tolerance: certainly when the ball in t is at most
  // thin_radius_, possibly up to thick_radius_ (parameters of unequal ranges), which an LP in theta settles.
  bool thin = ball.radius <= thin_radius_;
  if (!thin && ball.radius <= thick_radius_) {
    ++w.diag.lps_solved;
    thin = theta_radius(cand) <= s_.region_tolerance;
  }
  if (thin) {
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

// The Chebyshev radius in theta of the candidate region (its rows mapped back, theta = c + r t), for
// the candidates whose radius in t leaves it open whether they are thin (an LP; 0 when it fails).
double Explorer::theta_radius(const Candidate& cand) const {
  Matrix E = cand.g * N_.r.cwiseInverse().asDiagonal();
  Vector e = cand.h + E * N_.c;
  for (Index i = 0; i < E.rows(); ++i) {
    const double s = E.row(i).norm();
    E.row(i) /= s;
    e(i) /= s;
  }
  const qp::ChebyshevBall ball = qp::chebyshev_ball(E, e, Vector(N_.c + N_.r.cwiseProduct(cand.center)), 1e12);
  return ball.status == qp::LpStatus::optimal ? ball.radius : 0.0;
}

// An orthogonal factor of the working rows (w.gram_q, w.gaa); false when they violate LICQ.
bool Explorer::factor_working_rows(Worker& w) const {
  const std::vector<int>& as = w.as;
  const Index k = static_cast<Index>(as.size()), p = N_.p;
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
    if (!(d * d > s_.licq_tolerance)) return false;
    Gaa(j, j) = d;
    Q.col(j) /= d;
  }
  return true;
}

// The working set's solution and multipliers as affine functions of t (w.lam_t, w.lam_c, the
// first k rows), and every row's product with the solution (w.my_buf).
void Explorer::solve_working_set(Worker& w) const {
  const std::vector<int>& as = w.as;
  const Index k = static_cast<Index>(as.size()), p = N_.p;
  const Matrix& Gaa = w.gaa;
  const Matrix& Q = w.gram_q;
  // In y = L_H' z (H = L_H L_H') the working set's solution is y(t) = -g(t) + Q v(t) with
  // v = Q' g + L^-1 w (w: the working rows' right-hand sides over their norms), and its multipliers
  // (of the unit rows) lambda(t) = -L^-T v(t); every inactive row's slack is then computed from y(t)
  // itself, mu_i(t) = w_i(t) - m_i y(t). (Through the least-distance shift, mu = d_I + G_IW lambda,
  // the terms grow with the unconstrained optimum and the Gram matrix squares the conditioning, which
  // badly scaled problems do not afford.)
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
  w.lam_t.topRows(k) = -V.leftCols(p);
  w.lam_c.head(k) = -V.col(p);
  w.my_buf.noalias() = N_.M * Y;  // m x (p + 1): m_i y(t)
}

// The rows of the candidate region in t (w.gbuf, w.hbuf; their origin in w.cand): the parameter
// set, the multipliers' signs and the inactive rows' slacks, each over its norm. Their number, or
// -1 when a row of zero normal proves the region empty; `weak` is set when a multiplier is zero on
// the whole region.
Index Explorer::region_rows(Worker& w, bool& weak) const {
  const std::vector<int>& as = w.as;
  Candidate& cand = w.cand;
  const Index k = static_cast<Index>(as.size()), p = N_.p, m = N_.m;
  const auto lam_t = w.lam_t.topRows(k);
  const auto lam_c = w.lam_c.head(k);
  const Matrix& MY = w.my_buf;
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
    if (!push(gi, lam_c(a), RowKind::dual, as[static_cast<std::size_t>(a)])) return -1;
  }
  // mu_i(t) = w_i(t) - m_i y(t) >= 0 for the inactive rows
  std::vector<char>& in = w.in_set;
  in.assign(static_cast<std::size_t>(m), 0);
  for (int i : as) in[static_cast<std::size_t>(i)] = 1;
  for (int i : N_.candidates) {
    if (in[static_cast<std::size_t>(i)]) continue;
    gi = MY.row(i).head(p) - N_.Bh.row(i).head(p);
    if (!push(gi, N_.Bh(i, p) - MY(i, p), RowKind::primal, i)) return -1;
  }
  return r;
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

// make_region, unless an entry of the region or its law is not finite (then the region is not stored
// and the failure is counted: the solve ends with status numerical_error) or it is a sliver.
void Explorer::store_region(Worker& w, Outcome& out) const {
  make_region(w, out);
  const CriticalRegion& r = out.region;
  if (!(r.E.allFinite() && r.e.allFinite() && r.K.allFinite() && r.k.allFinite() && r.center.allFinite() &&
        std::isfinite(r.radius))) {
    out.has_region = false;
    ++w.diag.non_finite_laws;
    return;
  }
  // A region whose ball in theta is at most region_tolerance, or whose centre its own rows do not hold
  // (a sliver below the accuracy of its rows), is not stored; its facets were explored all the same.
  if (!(r.radius > s_.region_tolerance) || !((r.E * r.center - r.e).maxCoeff() <= 0.0)) {
    out.has_region = false;
    ++w.diag.lower_dimensional;
  }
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
// z = -H^-1 (F theta + f + A_A' lambda) from the multipliers grows with cond(M M') = cond(M)^2, which
// matters for an active set of n nearly dependent rows.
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

}  // namespace empc::mpqp
