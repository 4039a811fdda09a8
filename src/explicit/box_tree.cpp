#include "empc/explicit/box_tree.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"
#include "mpqp/work_pool.hpp"

namespace empc::explicit_ {

void BoxTreeSettings::validate() const {
  require(leaf_regions >= 1, "build_box_tree: leaf_regions must be >= 1");
  require(max_depth >= 0, "build_box_tree: max_depth must be >= 0");
  require(max_child_share > 0 && max_child_share < 1, "build_box_tree: max_child_share must be in (0, 1)");
  require(threads >= 0, "build_box_tree: threads must be >= 0 (0: one per hardware thread)");
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Region r's box: the range of each coordinate over {E theta <= e + tol}, every parameter the controller
// counts as inside r (2p LPs). An empty region gets an empty box (lo > hi).
void relaxed_box(const ExplicitController& law, int r, double* lo, double* hi, long& lps) {
  const PwaRegion reg = law.region(r);
  const Index p = law.n_parameter();
  const Vector e = reg.e.array() + law.tolerance();
  for (Index j = 0; j < p; ++j) {
    Vector c = Vector::Zero(p);
    c(j) = 1.0;
    const qp::LpResult a = qp::solve_lp(c, reg.E, e);
    const qp::LpResult b = qp::solve_lp(-c, reg.E, e);
    lps += 2;
    if (a.status == qp::LpStatus::infeasible || b.status == qp::LpStatus::infeasible) {
      lo[j] = kInf, hi[j] = -kInf;
      continue;
    }
    // Unbounded or failed: no bound on that side (always safe). Room for the LP's rounding and for a
    // float target's rounding of the thresholds (about 6e-8 relative).
    lo[j] = a.status == qp::LpStatus::optimal ? a.x(j) : -kInf;
    hi[j] = b.status == qp::LpStatus::optimal ? b.x(j) : kInf;
    const double pad = 1e-6 * (1.0 + std::max(std::abs(lo[j]), std::abs(hi[j])));
    if (std::isfinite(lo[j])) lo[j] -= pad;
    if (std::isfinite(hi[j])) hi[j] += pad;
  }
}

// Builds box subtrees into a tree: the boxes of the regions it is given, and nodes, leaves and
// thresholds appended to the tree's (the thresholds as unit hyperplanes after the tree's own).
class BoxTreeBuilder {
public:
  BoxTreeBuilder(const ExplicitController& law, const BoxTreeSettings& s, SearchTree& tree)
      : law_(law), s_(s), p_(law.n_parameter()), tree_(tree) {
    const auto R = static_cast<std::size_t>(law_.n_regions());
    const auto p = static_cast<std::size_t>(p_);
    lo_.assign(R * p, kInf);
    hi_.assign(R * p, -kInf);
  }

  // The boxes of `regions` (2p LPs each, in parallel); returns the LPs.
  long compute_boxes(const std::vector<int>& regions) {
    const auto p = static_cast<std::size_t>(p_);
    const int workers = mpqp::thread_count(s_.threads);
    mpqp::WorkPool pool(workers);
    std::vector<long> lps(static_cast<std::size_t>(workers), 0);
    std::atomic<long> boxed{0};
    const auto t0 = std::chrono::steady_clock::now();
    double next = 1.0;
    pool.run(regions.size(), [&](int worker, std::size_t k) {
      const auto r = static_cast<std::size_t>(regions[k]);
      relaxed_box(law_, regions[k], &lo_[r * p], &hi_[r * p], lps[static_cast<std::size_t>(worker)]);
      const long n = boxed.fetch_add(1, std::memory_order_relaxed) + 1;
      if (worker != 0 || !s_.progress) return;  // worker 0 alone reports
      const double t = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (t < next) return;
      next = t + 1.0;
      s_.progress(n, static_cast<long>(regions.size()), t);
    });
    long n = 0;
    for (long l : lps) n += l;
    return n;
  }

  // Whether the region's box is not empty (it can hold a parameter).
  bool has_box(int r) const { return lo(r, 0) <= hi(r, 0); }

  // Whether a node of these regions would split (else it stays a leaf).
  bool splits(const std::vector<int>& regions) const {
    if (static_cast<int>(regions.size()) <= s_.leaf_regions || s_.max_depth == 0) return false;
    const Split sp = best_split(regions);
    return sp.axis >= 0 && static_cast<double>(sp.worst) <= s_.max_child_share * static_cast<double>(regions.size());
  }

  // The subtree of the regions (sorted), at `depth`: its node index, or -(leaf + 1).
  int node(const std::vector<int>& regions, int depth) {
    depth_ = std::max(depth_, depth);
    if (static_cast<int>(regions.size()) <= s_.leaf_regions || depth >= s_.max_depth) return leaf(regions);
    const Split sp = best_split(regions);
    if (sp.axis < 0 || static_cast<double>(sp.worst) > s_.max_child_share * static_cast<double>(regions.size()))
      return leaf(regions);
    std::vector<int> in_true, in_false;
    for (int r : regions) {
      if (lo(r, sp.axis) <= sp.value) in_true.push_back(r);  // theta_j <= v can reach the box
      if (hi(r, sp.axis) > sp.value) in_false.push_back(r);  // theta_j > v can
    }
    const int id = static_cast<int>(tree_.node_hyperplane.size());
    tree_.node_hyperplane.push_back(static_cast<int>(tree_.hyperplanes.rows() + static_cast<Index>(planes_.size())));
    planes_.emplace_back(sp.axis, sp.value);
    tree_.node_true.push_back(0);
    tree_.node_false.push_back(0);
    const int t = node(in_true, depth + 1);
    const int f = node(in_false, depth + 1);
    tree_.node_true[static_cast<std::size_t>(id)] = t;
    tree_.node_false[static_cast<std::size_t>(id)] = f;
    return id;
  }

  // Appends the thresholds to the tree's hyperplanes.
  void store_planes() {
    const Index h0 = tree_.hyperplanes.rows(), h = h0 + static_cast<Index>(planes_.size());
    tree_.hyperplanes.conservativeResize(h, p_);
    tree_.offsets.conservativeResize(h);
    for (std::size_t k = 0; k < planes_.size(); ++k) {
      const Index row = h0 + static_cast<Index>(k);
      tree_.hyperplanes.row(row).setZero();
      tree_.hyperplanes(row, planes_[k].first) = 1.0;
      tree_.offsets(row) = planes_[k].second;
    }
    planes_.clear();
  }

  int depth() const { return depth_; }

private:
  struct Split {
    Index axis = -1;
    double value = 0;
    std::size_t worst = 0, total = 0;
  };

  // The best threshold for the regions: over every axis, the medians of the boxes' finite ends (the
  // cell's regions are sorted by them), the one whose larger child holds the fewest regions.
  Split best_split(const std::vector<int>& regions) const {
    Split best;
    std::vector<double> ends;
    for (Index j = 0; j < p_; ++j) {
      ends.clear();
      for (int r : regions) {
        const double a = lo(r, j), b = hi(r, j);
        if (std::isfinite(a)) ends.push_back(a);
        if (std::isfinite(b)) ends.push_back(b);
      }
      if (ends.size() < 2) continue;
      for (const double q : {0.5, 0.35, 0.65}) {
        auto at = ends.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(ends.size() - 1));
        std::nth_element(ends.begin(), at, ends.end());
        const double v = *at;
        std::size_t nt = 0, nf = 0;
        for (int r : regions) {
          nt += lo(r, j) <= v ? 1 : 0;
          nf += hi(r, j) > v ? 1 : 0;
        }
        const std::size_t worst = std::max(nt, nf);
        if (best.axis < 0 || worst < best.worst || (worst == best.worst && nt + nf < best.total))
          best = {j, v, worst, nt + nf};
      }
    }
    return best;
  }

  // A region leaf (in index order: the sequential search's), with the per-leaf entries of the tree's
  // other leaf kinds when it has them.
  int leaf(const std::vector<int>& regions) {
    tree_.leaf_regions.push_back(regions);
    if (!tree_.leaf_law.empty()) tree_.leaf_law.push_back(-1);
    if (!tree_.leaf_checks.empty()) tree_.leaf_checks.emplace_back();
    if (!tree_.leaf_lattice.empty()) tree_.leaf_lattice.emplace_back();
    if (!tree_.leaf_lattice_terms.empty()) tree_.leaf_lattice_terms.emplace_back();
    return -static_cast<int>(tree_.leaf_regions.size());
  }

  double lo(int r, Index j) const {
    return lo_[static_cast<std::size_t>(r) * static_cast<std::size_t>(p_) + static_cast<std::size_t>(j)];
  }
  double hi(int r, Index j) const {
    return hi_[static_cast<std::size_t>(r) * static_cast<std::size_t>(p_) + static_cast<std::size_t>(j)];
  }

  const ExplicitController& law_;
  const BoxTreeSettings& s_;
  Index p_;
  SearchTree& tree_;
  std::vector<double> lo_, hi_;
  std::vector<std::pair<Index, double>> planes_;
  int depth_ = 0;
};

// Moves the tree's last leaf into slot `to` (a leaf nothing points to any more) and drops the last.
void move_last_leaf(SearchTree& tree, int to) {
  const auto last = static_cast<std::size_t>(tree.n_leaves() - 1), t = static_cast<std::size_t>(to);
  if (last != t) {
    for (auto* child : {&tree.node_true, &tree.node_false})
      for (int& c : *child)
        if (c == -static_cast<int>(last) - 1) c = -to - 1;
    tree.leaf_regions[t] = std::move(tree.leaf_regions[last]);
    if (!tree.leaf_law.empty()) tree.leaf_law[t] = tree.leaf_law[last];
    if (!tree.leaf_checks.empty()) tree.leaf_checks[t] = std::move(tree.leaf_checks[last]);
    if (!tree.leaf_lattice.empty()) tree.leaf_lattice[t] = std::move(tree.leaf_lattice[last]);
    if (!tree.leaf_lattice_terms.empty()) tree.leaf_lattice_terms[t] = std::move(tree.leaf_lattice_terms[last]);
    if (tree.single_leaf == static_cast<int>(last)) tree.single_leaf = to;
  }
  tree.leaf_regions.pop_back();
  if (!tree.leaf_law.empty()) tree.leaf_law.pop_back();
  if (!tree.leaf_checks.empty()) tree.leaf_checks.pop_back();
  if (!tree.leaf_lattice.empty()) tree.leaf_lattice.pop_back();
  if (!tree.leaf_lattice_terms.empty()) tree.leaf_lattice_terms.pop_back();
}

}  // namespace

