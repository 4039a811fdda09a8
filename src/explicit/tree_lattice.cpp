// Lattice leaves (tree_lattice.hpp), in steps: the parents of nodes and leaves and the tree's worst
// path; bottom-up, the laws and law leaves below each node, their terms and whether the lattice form
// holds (one memoised LP per leaf, law and direction); top-down, the tree again with the highest
// subtrees that may become lattice leaves within the worst path replaced by one; last, the
// hyperplanes still in use.
#include "explicit/tree_lattice.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <map>
#include <mutex>
#include <tuple>
#include <utility>

#include "empc/qp/lp_solver.hpp"

namespace empc::explicit_::detail {
namespace {

constexpr double kLatticeTol = 1e-9;  // g_j > g_c by more than this somewhere: not dominated
// A point of the LP with t above this (far beyond what its feasibility tolerance could add to the
// maximum) shows "not dominated" without solving to the optimum.
constexpr double kLatticeStop = 1e-7;
constexpr int kMaxLatticeTerms = 8;

class LatticePass {
public:
  LatticePass(const SearchTree& t, const ExplicitController& law, const std::vector<int>& law_of_region,
              const std::vector<Limit>& limits, int max_laws, int path_tests, const std::vector<double>* leaf_points)
      : t_(t),
        law_(law),
        law_id_(law_of_region),
        limits_(limits),
        max_laws_(max_laws),
        path_tests_(path_tests),
        leaf_points_(leaf_points),
        p_(law.n_parameter()),
        nodes_(static_cast<std::size_t>(t.n_nodes())),
        leaves_(static_cast<std::size_t>(t.n_leaves())),
        cell_A_(leaves_),
        cell_b_(leaves_),
        info_(nodes_) {}

  SearchTree run(LatticeCounts& counts, mpqp::WorkPool* pool) {
    find_parents();
    depth_ = t_.node_depths();
    worst_ = worst_path();
    for (std::size_t i = nodes_; i-- > 0;) below(i);
    settle_upper(pool);
    forms(pool);
    out_.p = t_.p;
    out_.hyperplanes = t_.hyperplanes;
    out_.offsets = t_.offsets;
    const int root = emit(0);
    if (root < 0) out_.single_leaf = -(root + 1);
    if (!any_lattice_) {
      out_.leaf_lattice.clear();
      out_.leaf_lattice_terms.clear();
    }
    drop_unused_hyperplanes();
    counts = counts_;
    return std::move(out_);
  }

private:
  // Below a node, bottom-up: the laws and law leaves and the lattice form of its output.
  struct Info {
    bool usable = true;           // only unshared law leaves below, at most max_laws laws
    bool valid = false;           // the lattice form below reproduces every leaf
    std::vector<int> laws;        // sorted law ids
    std::vector<int> leaves;      // law leaves
    std::vector<unsigned> terms;  // bit masks over `laws`: max over terms of min over bits
    long checks = 0;              // distinct checks over the leaves
    long internal = 0;            // internal nodes of the subtree
  };

  // ---- The tree as it is: parents and the worst path.

  // Parents as codes 2 node + (0: its true child, 1: its false child); a leaf with two parents is
  // left alone (shared).
  void find_parents() {
    parent_of_node_.assign(nodes_, -1);
    parent_of_leaf_.assign(leaves_, -1);
    leaf_shared_.assign(leaves_, 0);
    for (std::size_t i = 0; i < nodes_; ++i)
      for (int c : {t_.node_true[i], t_.node_false[i]}) {
        const int code = static_cast<int>(2 * i) + (c == t_.node_true[i] ? 0 : 1);
        if (c >= 0) {
          parent_of_node_[static_cast<std::size_t>(c)] = code;
        } else {
          const auto lu = static_cast<std::size_t>(-(c + 1));
          if (parent_of_leaf_[lu] >= 0) leaf_shared_[lu] = 1;
          parent_of_leaf_[lu] = code;
        }
      }
  }

