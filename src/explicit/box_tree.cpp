#include "empc/explicit/box_tree.hpp"

#include <algorithm>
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

class BoxTreeBuilder {
public:
  BoxTreeBuilder(const ExplicitController& law, const BoxTreeSettings& s) : law_(law), s_(s), p_(law.n_parameter()) {}

  SearchTree build(TreeReport& report) {
    const auto R = static_cast<std::size_t>(law_.n_regions());
    const auto p = static_cast<std::size_t>(p_);
    lo_.assign(R * p, 0.0);
    hi_.assign(R * p, 0.0);
    mpqp::WorkPool pool(mpqp::thread_count(s_.threads));
    std::vector<long> lps(static_cast<std::size_t>(mpqp::thread_count(s_.threads)), 0);
    pool.run(R, [&](int worker, std::size_t r) {
      relaxed_box(law_, static_cast<int>(r), &lo_[r * p], &hi_[r * p], lps[static_cast<std::size_t>(worker)]);
    });
    for (long n : lps) report.lps += n;
    std::vector<int> regions;
    for (std::size_t r = 0; r < R; ++r)
      if (lo_[r * p] <= hi_[r * p]) regions.push_back(static_cast<int>(r));
    tree_.p = p_;
    const int root = node(regions, 0);
    if (root < 0) tree_.single_leaf = -(root + 1);
    tree_.hyperplanes.resize(static_cast<Index>(planes_.size()), p_);
    tree_.offsets.resize(static_cast<Index>(planes_.size()));
    for (std::size_t h = 0; h < planes_.size(); ++h) {
      tree_.hyperplanes.row(static_cast<Index>(h)).setZero();
      tree_.hyperplanes(static_cast<Index>(h), planes_[h].first) = 1.0;
      tree_.offsets(static_cast<Index>(h)) = planes_[h].second;
    }
    report.nodes = tree_.n_nodes();
    report.leaves = tree_.n_leaves();
    for (const auto& leaf : tree_.leaf_regions) (leaf.empty() ? report.outside_leaves : report.region_leaves) += 1;
    report.depth = depth_;
    return std::move(tree_);
  }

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
    tree_.node_hyperplane.push_back(static_cast<int>(planes_.size()));
    planes_.emplace_back(sp.axis, sp.value);
    tree_.node_true.push_back(0);
    tree_.node_false.push_back(0);
    const int t = node(in_true, depth + 1);
    const int f = node(in_false, depth + 1);
    tree_.node_true[static_cast<std::size_t>(id)] = t;
    tree_.node_false[static_cast<std::size_t>(id)] = f;
    return id;
  }

  int leaf(const std::vector<int>& regions) {
    tree_.leaf_regions.push_back(regions);  // in index order: the sequential search's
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
  std::vector<double> lo_, hi_;
  std::vector<std::pair<Index, double>> planes_;
  SearchTree tree_;
  int depth_ = 0;
};

}  // namespace

SearchTree build_box_tree(const ExplicitController& law, const BoxTreeSettings& settings, TreeReport* report) {
  settings.validate();
  const auto t0 = std::chrono::steady_clock::now();
  TreeReport rep;
  BoxTreeBuilder b(law, settings);
  SearchTree tree = b.build(rep);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (report) *report = rep;
  return tree;
}

}  // namespace empc::explicit_
