#include "empc/mpqp/enumerate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <set>

#include "empc/mpqp/feasible_extent.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::mpqp {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

class Enumerator {
public:
  Enumerator(const mpc::ParametricQp& qp, const EnumerationSettings& s) : qp_(qp), s_(s) {
    const Index n = qp.n(), m = qp.m(), p = qp.p();
    // Parameters: theta = c + r t, as the solver normalises them (the box, else the feasible extent).
    c_ = Vector::Zero(p);
    r_ = Vector::Ones(p);
    Vector ext_lo = Vector::Constant(p, -kInf), ext_hi = Vector::Constant(p, kInf);
    if (!(qp.theta_lb.allFinite() && qp.theta_ub.allFinite())) feasible_extent(qp, ext_lo, ext_hi, true);
    for (Index j = 0; j < p; ++j) {
      const double lo = qp.theta_lb(j), hi = qp.theta_ub(j);
      if (std::isfinite(lo) && std::isfinite(hi)) {
        c_(j) = 0.5 * (lo + hi);
        r_(j) = 0.5 * (hi - lo);
      } else {
        const double a = std::max(lo, ext_lo(j)), b = std::min(hi, ext_hi(j));
        if (std::isfinite(a) && std::isfinite(b) && b - a > 1e-9) {
          c_(j) = 0.5 * (a + b);
          r_(j) = 0.5 * (b - a);
        }
      }
    }
    // Constraint data in t: A z <= bt + Bt t.
    Bt_ = qp.B * r_.asDiagonal();
    bt_ = qp.b + qp.B * c_;
    // Parameter rows in t: the box, theta_A, and the constraints whose row of A is zero.
    std::vector<Eigen::RowVectorXd> rows;
    std::vector<double> rhs;
    for (Index j = 0; j < p; ++j) {
      Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(p);
      e(j) = r_(j);
      if (std::isfinite(qp.theta_ub(j))) rows.push_back(e), rhs.push_back(qp.theta_ub(j) - c_(j));
      if (std::isfinite(qp.theta_lb(j))) rows.push_back(-e), rhs.push_back(c_(j) - qp.theta_lb(j));
    }
    for (Index i = 0; i < qp.theta_A.rows(); ++i) {
      rows.push_back(qp.theta_A.row(i).cwiseProduct(r_.transpose()));
      rhs.push_back(qp.theta_b(i) - qp.theta_A.row(i).dot(c_));
    }
    norm_ = Vector::Zero(m);
    for (Index i = 0; i < m; ++i) {
      norm_(i) = qp.A.row(i).norm();
      if (norm_(i) == 0) {
        rows.push_back(-Bt_.row(i));
        rhs.push_back(bt_(i));
        continue;
      }
      // A constraint that is a positive multiple of an earlier one counts once.
      bool duplicate = false;
      for (int j : cands_) {
        const double si = norm_(i), sj = norm_(j);
        if ((qp.A.row(i) / si - qp.A.row(j) / sj).norm() <= 1e-10 &&
            std::abs(bt_(i) / si - bt_(j) / sj) <= 1e-10 * std::max(1.0, std::abs(bt_(j) / sj)) &&
            (Bt_.row(i) / si - Bt_.row(j) / sj).norm() <= 1e-10 * std::max(1.0, Bt_.row(j).norm() / sj)) {
          duplicate = true;
          break;
        }
      }
      if (!duplicate) cands_.push_back(static_cast<int>(i));
    }
    P_.resize(static_cast<Index>(rows.size()), p);
    pb_.resize(static_cast<Index>(rows.size()));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      P_.row(static_cast<Index>(i)) = rows[i];
      pb_(static_cast<Index>(i)) = rhs[i];
    }
    // Unit rows of M = A L^-T (L L' = H): the metric in which the solver tests linear independence.
    const Eigen::LLT<Matrix> llt(qp.H);
    Mhat_ = m > 0 ? Matrix(llt.matrixL().solve(qp.A.transpose()).transpose()) : Matrix(0, qp.n());
    for (Index i = 0; i < m; ++i)
      if (norm_(i) > 0) Mhat_.row(i).normalize();
    (void)n;
  }

  Enumeration run() {
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
    Enumeration out;
    out.complete = true;
    // Depth-first: a node is an independent set that can be active; its children add a later constraint.
    std::vector<std::vector<int>> stack{{}};
    while (!stack.empty()) {
      if (s_.time_limit > 0 && (out.sets_examined & 63) == 0 && elapsed() > s_.time_limit) {
        out.complete = false;
        break;
      }
      std::vector<int> W = std::move(stack.back());
      stack.pop_back();
      ++out.sets_examined;
      examine(W, out);
      if (static_cast<Index>(W.size()) >= qp_.n()) continue;
      const int last = W.empty() ? -1 : W.back();
      // (children pushed in reverse so that they are taken in increasing order)
      for (auto it = cands_.rbegin(); it != cands_.rend() && *it > last; ++it) {
        std::vector<int> child = W;
        child.push_back(*it);
        if (!independent(child)) continue;
        if (!can_be_active(child, out)) continue;
        stack.push_back(std::move(child));
      }
    }
    std::sort(out.regions.begin(), out.regions.end(),
              [](const EnumeratedRegion& a, const EnumeratedRegion& b) { return a.active_set < b.active_set; });
    out.seconds = elapsed();
    return out;
  }