  // The worst path of the tree as it is (tests and checks): what a lattice leaf may not exceed.
  long worst_path() const {
    long worst = 0;
    for (std::size_t l = 0; l < leaves_; ++l) {
      if (parent_of_leaf_[l] < 0) continue;
      worst = std::max(worst, static_cast<long>(depth_[static_cast<std::size_t>(parent_of_leaf_[l] / 2)]) +
                                  static_cast<long>(t_.leaf_checks[l].size()));
    }
    return worst;
  }

  // ---- Dominance between two laws on a leaf's cell (one LP, memoised).

  const double* coeffs(int region) const {
    return law_.law_table().data() + static_cast<std::size_t>(region) * static_cast<std::size_t>(p_ + 1);
  }

  // Row k of (A, b) over (x, t): a'x <= b of a code 2 h + s (s = 1: a'x >= b).
  void code_row(int code, Matrix& A, Vector& b, Index k) const {
    const double sg = (code & 1) ? -1.0 : 1.0;
    A.row(k).head(p_) = sg * t_.hyperplanes.row(code >> 1);
    A(k, p_) = 0.0;
    b(k) = sg * t_.offsets(code >> 1);
  }

  // Leaf c's cell within its checks: its checks and the tests on its path.
  void cell_rows(std::size_t c) {
    std::vector<int> codes = t_.leaf_checks[c];
    for (int code = parent_of_leaf_[c]; code >= 0;) {
      const auto node = static_cast<std::size_t>(code / 2);
      codes.push_back(2 * t_.node_hyperplane[node] + (code & 1));
      code = parent_of_node_[node];
    }
    cell_A_[c] = Matrix::Zero(static_cast<Index>(codes.size()), p_ + 1);
    cell_b_[c].resize(static_cast<Index>(codes.size()));
    for (std::size_t k = 0; k < codes.size(); ++k) code_row(codes[k], cell_A_[c], cell_b_[c], static_cast<Index>(k));
  }

  // Whether clamp(L_j) <= clamp(L_c) (want_min: >=) on leaf c's cell within its checks.
  bool dominated(std::size_t c, int j, bool want_min) {
    const auto key = std::make_tuple(c, j, want_min);
    {
      const std::lock_guard<std::mutex> lock(memo_mutex_);
      if (const auto it = memo_.find(key); it != memo_.end()) return it->second;
    }
    if (cell_A_[c].rows() == 0) cell_rows(c);  // only before the parallel forms (they find them built)
    const bool ok = solve_dominated(c, j, want_min);
    const std::lock_guard<std::mutex> lock(memo_mutex_);
    // Two threads may have solved it at once (the same answer): counted once, by the one that stores
    // it, so the count does not depend on the threads' timing.
    if (memo_.emplace(key, ok).second) ++counts_.lps;
    return ok;
  }

  // An optimum of an earlier LP over a leaf's cell: the cell's rows in its basis and its x (p).
  struct Warm {
    std::vector<int> rows;
    Vector x;
  };

