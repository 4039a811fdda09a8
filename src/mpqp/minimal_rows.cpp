// Keeps the rows of a candidate region's description that are facets (non-redundant),
// deduplicated; the adjacent rows are the facets and the rows that touch the region or coincide
// with one that does: the rows across which the exploration looks for neighbours.
//
// Facets are found by ray shooting from the Chebyshev centre; every other row i is decided by
// Clarkson's scheme with least-distance problems instead of LPs: i is redundant when the known
// facets S and the reversed row {g_i s >= slack_i + delta} have no common point; otherwise the
// least-distance point s* either satisfies every row but i (a witness: i is a facet) or the ray from
// the centre to s* leaves the region through a new facet, which joins S, and i is tried again. The
// problems have |S| + 1 rows rather than all of them.
#include "mpqp/minimal_rows.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "empc/qp/lp_solver.hpp"
#include "mpqp/row_kernels.hpp"

namespace empc::mpqp {
namespace {

// A facet is a row that some point of the region without it exceeds by kMargin; such a witness is
// found (and checked) with every other row satisfied within kTol, so a row that the others bound
// exactly (it touches the region in a lower-dimensional face only) is redundant. A row touches the
// region when it is not proved to stay kTouch clear of it: its constraint is flipped by the
// exploration (process()), facet or not.
constexpr double kMargin = 2e-9, kTol = 1e-12, kTouch = 1e-8;

// One call of MinimalRows::find, step by step. Row states: 0 undecided, 1 facet, -1 redundant.
class FacetSearch {
public:
  FacetSearch(const Matrix& g, const Vector& h, const Vector& center, double radius, MinimalRows::Workspace& w,
              MpqpReport& diag)
      : g_(g), h_(h), center_(center), radius_(radius), rows_(g.rows()), p_(g.cols()), w_(w), diag_(diag) {}

  // Exact duplicates: of two rows with the same normal the one of larger h is dropped, and
  // remembered as a copy of the other when their h agree too.
  void drop_duplicates() {
    const Index rows = rows_, p = p_;
    std::vector<char>& alive = w_.alive;
    alive.assign(static_cast<std::size_t>(rows), 1);
    std::vector<int>& same_as = w_.same_as;  // a removed duplicate: the row it coincides with
    same_as.assign(static_cast<std::size_t>(rows), -1);
    auto same_normal = [&](Index i, Index j) {
      double d2 = 0;
      for (Index c = 0; c < p && d2 <= 1e-20; ++c) {
        const double d = g_(i, c) - g_(j, c);
        d2 += d * d;
      }
      return d2 <= 1e-20;
    };
    // Only rows whose first entries agree within 1e-10 can have the same normal: those pairs are found
    // by sorting on the first entry, then taken in the order (i, j < i) of the full comparison.
    std::vector<std::pair<Index, Index>>& pairs = w_.same_pairs;
    std::vector<Index>& order = w_.order;
    pairs.clear();
    order.resize(static_cast<std::size_t>(rows));
    for (Index i = 0; i < rows; ++i) order[static_cast<std::size_t>(i)] = i;
    auto first = [&](Index i) { return p > 0 ? g_(i, 0) : 0.0; };
    std::sort(order.begin(), order.end(), [&](Index a, Index b) { return first(a) < first(b); });
    for (std::size_t u = 0; u < order.size(); ++u)
      for (std::size_t v = u + 1; v < order.size() && first(order[v]) - first(order[u]) <= 1e-10; ++v) {
        const Index i = std::max(order[u], order[v]), j = std::min(order[u], order[v]);
        if (same_normal(i, j)) pairs.emplace_back(i, j);
      }
    std::sort(pairs.begin(), pairs.end());
    for (const auto& [i, j] : pairs)
      if (alive[static_cast<std::size_t>(i)] && alive[static_cast<std::size_t>(j)]) {
        const Index drop = h_(i) >= h_(j) ? i : j, stay = drop == i ? j : i;
        alive[static_cast<std::size_t>(drop)] = 0;
        if (std::abs(h_(i) - h_(j)) <= 1e-9 * std::max(1.0, std::abs(h_(stay))))
          same_as[static_cast<std::size_t>(drop)] = static_cast<int>(stay);
      }
  }

