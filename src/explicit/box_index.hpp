#pragma once
// An exact point location over the regions of an explicit solution for offline checks (verify): every
// region gets an axis-aligned box that holds it, the boxes a bounding-volume hierarchy (median splits
// on the widest axis of the centres), and a query tests, in index order, the regions whose box holds
// the parameter. It answers as the sequential search does (the first region holding the parameter)
// in about the time of a few tree levels instead of one pass over every region.
//
// A region's box comes from 2p LPs (exact: the outer simplex of its Chebyshev ball would be valid but
// far looser, docs/explicit.md), computed on every hardware thread.
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {

class BoxIndex {
public:
  /// `law` must be made from `solution` (the same regions, in order).
  BoxIndex(const mpqp::ExplicitSolution& solution, const ExplicitController& law);
  /// Over boxes given (p lower and p upper bounds a region, `lo` and `hi` of n_regions * p entries;
  /// an empty region: lower above upper).
  BoxIndex(const ExplicitController& law, std::vector<double> lo, std::vector<double> hi);
  /// The first region (by index) holding theta within the law's tolerance, or -1.
  int locate(const Vector& theta) const;
  /// Whether `pred(r)` holds for a region r whose box, widened by `pad`, holds theta (the regions
  /// tried in no particular order, up to the first that answers yes).
  template <class Pred>
  bool any(const double* theta, double pad, Pred&& pred) const;
  /// Region r's box: p lower and p upper bounds.
  const double* lower(int r) const { return &lo_[static_cast<std::size_t>(r) * static_cast<std::size_t>(p_)]; }
  const double* upper(int r) const { return &hi_[static_cast<std::size_t>(r) * static_cast<std::size_t>(p_)]; }

private:
  struct Node {
    std::vector<double> lo, hi;  // the union of its regions' boxes
    int left = -1, right = -1;   // children, or -1 at a leaf
    int first = 0, count = 0;    // a leaf's regions: order_[first .. first + count)
  };
  int build(int first, int count);
  void index();
  const ExplicitController& law_;
  Index p_ = 0;
  std::vector<double> lo_, hi_;  // per region p entries each
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

template <class Pred>
bool BoxIndex::any(const double* theta, double pad, Pred&& pred) const {
  if (nodes_.empty()) return false;
  const auto p = static_cast<std::size_t>(p_);
  thread_local std::vector<int> stack;
  stack.assign(1, 0);
  while (!stack.empty()) {
    const Node& nd = nodes_[static_cast<std::size_t>(stack.back())];
    stack.pop_back();
    bool in = true;
    for (std::size_t j = 0; j < p && in; ++j) in = theta[j] >= nd.lo[j] - pad && theta[j] <= nd.hi[j] + pad;
    if (!in) continue;
    if (nd.left >= 0) {
      stack.push_back(nd.left);
      stack.push_back(nd.right);
      continue;
    }
    for (int k = nd.first; k < nd.first + nd.count; ++k) {
      const int r = order_[static_cast<std::size_t>(k)];
      const std::size_t ru = static_cast<std::size_t>(r) * p;
      bool box = true;
      for (std::size_t j = 0; j < p && box; ++j) box = theta[j] >= lo_[ru + j] - pad && theta[j] <= hi_[ru + j] + pad;
      if (box && pred(r)) return true;
    }
  }
  return false;
}

}  // namespace empc::explicit_