  // The LP of dominated() (leaf c's cell built); thread-safe. With `warm`, from its optimum over the
  // same cell (then its optimum, when one is found, for the next).
  bool solve_dominated(std::size_t c, int j, bool want_min, Warm* warm = nullptr) const {
    const double* Lc = coeffs(t_.leaf_law[c]);
    const double* Lj = coeffs(rep_.at(j));
    // Rows g'x + t <= h of "f(x) >= t" for f = a'x + a0: -a'x + t <= a0.
    std::vector<std::pair<Vector, double>> gt;
    auto at_least = [&](const Vector& a, double a0) { gt.emplace_back(a, a0); };
    Vector diff(p_);
    for (Index k = 0; k < p_; ++k) diff(k) = want_min ? Lc[k] - Lj[k] : Lj[k] - Lc[k];
    at_least(diff, want_min ? Lc[p_] - Lj[p_] : Lj[p_] - Lc[p_]);
    // max: hi_k - L_c >= t and L_j - lo_k >= t; min: L_c - lo_k >= t and hi_k - L_j >= t.
    for (const Limit& lim : limits_) {
      if (!std::isfinite(lim.b)) continue;
      const double* L = (lim.upper != want_min) ? Lc : Lj;
      Vector a(p_);
      for (Index k = 0; k < p_; ++k) a(k) = lim.upper ? lim.a(k) - L[k] : L[k] - lim.a(k);
      at_least(a, lim.upper ? lim.b - L[p_] : L[p_] - lim.b);
    }
    const Index base = cell_A_[c].rows();
    Matrix A(base + static_cast<Index>(gt.size()) + 1, p_ + 1);
    Vector b(A.rows());
    A.topRows(base) = cell_A_[c];
    b.head(base) = cell_b_[c];
    for (std::size_t k = 0; k < gt.size(); ++k) {
      const auto r = base + static_cast<Index>(k);
      A.row(r).head(p_) = -gt[k].first.transpose();
      A(r, p_) = 1.0;
      b(r) = gt[k].second;
    }
    A.row(A.rows() - 1).setZero();
    A(A.rows() - 1, p_) = 1.0;
    b(A.rows() - 1) = 1.0;
    Vector obj = Vector::Zero(p_ + 1);
    obj(p_) = -1.0;
    // From the leaf's point x, with the largest t it allows (when x is in the cell, no Phase I).
    const double* x = leaf_points_ ? leaf_points_->data() + c * static_cast<std::size_t>(p_) : nullptr;
    bool start = x != nullptr;
    for (Index k = 0; start && k < p_; ++k) start = std::isfinite(x[k]);
    if (!start) {
      const qp::LpResult lp = qp::solve_lp(obj, A, b);
      return lp.status == qp::LpStatus::infeasible ||
             (lp.status == qp::LpStatus::optimal && -lp.objective <= kLatticeTol);
    }
    const bool warmed = warm && !warm->rows.empty();
    Vector from(p_ + 1);
    for (Index k = 0; k < p_; ++k) from(k) = warmed ? warm->x(k) : x[k];
    double t0 = 1.0;
    for (Index r = base; r < A.rows(); ++r) t0 = std::min(t0, b(r) - A.row(r).head(p_).dot(from.head(p_)));
    from(p_) = t0;
    // A point with t >= kLatticeStop answers "not dominated": the LP stops there.
    qp::LpSettings ls;
    ls.objective_limit = -kLatticeStop;
    ls.duals = false;
    thread_local qp::LpResult lp;
    static const std::vector<int> no_rows;
    qp::solve_lp(qp::LpTable(A, b), obj, from, warmed ? warm->rows : no_rows, lp, ls);  // no rows: from `from`
    if (warm && lp.status == qp::LpStatus::optimal) {
      warm->rows.clear();
      for (int r : lp.basis)
        if (r < base) warm->rows.push_back(r);
      warm->x = lp.x.head(p_);
    }
    return lp.status == qp::LpStatus::infeasible ||
           (lp.status == qp::LpStatus::optimal && -lp.objective <= kLatticeTol);
  }

