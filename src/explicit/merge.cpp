// Greedy merging of regions with equal (or, with clipping, equal after clamping) laws; see merge.hpp.
#include "empc/explicit/merge.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>

#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::explicit_ {
namespace {

struct Work {
  Matrix E;
  Vector e;
  Matrix K;  // q x p
  Vector k;
  std::set<int> adj;
  bool alive = true;
};

class Merger {
public:
  Merger(const ExplicitController& law, const MergeSettings& s, MergeReport& rep)
      : s_(s), rep_(rep), p_(law.n_parameter()), q_(law.n_output()) {
    const int R = static_cast<int>(law.n_regions());
    w_.resize(static_cast<std::size_t>(R));
    for (int r = 0; r < R; ++r) {
      PwaRegion reg = law.region(r);
      auto& w = w_[static_cast<std::size_t>(r)];
      w.E = std::move(reg.E);
      w.e = std::move(reg.e);
      w.K = std::move(reg.K);
      w.k = std::move(reg.k);
      for (int n : reg.neighbours)
        if (n >= 0 && n != r) {
          w.adj.insert(n);
          w_[static_cast<std::size_t>(n)].adj.insert(r);
        }
    }
  }

  void run() {
    bool changed = true;
    while (changed && rep_.passes < s_.max_passes) {
      changed = false;
      ++rep_.passes;
      for (std::size_t i = 0; i < w_.size(); ++i) {
        if (!w_[i].alive) continue;
        bool merged = true;
        while (merged) {
          merged = false;
          const std::vector<int> adj(w_[i].adj.begin(), w_[i].adj.end());
          for (int j : adj) {
            if (!w_[static_cast<std::size_t>(j)].alive) continue;
            if (try_merge(static_cast<int>(i), j)) {
              merged = changed = true;
              break;
            }
          }
        }
      }
    }
  }

  std::vector<PwaRegion> result() {
    std::vector<int> new_index(w_.size(), -1);
    int count = 0;
    for (std::size_t i = 0; i < w_.size(); ++i)
      if (w_[i].alive) new_index[i] = count++;
    std::vector<PwaRegion> out;
    for (std::size_t i = 0; i < w_.size(); ++i) {
      if (!w_[i].alive) continue;
      PwaRegion r;
      r.E = w_[i].E;
      r.e = w_[i].e;
      r.K = w_[i].K;
      r.k = w_[i].k;
      r.neighbours.assign(static_cast<std::size_t>(r.E.rows()), -1);
      // The region across row a'x <= b: an adjacent region with the opposite row -a'x <= -b.
      for (Index row = 0; row < r.E.rows(); ++row) {
        for (int j : w_[i].adj) {
          const auto& o = w_[static_cast<std::size_t>(j)];
          if (!o.alive) continue;
          bool match = false;
          for (Index orow = 0; orow < o.E.rows() && !match; ++orow)
            match = (o.E.row(orow) + r.E.row(row)).norm() < 1e-7 && std::abs(o.e(orow) + r.e(row)) < 1e-7;
          if (match) {
            r.neighbours[static_cast<std::size_t>(row)] = new_index[static_cast<std::size_t>(j)];
            break;
          }
        }
      }
      out.push_back(std::move(r));
    }
    return out;
  }

private:
  // min (sign = +1) or -max (sign = -1) of the affine form K_c x + k_c over region r.
  double extreme(const Work& r, const Matrix& K, const Vector& k, Index c, double sign) {
    ++rep_.lps;
    const qp::LpResult lp = qp::solve_lp(sign * K.row(c).transpose(), r.E, r.e);
    if (lp.status != qp::LpStatus::optimal) return -INFINITY;
    return lp.objective + sign * k(c);
  }

  static bool same_component(const Work& a, const Work& b, Index c) {
    const auto close = [](double x, double y) {
      return std::abs(x - y) <= 1e-10 * (1.0 + std::max(std::abs(x), std::abs(y)));
    };
    for (Index j = 0; j < a.K.cols(); ++j)
      if (!close(a.K(c, j), b.K(c, j))) return false;
    return close(a.k(c), b.k(c));
  }

  // Whether law (K, k) equals region r's law after clamping on all of r.
  bool admissible(const Work& r, const Work& law_of) {
    for (Index c = 0; c < q_; ++c) {
      if (same_component(r, law_of, c)) continue;
      if (!s_.clip) return false;
      const double hi = s_.out_max(c), lo = s_.out_min(c);
      const bool both_max = std::isfinite(hi) && extreme(r, r.K, r.k, c, 1.0) >= hi - s_.tolerance &&
                            extreme(r, law_of.K, law_of.k, c, 1.0) >= hi - s_.tolerance;
      if (both_max) continue;
      const bool both_min = std::isfinite(lo) && -extreme(r, r.K, r.k, c, -1.0) <= lo + s_.tolerance &&
                            -extreme(r, law_of.K, law_of.k, c, -1.0) <= lo + s_.tolerance;
      if (!both_min) return false;
    }
    return true;
  }

  // Whether row (a, b) holds on all of region r.
  bool valid_on(const Work& r, const Vector& a, double b) {
    ++rep_.lps;
    const qp::LpResult lp = qp::solve_lp(-a, r.E, r.e);
    return lp.status == qp::LpStatus::optimal && -lp.objective <= b + s_.tolerance;
  }

