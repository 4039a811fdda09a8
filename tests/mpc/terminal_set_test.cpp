// The LQR's maximal output-admissible set as a terminal set: admissible and invariant under the LQR
// loop (checked by simulation), maximal (from outside it the LQR violates a bound), and the MPC with
// it stays feasible in closed loop where the MPC without it does not.
#include "empc/mpc/terminal_set.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "empc/core/error.hpp"
#include "empc/model/lqr.hpp"
#include "empc/qp/qp_solver.hpp"

namespace empc::mpc {
namespace {

// The two-mass spring of examples/two_mass.toml: a force on mass 1, a spring to the load (mass 2),
// the load tracked, its speed and the spring's deflection limited.
MpcProblem two_mass(int N, const std::string& terminal_set) {
  Matrix A(4, 4), B(4, 1), C(2, 4);
  A << 0, 0, 1, 0, 0, 0, 0, 1, -1, 1, -0.1, 0.1, 1, -1, 0.1, -0.1;
  B << 0, 0, 1, 0;
  C << 0, 1, 0, 0, 1, -1, 0, 0;
  MpcProblem p;
  p.model = model::discretize_zoh(model::LtiSystem(A, B, C, Matrix::Zero(2, 1)), 0.1);
  p.horizon = N;
  p.Q = Vector((Vector(4) << 0.1, 10.0, 0.1, 0.1).finished()).asDiagonal();
  p.R = Matrix::Constant(1, 1, 0.1);
  p.tracked_outputs = {0};
  p.u_min = Vector::Constant(1, -2.0);
  p.u_max = Vector::Constant(1, 2.0);
  p.du_min = Vector::Constant(1, -0.5);
  p.du_max = Vector::Constant(1, 0.5);
  const double inf = std::numeric_limits<double>::infinity();
  p.x_min = (Vector(4) << -inf, -inf, -inf, -0.6).finished();
  p.x_max = (Vector(4) << inf, inf, inf, 0.6).finished();
  p.y_min = (Vector(2) << -inf, -0.3).finished();
  p.y_max = (Vector(2) << inf, 0.3).finished();
  p.x_lb = (Vector(4) << -3, -3, -1, -1).finished();
  p.x_ub = -p.x_lb;
  p.r_lb = Vector::Constant(1, -2.0);
  p.r_ub = Vector::Constant(1, 2.0);
  p.terminal_set = terminal_set;
  return p;
}

struct Loop {
  Matrix Phi, Y;  // w+ = Phi w; bounds Y w <= g
  Vector g;
  Matrix K;
};

// The LQR loop in w = [e; r; u_last] and its bounds, written out independently of the library.
Loop lqr_loop(const MpcProblem& p, const Matrix& Mx, const Matrix& Mu) {
  const auto& s = p.model;
  Loop L;
  L.K = model::dlqr(s.A, s.B, p.Q, p.R).K;
  L.Phi = Matrix::Zero(6, 6);
  L.Phi.topLeftCorner(4, 4) = s.A - s.B * L.K;
  L.Phi(4, 4) = 1;
  L.Phi.block(5, 0, 1, 4) = -L.K;
  L.Phi.block(5, 4, 1, 1) = Mu;
  Matrix X = Matrix::Zero(4, 6), U = Matrix::Zero(1, 6);
  X.leftCols(4).setIdentity();
  X.col(4) = Mx;
  U.leftCols(4) = -L.K;
  U(0, 4) = Mu(0, 0);
  Matrix dU = U;
  dU(0, 5) -= 1;
  const Matrix Yd = s.C * X + s.D * U;
  L.Y.resize(8, 6);
  L.Y << U, -U, dU, -dU, X.row(3), -X.row(3), Yd.row(1), -Yd.row(1);
  L.g.resize(8);
  L.g << 2, 2, 0.5, 0.5, 0.6, 0.6, 0.3, 0.3;
  return L;
}

bool inside(const TerminalSet& ts, const Vector& w, double tol = 1e-9) {
  const Vector v = ts.Hx * w.head(4) + ts.Hr * w.segment(4, 1) + ts.Hu * w.tail(1) - ts.h;
  return v.maxCoeff() <= tol;
}

TEST(TerminalSet, IsAdmissibleInvariantAndMaximalForTheLqrLoop) {
  const MpcProblem p = two_mass(5, "lqr");
  Matrix Mx, Mu;
  tracking_target(p.model, p.tracked_outputs, Mx, Mu);
  const TerminalSet ts = lqr_terminal_set(p, Mx, Mu);
  ASSERT_GT(ts.rows(), 8);
  EXPECT_LE(ts.rows(), ts.rows_before);
  EXPECT_GT(ts.steps, 1);
  const Loop L = lqr_loop(p, Mx, Mu);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  int in = 0, out = 0;
  for (int k = 0; k < 20000; ++k) {
    Vector w(6);
    w << 0.3 * U(rng), 0.3 * U(rng), 0.3 * U(rng), 0.3 * U(rng), 1.0 * U(rng), 1.0 * U(rng);
    const bool member = inside(ts, w);
    // Simulate the LQR loop: a member never violates a bound; a non-member whose steady state is well
    // inside the bounds violates one within a few hundred steps (the set is maximal).
    Vector x = w;
    bool violated = false;
    for (int t = 0; t < 400 && !violated; ++t) {
      violated = (L.Y * x - L.g).maxCoeff() > 1e-7;
      if (member) {
        ASSERT_FALSE(violated) << "step " << t << " from a member " << w.transpose();
      }
      x = L.Phi * x;
      if (member && t < 5) {
        EXPECT_TRUE(inside(ts, x, 1e-7)) << "not invariant at step " << t;
      }
    }
    Vector ss = Vector::Zero(6);
    ss(4) = w(4);
    ss(5) = Mu(0, 0) * w(4);
    const bool steady_well_inside = (L.Y * ss - 0.98 * L.g).maxCoeff() < 0;
    if (!member && steady_well_inside) {
      EXPECT_TRUE(violated) << "a non-member the LQR keeps admissible: " << w.transpose();
    }
    (member ? in : out) += 1;
  }
  EXPECT_GT(in, 200);
  EXPECT_GT(out, 200);
}

TEST(TerminalSet, MakesTheMpcRecursivelyFeasibleWhereItWasNot) {
  // From random initial states the online MPC runs 60 steps on its own model. With the terminal set,
  // every run that starts feasible stays feasible; without it (N = 5, as the example) some become
  // infeasible.
  for (const std::string kind : {"none", "lqr"}) {
    const CondensedMpc cm = condense(two_mass(5, kind));
    if (kind == "lqr") {
      EXPECT_GT(cm.terminal_set_rows, 0);
    } else {
      EXPECT_EQ(cm.terminal_set_rows, 0);
    }
    const auto& s = cm.qp;
    const MpcProblem p = two_mass(5, kind);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> U(-1.0, 1.0);
    int started = 0, lost = 0;
    for (int run = 0; run < 1000; ++run) {
      Vector x(4);
      x(1) = 0.5 * U(rng);
      x(0) = x(1) + 0.25 * U(rng);  // a deflection within its limit 0.3
      x(2) = 0.5 * U(rng);
      x(3) = 0.55 * U(rng);
      Vector u_prev = Vector::Constant(1, 2.0 * U(rng));
      const Vector r = Vector::Constant(1, 1.5 * U(rng));
      bool first = true, failed = false;
      for (int k = 0; k < 60 && !failed; ++k) {
        const Vector th = cm.parameter(x, u_prev, r);
        const qp::QpResult res = qp::solve_qp(s.H, s.f + s.F * th, s.A, s.b + s.B * th);
        if (res.status != qp::QpStatus::optimal) {
          failed = !first;
          break;
        }
        if (first) ++started;
        first = false;
        u_prev = res.z.head(1);
        x = p.model.A * x + p.model.B * u_prev;
      }
      lost += failed ? 1 : 0;
    }
    EXPECT_GT(started, 50) << kind;
    std::printf("[ two-mass, N = 5, terminal set %s ] %d of 1000 runs start feasible, %d lose feasibility\n",
                kind.c_str(), started, lost);
    if (kind == "lqr") {
      EXPECT_EQ(lost, 0) << "runs that became infeasible with the terminal set";
    } else {
      EXPECT_GT(lost, 0) << "the two-mass spring at N = 5 without a terminal set should lose feasibility";
    }
  }
}

TEST(TerminalSet, RefusesWhatItCannotBuild) {
  MpcProblem p = two_mass(3, "lqr");
  p.terminal_set = "box";
  EXPECT_THROW(condense(p), Error);
  MpcProblem none = two_mass(3, "lqr");
  none.u_min.resize(0);
  none.u_max.resize(0);
  none.du_min.resize(0);
  none.du_max.resize(0);
  none.x_min.resize(0);
  none.x_max.resize(0);
  none.y_min.resize(0);
  none.y_max.resize(0);
  EXPECT_THROW(condense(none), Error);  // no hard bound to keep
}

}  // namespace
}  // namespace empc::mpc