  // The upper relations (dominated(c, j, true)) that minimal_terms() asks, solved on all threads: of
  // each leaf, those with every other law of its highest usable ancestor, whose laws include those
  // of every usable node above the leaf.
  void settle_upper(mpqp::WorkPool* pool) {
    std::vector<std::tuple<std::size_t, int, bool>> keys;
    for (std::size_t i = 0; i < nodes_; ++i) {
      const Info& in = info_[i];
      const int parent = parent_of_node_[i];
      if (!in.usable || (parent >= 0 && info_[static_cast<std::size_t>(parent / 2)].usable)) continue;
      for (int c : in.leaves) {
        const auto cu = static_cast<std::size_t>(c);
        const int own = law_of(t_.leaf_law[cu]);
        if (cell_A_[cu].rows() == 0) cell_rows(cu);
        for (int j : in.laws)
          if (j != own) keys.emplace_back(cu, j, true);
      }
    }
    // A leaf's keys in a row, by one thread, each LP from the optimum of the one before.
    std::vector<std::size_t> first;
    for (std::size_t k = 0; k < keys.size(); ++k)
      if (k == 0 || std::get<0>(keys[k]) != std::get<0>(keys[k - 1])) first.push_back(k);
    first.push_back(keys.size());
    std::vector<char> ok(keys.size(), 0);
    const auto solve = [&](int, std::size_t g) {
      Warm warm;
      for (std::size_t k = first[g]; k < first[g + 1]; ++k) {
        const auto& [c, j, want_min] = keys[k];
        ok[k] = solve_dominated(c, j, want_min, &warm) ? 1 : 0;
      }
    };
    if (pool)
      pool->run(first.size() - 1, solve);
    else
      for (std::size_t g = 0; g + 1 < first.size(); ++g) solve(0, g);
    for (std::size_t k = 0; k < keys.size(); ++k) memo_.emplace(keys[k], ok[k] != 0);
    counts_.lps += static_cast<long>(keys.size());
  }

  // ---- Bottom-up: what lies below each node.

  // What child c contributes: a node's laws, leaves and size (its form is its own), or a law leaf.
  Info child_info(int c) {
    if (c >= 0) {
      const Info& in = info_[static_cast<std::size_t>(c)];
      Info out;
      out.usable = in.usable;
      out.laws = in.laws;
      out.leaves = in.leaves;
      out.internal = in.internal;
      return out;
    }
    Info in;
    const auto lu = static_cast<std::size_t>(-(c + 1));
    if (!t_.is_law_leaf(static_cast<Index>(lu)) || leaf_shared_[lu]) {
      in.usable = false;
      return in;
    }
    const int law = law_of(t_.leaf_law[lu]);
    rep_.emplace(law, t_.leaf_law[lu]);
    in.laws = {law};
    in.leaves = {static_cast<int>(lu)};
    return in;
  }

  // Node i's laws and leaves from its children's.
  void below(std::size_t i) {
    Info a = child_info(t_.node_true[i]);
    Info b = child_info(t_.node_false[i]);
    Info& in = info_[i];
    in.usable = a.usable && b.usable;
    in.internal = 1 + a.internal + b.internal;
    if (in.usable) {
      std::set_union(a.laws.begin(), a.laws.end(), b.laws.begin(), b.laws.end(), std::back_inserter(in.laws));
      in.usable = static_cast<int>(in.laws.size()) <= max_laws_;
    }
    if (!in.usable) {
      in.laws.clear();
      return;
    }
    in.leaves = std::move(a.leaves);
    in.leaves.insert(in.leaves.end(), b.leaves.begin(), b.leaves.end());
  }

  // Every usable node's form, on all threads: a node's form needs only its own laws and leaves, the
  // upper relations (settled) and lower ones (memoised under a lock); its leaves' cells are built (by
  // settle_upper: they lie below a highest usable node).
  void forms(mpqp::WorkPool* pool) {
    std::vector<std::size_t> usable;
    for (std::size_t i = nodes_; i-- > 0;)
      if (info_[i].usable) usable.push_back(i);
    const auto one = [&](int, std::size_t k) { form(usable[k]); };
    if (pool)
      pool->run(usable.size(), one);
    else
      for (std::size_t k = 0; k < usable.size(); ++k) one(0, k);
  }

  // Node i's lattice form, its laws and leaves known.
  void form(std::size_t i) {
    Info& in = info_[i];
    if (!in.usable) return;
    in.terms = minimal_terms(in);
    in.valid = static_cast<int>(in.terms.size()) <= kMaxLatticeTerms && form_holds(in);
    if (in.valid) in.checks = static_cast<long>(union_checks(in.leaves).size());
  }

  int law_of(int region) const { return law_id_[static_cast<std::size_t>(region)]; }

  // The bit of `law` in in.laws.
  static unsigned index_of(const Info& in, int law) {
    return static_cast<unsigned>(std::lower_bound(in.laws.begin(), in.laws.end(), law) - in.laws.begin());
  }

