// Dual active-set QP solver on the least-distance form (see qp_solver.hpp).
//
// Notation: rows of M are scaled to unit norm (M_i <- M_i / |M_i|, d_i <- d_i / |M_i|), so that a
// violation M_i u - d_i is the Euclidean distance of u from the half-space in u-space, and the Gram
// matrix of the working set has a unit diagonal. The dual of min 1/2|u|^2 s.t. M u <= d is
//   min 1/2 lam' M M' lam + d' lam  s.t.  lam >= 0,   u = -M' lam,
// and the iteration below is the DAQP scheme: solve the equality-constrained dual on the working set,
// step towards it while keeping lam >= 0 (dropping blocking constraints), add the most violated
// constraint when the working-set solution is dual feasible, and when a new constraint is linearly
// dependent on the working set, move along the null-space direction of the Gram matrix until a
// multiplier hits zero (none: the QP is infeasible).
#include "empc/qp/qp_solver.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "empc/core/error.hpp"

namespace empc::qp {

std::string_view to_string(QpStatus status) {
  switch (status) {
    case QpStatus::optimal: return "optimal";
    case QpStatus::infeasible: return "infeasible";
    case QpStatus::iteration_limit: return "iteration limit";
    case QpStatus::numerical_error: return "numerical error";
    case QpStatus::not_setup: return "not set up";
  }
  return "unknown";
}

DualActiveSetSolver::DualActiveSetSolver(const Matrix& H, const Matrix& A, const QpSettings& settings) {
  setup(H, A, settings);
}

void DualActiveSetSolver::setup(const Matrix& H, const Matrix& A, const QpSettings& settings) {
  ready_ = false;
  if (H.rows() != H.cols() || H.rows() == 0)
    throw Error(fmt::format("H: expected a nonempty square matrix, got {}x{}", H.rows(), H.cols()));
  const Index n = H.rows();
  if (A.cols() != n && !(A.rows() == 0))
    throw Error(fmt::format("A: expected {} columns (the size of H), got {}x{}", n, A.rows(), A.cols()));
  check_finite(H, "H");
  check_finite(A, "A");
  if (settings.max_iterations < 0) throw Error("settings.max_iterations: must be >= 0");
  if (!(settings.primal_tolerance >= 0) || !(settings.dual_tolerance >= 0) || !(settings.pivot_tolerance >= 0))
    throw Error("settings: tolerances must be >= 0");
  const double hscale = H.cwiseAbs().maxCoeff();
  if (!((H - H.transpose()).cwiseAbs().maxCoeff() <= 1e-10 * std::max(1.0, hscale))) throw Error("H is not symmetric");
  Eigen::LLT<Matrix> llt(0.5 * (H + H.transpose()));
  if (llt.info() != Eigen::Success) throw Error("H is not positive definite");
  Matrix R = llt.matrixU();
  for (Index i = 0; i < n; ++i)
    if (!(R(i, i) > 0) || !std::isfinite(R(i, i))) throw Error("H is not positive definite");
  // Reject numerically singular H (rcond below ~1e-14): the factor would be meaningless.
  const double rmax = R.diagonal().maxCoeff(), rmin = R.diagonal().minCoeff();
  if (rmin <= 1e-7 * rmax) throw Error("H is not positive definite (numerically singular)");

  settings_ = settings;
  n_ = n;
  m_ = A.rows();
  cap_ = static_cast<int>(n) + 1;
  H_ = H;
  Matrix Rinv = R.triangularView<Eigen::Upper>().solve(Matrix::Identity(n, n));
  Rinv.triangularView<Eigen::StrictlyLower>().setZero();
  Rinv_.assign(static_cast<size_t>(n * n), 0.0);
  for (Index i = 0; i < n; ++i)
    for (Index j = 0; j < n; ++j) Rinv_[static_cast<size_t>(i * n + j)] = Rinv(i, j);

  const Matrix M = m_ > 0 ? Matrix(A * Rinv) : Matrix(0, n);
  M_.assign(static_cast<size_t>(m_ * n), 0.0);
  inv_norm_.assign(static_cast<size_t>(m_), 0.0);
  zero_row_.assign(static_cast<size_t>(m_), 0);
  double max_norm = 0.0;
  for (Index i = 0; i < m_; ++i) max_norm = std::max(max_norm, M.row(i).norm());
  for (Index i = 0; i < m_; ++i) {
    const double nrm = M.row(i).norm();
    if (nrm == 0.0 || nrm <= 1e-14 * max_norm || A.row(i).cwiseAbs().maxCoeff() == 0.0) {
      zero_row_[static_cast<size_t>(i)] = 1;
      continue;
    }
    inv_norm_[static_cast<size_t>(i)] = 1.0 / nrm;
    for (Index j = 0; j < n; ++j) M_[static_cast<size_t>(i * n + j)] = M(i, j) / nrm;
  }
  const auto nn = static_cast<size_t>(n);
  const auto cap = static_cast<size_t>(cap_);
  v_.assign(nn, 0.0);
  u_.assign(nn, 0.0);
  d_.assign(static_cast<size_t>(m_), 0.0);
  lam_.assign(cap, 0.0);
  lam_star_.assign(cap, 0.0);
  p_.assign(cap, 0.0);
  work_.assign(std::max(cap, nn), 0.0);
  L_.assign(cap * cap, 0.0);
  D_.assign(cap, 0.0);
  W_.assign(cap, -1);
  in_W_.assign(static_cast<size_t>(m_), 0);
  nW_ = 0;
  ready_ = true;
}

// Appends constraint k as the last row of the factor: l = D^{-1} L^{-1} (M_W M_k'), delta = 1 - l'D l.
void DualActiveSetSolver::add_row(int k) {
  const int n = static_cast<int>(n_), s = nW_, cap = cap_;
  const double* mk = &M_[static_cast<size_t>(k) * n];
  double* row = &L_[static_cast<size_t>(s) * cap];
  double delta = 1.0;
  for (int i = 0; i < s; ++i) {
    const double* mi = &M_[static_cast<size_t>(W_[i]) * n];
    double g = 0.0;
    for (int j = 0; j < n; ++j) g += mi[j] * mk[j];
    const double* Li = &L_[static_cast<size_t>(i) * cap];
    for (int c = 0; c < i; ++c) g -= Li[c] * work_[c];
    work_[i] = g;  // y = L^{-1} g
    const double l = g / D_[i];
    row[i] = l;
    delta -= g * l;
  }
  row[s] = 1.0;
  D_[s] = delta;
  W_[s] = k;
  lam_[s] = 0.0;
  in_W_[static_cast<size_t>(k)] = 1;
  ++nW_;
}

// Removes position pos: the trailing block becomes L22 D2 L22' + D_pos z z' (z = column pos of L
// below the diagonal), a positive rank-one update done in place.
void DualActiveSetSolver::remove_at(int pos) {
  const int s = nW_, cap = cap_;
  in_W_[static_cast<size_t>(W_[pos])] = 0;
  double alpha = std::max(D_[pos], 0.0);
  double* z = work_.data();
  for (int r = pos + 1; r < s; ++r) {
    const double* src = &L_[static_cast<size_t>(r) * cap];
    double* dst = &L_[static_cast<size_t>(r - 1) * cap];
    z[r - pos - 1] = src[pos];
    for (int c = 0; c < pos; ++c) dst[c] = src[c];
    for (int c = pos + 1; c < r; ++c) dst[c - 1] = src[c];
    dst[r - 1] = 1.0;
    D_[r - 1] = D_[r];
    W_[r - 1] = W_[r];
    lam_[r - 1] = lam_[r];
  }
  --nW_;
  // Rank-one update of the trailing block (rows/columns pos .. nW_-1) with alpha z z'.
  const int t = nW_;
  for (int i = pos; i < t && alpha > 0.0; ++i) {
    const double p = z[i - pos];
    if (p == 0.0) continue;
    const double dbar = D_[i] + alpha * p * p;
    const double beta = p * alpha / dbar;
    alpha = D_[i] * alpha / dbar;
    D_[i] = dbar;
    for (int r = i + 1; r < t; ++r) {
      double& Lri = L_[static_cast<size_t>(r) * cap + i];
      z[r - pos] -= p * Lri;
      Lri += beta * z[r - pos];
    }
  }
}

void DualActiveSetSolver::solve_multipliers() {
  const int s = nW_, cap = cap_;
  double* y = lam_star_.data();
  for (int i = 0; i < s; ++i) {
    double v = -d_[static_cast<size_t>(W_[i])];
    const double* Li = &L_[static_cast<size_t>(i) * cap];
    for (int c = 0; c < i; ++c) v -= Li[c] * y[c];
    y[i] = v;
  }
  for (int i = 0; i < s; ++i) y[i] /= D_[i];
  for (int i = s - 1; i >= 0; --i) {
    double v = y[i];
    for (int r = i + 1; r < s; ++r) v -= L_[static_cast<size_t>(r) * cap + i] * y[r];
    y[i] = v;
  }
}

void DualActiveSetSolver::compute_primal() {
  const int n = static_cast<int>(n_);
  for (int j = 0; j < n; ++j) u_[j] = 0.0;
  for (int i = 0; i < nW_; ++i) {
    const double li = lam_[i];
    if (li == 0.0) continue;
    const double* mi = &M_[static_cast<size_t>(W_[i]) * n];
    for (int j = 0; j < n; ++j) u_[j] -= li * mi[j];
  }
}

void DualActiveSetSolver::write_result(const Vector& f, QpResult& result, QpStatus status) {
  const int n = static_cast<int>(n_);
  result.status = status;
  // z = R^{-1} (u - v)
  for (int j = 0; j < n; ++j) work_[j] = u_[j] - v_[j];
  for (int i = 0; i < n; ++i) {
    const double* ri = &Rinv_[static_cast<size_t>(i) * n];
    double s = 0.0;
    for (int j = i; j < n; ++j) s += ri[j] * work_[j];
    result.z[i] = s;
  }
  result.lambda.setZero();
  result.active_set.clear();
  for (int i = 0; i < nW_; ++i) {
    const int k = W_[i];
    result.lambda[k] = std::max(0.0, lam_[i]) * inv_norm_[static_cast<size_t>(k)];
    result.active_set.push_back(k);
  }
  std::sort(result.active_set.begin(), result.active_set.end());
  double obj = 0.0;
  for (int i = 0; i < n; ++i) {
    double hz = 0.0;
    for (int j = 0; j < n; ++j) hz += H_(i, j) * result.z[j];
    obj += result.z[i] * (0.5 * hz + f[i]);
  }
  result.objective = obj;
}

QpStatus DualActiveSetSolver::solve(const Vector& f, const Vector& b, QpResult& result,
                                    std::span<const int> warm_start) {
  if (!ready_) {
    result.status = QpStatus::not_setup;
    return result.status;
  }
  if (f.size() != n_) throw Error(fmt::format("f: expected a vector of size {}, got {}", n_, f.size()));
  if (b.size() != m_) throw Error(fmt::format("b: expected a vector of size {}, got {}", m_, b.size()));
  if (result.z.size() != n_) result.z.resize(n_);
  if (result.lambda.size() != m_) result.lambda.resize(m_);
  if (result.active_set.capacity() < static_cast<size_t>(cap_)) result.active_set.reserve(static_cast<size_t>(cap_));

  const int n = static_cast<int>(n_), m = static_cast<int>(m_);
  const double ptol = settings_.primal_tolerance, dtol = settings_.dual_tolerance;
  const double pivtol = std::max(settings_.pivot_tolerance, 1e-15);
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(f[j])) throw Error(fmt::format("f: entry {} is not finite", j));
    // v = R^{-T} f: v_j = sum_{i <= j} Rinv(i, j) f_i
    double s = 0.0;
    for (int i = 0; i <= j; ++i) s += Rinv_[static_cast<size_t>(i) * n + j] * f[i];
    v_[j] = s;
  }
  // Reset the working set.
  for (int i = 0; i < nW_; ++i) in_W_[static_cast<size_t>(W_[i])] = 0;
  nW_ = 0;
  for (int j = 0; j < n; ++j) u_[j] = 0.0;
  result.iterations = 0;

  bool zero_row_infeasible = false;
  for (int i = 0; i < m; ++i) {
    const double bi = b[i];
    if (!std::isfinite(bi)) throw Error(fmt::format("b: entry {} is not finite", i));
    if (zero_row_[static_cast<size_t>(i)]) {
      if (bi < -ptol) zero_row_infeasible = true;
      d_[i] = 0.0;
      continue;
    }
    const double* mi = &M_[static_cast<size_t>(i) * n];
    double s = 0.0;
    for (int j = 0; j < n; ++j) s += mi[j] * v_[j];
    d_[i] = bi * inv_norm_[static_cast<size_t>(i)] + s;
  }
  if (zero_row_infeasible) {
    write_result(f, result, QpStatus::infeasible);
    return result.status;
  }

  // Warm start: add the given rows that are independent of those added before.
  for (const int k : warm_start) {
    if (k < 0 || k >= m) throw Error(fmt::format("warm_start: index {} out of range [0, {})", k, m));
    if (zero_row_[static_cast<size_t>(k)] || in_W_[static_cast<size_t>(k)] || nW_ >= n) continue;
    add_row(k);
    if (!(D_[nW_ - 1] > pivtol)) {
      in_W_[static_cast<size_t>(k)] = 0;
      --nW_;
    }
  }

  bool singular = false;
  int iter = 0;
  const int max_iter = settings_.max_iterations;
  QpStatus status = QpStatus::iteration_limit;
  while (true) {
    if (!singular) {
      solve_multipliers();
      // Blocking test: lam_star must be >= 0.
      int block = -1;
      double alpha = std::numeric_limits<double>::infinity(), most_negative = 0.0;
      for (int i = 0; i < nW_; ++i) {
        const double ls = lam_star_[i];
        if (ls < -dtol) {
          const double li = std::max(lam_[i], 0.0);
          const double ratio = li / (li - ls);
          if (ratio < alpha || (ratio == alpha && ls < most_negative)) {
            alpha = ratio;
            block = i;
            most_negative = ls;
          }
        }
      }
      if (block < 0) {
        for (int i = 0; i < nW_; ++i) lam_[i] = lam_star_[i];
        compute_primal();
        // Most violated constraint.
        int k = -1;
        double worst = ptol;
        if (nW_ == 0) {  // u = 0
          for (int i = 0; i < m; ++i) {
            if (-d_[i] > worst && !zero_row_[static_cast<size_t>(i)]) {
              worst = -d_[i];
              k = i;
            }
          }
        } else {
          for (int i = 0; i < m; ++i) {
            if (in_W_[static_cast<size_t>(i)] || zero_row_[static_cast<size_t>(i)]) continue;
            const double* mi = &M_[static_cast<size_t>(i) * n];
            double s = -d_[i];
            for (int j = 0; j < n; ++j) s += mi[j] * u_[j];
            if (s > worst) {
              worst = s;
              k = i;
            }
          }
        }
        if (k < 0) {
          // The working rows hold with equality only as far as the factor is accurate: on a nearly
          // dependent working set it is not, and the point can violate them (or the QP may even be
          // infeasible). Such an answer is refused rather than returned as optimal.
          double unorm = 1.0;
          for (int j = 0; j < n; ++j) unorm = std::max(unorm, std::abs(u_[j]));
          bool accurate = true;
          for (int w = 0; w < nW_ && accurate; ++w) {
            const int i = W_[w];
            const double* mi = &M_[static_cast<size_t>(i) * n];
            double s = -d_[i];
            for (int j = 0; j < n; ++j) s += mi[j] * u_[j];
            accurate = std::abs(s) <= 1e-8 * unorm;
          }
          status = accurate ? QpStatus::optimal : QpStatus::numerical_error;
          break;
        }
        if (iter >= max_iter) break;
        ++iter;
        const bool full = nW_ == n;  // n independent rows already: the new one depends on them
        add_row(k);
        if (full || !(D_[nW_ - 1] > pivtol)) singular = true;
      } else {
        if (iter >= max_iter) {
          compute_primal();
          break;
        }
        ++iter;
        for (int i = 0; i < nW_; ++i) lam_[i] += alpha * (lam_star_[i] - lam_[i]);
        lam_[block] = 0.0;
        remove_at(block);
      }
    } else {
      // The last row k = W_[s-1] depends on the others: G p = 0 with p_k = 1, p_top = -L_top^{-T} l.
      const int s = nW_;
      const double* lk = &L_[static_cast<size_t>(s - 1) * cap_];
      for (int i = s - 2; i >= 0; --i) {
        double v = -lk[i];
        for (int r = i + 1; r < s - 1; ++r) v -= L_[static_cast<size_t>(r) * cap_ + i] * p_[r];
        p_[i] = v;
      }
      p_[s - 1] = 1.0;
      int block = -1;
      double alpha = std::numeric_limits<double>::infinity();
      for (int i = 0; i < s - 1; ++i) {
        if (p_[i] < -pivtol) {
          const double ratio = std::max(lam_[i], 0.0) / -p_[i];
          if (ratio < alpha) {
            alpha = ratio;
            block = i;
          }
        }
      }
      if (block < 0) {
        // Dual unbounded along p: the constraints admit no point.
        --nW_;
        in_W_[static_cast<size_t>(W_[nW_])] = 0;
        compute_primal();
        status = QpStatus::infeasible;
        break;
      }
      if (iter >= max_iter) {
        --nW_;
        in_W_[static_cast<size_t>(W_[nW_])] = 0;
        compute_primal();
        break;
      }
      ++iter;
      for (int i = 0; i < s; ++i) lam_[i] += alpha * p_[i];
      lam_[block] = 0.0;
      // Drop k from the factor, remove the blocking row, then add k back (now independent).
      const int k = W_[s - 1];
      const double lam_k = lam_[s - 1];
      --nW_;
      in_W_[static_cast<size_t>(k)] = 0;
      remove_at(block);
      add_row(k);
      lam_[nW_ - 1] = lam_k;
      singular = nW_ > n || !(D_[nW_ - 1] > pivtol);
    }
  }
  result.iterations = iter;
  write_result(f, result, status);
  return status;
}

QpResult solve_qp(const Matrix& H, const Vector& f, const Matrix& A, const Vector& b, const QpSettings& settings) {
  DualActiveSetSolver solver(H, A, settings);
  QpResult result;
  solver.solve(f, b, result);
  return result;
}

}  // namespace empc::qp
