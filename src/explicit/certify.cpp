#include "empc/explicit/certify.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <random>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/qp/lp_solver.hpp"
#include "explicit/box_index.hpp"

namespace empc::explicit_ {
namespace {

// An interior point of facet i of {E x <= e}: maximise t with E_j x + |E_j| t <= e_j (j != i),
// E_i x = e_i, t <= 1. False when the row is no facet (t not positive).
bool facet_point(const Matrix& E, const Vector& e, Index i, Vector& x, double& t) {
  const Index rows = E.rows(), p = E.cols();
  Matrix A = Matrix::Zero(rows + 2, p + 1);
  Vector b(rows + 2);
  for (Index j = 0; j < rows; ++j) {
    A.row(j).head(p) = E.row(j);
    A(j, p) = j == i ? 0.0 : E.row(j).norm();
    b(j) = e(j);
  }
  A.row(rows).head(p) = -E.row(i);
  b(rows) = -e(i);
  A(rows + 1, p) = 1.0;
  b(rows + 1) = 1.0;
  Vector c = Vector::Zero(p + 1);
  c(p) = -1.0;
  const qp::LpResult lp = qp::solve_lp(c, A, b);
  if (lp.status != qp::LpStatus::optimal || !(lp.x(p) > 1e-12)) return false;
  x = lp.x.head(p);
  t = lp.x(p);
  return true;
}

// The QP's feasible set within the region of interest, lifted: [A -B] (z, theta) <= b, the box and
// theta_A theta <= theta_b.
void lifted_feasible_set(const mpc::ParametricQp& q, Matrix& lifted, Vector& lifted_rhs) {
  const Index n = q.n(), p = q.p();
  std::vector<Eigen::RowVectorXd> rows;
  std::vector<double> rhs;
  for (Index i = 0; i < q.m(); ++i) {
    Eigen::RowVectorXd a(n + p);
    a << q.A.row(i), -q.B.row(i);
    rows.push_back(a);
    rhs.push_back(q.b(i));
  }
  for (Index j = 0; j < p; ++j)
    for (double sgn : {1.0, -1.0}) {
      const double bound = sgn > 0 ? q.theta_ub(j) : -q.theta_lb(j);
      if (!std::isfinite(bound)) continue;
      Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(n + p);
      a(n + j) = sgn;
      rows.push_back(a);
      rhs.push_back(bound);
    }
  for (Index i = 0; i < q.theta_A.rows(); ++i) {
    Eigen::RowVectorXd a = Eigen::RowVectorXd::Zero(n + p);
    a.tail(p) = q.theta_A.row(i);
    rows.push_back(a);
    rhs.push_back(q.theta_b(i));
  }
  lifted.resize(static_cast<Index>(rows.size()), n + p);
  lifted_rhs.resize(static_cast<Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    lifted.row(static_cast<Index>(i)) = rows[i];
    lifted_rhs(static_cast<Index>(i)) = rhs[i];
  }
}

// The domain's boundary: region rows with no region just beyond an interior point of their facet (or,
// with the QP, the rows that support its lifted feasible set: max g'theta over it <= c). Unit rows.
void domain_boundary(const mpqp::ExplicitSolution& sol, const BoxIndex& index, const CertifySettings& settings,
                     std::vector<Eigen::RowVectorXd>& G, std::vector<double>& g, long& lps) {
  Matrix lifted;
  Vector lifted_rhs;
  if (settings.qp != nullptr) lifted_feasible_set(*settings.qp, lifted, lifted_rhs);
  const Index p = sol.p;
  auto supports = [&](const Eigen::RowVectorXd& row, double rhs) {
    Vector c = Vector::Zero(lifted.cols());
    c.tail(p) = -row.transpose();
    ++lps;
    const qp::LpResult lp = qp::solve_lp(c, lifted, lifted_rhs);
    return lp.status == qp::LpStatus::optimal && -lp.objective <= rhs + 1e-9 * (1.0 + std::abs(rhs));
  };
  for (const auto& reg : sol.regions) {
    for (Index i = 0; i < reg.E.rows(); ++i) {
      if (!reg.neighbours.empty() && reg.neighbours[static_cast<std::size_t>(i)] >= 0) continue;
      const Eigen::RowVectorXd row = reg.E.row(i) / reg.E.row(i).norm();
      const double rhs = reg.e(i) / reg.E.row(i).norm();
      bool known = false;
      for (std::size_t q = 0; q < G.size() && !known; ++q)
        known = (G[q] - row).norm() <= 1e-9 && std::abs(g[q] - rhs) <= 1e-9 * (1.0 + std::abs(rhs));
      if (known) continue;
      if (settings.qp != nullptr) {
        if (supports(row, rhs)) {
          G.push_back(row);
          g.push_back(rhs);
        }
        continue;
      }
      Vector x;
      double t = 0;
      ++lps;
      if (!facet_point(reg.E, reg.e, i, x, t)) continue;
      // The domain is convex: a row is one of its supporting half-spaces only when no region holds a
      // point beyond it, at any distance. Points near the facet are tried first, then farther ones
      // (a facet of a few 1e-8, which a step of half its radius barely leaves, may still lie inside).
      const double scale = std::max(1.0, x.lpNorm<Eigen::Infinity>());
      bool inside = false;
      for (double d : {1e-8, 1e-6, 1e-4, 1e-3, 1e-2}) {
        for (const double delta : {std::min(0.5 * t, d * scale), d * scale}) {
          if (index.locate(x + delta * row.transpose()) >= 0) {
            inside = true;
            break;
          }
        }
        if (inside) break;
      }
      if (inside) continue;
      G.push_back(row);
      g.push_back(rhs);
    }
  }
}

// Whether a unit row bounds the region of interest (the box, theta_A) rather than the feasible set.
bool region_of_interest_row(const mpqp::ExplicitSolution& sol, const Eigen::RowVectorXd& row, double rhs) {
  const Index p = sol.p;
  for (Index j = 0; j < p; ++j)
    for (double sgn : {1.0, -1.0}) {
      const double bound = sgn > 0 ? sol.theta_ub(j) : -sol.theta_lb(j);
      if (!std::isfinite(bound)) continue;
      Eigen::RowVectorXd e = Eigen::RowVectorXd::Zero(p);
      e(j) = sgn;
      if ((row - e).norm() <= 1e-9 && std::abs(rhs - bound) <= 1e-9 * (1.0 + std::abs(bound))) return true;
    }
  for (Index i = 0; i < sol.theta_A.rows(); ++i) {
    const double nrm = sol.theta_A.row(i).norm();
    if ((row - sol.theta_A.row(i) / nrm).norm() <= 1e-9 &&
        std::abs(rhs - sol.theta_b(i) / nrm) <= 1e-9 * (1.0 + std::abs(rhs)))
      return true;
  }
  return false;
}

// The successor theta+ = M theta + N u0 of the nominal model (u0 the law's first input).
void successor_map(const SolutionFile& file, const model::DiscreteLti& model, Matrix& M, Matrix& N) {
  const mpc::ParameterLayout& L = file.layout;
  const Index p = file.solution.p, nu = file.n_output, nx = L.nx;
  M = Matrix::Zero(p, p);
  N = Matrix::Zero(p, nu);
  M.block(L.x_offset, L.x_offset, nx, nx) = model.A;
  N.block(L.x_offset, 0, nx, nu) = model.B;
  if (L.nu_prev > 0) N.block(L.u_prev_offset, 0, nu, nu) = Matrix::Identity(nu, nu);
  if (L.nr > 0) M.block(L.r_offset, L.r_offset, L.nr, L.nr) = Matrix::Identity(L.nr, L.nr);
  if (L.nd > 0) {  // offset-free: the nominal model carries the constant disturbance, x+ += Bd d, d+ = d
    const mpc::AugmentedObserver& o = file.observer;
    require(o.nx == nx && o.nd == L.nd, "certify: an offset-free law needs its observer's augmented model");
    M.block(L.x_offset, L.d_offset, nx, L.nd) = o.A.block(0, nx, nx, L.nd);
    M.block(L.d_offset, L.d_offset, L.nd, L.nd) = Matrix::Identity(L.nd, L.nd);
  }
}

// The regions from which the next step can leave the domain (a boundary row exceeded at a successor),
// each with its worst row and witness; `leaves` marks them.
std::vector<LeavingRegion> leaving_regions(const mpqp::ExplicitSolution& sol, const BoxIndex& index, const Matrix& M,
                                           const Matrix& N, const CertifySettings& settings, CertifyReport& rep,
                                           std::vector<char>& leaves) {
  const Index p = sol.p, nu = N.cols();
  std::vector<LeavingRegion> leaving;
  leaves.assign(sol.regions.size(), 0);
  for (std::size_t r = 0; r < sol.regions.size(); ++r) {
    const auto& reg = sol.regions[r];
    const Matrix S = M + N * reg.K.topRows(nu);
    const Vector s = N * reg.k.head(nu);
    LeavingRegion worst;
    worst.region = static_cast<int>(r);
    bool feasible_rows_left = false;  // a feasible-set row (not only the region of interest) is exceeded
    const double* lo = index.lower(static_cast<int>(r));
    const double* hi = index.upper(static_cast<int>(r));
    for (Index q = 0; q < rep.boundary.rows(); ++q) {
      const Vector c = S.transpose() * rep.boundary.row(q).transpose();
      const double offset = rep.boundary.row(q).dot(s) - rep.boundary_rhs(q);
      // the region's box bounds the LP: most rows are far from every successor
      double bound = offset;
      for (Index j = 0; j < p; ++j) bound += std::max(c(j) * lo[j], c(j) * hi[j]);
      if (bound <= settings.tolerance) continue;
      ++rep.lps;
      const qp::LpResult lp = qp::solve_lp(-c, reg.E, reg.e, reg.center);
      if (lp.status != qp::LpStatus::optimal) continue;
      const double excess = c.dot(lp.x) + offset;
      if (!(excess > settings.tolerance)) continue;
      const bool roi = rep.boundary_roi[static_cast<std::size_t>(q)] != 0;
      feasible_rows_left = feasible_rows_left || !roi;
      // the witness: a feasible-set row first, else the worst
      if ((!roi && (worst.region_of_interest || worst.boundary_row < 0)) ||
          (roi == worst.region_of_interest && excess > worst.excess) || worst.boundary_row < 0) {
        worst.excess = excess;
        worst.boundary_row = static_cast<int>(q);
        worst.region_of_interest = roi;
        worst.witness = lp.x;
        worst.successor = S * lp.x + s;
      }
    }
    if (worst.boundary_row >= 0) {
      leaves[r] = 1;
      if (!feasible_rows_left) ++rep.leaving_roi_only;
      leaving.push_back(std::move(worst));
    }
  }
  return leaving;
}

// The share of the domain from which the next step can leave, on random parameters of the box that
// holds every region.
void sample_leaving_share(const mpqp::ExplicitSolution& sol, const ExplicitController& law, const BoxIndex& index,
                          const Matrix& M, const Matrix& N, const std::vector<char>& leaves,
                          const CertifySettings& settings, CertifyReport& rep) {
  const Index p = sol.p, nu = N.cols();
  Vector lo = Vector::Constant(p, std::numeric_limits<double>::infinity()), hi = -lo;
  for (std::size_t r = 0; r < sol.regions.size(); ++r)
    for (Index j = 0; j < p; ++j) {
      lo(j) = std::min(lo(j), index.lower(static_cast<int>(r))[j]);
      hi(j) = std::max(hi(j), index.upper(static_cast<int>(r))[j]);
    }
  std::mt19937_64 gen(settings.seed);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  long in = 0, bad = 0, gone = 0;
  Vector th(p), z(sol.n);
  for (long k = 0; k < settings.samples; ++k) {
    for (Index j = 0; j < p; ++j) th(j) = lo(j) + unif(gen) * (hi(j) - lo(j));
    const int r = index.locate(th);
    if (r < 0) continue;
    ++in;
    bad += leaves[static_cast<std::size_t>(r)];
    if (leaves[static_cast<std::size_t>(r)]) {
      law.apply_law(r, th.data(), z.data());
      gone += index.locate(M * th + N * z.head(nu)) < 0;
    }
  }
  rep.samples_in_domain = in;
  rep.leaving_share = in > 0 ? static_cast<double>(bad) / static_cast<double>(in) : 0.0;
  rep.leaving_parameter_share = in > 0 ? static_cast<double>(gone) / static_cast<double>(in) : 0.0;
}

}  // namespace

CertifyReport certify(const SolutionFile& file, const model::DiscreteLti& model, const CertifySettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  const auto& sol = file.solution;
  require(file.kind == "mpc", "certify: the solution was made from an mpQP file, not an MPC spec: it has no successor");
  require(mpqp::complete(sol.status),
          fmt::format("certify: the solution is incomplete (status {}): its domain is not the feasible set",
                      mpqp::to_string(sol.status)));
  const Index p = sol.p, nu = file.n_output, nx = file.layout.nx;
  require(
      model.nx() == nx && model.nu() == nu,
      fmt::format("certify: the model has {} states and {} inputs, the law {} and {}", model.nx(), model.nu(), nx, nu));
  if (settings.qp != nullptr)
    require(settings.qp->p() == p,
            fmt::format("certify: the QP has {} parameters, the solution {}", settings.qp->p(), p));
  CertifyReport rep;
  rep.regions = static_cast<long>(sol.regions.size());
  const ExplicitController law(sol, sol.n);
  const BoxIndex index(sol, law);

  std::vector<Eigen::RowVectorXd> G;
  std::vector<double> g;
  domain_boundary(sol, index, settings, G, g, rep.lps);
  rep.boundary_rows = static_cast<long>(G.size());
  rep.boundary.resize(static_cast<Index>(G.size()), p);
  rep.boundary_rhs.resize(static_cast<Index>(G.size()));
  for (std::size_t q = 0; q < G.size(); ++q) {
    rep.boundary.row(static_cast<Index>(q)) = G[q];
    rep.boundary_rhs(static_cast<Index>(q)) = g[q];
    rep.boundary_roi.push_back(region_of_interest_row(sol, G[q], g[q]) ? 1 : 0);
  }

  Matrix M, N;
  successor_map(file, model, M, N);
  std::vector<char> leaves;
  std::vector<LeavingRegion> leaving = leaving_regions(sol, index, M, N, settings, rep, leaves);
  rep.leaving = static_cast<long>(leaving.size());
  rep.certified = leaving.empty();
  rep.feasible_set_invariant = rep.leaving == rep.leaving_roi_only;
  std::sort(leaving.begin(), leaving.end(), [](const auto& a, const auto& b) {
    return a.region_of_interest != b.region_of_interest ? !a.region_of_interest : a.excess > b.excess;
  });
  if (leaving.size() > settings.max_listed) leaving.resize(settings.max_listed);
  rep.listed = std::move(leaving);
  if (!rep.certified && settings.samples > 0 && !sol.regions.empty())
    sample_leaving_share(sol, law, index, M, N, leaves, settings, rep);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return rep;
}

}  // namespace empc::explicit_
