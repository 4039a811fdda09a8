#include "mpqp/normalise.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "empc/mpqp/feasible_extent.hpp"

namespace empc::mpqp {
namespace {

constexpr double kZero = 1e-12;

// Candidates: non-zero rows, without exact duplicates (same row of M and of d(t)); the rows
// antiparallel to each.
void find_candidates(Normalised& N) {
  const Index m = N.m;
  N.opposite.assign(static_cast<std::size_t>(m), {});
  N.representative.resize(static_cast<std::size_t>(m));
  for (Index i = 0; i < m; ++i) N.representative[static_cast<std::size_t>(i)] = static_cast<int>(i);
  for (Index i = 0; i < m; ++i) {
    if (N.nu(i) == 0) continue;
    bool duplicate = false;
    for (int j : N.candidates) {
      const bool same_m = (N.M.row(i) - N.M.row(j)).norm() <= 1e-10;
      if (same_m && std::abs(N.dc(i) - N.dc(j)) <= 1e-10 * std::max(1.0, std::abs(N.dc(j))) &&
          (N.D.row(i) - N.D.row(j)).norm() <= 1e-10 * std::max(1.0, N.D.row(j).norm())) {
        duplicate = true;  // the same constraint twice: keep the first
        N.representative[static_cast<std::size_t>(i)] = j;
        break;
      }
    }
    if (duplicate) continue;
    for (int j : N.candidates) {
      if ((N.M.row(i) + N.M.row(j)).norm() <= 1e-10) {
        N.opposite[static_cast<std::size_t>(i)].push_back(j);
        N.opposite[static_cast<std::size_t>(j)].push_back(static_cast<int>(i));
      }
    }
    N.candidates.push_back(static_cast<int>(i));
  }
}

}  // namespace

Normalised normalise(const mpc::ParametricQp& qp) {
  Normalised N;
  N.n = qp.n();
  N.m = qp.m();
  N.p = qp.p();
  const Index m = N.m, p = N.p;
  N.c = Vector::Zero(p);
  N.r = Vector::Ones(p);
  std::vector<Vector> rows;
  std::vector<double> rhs;
  // A row g't <= h of the parameters; g = 0 (or negligible against h) is the check 0 <= h, where h < 0
  // by more than 1e-9 of `size` (the size of the constraint it came from) leaves no parameter.
  auto add_row = [&](Vector g, double h, double size) {
    const double s = g.norm();
    if (s == 0 || s <= kZero * std::abs(h)) {
      if (h < -1e-9 * size) N.empty_parameter_set = true;
      return;
    }
    rows.push_back(g / s);
    rhs.push_back(h / s);
  };
  // Parameters without a finite box are bounded implicitly by the constraints: their extent over the
  // feasible set {(z, theta) : A z <= b + B theta, theta in the region of interest} scales them
  // (no rows are added; the constraints themselves bound the regions).
  Vector implicit_lo = Vector::Constant(p, -std::numeric_limits<double>::infinity());
  Vector implicit_hi = Vector::Constant(p, std::numeric_limits<double>::infinity());
  // The extent of every parameter over the feasible set: it scales the parameters without a box, and
  // for all of them it gives the box of the redundancy test of step 5 (often much smaller than the
  // parameters' box).
  feasible_extent(qp, implicit_lo, implicit_hi);
  N.t_lo = Vector::Constant(p, -std::numeric_limits<double>::infinity());
  N.t_hi = Vector::Constant(p, std::numeric_limits<double>::infinity());
  for (Index j = 0; j < p; ++j) {
    const double lo = qp.theta_lb(j), hi = qp.theta_ub(j);
    const double ilo = std::max(lo, implicit_lo(j)), ihi = std::min(hi, implicit_hi(j));
    if (!(std::isfinite(lo) && std::isfinite(hi)) && std::isfinite(ilo) && std::isfinite(ihi) && ihi - ilo > 1e-9) {
      N.c(j) = 0.5 * (ilo + ihi);
      N.r(j) = 0.5 * (ihi - ilo);
    }
    if (std::isfinite(lo) && std::isfinite(hi)) {
      N.c(j) = 0.5 * (lo + hi);
      N.r(j) = 0.5 * (hi - lo);
      Vector e = Vector::Zero(p);
      e(j) = 1;
      add_row(e, 1.0, 1.0);
      add_row(-e, 1.0, 1.0);
      const double pad = 1e-6 * (1.0 + std::abs(ilo) + std::abs(ihi));
      N.t_lo(j) = std::isfinite(ilo) ? std::max(-1.0, (ilo - pad - N.c(j)) / N.r(j)) : -1.0;
      N.t_hi(j) = std::isfinite(ihi) ? std::min(1.0, (ihi + pad - N.c(j)) / N.r(j)) : 1.0;
    } else {
      // theta_j = c_j + r_j t_j
      Vector e = Vector::Zero(p);
      e(j) = N.r(j);
      if (std::isfinite(hi)) add_row(e, hi - N.c(j), std::max(N.r(j), std::abs(hi - N.c(j))));
      if (std::isfinite(lo)) add_row(-e, N.c(j) - lo, std::max(N.r(j), std::abs(N.c(j) - lo)));
      // The implicit extent comes from LPs: widen it a little so that it certainly holds every region.
      const double pad = 1e-6 * (1.0 + std::abs(ilo) + std::abs(ihi));
      if (std::isfinite(ilo)) N.t_lo(j) = (ilo - pad - N.c(j)) / N.r(j);
      if (std::isfinite(ihi)) N.t_hi(j) = (ihi + pad - N.c(j)) / N.r(j);
    }
  }
  for (Index i = 0; i < qp.theta_A.rows(); ++i) {
    const Vector g = (qp.theta_A.row(i).transpose().array() * N.r.array()).matrix();
    const double h = qp.theta_b(i) - qp.theta_A.row(i).dot(N.c);
    add_row(g, h, std::max(g.norm(), std::abs(h)));
  }

  // Least-distance form: H = L L', M = A L^{-T}, d(theta) = b + B theta + A H^{-1} (f + F theta).
  const Eigen::LLT<Matrix> llt(qp.H);
  const Matrix L = llt.matrixL();
  // n x m (no constraints: no columns, and no solve, which Eigen does not define for them)
  const Matrix Mt = m > 0 ? Matrix(L.triangularView<Eigen::Lower>().solve(qp.A.transpose())) : Matrix(N.n, 0);
  N.M = Mt.transpose();
  const Vector Hf = llt.solve(qp.f);
  const Matrix HF = llt.solve(qp.F);
  Vector dc = qp.b + qp.A * Hf;
  Matrix Dtheta = qp.B + qp.A * HF;  // m x p, in theta
  N.dc = dc + Dtheta * N.c;
  N.D = Dtheta * N.r.asDiagonal();
  N.nu = Vector::Ones(m);
  for (Index i = 0; i < m; ++i) {
    // A row whose z part is zero, or negligible against its own other entries (the test is the row's
    // alone, so that scaling a constraint by any positive factor changes nothing), constrains the
    // parameters only: 0 <= d_i(t).
    const double a = qp.A.row(i).norm();
    const double size = std::max({a, qp.B.row(i).norm(), std::abs(qp.b(i))});
    const double s = N.M.row(i).norm();
    if (a == 0 || a <= kZero * size || !(s > 0)) {
      add_row(-N.D.row(i).transpose(), N.dc(i), std::max({N.D.row(i).norm(), std::abs(N.dc(i)), size}));
      N.nu(i) = 0;
      continue;
    }
    N.nu(i) = s;
    N.M.row(i) /= s;
    N.dc(i) /= s;
    N.D.row(i) /= s;
  }
  // The same problem without the least-distance shift, for the critical regions' rows (evaluate()).
  N.Gy.resize(N.n, p + 1);
  N.Gy.leftCols(p) = L.triangularView<Eigen::Lower>().solve(qp.F * N.r.asDiagonal());
  N.Gy.col(p) = L.triangularView<Eigen::Lower>().solve(qp.f + qp.F * N.c);
  N.Bh = Matrix::Zero(m, p + 1);
  for (Index i = 0; i < m; ++i) {
    if (N.nu(i) == 0) continue;
    N.Bh.row(i).head(p) = qp.B.row(i).cwiseProduct(N.r.transpose()) / N.nu(i);
    N.Bh(i, p) = (qp.b(i) + qp.B.row(i).dot(N.c)) / N.nu(i);
  }
  N.theta_rows.resize(static_cast<Index>(rows.size()), p);
  N.theta_rhs.resize(static_cast<Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    N.theta_rows.row(static_cast<Index>(i)) = rows[i].transpose();
    N.theta_rhs(static_cast<Index>(i)) = rhs[i];
  }
  N.G = N.M * N.M.transpose();

  find_candidates(N);
  return N;
}

}  // namespace empc::mpqp
