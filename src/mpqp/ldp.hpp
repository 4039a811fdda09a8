#pragma once
// Feasibility of a small polytope {t : G t <= h} by the least-distance problem
//   minimise 1/2 |t|^2  subject to  G t <= h,
// solved with the dual method of Goldfarb and Idnani (1983) for H = I: start from t = 0, add the
// most violated row, step along its projection onto the null space of the working rows, drop rows
// whose multiplier would turn negative. The dual objective grows monotonically, so the method
// ends; an added row that is a non-negative combination of the working rows with no room left
// certifies that the polytope is empty. Rows are expected to have unit norm (tolerances are then
// distances). Workspaces are kept between calls, so repeated solves do not allocate.
#include <vector>

#include "empc/core/types.hpp"

namespace empc::mpqp {

class LeastDistance {
public:
  /// True when {t : G t <= h + tol} is non-empty; t() is then the least-norm point found. Also true
  /// (the safe side for an emptiness test) when numerical trouble leaves the question open; then
  /// undecided() is true and t() is not a solution.
  bool feasible(const Eigen::Ref<const Matrix>& G, const Eigen::Ref<const Vector>& h, double tol);
  /// The same for m rows of p entries each, stored one row after the other (read in place).
  /// `only_violated` >= 0 says that no other row is violated at t = 0 (h_i >= 0 for every other
  /// row i), which saves the first search for the most violated row.
  bool feasible_rows(const double* rows, Index m, int p, const double* h, double tol, int only_violated);
  bool undecided() const { return undecided_; }
  const Vector& t() const { return t_; }
  int iterations() const { return iterations_; }

private:
  bool refactor(int k, int from);
  template <int P>  // P > 0: the number of columns, known at compile time; 0: p_
  bool solve(Index m, double tol);
  bool give_up() {
    undecided_ = true;
    return true;
  }
  bool undecided_ = false;
  int p_ = 0;
  const double* base_ = nullptr;  // the rows of the current problem (row-major)
  const double* h_ = nullptr;
  int first_ = -1;
  Vector t_;
  std::vector<double> rows_, L_, dinv_, lam_, r_, y_, z_;  // dinv_: the reciprocals of L's diagonal
  std::vector<int> active_;
  int iterations_ = 0;
};

}  // namespace empc::mpqp