SearchTree build_box_tree(const ExplicitController& law, const BoxTreeSettings& settings, TreeReport* report) {
  settings.validate();
  const auto t0 = std::chrono::steady_clock::now();
  TreeReport rep;
  SearchTree tree;
  tree.p = law.n_parameter();
  tree.hyperplanes.resize(0, tree.p);
  BoxTreeBuilder b(law, settings, tree);
  std::vector<int> all(static_cast<std::size_t>(law.n_regions()));
  std::iota(all.begin(), all.end(), 0);
  rep.lps = b.compute_boxes(all);
  std::vector<int> regions;
  for (int r : all)
    if (b.has_box(r)) regions.push_back(r);
  const int root = b.node(regions, 0);
  if (root < 0) tree.single_leaf = -(root + 1);
  b.store_planes();
  rep.nodes = tree.n_nodes();
  rep.leaves = tree.n_leaves();
  for (const auto& leaf : tree.leaf_regions) (leaf.empty() ? rep.outside_leaves : rep.region_leaves) += 1;
  rep.depth = b.depth();
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;
  return tree;
}

long index_region_leaves(SearchTree& tree, const ExplicitController& law, const BoxTreeSettings& settings, long* lps) {
  settings.validate();
  require(tree.p == law.n_parameter(), "index_region_leaves: the tree has another number of parameters");
  std::vector<int> large;  // region leaves that list more than leaf_regions regions
  std::vector<char> listed(static_cast<std::size_t>(law.n_regions()), 0);
  for (Index l = 0; l < tree.n_leaves(); ++l) {
    const auto& regs = tree.leaf_regions[static_cast<std::size_t>(l)];
    if (tree.is_law_leaf(l) || static_cast<int>(regs.size()) <= settings.leaf_regions) continue;
    large.push_back(static_cast<int>(l));
    for (int r : regs) listed[static_cast<std::size_t>(r)] = 1;
  }
  if (large.empty()) return 0;
  BoxTreeBuilder b(law, settings, tree);
  std::vector<int> boxed;
  for (std::size_t r = 0; r < listed.size(); ++r)
    if (listed[r]) boxed.push_back(static_cast<int>(r));
  const long n_lps = b.compute_boxes(boxed);
  if (lps) *lps += n_lps;
  std::vector<int> replaced;
  const auto old_nodes = static_cast<std::size_t>(tree.n_nodes());
  for (const int l : large) {
    std::vector<int> regions;  // the leaf's order is kept: the first region that holds theta answers
    for (int r : tree.leaf_regions[static_cast<std::size_t>(l)])
      if (b.has_box(r)) regions.push_back(r);
    if (!b.splits(regions)) continue;
    const int sub = b.node(regions, 0);
    for (std::size_t i = 0; i < old_nodes; ++i) {
      if (tree.node_true[i] == -l - 1) tree.node_true[i] = sub;
      if (tree.node_false[i] == -l - 1) tree.node_false[i] = sub;
    }
    if (tree.single_leaf == l) tree.single_leaf = -1;  // the subtree's root is node 0
    replaced.push_back(l);
  }
  b.store_planes();
  // Nothing reaches a replaced leaf now: its slot takes the last leaf (highest slots first, so that the
  // last leaf is never one that is replaced).
  for (auto it = replaced.rbegin(); it != replaced.rend(); ++it) move_last_leaf(tree, *it);
  return static_cast<long>(replaced.size());
}

}  // namespace empc::explicit_