  void keep_alive(std::vector<int>& keep) const {
    for (Index i = 0; i < rows_; ++i)
      if (w_.alive[static_cast<std::size_t>(i)]) keep.push_back(static_cast<int>(i));
  }

  // The duplicates dropped are redundant; so is a row that holds with a clear margin on the box
  // [lo, hi] holding every region: no problem to solve.
  void drop_clear_of_box(const Vector& lo, const Vector& hi) {
    const Index rows = rows_, p = p_;
    std::vector<signed char>& state = w_.state;
    state.assign(static_cast<std::size_t>(rows), 0);
    for (Index i = 0; i < rows; ++i)
      if (!w_.alive[static_cast<std::size_t>(i)]) state[static_cast<std::size_t>(i)] = -1;
    for (Index i = 0; i < rows; ++i) {
      if (state[static_cast<std::size_t>(i)] != 0) continue;
      double sup = 0;
      for (Index j = 0; j < p; ++j) {
        const double gij = g_(i, j);
        sup += gij > 0 ? gij * hi(j) : gij < 0 ? gij * lo(j) : 0.0;
      }
      if (sup <= h_(i) - 1e-9) state[static_cast<std::size_t>(i)] = -1;
    }
  }

  // Work relative to the centre: s = t - c, rows g_i s <= slack_i; the rows also one after the other
  // (row-major), for the products below and the least-distance problems.
  void centre_rows() {
    const Index rows = rows_, p = p_;
    Vector& slack = w_.slack;
    slack.noalias() = g_ * center_;
    slack = h_ - slack;
    w_.gd.resize(rows);
    std::vector<double>& gr = w_.rows_g;
    gr.resize(static_cast<std::size_t>(rows * p));
    for (Index i = 0; i < rows; ++i)
      for (Index c = 0; c < p; ++c) gr[static_cast<std::size_t>(i * p + c)] = g_(i, c);
  }

  // Rays along the axes +-e_j: their products with the rows are the rows' columns, negated for -e_j
  // (random directions found few more facets than they cost).
  void shoot_axis_rays() {
    const Index rows = rows_, p = p_;
    Vector& gd = w_.gd;
    for (Index ray = 0; ray < 2 * p; ++ray) {
      const Index j = ray / 2;
      const double sign = ray % 2 ? -1.0 : 1.0;
      for (Index i = 0; i < rows; ++i) gd(i) = sign * g_(i, j);
      if (const Index hit = exit_of(gd.data()); hit >= 0) w_.state[static_cast<std::size_t>(hit)] = 1;
    }
  }

