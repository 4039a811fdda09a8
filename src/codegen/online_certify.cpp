// The certified iteration bound of the online MPC's solver (online_certify.hpp): the solver's
// decisions of src/qp/qp_solver.cpp, taken for a polyhedral piece of parameters at a time.
#include "empc/codegen/online_certify.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <vector>

#include "codegen/online_tables.hpp"
#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::codegen {
namespace online_certify_detail {

// A piece of the parameter box with the solver's state on it.
struct Piece {
  std::vector<int> working;               // in factor order
  std::vector<std::vector<int>> path;     // the working sets before, for diagnosis
  std::vector<std::vector<int>> settled;  // working sets (sorted) at which no multiplier blocked, in order
  Matrix A;                               // the piece: A theta <= b (unit rows)
  Vector b;
  Vector centre;  // a ball inside the piece
  double radius = 0.0;
  int iterations = 0;
  bool singular = false;
  bool lam_known = false;  // lam(theta) = K theta + k on the piece (after adds and exchanges)
  Matrix lam_K;
  Vector lam_k;
};

// The LDL' factor of M_W M_W' built row by row as the solver's add_row does; returns D.
Vector factor(const Matrix& M, const std::vector<int>& w, Matrix& L) {
  const Index s = static_cast<Index>(w.size());
  L = Matrix::Identity(s, s);
  Vector D(s), y(s);
  for (Index r = 0; r < s; ++r) {
    double delta = 1.0;
    for (Index i = 0; i < r; ++i) {
      double g = M.row(w[static_cast<std::size_t>(i)]).dot(M.row(w[static_cast<std::size_t>(r)]));
      for (Index c = 0; c < i; ++c) g -= L(i, c) * y(c);
      y(i) = g;
      L(r, i) = g / D(i);
      delta -= g * L(r, i);
    }
    D(r) = delta;
  }
  return D;
}

class Explorer {
public:
  Explorer(const OnlineTables& t, const CertifySettings& s, IterationCertificate& out)
      : s_(s), out_(out), n_(t.n), m_(t.m), p_(t.p), M_(t.m, t.n), Dm_(t.m, t.p), d0_(t.m) {
    for (Index i = 0; i < m_; ++i) {
      for (Index j = 0; j < n_; ++j) M_(i, j) = t.M[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      for (Index j = 0; j < p_; ++j) Dm_(i, j) = t.d[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
      d0_(i) = t.d[static_cast<std::size_t>(i)][static_cast<std::size_t>(p_)];
    }
  }

  void run(Piece root) {
    stack_.push_back(std::move(root));
    while (!stack_.empty() && out_.reason.empty()) {
      Piece piece = std::move(stack_.back());
      stack_.pop_back();
      if (++out_.pieces > s_.max_pieces) {
        out_.reason = fmt::format("more than {} pieces (CertifySettings::max_pieces)", s_.max_pieces);
        return;
      }
      if (piece.singular)
        dependent(piece);
      else
        independent(piece);
    }
  }

private:
  // The piece with the rows K theta <= k added, when it is thicker than min_radius.
  bool cut(const Piece& piece, const Matrix& K, const Vector& k, Piece& child) {
    Matrix A(piece.A.rows() + K.rows(), p_);
    Vector b(A.rows());
    A.topRows(piece.A.rows()) = piece.A;
    b.head(piece.b.size()) = piece.b;
    Index r = piece.A.rows();
    for (Index i = 0; i < K.rows(); ++i) {
      const double norm = K.row(i).norm();
      if (norm < 1e-12) {
        if (k(i) < -1e-12) return false;
        continue;
      }
      A.row(r) = K.row(i) / norm;
      b(r++) = k(i) / norm;
    }
    A.conservativeResize(r, p_);
    b.conservativeResize(r);
    // The parent's ball, shrunk to the new rows, when it stays thick enough: no LP needed (the LP's
    // ball would be at least as large).
    double radius = piece.radius;
    for (Index i = piece.A.rows(); i < r; ++i) radius = std::min(radius, b(i) - A.row(i).dot(piece.centre));
    Vector centre = piece.centre;
    if (!(radius > s_.min_radius)) {
      ++out_.lps;
      const qp::ChebyshevBall ball = qp::chebyshev_ball(A, b, 1e6);
      if (ball.status != qp::LpStatus::optimal || !(ball.radius > s_.min_radius)) return false;
      centre = ball.center;
      radius = ball.radius;
    }
    child = piece;
    child.A = std::move(A);
    child.b = std::move(b);
    child.centre = std::move(centre);
    child.radius = radius;
    return true;
  }

  void finish(const Piece& piece) {
    ++out_.final_pieces;
    out_.final_centres.push_back(piece.centre);
    out_.final_radius.push_back(piece.radius);
    out_.final_iterations.push_back(piece.iterations);
    out_.max_iterations = std::max(out_.max_iterations, piece.iterations);
  }

  // A working-set change from `child` (already cut); false when the cap is reached.
  bool step(Piece& child) {
    if (child.iterations >= s_.qp.max_iterations) {
      out_.reason = fmt::format("a piece reaches the cap of {} iterations", s_.qp.max_iterations);
      out_.capped_path = child.path;
      return false;
    }
    ++child.iterations;
    child.path.push_back(child.working);
    return true;
  }

  // lo <= theta <= hi on the piece (its Chebyshev ball's box where an LP fails).
  void bounding_box(const Piece& piece, Vector& lo, Vector& hi) {
    lo.resize(p_);
    hi.resize(p_);
    for (Index j = 0; j < p_; ++j) {
      Vector cost = Vector::Zero(p_);
      for (const int sign : {1, -1}) {
        cost(j) = sign;
        ++out_.lps;
        const qp::LpResult lp = qp::solve_lp(cost, piece.A, piece.b, piece.centre);
        const double fallback =
            sign > 0 ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
        const double v = lp.status == qp::LpStatus::optimal ? lp.x(j) : fallback;
        (sign > 0 ? lo(j) : hi(j)) = v;
      }
    }
  }

  void independent(const Piece& piece);
  void exchange(const Piece& piece, const Vector& p, Index b, Piece& child);
  void settle(const Piece& free, const Matrix& MW, const Matrix& lamK, const Vector& lamk);
  void dependent(const Piece& piece);

  const CertifySettings& s_;
  IterationCertificate& out_;
  Index n_, m_, p_;
  Matrix M_, Dm_;
  Vector d0_;
  std::vector<Piece> stack_;
};

// The working set is independent: the multipliers lam* = -(M_W M_W')^{-1} d_W are affine in theta.
void Explorer::independent(const Piece& piece) {
  const std::vector<int>& w = piece.working;
  const Index s = static_cast<Index>(w.size());
  const double dtol = s_.qp.dual_tolerance;
  Matrix MW(s, n_), DW(s, p_);
  Vector dW(s);
  for (Index i = 0; i < s; ++i) {
    MW.row(i) = M_.row(w[static_cast<std::size_t>(i)]);
    DW.row(i) = Dm_.row(w[static_cast<std::size_t>(i)]);
    dW(i) = d0_(w[static_cast<std::size_t>(i)]);
  }
  const Eigen::LDLT<Matrix> gram(MW * MW.transpose());
  const Matrix lamK = s > 0 ? Matrix(-gram.solve(DW)) : Matrix(0, p_);
  const Vector lamk = s > 0 ? Vector(-gram.solve(dW)) : Vector(0);
  // Blocking: each multiplier that can drop below -dtol on the piece (the ratio test among several is
  // not a half-space: each is followed).
  int blocking = 0;
  for (Index i = 0; i < s; ++i) {
    Piece child;
    if (!cut(piece, lamK.row(i), Vector::Constant(1, -dtol - lamk(i)), child)) continue;
    ++blocking;
    if (!step(child)) return;
    child.working.erase(child.working.begin() + i);
    child.singular = false;
    child.lam_known = false;
    stack_.push_back(std::move(child));
  }
  if (blocking > 1) ++out_.over_approximated;
  // No multiplier blocks: see settle.
  Piece free;
  if (!cut(piece, -lamK, Vector::Constant(s, dtol) + lamk, free)) return;
  // Between two working sets at which no multiplier blocks, the least-distance objective 1/2 |u|^2
  // strictly increases (Goldfarb and Idnani 1983): a path that settles at the same set twice is no
  // execution of the solver (it comes from following every blocking candidate).
  std::vector<int> sorted = w;
  std::sort(sorted.begin(), sorted.end());
  if (std::find(free.settled.begin(), free.settled.end(), sorted) != free.settled.end()) {
    ++out_.pruned;
    return;
  }
  free.settled.push_back(sorted);
  settle(free, MW, lamK, lamk);
}

// No multiplier blocks on `free`: lam = lam*, u = -M_W' lam*; the piece where no constraint is violated
// is final, and each constraint that can be the most violated is added on its part.
void Explorer::settle(const Piece& free, const Matrix& MW, const Matrix& lamK, const Vector& lamk) {
  const std::vector<int>& w = free.working;
  const Index s = static_cast<Index>(w.size());
  const double ptol = s_.qp.primal_tolerance;
  const double pivtol = std::max(s_.qp.pivot_tolerance, 1e-15);
  const Matrix uK = -MW.transpose() * lamK;
  const Vector uk = -MW.transpose() * lamk;
  std::vector<char> in_w(static_cast<std::size_t>(m_), 0);
  for (const int i : w) in_w[static_cast<std::size_t>(i)] = 1;
  std::vector<Index> out;
  for (Index j = 0; j < m_; ++j)
    if (!in_w[static_cast<std::size_t>(j)]) out.push_back(j);
  const Index c = static_cast<Index>(out.size());
  Matrix vK(c, p_);  // violation M_j u - d_j = vK theta + vk
  Vector vk(c);
  for (Index r = 0; r < c; ++r) {
    vK.row(r) = M_.row(out[static_cast<std::size_t>(r)]) * uK - Dm_.row(out[static_cast<std::size_t>(r)]);
    vk(r) = M_.row(out[static_cast<std::size_t>(r)]).dot(uk) - d0_(out[static_cast<std::size_t>(r)]);
  }
  Piece done;
  if (cut(free, vK, Vector::Constant(c, ptol) - vk, done)) finish(done);
  // The piece's bounding box (2 p LPs) rules out, without an LP each, the constraints that are violated
  // nowhere in it.
  Vector lo, hi;
  bounding_box(free, lo, hi);
  Matrix L;
  for (Index r = 0; r < c; ++r) {
    // Constraint out[r] the most violated: v_r >= ptol and v_j <= v_r.
    double top = vk(r);
    for (Index j = 0; j < p_; ++j) top += std::max(vK(r, j) * lo(j), vK(r, j) * hi(j));
    if (top < ptol) continue;
    Matrix K(c, p_);
    Vector k(c);
    K.row(0) = -vK.row(r);
    k(0) = vk(r) - ptol;
    Index row = 1;
    for (Index j = 0; j < c; ++j) {
      if (j == r) continue;
      K.row(row) = vK.row(j) - vK.row(r);
      k(row++) = vk(r) - vk(j);
    }
    Piece child;
    if (!cut(free, K, k, child)) continue;
    if (!step(child)) return;
    child.working.push_back(static_cast<int>(out[static_cast<std::size_t>(r)]));
    const Vector D = factor(M_, child.working, L);
    child.singular = s == n_ || !(D(s) > pivtol);
    child.lam_known = true;
    child.lam_K = Matrix::Zero(s + 1, p_);
    child.lam_K.topRows(s) = lamK;
    child.lam_k = Vector::Zero(s + 1);
    child.lam_k.head(s) = lamk;
    stack_.push_back(std::move(child));
  }
}

// The last working row depends on the others: the step along the null-space direction p (which depends
// on the working set only) to the first multiplier it zeroes; lam is affine here, so is the choice.
void Explorer::dependent(const Piece& piece) {
  const std::vector<int>& w = piece.working;
  const Index s = static_cast<Index>(w.size());
  const double dtol = s_.qp.dual_tolerance;
  const double pivtol = std::max(s_.qp.pivot_tolerance, 1e-15);
  require(piece.lam_known, "certify_iterations: a dependent step without affine multipliers");
  Matrix L;
  factor(M_, w, L);
  Vector p(s);
  p(s - 1) = 1.0;
  for (Index i = s - 2; i >= 0; --i) {
    double v = -L(s - 1, i);
    for (Index r = i + 1; r < s - 1; ++r) v -= L(r, i) * p(r);
    p(i) = v;
  }
  std::vector<Index> cand;
  for (Index i = 0; i < s - 1; ++i)
    if (p(i) < -pivtol) cand.push_back(i);
  if (cand.empty()) {  // dual unbounded: infeasible on the whole piece
    finish(piece);
    return;
  }
  const Matrix& K = piece.lam_K;
  const Vector& k = piece.lam_k;
  for (const Index b : cand) {
    // lam_b / -p_b <= lam_j / -p_j for every other candidate (the multipliers are >= -dtol).
    Matrix C(static_cast<Index>(cand.size()), p_);
    Vector c(C.rows());
    Index row = 0;
    for (const Index j : cand) {
      if (j == b) continue;
      C.row(row) = -p(j) * K.row(b) + p(b) * K.row(j);
      c(row++) = -p(b) * (k(j) + dtol) + p(j) * k(b);
    }
    Piece child;
    if (!cut(piece, C.topRows(row), c.head(row), child)) continue;
    if (!step(child)) return;
    exchange(piece, p, b, child);
    stack_.push_back(std::move(child));
  }
}

// The dependent step's result on `child`: lam += alpha p with alpha = lam_b / -p_b, lam_b = 0, and the
// dependent row moves to the end without b (as the solver's remove_at and add_row leave it).
void Explorer::exchange(const Piece& piece, const Vector& p, Index b, Piece& child) {
  const std::vector<int>& w = piece.working;
  const Index s = static_cast<Index>(w.size());
  const double pivtol = std::max(s_.qp.pivot_tolerance, 1e-15);
  const Matrix& K = piece.lam_K;
  const Vector& k = piece.lam_k;
  Matrix L;
  Matrix nK = K - (p / p(b)) * K.row(b);
  Vector nk = k - (p / p(b)) * k(b);
  nK.row(b).setZero();
  nk(b) = 0.0;
  const int kept = w[static_cast<std::size_t>(s - 1)];
  std::vector<int> order;
  std::vector<Index> rows;
  for (Index i = 0; i < s - 1; ++i)
    if (i != b) {
      order.push_back(w[static_cast<std::size_t>(i)]);
      rows.push_back(i);
    }
  order.push_back(kept);
  rows.push_back(s - 1);
  child.working = order;
  child.lam_K.resize(static_cast<Index>(rows.size()), p_);
  child.lam_k.resize(static_cast<Index>(rows.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    child.lam_K.row(static_cast<Index>(r)) = nK.row(rows[r]);
    child.lam_k(static_cast<Index>(r)) = nk(rows[r]);
  }
  const Vector D = factor(M_, order, L);
  child.singular = static_cast<Index>(order.size()) > n_ || !(D(D.size() - 1) > pivtol);
  child.lam_known = true;
}

}  // namespace online_certify_detail

std::string IterationCertificate::statement() const {
  if (!certified) return "not certified: " + reason;
  return fmt::format(
      "certified in exact arithmetic: at most {} iterations at every parameter of the box (a parametric execution "
      "of the solver, {} pieces, {} of them over-approximated; pieces thinner than 1e-9 not explored)",
      max_iterations, pieces, over_approximated);
}

IterationCertificate certify_iterations(const mpc::ParametricQp& qp, const CertifySettings& settings) {
  using namespace online_certify_detail;
  require(settings.max_pieces >= 1,
          fmt::format("certify_iterations: max_pieces must be >= 1, got {}", settings.max_pieces));
  require(settings.min_radius >= 0, "certify_iterations: min_radius must be >= 0");
  require(settings.qp.max_iterations >= 1, "certify_iterations: qp.max_iterations must be >= 1");
  const auto start = std::chrono::steady_clock::now();
  const OnlineTables t = make_online_tables(qp, 1, {});
  IterationCertificate out;
  parameter_box(qp, out.box_lo, out.box_hi, "certify_iterations");
  const Index p = qp.p(), k = qp.theta_A.rows();
  Piece root;
  root.A = Matrix::Zero(2 * p + k, p);
  root.b.resize(2 * p + k);
  for (Index j = 0; j < p; ++j) {
    root.A(2 * j, j) = 1.0;
    root.b(2 * j) = out.box_hi(j);
    root.A(2 * j + 1, j) = -1.0;
    root.b(2 * j + 1) = -out.box_lo(j);
  }
  for (Index i = 0; i < k; ++i) {
    const double norm = std::max(qp.theta_A.row(i).norm(), 1e-300);
    root.A.row(2 * p + i) = qp.theta_A.row(i) / norm;
    root.b(2 * p + i) = qp.theta_b(i) / norm;
  }
  root.centre = 0.5 * (out.box_lo + out.box_hi);
  root.radius = 0.0;  // the first cut solves its LP
  Explorer explorer(t, settings, out);
  explorer.run(std::move(root));
  out.certified = out.reason.empty();
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace empc::codegen