private:
  // Linear independence of the unit rows of M, as the solver tests it: the pivots of their Gram
  // matrix (the squared diagonal of a QR factor) above 1e-10.
  bool independent(const std::vector<int>& W) const {
    const Index k = static_cast<Index>(W.size());
    if (k > qp_.n()) return false;
    Matrix Mt(qp_.n(), k);
    for (Index a = 0; a < k; ++a) Mt.col(a) = Mhat_.row(W[static_cast<std::size_t>(a)]).transpose();
    const Eigen::HouseholderQR<Matrix> qr(Mt);
    for (Index a = 0; a < k; ++a)
      if (!(qr.matrixQR()(a, a) * qr.matrixQR()(a, a) > 1e-10)) return false;
    return true;
  }

  // Whether the constraints of W can be active together at a feasible (z, t) (within 1e-8).
  bool can_be_active(const std::vector<int>& W, Enumeration& out) const {
    const Index n = qp_.n(), m = qp_.m(), p = qp_.p(), k = static_cast<Index>(W.size()), q = P_.rows();
    Matrix J = Matrix::Zero(m + k + q, n + p);
    Vector h(m + k + q);
    for (Index i = 0; i < m; ++i) {
      const double s = norm_(i) > 0 ? norm_(i) : 1.0;
      J.row(i).head(n) = qp_.A.row(i) / s;
      J.row(i).tail(p) = -Bt_.row(i) / s;
      h(i) = bt_(i) / s + 1e-8;
    }
    for (Index a = 0; a < k; ++a) {
      const int i = W[static_cast<std::size_t>(a)];
      J.row(m + a) = -J.row(i);
      h(m + a) = -(h(i) - 1e-8) + 1e-8;
    }
    J.bottomRightCorner(q, p) = P_;
    h.tail(q) = pb_.array() + 1e-8;
    ++out.lps_solved;
    const qp::LpResult lp = qp::solve_lp(Vector::Zero(n + p), J, h);
    return lp.status != qp::LpStatus::infeasible;
  }

  void examine(const std::vector<int>& W, Enumeration& out) const {
    const Index n = qp_.n(), p = qp_.p(), k = static_cast<Index>(W.size());
    // KKT: [H A_W'; A_W 0] [z; lam] = [-(f + F c) - F R t; bt_W + Bt_W t], affine in t.
    Matrix K = Matrix::Zero(n + k, n + k);
    K.topLeftCorner(n, n) = qp_.H;
    Matrix rhs = Matrix::Zero(n + k, p + 1);
    rhs.topLeftCorner(n, p) = -qp_.F * r_.asDiagonal();
    rhs.block(0, p, n, 1) = -(qp_.f + qp_.F * c_);
    for (Index a = 0; a < k; ++a) {
      const int i = W[static_cast<std::size_t>(a)];
      K.block(n + a, 0, 1, n) = qp_.A.row(i);
      K.block(0, n + a, n, 1) = qp_.A.row(i).transpose();
      rhs.block(n + a, 0, 1, p) = Bt_.row(i);
      rhs(n + a, p) = bt_(i);
    }
    const Eigen::FullPivLU<Matrix> lu(K);
    if (!lu.isInvertible()) return;
    const Matrix sol = lu.solve(rhs);
    const Matrix Zt = sol.topRows(n);  // z = Zt [t; 1]
    // Rows g t <= h of the critical region, unit norm; constant rows are checked at once.
    std::vector<Eigen::RowVectorXd> g;
    std::vector<double> h;
    std::vector<int> active_everywhere;  // constraints outside W active on the whole region
    for (Index i = 0; i < P_.rows(); ++i) {
      const double s = P_.row(i).norm();
      if (s == 0) {
        if (pb_(i) < -1e-9) return;
        continue;
      }
      g.push_back(P_.row(i) / s);
      h.push_back(pb_(i) / s);
    }
    auto add = [&](const Eigen::RowVectorXd& gi, double hi, bool dual, int index) -> bool {
      const double s = gi.norm();
      if (s <= 1e-9 * std::max(1.0, std::abs(hi))) {
        if (hi < -1e-9) return false;          // empty
        if (hi <= 1e-9 && dual) return false;  // a multiplier zero on the whole region: its subset's
        if (hi <= 1e-9) active_everywhere.push_back(index);
        return true;
      }
      g.push_back(gi / s);
      h.push_back(hi / s);
      return true;
    };
    for (Index a = 0; a < k; ++a) {  // lam_a(t) >= 0, in units of the unit constraint row
      const int i = W[static_cast<std::size_t>(a)];
      const Eigen::RowVectorXd row = sol.row(n + a) * norm_(i);
      if (!add(-row.head(p), row(p), true, i)) return;
    }
    for (int i : cands_) {
      if (std::find(W.begin(), W.end(), i) != W.end()) continue;
      // A_i z(t) <= bt_i + Bt_i t, in units of the unit row
      const Eigen::RowVectorXd az = qp_.A.row(i) * Zt / norm_(i);
      if (!add(az.head(p) - Bt_.row(i) / norm_(i), bt_(i) / norm_(i) - az(p), false, i)) return;
    }
    // Of the bases of constraints active on the whole region, the lexicographically optimal one.
    for (int i : active_everywhere) {
      if (k == 0) break;  // (independent of an empty set: the weakly active superset is not stored)
      Matrix Aw(n, k);
      for (Index a = 0; a < k; ++a)
        Aw.col(a) = qp_.A.row(W[static_cast<std::size_t>(a)]).transpose() / norm_(W[static_cast<std::size_t>(a)]);
      const Vector ai = qp_.A.row(i).transpose() / norm_(i);
      const Vector alpha = Aw.colPivHouseholderQr().solve(ai);
      if ((Aw * alpha - ai).norm() > 1e-9) continue;  // independent: the weakly active superset is not stored
      const double amax = alpha.cwiseAbs().maxCoeff();
      int lead = i;
      double sign = 1.0;
      for (Index a = 0; a < k; ++a)
        if (std::abs(alpha(a)) > 1e-9 * amax && W[static_cast<std::size_t>(a)] < lead) {
          lead = W[static_cast<std::size_t>(a)];
          sign = -alpha(a);
        }
      if (sign < 0) return;  // bringing i in would lower the lexicographic objective
    }
    Matrix G(static_cast<Index>(g.size()), p);
    Vector hv(static_cast<Index>(h.size()));
    for (std::size_t i = 0; i < g.size(); ++i) {
      G.row(static_cast<Index>(i)) = g[i];
      hv(static_cast<Index>(i)) = h[i];
    }
    ++out.lps_solved;
    const qp::ChebyshevBall ball = qp::chebyshev_ball(G, hv, 1e3);
    if (ball.status != qp::LpStatus::optimal || !(ball.radius > s_.region_tolerance)) return;
    EnumeratedRegion reg;
    reg.active_set = W;
    reg.center = c_ + r_.cwiseProduct(ball.center);
    reg.radius = ball.radius;
    out.regions.push_back(std::move(reg));
  }

  const mpc::ParametricQp& qp_;
  const EnumerationSettings& s_;
  Vector c_, r_;
  Matrix Bt_;
  Vector bt_;
  Matrix P_;  // parameter rows in t
  Vector pb_;
  Vector norm_;
  Matrix Mhat_;
  std::vector<int> cands_;
};

}  // namespace

Enumeration enumerate_regions(const mpc::ParametricQp& problem, const EnumerationSettings& settings) {
  problem.validate();
  // (rows of unit norm: its tolerances mean the same for a row however it was scaled)
  const mpc::ParametricQp scaled = mpc::with_unit_rows(problem);
  Enumerator e(scaled, settings);
  return e.run();
}

ActiveSetComparison compare_active_sets(const std::vector<std::vector<int>>& solution_sets, const Enumeration& en) {
  std::set<std::vector<int>> sol(solution_sets.begin(), solution_sets.end()), ref;
  for (const auto& r : en.regions) ref.insert(r.active_set);
  ActiveSetComparison c;
  for (const auto& a : sol) (ref.count(a) ? c.both : c.only_solution) += 1;
  for (const auto& a : ref) c.only_enumeration += sol.count(a) ? 0 : 1;
  return c;
}

}  // namespace empc::mpqp