  // The outer simplex: when exactly p + 1 rows touch the Chebyshev ball (the usual case), they bound
  // a simplex that holds the region (its rows are some of the region's). A row that holds with a
  // margin at each of the simplex's p + 1 vertices holds on the whole simplex, so it is redundant:
  // no least-distance problem is needed for it.
  void cut_by_outer_simplex() {
    const Index rows = rows_, p = p_;
    const std::vector<char>& alive = w_.alive;
    const Vector& slack = w_.slack;
    std::vector<Index>& touching = w_.touching;
    touching.clear();
    for (Index i = 0; i < rows && static_cast<Index>(touching.size()) <= p; ++i)
      if (alive[static_cast<std::size_t>(i)] && slack(i) - radius_ <= 1e-10 * std::max(1.0, radius_))
        touching.push_back(i);
    if (static_cast<Index>(touching.size()) != p + 1 || !(radius_ > 0)) return;
    Matrix& V = w_.simplex_v;
    V.resize(p, p + 1);
    if (!simplex_vertices(g_, slack, touching, w_.simplex_work, V)) return;
    const double vmax = V.cwiseAbs().maxCoeff();
    // VP(i, m) = g_i v_m: the rows' values at the vertices.
    Matrix& VP = w_.simplex_products;
    VP.resize(rows, p + 1);
    for (Index m = 0; m <= p; ++m) {
      products(V.col(m).data(), VP.col(m).data());
      // (and the ray from the centre to the vertex: its exit row is a facet)
      if (const Index hit = exit_of(VP.col(m).data()); hit >= 0) w_.state[static_cast<std::size_t>(hit)] = 1;
    }
    // The row most violated at each vertex (-1: the vertex is in the region).
    std::vector<Index>& cut = w_.simplex_cut;
    cut.assign(static_cast<std::size_t>(p + 1), -1);
    for (Index m = 0; m <= p; ++m) {
      double worst = 0.0;
      for (Index i = 0; i < rows; ++i)
        if (alive[static_cast<std::size_t>(i)] && VP(i, m) - slack(i) > worst)
          worst = VP(i, m) - slack(i), cut[static_cast<std::size_t>(m)] = i;
    }
    const double margin = 1e-9 * (1.0 + vmax);
    for (Index i = 0; i < rows; ++i)
      if (w_.state[static_cast<std::size_t>(i)] == 0 && holds_on_simplex(i, margin))
        w_.state[static_cast<std::size_t>(i)] = -1;
  }

  // Every row not decided yet, by Clarkson's scheme (see the top of the file).
  void decide_the_rest() {
    const Index rows = rows_, p = p_;
    w_.touch.assign(static_cast<std::size_t>(rows), 0);
    w_.ldp_rows.resize(static_cast<std::size_t>((rows + 1) * p));
    w_.ldp_rhs.resize(static_cast<std::size_t>(rows + 1));
    w_.lp_g.resize(rows, p);
    w_.lp_h.resize(rows);
    w_.probe.resize(static_cast<std::size_t>(p));
    for (Index i = 0; i < rows; ++i)
      if (w_.state[static_cast<std::size_t>(i)] == 0) decide(i);
  }

