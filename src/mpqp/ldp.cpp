#include "mpqp/ldp.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace empc::mpqp {

namespace {

// How far from the origin (times 1 + |t|) the polytopes tested may reach: the parameters are normalised
// to a box of half width 1 (docs/mpqp.md), so their points lie well within.
constexpr double kReach = 1e2;

double dot(const double* a, const double* b, int n) {
  double s = 0.0;
  for (int i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

// The same sum with the length known at compile time (P > 0), in the same order.
template <int P>
double dot_n(const double* a, const double* b, int n) {
  if constexpr (P > 0) {
    double s = 0.0;
    for (int i = 0; i < P; ++i) s += a[i] * b[i];
    return s;
  } else {
    return dot(a, b, n);
  }
}

}  // namespace

// Working rows N = [g_a1 .. g_ak] (p x k); L (row-major, p x p buffer) is the Cholesky factor of
// N'N. Adding row q extends L by the row y = L^{-1} N' g_q and the diagonal |z|, z = g_q - N r the
// part of g_q orthogonal to the working rows; dropping working row `from` refactors the rows after
// it (k <= p is small). Their entries in the columns before `from` do not involve the dropped row:
// they move up one row unchanged, and only the rest is recomputed (the same numbers as a full
// factorisation).
bool LeastDistance::refactor(int k, int from) {
  for (int a = from; a < k; ++a) {
    const double* ga = &base_[static_cast<std::size_t>(active_[static_cast<std::size_t>(a)]) * p_];
    for (int b = 0; b < from; ++b) L_[a * p_ + b] = L_[(a + 1) * p_ + b];
    for (int b = from; b <= a; ++b) {
      const double* gb = &base_[static_cast<std::size_t>(active_[static_cast<std::size_t>(b)]) * p_];
      double v = dot(ga, gb, p_);
      for (int s = 0; s < b; ++s) v -= L_[a * p_ + s] * L_[b * p_ + s];
      if (a == b) {
        if (!(v > 1e-14)) return false;
        L_[a * p_ + a] = std::sqrt(v);
        dinv_[a] = 1.0 / L_[a * p_ + a];
      } else {
        L_[a * p_ + b] = v * dinv_[b];
      }
    }
  }
  return true;
}

bool LeastDistance::feasible(const Eigen::Ref<const Matrix>& G, const Eigen::Ref<const Vector>& h, double tol) {
  const Index m = G.rows();
  p_ = static_cast<int>(G.cols());
  const int p = p_;
  const std::size_t pp = static_cast<std::size_t>(p);
  // Rows contiguous (row-major copy), so that every product below is a plain loop.
  rows_.resize(static_cast<std::size_t>(m) * pp);
  for (int j = 0; j < p; ++j)
    for (Index i = 0; i < m; ++i) rows_[static_cast<std::size_t>(i) * pp + static_cast<std::size_t>(j)] = G(i, j);
  return feasible_rows(rows_.data(), m, p, h.data(), tol, -1);
}

bool LeastDistance::feasible_rows(const double* rows, Index m, int p, const double* h, double tol, int only_violated) {
  p_ = p;
  first_ = only_violated;
  base_ = rows;
  h_ = h;
  const std::size_t pp = static_cast<std::size_t>(p);
  t_.setZero(p);
  // (every entry below is written before it is read)
  if (lam_.size() < pp + 1) {
    lam_.resize(pp + 1);
    r_.resize(pp + 1);
    y_.resize(pp + 1);
    z_.resize(pp);
    L_.resize(pp * pp);
    dinv_.resize(pp);
  }
  active_.clear();
  iterations_ = 0;
  undecided_ = false;
  switch (p) {
    case 1: return solve<1>(m, tol);
    case 2: return solve<2>(m, tol);
    case 3: return solve<3>(m, tol);
    case 4: return solve<4>(m, tol);
    case 5: return solve<5>(m, tol);
    case 6: return solve<6>(m, tol);
    case 7: return solve<7>(m, tol);
    case 8: return solve<8>(m, tol);
    default: return solve<0>(m, tol);
  }
}

template <int P>
bool LeastDistance::solve(Index m, double tol) {
  const int p = P > 0 ? P : p_;
  const std::size_t pp = static_cast<std::size_t>(p);
  const double* rows = base_;
  const double* h = h_;
  double* t = t_.data();
  const int max_iterations = static_cast<int>(10 * (m + p) + 50);
  for (int round = 0;; ++round) {
    // Most violated row (at t = 0 the only violated one, when the caller says which).
    int q = -1;
    double worst = tol;
    if (round == 0 && first_ >= 0) {
      q = -h[first_] > tol ? first_ : -1;
    } else {
      for (Index i = 0; i < m; ++i) {
        const double v = dot_n<P>(&rows[static_cast<std::size_t>(i) * pp], t, p) - h[i];
        if (v > worst) worst = v, q = static_cast<int>(i);
        if (std::isnan(v)) return give_up();  // NaN data, or a point that overflowed
      }
    }
    if (q < 0) {
      for (int j = 0; j < p; ++j)
        if (!std::isfinite(t[j])) return give_up();
      return true;
    }
    const double* gq = &rows[static_cast<std::size_t>(q) * pp];
    double lam_q = 0.0;
    for (;;) {
      if (++iterations_ > max_iterations) return give_up();
      const int k = static_cast<int>(active_.size());
      // y = L^{-1} N' g_q, r = L^{-T} y = (N'N)^{-1} N' g_q, z = g_q - N r.
      for (int a = 0; a < k; ++a) {
        double v = dot_n<P>(&rows[static_cast<std::size_t>(active_[static_cast<std::size_t>(a)]) * pp], gq, p);
        for (int s = 0; s < a; ++s) v -= L_[a * p + s] * y_[s];
        y_[a] = v * dinv_[a];
      }
      for (int a = k - 1; a >= 0; --a) {
        double v = y_[a];
        for (int s = a + 1; s < k; ++s) v -= L_[s * p + a] * r_[s];
        r_[a] = v * dinv_[a];
      }
      for (int j = 0; j < p; ++j) z_[j] = gq[j];
      for (int a = 0; a < k; ++a) {
        const double* ga = &rows[static_cast<std::size_t>(active_[static_cast<std::size_t>(a)]) * pp];
        const double ra = r_[a];
        for (int j = 0; j < p; ++j) z_[j] -= ra * ga[j];
      }
      const double zz = dot_n<P>(z_.data(), z_.data(), p);
      // Dual step: the first working multiplier to reach zero.
      double tau1 = std::numeric_limits<double>::infinity();
      int drop = -1;
      for (int a = 0; a < k; ++a)
        if (r_[a] > 1e-14) {
          const double s = lam_[a] / r_[a];
          if (s < tau1) tau1 = s, drop = a;
        }
      const double viol = dot_n<P>(gq, t, p) - h[q];
      // Non-finite data or a step that overflowed: no decision (and no step that indexes by it).
      if (!std::isfinite(viol) || !std::isfinite(zz)) return give_up();
      // |z| below 1e-7 (unit rows): g_q is numerically a combination of the working rows.
      const bool primal = zz > 1e-14;
      if (!primal && drop < 0) {
        // g_q = N r + z with r <= 0: every point that meets row q and the working rows lies at least
        // viol / |z| from t. Empty when that is farther than any point of interest; else the working
        // rows are nearly dependent (a long thin wedge) and the question is open.
        double tmax = 0.0;
        for (int j = 0; j < p; ++j) tmax = std::max(tmax, std::abs(t[j]));
        return viol > kReach * (1.0 + tmax) * std::sqrt(zz) ? false : give_up();
      }
      const double tau2 = primal ? viol / zz : std::numeric_limits<double>::infinity();
      const double tau = std::min(tau1, tau2);
      if (primal)
        for (int j = 0; j < p; ++j) t[j] -= tau * z_[j];
      for (int a = 0; a < k; ++a) lam_[a] -= tau * r_[a];
      lam_q += tau;
      if (tau2 <= tau1) {              // full step: q joins the working set
        if (k >= p) return give_up();  // cannot happen in exact arithmetic (z would be 0)
        for (int s = 0; s < k; ++s) L_[k * p + s] = y_[s];
        L_[k * p + k] = std::sqrt(zz);
        dinv_[k] = 1.0 / L_[k * p + k];
        lam_[k] = lam_q;
        active_.push_back(q);
        break;
      }
      // Partial step: drop the blocking row and try again.
      if (drop < 0) return give_up();  // (tau2 not comparable: no blocking row to drop)
      for (int a = drop; a + 1 < k; ++a) lam_[a] = lam_[a + 1];
      active_.erase(active_.begin() + drop);
      if (!refactor(k - 1, drop)) return give_up();
    }
  }
}

}  // namespace empc::mpqp
