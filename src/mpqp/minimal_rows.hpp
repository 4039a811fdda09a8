#pragma once
// The minimal description of a candidate region {t : g t <= h}: which of its rows are facets, and
// which touch the region (the exploration looks for neighbours across them). Workspaces are kept
// between calls, so repeated calls of the same sizes do not allocate.
#include <utility>
#include <vector>

#include "empc/core/types.hpp"
#include "empc/mpqp/mpqp_solver.hpp"
#include "mpqp/ldp.hpp"

namespace empc::mpqp {

class MinimalRows {
public:
  /// Decides the rows of P = {t : g t <= h} (unit rows; `center` and `radius`: its Chebyshev ball,
  /// radius > 0; [lo, hi]: a box holding P, entries infinite where unknown). Without
  /// `remove_redundant` only exact duplicates are dropped. The least-distance problems and LPs
  /// solved are counted in `diag`.
  void find(const Matrix& g, const Vector& h, const Vector& center, double radius, const Vector& lo, const Vector& hi,
            bool remove_redundant, MpqpReport& diag);
  /// The facets of P, one row of each set of duplicates, in increasing order (without
  /// `remove_redundant`: every row but the duplicates dropped).
  const std::vector<int>& keep() const { return keep_; }
  /// The rows that touch P (facets, and rows that meet P in a lower-dimensional face or cannot be
  /// shown to stay clear of it) and the rows that coincide with one of them, in increasing order;
  /// empty without `remove_redundant`.
  const std::vector<int>& adjacent() const { return adjacent_; }

  // The buffers of find().
  struct Workspace {
    LeastDistance ldp;
    Matrix lp_g;
    Vector lp_h;
    std::vector<double> rows_g, ldp_rows, ldp_rhs;
    std::vector<std::pair<Index, Index>> same_pairs;
    std::vector<Index> order;
    std::vector<char> alive;
    std::vector<int> same_as;
    std::vector<signed char> state;
    std::vector<char> touch;
    std::vector<double> probe;
    Vector slack, gd;
    std::vector<Index> touching;
    std::vector<double> simplex_work;  // the outer simplex
    Matrix simplex_v;
    Matrix simplex_products;
    std::vector<Index> simplex_cut;
    std::vector<double> simplex_f;
  };

private:
  Workspace work_;
  std::vector<int> keep_, adjacent_;
};

}  // namespace empc::mpqp