  bool try_merge(int i, int j) {
    Work& P = w_[static_cast<std::size_t>(i)];
    Work& Q = w_[static_cast<std::size_t>(j)];
    bool same = true;
    for (Index c = 0; c < q_ && same; ++c) same = same_component(P, Q, c);
    bool use_q_law = false;
    if (!same) {
      if (!s_.clip) return false;
      if (!admissible(Q, P)) {
        if (!admissible(P, Q)) return false;
        use_q_law = true;
      }
    }
    // Envelope rows and the rows left out.
    std::vector<std::pair<Vector, double>> env, outP, outQ;
    for (Index r = 0; r < P.E.rows(); ++r) {
      const Vector a = P.E.row(r).transpose();
      (valid_on(Q, a, P.e(r)) ? env : outP).emplace_back(a, P.e(r));
    }
    for (Index r = 0; r < Q.E.rows(); ++r) {
      const Vector a = Q.E.row(r).transpose();
      (valid_on(P, a, Q.e(r)) ? env : outQ).emplace_back(a, Q.e(r));
    }
    const auto n_env = static_cast<Index>(env.size());
    Matrix A(n_env + 2, p_);
    Vector b(n_env + 2);
    for (Index r = 0; r < n_env; ++r) {
      A.row(r) = env[static_cast<std::size_t>(r)].first.transpose();
      b(r) = env[static_cast<std::size_t>(r)].second;
    }
    for (const auto& [a1, b1] : outP)
      for (const auto& [a2, b2] : outQ) {
        A.row(n_env) = -a1.transpose();
        b(n_env) = -b1;
        A.row(n_env + 1) = -a2.transpose();
        b(n_env + 1) = -b2;
        ++rep_.lps;
        const qp::ChebyshevBall ball = qp::chebyshev_ball(A, b);
        if (ball.status == qp::LpStatus::optimal && ball.radius > 1e-7) return false;
        if (ball.status != qp::LpStatus::optimal && ball.status != qp::LpStatus::infeasible) return false;
      }
    // Convex: P <- env without redundant or duplicate rows.
    std::vector<Index> keep;
    for (Index r = 0; r < n_env; ++r) {
      bool dup = false;
      for (Index k : keep) dup = dup || ((A.row(k) - A.row(r)).norm() < 1e-12 && std::abs(b(k) - b(r)) < 1e-12);
      if (!dup) keep.push_back(r);
    }
    for (std::size_t t = 0; t < keep.size();) {
      Matrix Ar(static_cast<Index>(keep.size()), p_);
      Vector br(static_cast<Index>(keep.size()));
      for (std::size_t u = 0; u < keep.size(); ++u) {
        Ar.row(static_cast<Index>(u)) = A.row(keep[u]);
        br(static_cast<Index>(u)) = b(keep[u]) + (u == t ? 1.0 : 0.0);  // relaxed: bounded LP
      }
      ++rep_.lps;
      const qp::LpResult lp = qp::solve_lp(-A.row(keep[t]).transpose(), Ar, br);
      if (lp.status == qp::LpStatus::optimal && -lp.objective <= b(keep[t]) + s_.tolerance)
        keep.erase(keep.begin() + static_cast<std::ptrdiff_t>(t));
      else
        ++t;
    }
    Matrix E(static_cast<Index>(keep.size()), p_);
    Vector e(static_cast<Index>(keep.size()));
    for (std::size_t u = 0; u < keep.size(); ++u) {
      E.row(static_cast<Index>(u)) = A.row(keep[u]);
      e(static_cast<Index>(u)) = b(keep[u]);
    }
    P.E = std::move(E);
    P.e = std::move(e);
    if (use_q_law) {
      P.K = Q.K;
      P.k = Q.k;
    }
    Q.alive = false;
    for (int n : Q.adj) {
      if (n == i) continue;
      auto& nb = w_[static_cast<std::size_t>(n)];
      nb.adj.erase(j);
      nb.adj.insert(i);
      P.adj.insert(n);
    }
    P.adj.erase(j);
    P.adj.erase(i);
    Q.adj.clear();
    ++rep_.merges;
    if (!same) ++rep_.clipped_merges;
    return true;
  }

  const MergeSettings& s_;
  MergeReport& rep_;
  Index p_, q_;
  std::vector<Work> w_;
};

}  // namespace

ExplicitController merge_regions(const ExplicitController& law, const MergeSettings& settings, MergeReport* report) {
  const auto t0 = std::chrono::steady_clock::now();
  MergeSettings s = settings;
  if (s.clip) {
    if (s.out_min.size() == 0 && s.out_max.size() == 0 && law.clamps_output()) {
      s.out_min = law.output_min();
      s.out_max = law.output_max();
    }
    check_size(s.out_min, law.n_output(), "merge_regions: out_min");
    check_size(s.out_max, law.n_output(), "merge_regions: out_max");
  }
  require(s.tolerance >= 0, "merge_regions: tolerance must be >= 0");
  MergeReport rep;
  rep.regions_before = static_cast<long>(law.n_regions());
  rep.before = law.footprint();
  Merger m(law, s, rep);
  m.run();
  ExplicitController out(m.result(), law.n_parameter(), law.n_output());
  out.set_complete(law.complete());  // the union of the regions is unchanged
  out.set_output_limits(law.output_limits());
  if (s.clip)
    out.set_output_bounds(s.out_min, s.out_max);
  else if (law.clamps_output())
    out.set_output_bounds(law.output_min(), law.output_max());
  out.set_mirror(law.mirror());  // a point-symmetric half stays one: the union of its regions is unchanged
  rep.regions_after = static_cast<long>(out.n_regions());
  rep.after = out.footprint();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;
  return out;
}

}  // namespace empc::explicit_