  // The terms: per leaf c its own law and those at least as large on its cell (I_c of the lattice
  // form), the minimal ones (a term over a superset of another's laws never is the largest).
  std::vector<unsigned> minimal_terms(const Info& in) {
    const auto k = in.laws.size();
    std::vector<unsigned> masks;
    for (int c : in.leaves) {
      const auto cu = static_cast<std::size_t>(c);
      const unsigned own = index_of(in, law_of(t_.leaf_law[cu]));
      unsigned m = 1u << own;
      for (unsigned j = 0; j < k; ++j)
        if (j != own && dominated(cu, in.laws[j], true)) m |= 1u << j;
      masks.push_back(m);
    }
    std::sort(masks.begin(), masks.end());
    masks.erase(std::unique(masks.begin(), masks.end()), masks.end());
    std::vector<unsigned> terms;
    for (unsigned m : masks) {
      bool minimal = true;
      for (unsigned o : masks) minimal = minimal && (o == m || (o & m) != o);
      if (minimal) terms.push_back(m);
    }
    return terms;
  }

  // Whether every term is at most leaf c's law on its cell (one of its laws is), for every leaf c.
  bool form_holds(const Info& in) {
    const auto k = in.laws.size();
    for (int c : in.leaves) {
      const auto cu = static_cast<std::size_t>(c);
      const unsigned own = index_of(in, law_of(t_.leaf_law[cu]));
      for (unsigned m : in.terms) {
        if (m & (1u << own)) continue;
        bool below = false;
        for (unsigned j = 0; j < k && !below; ++j) below = (m & (1u << j)) && dominated(cu, in.laws[j], false);
        if (!below) return false;
      }
    }
    return true;
  }

  std::vector<int> union_checks(const std::vector<int>& ls) const {
    std::vector<int> all;
    for (int l : ls) {
      const auto& ch = t_.leaf_checks[static_cast<std::size_t>(l)];
      all.insert(all.end(), ch.begin(), ch.end());
    }
    std::sort(all.begin(), all.end());
    all.erase(std::unique(all.begin(), all.end()), all.end());
    return all;
  }

  // ---- Top-down: the tree again, the highest nodes that may become lattice leaves replaced.

  int emit(int c) {
    if (c < 0) {
      const auto lu = static_cast<std::size_t>(-(c + 1));
      out_.leaf_regions.push_back(t_.leaf_regions[lu]);
      out_.leaf_law.push_back(t_.leaf_law[lu]);
      out_.leaf_checks.push_back(t_.leaf_checks[lu]);
      out_.leaf_lattice.emplace_back();
      out_.leaf_lattice_terms.emplace_back();
      return -static_cast<int>(out_.leaf_regions.size());
    }
    const auto cu = static_cast<std::size_t>(c);
    const Info& in = info_[cu];
    if (in.usable && in.valid) {
      const long above = depth_[cu] - 1;
      const long cost = above + SearchTree::lattice_extra_tests(in.laws.size(), in.terms) + in.checks;
      if (cost <= (path_tests_ > 0 ? static_cast<long>(path_tests_) : worst_)) return lattice_leaf(in);
    }
    out_.node_hyperplane.push_back(t_.node_hyperplane[cu]);
    out_.node_true.push_back(0);
    out_.node_false.push_back(0);
    const auto m = out_.node_hyperplane.size() - 1;
    const int tc = emit(t_.node_true[cu]);
    out_.node_true[m] = tc;
    const int fc = emit(t_.node_false[cu]);
    out_.node_false[m] = fc;
    return static_cast<int>(m);
  }

