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
  /// The first region (by index) holding theta within the law's tolerance, or -1.
  int locate(const Vector& theta) const;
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
  const ExplicitController& law_;
  Index p_ = 0;
  std::vector<double> lo_, hi_;  // per region p entries each
  std::vector<int> order_;
  std::vector<Node> nodes_;
};

}  // namespace empc::explicit_
