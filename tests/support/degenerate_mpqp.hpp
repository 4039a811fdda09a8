#pragma once
// Seeded mpQPs with one kind of degeneracy each (or all of them), for the completeness tests of the
// mpQP solver. The base problem is random and strictly feasible at theta = 0 (b > 0); each kind adds
// rows to it, which z = 0 satisfies at theta = 0 too, so that every problem is feasible:
//   exchange        a row and a positive multiple of it whose right-hand sides cross inside the box
//                   (which of the two binds changes there: the crossing exchanges them);
//   antiparallel    the negative of a row, a slab;
//   equality        a new row written twice with opposite signs (an equality constraint);
//   concurrent      n + 1 rows through the same point z0 + Z theta for every theta, their normals
//                   on one side of a direction (so that the cone they bound has an interior);
//   concurrent_once n + 2 rows through one point at theta = 0 only (normals on one side, as above);
//   duplicated      a row twice;
//   scaled          a row and 2.5 times it;
//   zero_row        a row of A that is zero (a constraint on theta alone);
//   weakly_active   a row through the unconstrained optimum for every theta (active with a zero
//                   multiplier wherever no other constraint is);
//   dependent_sum   the sum of two rows with the summed right-hand side, tilted in one parameter
//                   (dependent on them exactly on a hyperplane of theta: lower-dimensional sets);
//   badly_scaled    every row multiplied by its own factor 10^u, u uniform in [-12, 12] (the same
//                   problem; norms 24 orders of magnitude apart);
//   all             every one of the above.
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "empc/mpc/parametric_qp.hpp"

