#include "mpqp/ldp.hpp"

#include <cmath>
#include <limits>

namespace empc::mpqp {

bool cholesky_in_place(Matrix& a, Index k, double tol) {
  for (Index j = 0; j < k; ++j) {
    double d = a(j, j);
    for (Index s = 0; s < j; ++s) d -= a(j, s) * a(j, s);
    if (!(d > tol)) return false;
    d = std::sqrt(d);
    a(j, j) = d;
    for (Index i = j + 1; i < k; ++i) {
      double v = a(i, j);
      for (Index s = 0; s < j; ++s) v -= a(i, s) * a(j, s);
      a(i, j) = v / d;
    }
  }
  return true;
}

bool LeastDistance::feasible(const Eigen::Ref<const Matrix>& G, const Eigen::Ref<const Vector>& h, double tol) {
  const Index m = G.rows(), p = G.cols();
  t_.setZero(p);
  if (lam_.size() < p + 1) {
    lam_.resize(p + 1);
    r_.resize(p + 1);
    work_.resize(p + 1);
    N_.resize(p, p + 1);
    NtN_.resize(p + 1, p + 1);
  }
  z_.resize(p);
  active_.clear();
  iterations_ = 0;
  const int max_iterations = static_cast<int>(10 * (m + p) + 50);
  for (;;) {
    // Most violated row.
    int q = -1;
    double worst = tol;
    for (Index i = 0; i < m; ++i) {
      const double s = G.row(i).dot(t_) - h(i);
      if (s > worst) worst = s, q = static_cast<int>(i);
    }
    if (q < 0) return true;
    double lam_q = 0.0;
    for (;;) {
      if (++iterations_ > max_iterations) return true;  // cannot decide: keep the candidate (safe side)
      const Index k = static_cast<Index>(active_.size());
      // r = (N'N)^{-1} N' g_q, z = g_q - N r (the part of g_q orthogonal to the working rows).
      for (Index a = 0; a < k; ++a) {
        N_.col(a) = G.row(active_[static_cast<std::size_t>(a)]).transpose();
      }
      for (Index a = 0; a < k; ++a)
        for (Index b = 0; b <= a; ++b) NtN_(a, b) = N_.col(a).dot(N_.col(b));
      if (!cholesky_in_place(NtN_, k, 1e-14)) return true;  // numerically dependent working set: undecided, keep
      for (Index a = 0; a < k; ++a) work_(a) = N_.col(a).dot(G.row(q));
      for (Index a = 0; a < k; ++a) {  // forward
        double v = work_(a);
        for (Index s = 0; s < a; ++s) v -= NtN_(a, s) * r_(s);
        r_(a) = v / NtN_(a, a);
      }
      for (Index a = k - 1; a >= 0; --a) {  // backward
        double v = r_(a);
        for (Index s = a + 1; s < k; ++s) v -= NtN_(s, a) * r_(s);
        r_(a) = v / NtN_(a, a);
      }
      z_ = G.row(q).transpose();
      for (Index a = 0; a < k; ++a) z_ -= r_(a) * N_.col(a);
      const double zz = z_.squaredNorm();
      // Dual step: the first working multiplier to reach zero.
      double tau1 = std::numeric_limits<double>::infinity();
      Index drop = -1;
      for (Index a = 0; a < k; ++a)
        if (r_(a) > 1e-14) {
          const double s = lam_(a) / r_(a);
          if (s < tau1) tau1 = s, drop = a;
        }
      const double viol = G.row(q).dot(t_) - h(q);
      const bool primal = zz > 1e-20;
      if (!primal && drop < 0) return false;  // g_q in the cone of the working rows: empty
      const double tau2 = primal ? viol / zz : std::numeric_limits<double>::infinity();
      const double tau = std::min(tau1, tau2);
      if (primal) t_ -= tau * z_;
      for (Index a = 0; a < k; ++a) lam_(a) -= tau * r_(a);
      lam_q += tau;
      if (tau2 <= tau1) {  // full step: q joins the working set
        if (k >= p) {
          // Cannot happen for exact arithmetic (z would be 0); treat as undecided.
          return true;
        }
        lam_(k) = lam_q;
        active_.push_back(q);
        break;
      }
      // Partial step: drop the blocking row and try again.
      for (Index a = drop; a + 1 < k; ++a) lam_(a) = lam_(a + 1);
      active_.erase(active_.begin() + drop);
    }
  }
}

}  // namespace empc::mpqp