  // The leaf that stands for a subtree: its first leaf's law, then the others by id (a law leaf when
  // the subtree has one law only).
  int lattice_leaf(const Info& in) {
    counts_.nodes_removed += in.internal;
    const int law_region = t_.leaf_law[static_cast<std::size_t>(in.leaves.front())];
    const int first = law_of(law_region);
    std::vector<int> lattice;
    std::vector<unsigned> terms;
    if (in.laws.size() > 1) {
      ++counts_.leaves;
      std::vector<unsigned> position(in.laws.size());
      lattice.push_back(law_region);
      for (std::size_t j = 0; j < in.laws.size(); ++j) {
        if (in.laws[j] == first) {
          position[j] = 0;
          continue;
        }
        position[j] = static_cast<unsigned>(lattice.size());
        lattice.push_back(rep_.at(in.laws[j]));
      }
      for (unsigned m : in.terms) {
        unsigned r = 0;
        for (std::size_t j = 0; j < in.laws.size(); ++j)
          if (m & (1u << j)) r |= 1u << position[j];
        terms.push_back(r);
      }
    }
    out_.leaf_regions.emplace_back();
    out_.leaf_law.push_back(law_region);
    out_.leaf_checks.push_back(union_checks(in.leaves));
    any_lattice_ = any_lattice_ || !lattice.empty();
    out_.leaf_lattice.push_back(std::move(lattice));
    out_.leaf_lattice_terms.push_back(std::move(terms));
    return -static_cast<int>(out_.leaf_regions.size());
  }

  // Keeps only the hyperplanes still tested or checked, in their order.
  void drop_unused_hyperplanes() {
    std::vector<int> keep(static_cast<std::size_t>(out_.hyperplanes.rows()), -1);
    for (int h : out_.node_hyperplane) keep[static_cast<std::size_t>(h)] = 0;
    for (const auto& checks : out_.leaf_checks)
      for (int code : checks) keep[static_cast<std::size_t>(code >> 1)] = 0;
    Index kept = 0;
    for (int& k : keep)
      if (k == 0) k = static_cast<int>(kept++);
    Matrix H(kept, p_);
    Vector off(kept);
    for (std::size_t h = 0; h < keep.size(); ++h)
      if (keep[h] >= 0) {
        H.row(keep[h]) = out_.hyperplanes.row(static_cast<Index>(h));
        off(keep[h]) = out_.offsets(static_cast<Index>(h));
      }
    out_.hyperplanes = std::move(H);
    out_.offsets = std::move(off);
    for (int& h : out_.node_hyperplane) h = keep[static_cast<std::size_t>(h)];
    for (auto& checks : out_.leaf_checks)
      for (int& code : checks) code = 2 * keep[static_cast<std::size_t>(code >> 1)] + (code & 1);
  }

  const SearchTree& t_;
  const ExplicitController& law_;
  const std::vector<int>& law_id_;
  const std::vector<Limit>& limits_;
  const int max_laws_, path_tests_;
  const std::vector<double>* leaf_points_;
  const Index p_;
  const std::size_t nodes_, leaves_;
  std::vector<int> parent_of_node_, parent_of_leaf_;
  std::vector<char> leaf_shared_;
  std::vector<int> depth_;  // tests on the path to a node, its own included
  long worst_ = 0;
  std::map<int, int> rep_;  // law id -> a region with it (from the leaves)
  std::vector<Matrix> cell_A_;
  std::vector<Vector> cell_b_;
  std::map<std::tuple<std::size_t, int, bool>, bool> memo_;
  std::mutex memo_mutex_;
  std::vector<Info> info_;
  SearchTree out_;
  bool any_lattice_ = false;
  LatticeCounts counts_;
};

}  // namespace

LatticeCounts make_lattice_leaves(SearchTree& tree, const ExplicitController& law,
                                  const std::vector<int>& law_of_region, const std::vector<Limit>& limits, int max_laws,
                                  int path_tests, mpqp::WorkPool* pool, const std::vector<double>* leaf_points) {
  LatticeCounts counts;
  if (max_laws < 2 || law.n_output() != 1 || tree.n_nodes() == 0) return counts;
  SearchTree out = LatticePass(tree, law, law_of_region, limits, max_laws, path_tests, leaf_points).run(counts, pool);
  tree = std::move(out);
  return counts;
}

}  // namespace empc::explicit_::detail