namespace empc::testing {

enum class Degeneracy {
  exchange,
  antiparallel,
  equality,
  concurrent,
  concurrent_once,
  duplicated,
  scaled,
  zero_row,
  weakly_active,
  dependent_sum,
  badly_scaled,
  all
};

inline const std::vector<Degeneracy>& every_degeneracy() {
  static const std::vector<Degeneracy> kinds{
      Degeneracy::exchange,        Degeneracy::antiparallel,  Degeneracy::equality,     Degeneracy::concurrent,
      Degeneracy::concurrent_once, Degeneracy::duplicated,    Degeneracy::scaled,       Degeneracy::zero_row,
      Degeneracy::weakly_active,   Degeneracy::dependent_sum, Degeneracy::badly_scaled, Degeneracy::all};
  return kinds;
}

inline std::string to_string(Degeneracy d) {
  static const char* names[] = {"exchange",        "antiparallel",  "equality",     "concurrent",
                                "concurrent_once", "duplicated",    "scaled",       "zero_row",
                                "weakly_active",   "dependent_sum", "badly_scaled", "all"};
  return names[static_cast<int>(d)];
}

struct DegenerateMpqpOptions {
  int n = 3, m = 8, p = 2;  ///< sizes of the random base problem (rows are added to it)
  double box = 1.0;         ///< theta in [-box, box]^p
};

inline mpc::ParametricQp degenerate_mpqp(unsigned seed, Degeneracy kind, const DegenerateMpqpOptions& o = {}) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  auto randn = [&](Index r, Index c) {
    Matrix x(r, c);
    for (Index j = 0; j < c; ++j)
      for (Index i = 0; i < r; ++i) x(i, j) = normal(gen);
    return x;
  };
  const Index n = o.n, p = o.p;
  mpc::ParametricQp qp;
  const Matrix S = randn(n, n);
  qp.H = S * S.transpose() + 0.5 * Matrix::Identity(n, n);
  qp.f = randn(n, 1);
  qp.F = randn(n, p);
  std::vector<Eigen::RowVectorXd> A, B;
  std::vector<double> b;
  auto row = [&](const Eigen::RowVectorXd& a, double bi, const Eigen::RowVectorXd& Bi) {
    A.push_back(a);
    b.push_back(bi);
    B.push_back(Bi);
  };
  for (Index i = 0; i < o.m; ++i) row(randn(1, n), 0.3 + unif(gen), 0.5 * randn(1, p));
  auto has = [&](Degeneracy d) { return kind == d || kind == Degeneracy::all; };
  if (has(Degeneracy::exchange)) {
    // 2 a0 z <= 2 b0 + (2 B0 + c) theta: tighter than row 0 where c theta < 0, looser where > 0.
    row(2.0 * A[0], 2.0 * b[0], 2.0 * B[0] + randn(1, p));
  }
  if (has(Degeneracy::antiparallel)) row(-A[1], 0.2, -B[1] + 0.2 * randn(1, p));
  if (has(Degeneracy::equality)) {
    const Eigen::RowVectorXd a = randn(1, n), Be = 0.5 * randn(1, p);
    row(a, 0.0, Be);
    row(-a, 0.0, -Be);
  }
  // Concurrent rows have normals on one side of a direction d, so that the cone they bound at their
  // common point holds that point minus t d (an interior: the problem stays feasible).
  const Vector d = randn(n, 1);
  auto towards_d = [&] {
    Eigen::RowVectorXd a = randn(1, n);
    return a.dot(d) < 0 ? Eigen::RowVectorXd(-a) : a;
  };
  const Vector z0 = 0.05 * d.normalized();  // (z = 0 lies inside their cone at theta = 0)
  if (has(Degeneracy::concurrent)) {
    const Matrix Z = 0.1 * randn(n, p);
    for (Index k = 0; k <= n; ++k) {
      const Eigen::RowVectorXd a = towards_d();
      row(a, a.dot(z0), a * Z);
    }
  }
  if (has(Degeneracy::concurrent_once)) {
    for (Index k = 0; k < n + 2; ++k) {
      const Eigen::RowVectorXd a = towards_d();
      row(a, a.dot(z0), 0.5 * randn(1, p));
    }
  }
  if (has(Degeneracy::duplicated)) row(A[3], b[3], B[3]);
  if (has(Degeneracy::scaled)) row(2.5 * A[4], 2.5 * b[4], 2.5 * B[4]);
  if (has(Degeneracy::zero_row)) row(Eigen::RowVectorXd::Zero(n), 0.8, 0.5 * randn(1, p));
  if (has(Degeneracy::weakly_active)) {
    // a z_u(theta) = b + B theta with z_u = -H^-1 (f + F theta)
    // (its side chosen so that z = 0 satisfies it at theta = 0, as every other row)
    const Eigen::LLT<Matrix> llt(qp.H);
    Eigen::RowVectorXd a = randn(1, n);
    if (a.dot(llt.solve(qp.f)) > 0) a = -a;
    row(a, -a.dot(llt.solve(qp.f)), -(a * llt.solve(qp.F)));
  }
  if (has(Degeneracy::dependent_sum)) {
    Eigen::RowVectorXd tilt = Eigen::RowVectorXd::Zero(p);
    tilt(0) = 0.5;
    row(A[5] + A[6], b[5] + b[6], B[5] + B[6] + tilt);
  }
  if (has(Degeneracy::badly_scaled))
    for (std::size_t i = 0; i < A.size(); ++i) {
      const double f = std::pow(10.0, -12.0 + 24.0 * unif(gen));
      A[i] *= f;
      b[i] *= f;
      B[i] *= f;
    }
  const Index m = static_cast<Index>(A.size());
  qp.A.resize(m, n);
  qp.b.resize(m);
  qp.B.resize(m, p);
  for (Index i = 0; i < m; ++i) {
    qp.A.row(i) = A[static_cast<std::size_t>(i)];
    qp.b(i) = b[static_cast<std::size_t>(i)];
    qp.B.row(i) = B[static_cast<std::size_t>(i)];
  }
  qp.theta_lb = Vector::Constant(p, -o.box);
  qp.theta_ub = Vector::Constant(p, o.box);
  qp.theta_A.resize(0, p);
  qp.theta_b.resize(0);
  qp.name = "degenerate-" + to_string(kind);
  return qp;
}

}  // namespace empc::testing