  // The facets, and the rows adjacent to the region: the rows that touch it and their duplicates.
  void collect(std::vector<int>& keep, std::vector<int>& adjacent) const {
    const Index rows = rows_;
    const std::vector<signed char>& state = w_.state;
    const std::vector<int>& same_as = w_.same_as;
    const std::vector<char>& touch = w_.touch;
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

private:
  const double* row_of(Index i) const { return &w_.rows_g[static_cast<std::size_t>(i * p_)]; }
  void products(const double* dir, double* out) const { row_products(w_.rows_g.data(), rows_, p_, dir, out); }

  // The row that the ray {lambda d, lambda > 0} leaves through first, when it does so by a clear margin.
  // (gd: the rows' products with the direction; the step to row i is slack_i / gd_i, and the two
  // smallest steps are kept as fractions, so the loop has no division.)
  Index exit_of(const double* gd) const {
    const Index rows = rows_;
    const std::vector<signed char>& state = w_.state;
    const Vector& slack = w_.slack;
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
  }

  Index first_exit(const Vector& dir) {
    products(dir.data(), w_.gd.data());
    return exit_of(w_.gd.data());
  }

  // Whether row i holds with `margin` on the outer simplex (whose rows' values at its vertices are
  // w_.simplex_products), or on the simplex cut by the row most violated at the vertex where row i is
  // largest.
  bool holds_on_simplex(Index i, double margin) {
    const Index p = p_;
    const Matrix& VP = w_.simplex_products;
    const Vector& slack = w_.slack;
    Index top = 0;
    for (Index m = 1; m <= p; ++m)
      if (VP(i, m) > VP(i, top)) top = m;
    if (VP(i, top) <= slack(i) - margin) return true;
    // The simplex cut by the row j most violated at the vertex where row i is largest: its
    // vertices are the simplex's vertices on the right side of row j and the points where
    // row j crosses the edges between the two sides (every pair of a simplex's vertices is
    // an edge). Row i holds on it when it holds at all of them.
    const Index j = w_.simplex_cut[static_cast<std::size_t>(top)];
    if (j < 0 || j == i) return false;
    std::vector<double>& f = w_.simplex_f;
    f.resize(static_cast<std::size_t>(p + 1));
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
    return inside && best <= slack(i) - margin;
  }

  // Least-distance test of row i against the rows with state >= `level` (1: the facets found so far,
  // 0: every row not known redundant): 1 when a point of theirs has g_i s >= slack_i + offset
  // (w_.ldp.t(), checked), -1 when none has, 0 when the solver could not tell.
  // The facets' rows stay in the buffer between tests (`facet_rows_` of them; -1: to be copied again).
  int exceeds(Index i, int level, double offset) {
    const Index rows = rows_, p = p_;
    const std::vector<signed char>& state = w_.state;
    const Vector& slack = w_.slack;
    std::vector<double>& Gs = w_.ldp_rows;  // row-major
    std::vector<double>& hs = w_.ldp_rhs;
    Index q = 0;
    if (level == 1 && facet_rows_ >= 0) {
      q = facet_rows_;  // (row i is undecided, so not among them)
    } else {
      for (Index j = 0; j < rows; ++j) {
        if (j == i || state[static_cast<std::size_t>(j)] < level) continue;
        std::copy_n(row_of(j), p, &Gs[static_cast<std::size_t>(q * p)]);
        hs[static_cast<std::size_t>(q)] = slack(j);
        ++q;
      }
      facet_rows_ = level == 1 ? q : -1;
    }
    for (Index c = 0; c < p; ++c) Gs[static_cast<std::size_t>(q * p + c)] = -row_of(i)[c];
    hs[static_cast<std::size_t>(q)] = -slack(i) - offset;
    ++q;
    ++diag_.ldps_solved;
    // (the other rows hold at the centre, s = 0: their slacks are positive)
    if (!w_.ldp.feasible_rows(Gs.data(), q, static_cast<int>(p), hs.data(), kTol, static_cast<int>(q - 1))) return -1;
    if (w_.ldp.undecided()) return 0;
    const double* t = w_.ldp.t().data();
    double worst = -std::numeric_limits<double>::infinity();
    for (Index r = 0; r < q; ++r) {
      double v = -hs[static_cast<std::size_t>(r)];
      for (Index c = 0; c < p; ++c) v += Gs[static_cast<std::size_t>(r * p + c)] * t[c];
      worst = std::max(worst, v);
    }
    return worst <= 10 * kTol ? 1 : 0;  // (the solver stops within kTol)
  }

  // The reference when the least-distance test cannot tell: the LP  max g_i s  over the other rows.
  double lp_max(Index i) {
    const Index rows = rows_, p = p_;
    Matrix& A = w_.lp_g;
    Vector& b = w_.lp_h;
    Index q = 0;
    for (Index j = 0; j < rows; ++j) {
      if (w_.state[static_cast<std::size_t>(j)] < 0 && j != i) continue;
      A.row(q) = g_.row(j);
      b(q) = w_.slack(j) + (j == i ? 1.0 : 0.0);
      ++q;
    }
    const qp::LpResult lp = qp::solve_lp(-g_.row(i).transpose(), A.topRows(q), b.head(q), Vector::Zero(p));
    ++diag_.lps_solved;
    return lp.status == qp::LpStatus::optimal ? -lp.objective : std::numeric_limits<double>::infinity();
  }

  // (a new facet makes the facets' rows in the buffer stale)
  void set_state(Index i, signed char v) {
    w_.state[static_cast<std::size_t>(i)] = v;
    if (v > 0) facet_rows_ = -1;
  }

  // Whether the point s satisfies every row not known redundant but i within `tol`.
  bool inside_but(const double* s, Index i, double tol) {
    const Index rows = rows_;
    const std::vector<signed char>& state = w_.state;
    const Vector& slack = w_.slack;
    Vector& gd = w_.gd;
    products(s, gd.data());
    for (Index j = 0; j < rows; ++j)
      if (j != i && state[static_cast<std::size_t>(j)] >= 0 && gd(j) > slack(j) + tol) return false;
    return true;
  }

  // Row i touches the region (or cannot be shown not to): facet or redundant? The point wit of the
  // region within kTouch of row i, moved 2 kTouch across it, is a witness when the other rows still
  // hold there; otherwise the facet test against every row decides.
  void decide_touching(Index i, const double* wit) {
    const Index p = p_;
    std::vector<double>& probe = w_.probe;
    w_.touch[static_cast<std::size_t>(i)] = 1;
    if (wit != nullptr) {
      for (Index c = 0; c < p; ++c) probe[static_cast<std::size_t>(c)] = wit[c] + 2 * kTouch * row_of(i)[c];
      if (inside_but(probe.data(), i, 10 * kTol)) {
        set_state(i, 1);
        return;
      }
    }
    const int full = exceeds(i, 0, kMargin);
    set_state(i, full > 0 || (full == 0 && lp_max(i) > w_.slack(i) + kMargin) ? 1 : -1);
  }

  // Row i against every row not known redundant: clear of the region (redundant), or touching.
  void decide_against_all(Index i) {
    const int near = exceeds(i, 0, -kTouch);
    if (near < 0) {
      w_.state[static_cast<std::size_t>(i)] = -1;
      return;
    }
    if (near > 0 && inside_but(w_.ldp.t().data(), i, 10 * kTol)) {
      decide_touching(i, w_.ldp.t().data());
    } else if (near == 0 && lp_max(i) < w_.slack(i) - kTouch) {
      w_.state[static_cast<std::size_t>(i)] = -1;
    } else {
      decide_touching(i, nullptr);
    }
  }

  // Row i by Clarkson's scheme: against the facets found so far, each round either deciding it or
  // finding a new facet.
  void decide(Index i) {
    for (int round = 0;; ++round) {
      // The facets found so far and the row reversed, kTouch inside: no common point proves that the
      // row stays clear of the region (redundant, and no flip).
      const int verdict = exceeds(i, 1, -kTouch);
      if (verdict < 0) {
        w_.state[static_cast<std::size_t>(i)] = -1;
        return;
      }
      if (verdict == 0 || round > rows_) {
        decide_against_all(i);
        return;
      }
      const Vector& wit = w_.ldp.t();
      if (inside_but(wit.data(), i, 10 * kTol)) {
        decide_touching(i, wit.data());  // wit lies in the region, within kTouch of row i
        return;
      }
      // wit lies outside the region: the ray from the centre to it leaves through a facet.
      const Index hit = first_exit(wit);
      if (hit < 0 || hit == i || w_.state[static_cast<std::size_t>(hit)] != 0) {
        decide_against_all(i);  // a tie or a numerical corner
        return;
      }
      set_state(hit, 1);
    }
  }

  const Matrix& g_;
  const Vector& h_;
  const Vector& center_;
  const double radius_;
  const Index rows_, p_;
  MinimalRows::Workspace& w_;
  MpqpReport& diag_;
  Index facet_rows_ = -1;
};

}  // namespace

void MinimalRows::find(const Matrix& g, const Vector& h, const Vector& center, double radius, const Vector& lo,
                       const Vector& hi, bool remove_redundant, MpqpReport& diag) {
  FacetSearch search(g, h, center, radius, work_, diag);
  search.drop_duplicates();
  keep_.clear();
  adjacent_.clear();
  if (!remove_redundant) {
    search.keep_alive(keep_);
    return;
  }
  search.drop_clear_of_box(lo, hi);
  search.centre_rows();
  search.shoot_axis_rays();
  search.cut_by_outer_simplex();
  search.decide_the_rest();
  search.collect(keep_, adjacent_);
}

}  // namespace empc::mpqp
