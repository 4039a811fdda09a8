#pragma once
// The mpQP in the coordinates the exploration works in: parameters scaled to the box (or to their
// extent over the feasible set), the constraints in least-distance form with rows of unit norm, and
// the parameter set as rows in the scaled parameters.
#include <vector>

#include "empc/core/types.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpqp {

// The problem in normalised coordinates: theta = c + diag(r) t, least-distance rows of unit norm.
struct Normalised {
  Index n = 0, m = 0, p = 0;
  Vector c, r;        // parameter translation and scaling
  Matrix M;           // m x n, unit rows (zero rows left as they are)
  Vector nu;          // row norms of A L^-T (H = L L')
  Vector dc;          // m, constant part of d(t)
  Matrix D;           // m x p, d(t) = dc + D t
  Matrix Gy;          // n x (p + 1): g(t) = L^-1 (f + F theta) = Gy [t; 1], the linear term in y = L' z
  Matrix Bh;          // m x (p + 1): (b + B theta) / nu = Bh [t; 1], each row over its norm nu
  Matrix G;           // M M'
  Matrix theta_rows;  // parameter constraints in t: theta_rows t <= theta_rhs (unit rows)
  Vector theta_rhs;
  Vector t_lo, t_hi;                       // a box in t holding every region (infinite where unknown)
  std::vector<int> candidates;             // rows that may enter an active set
  std::vector<std::vector<int>> opposite;  // rows antiparallel to each row (never needed together, see process())
  std::vector<int> representative;         // the candidate each row duplicates (itself for a candidate)
  bool empty_parameter_set = false;
};

/// The problem `qp` in normalised coordinates.
Normalised normalise(const mpc::ParametricQp& qp);

}  // namespace empc::mpqp
