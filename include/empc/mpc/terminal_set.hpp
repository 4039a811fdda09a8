#pragma once
// The terminal set of an MPC problem: the maximal output-admissible set of its LQR loop (Gilbert and
// Tan 1991), for tracking.
//
// Beyond the horizon the LQR u = u_ref - K (x - x_ref) (K = dlqr(A, B, Q, R), (x_ref, u_ref) =
// (Mx r, Mu r)) drives the deviation e = x - x_ref by e+ = (A - B K) e, with r constant and, when the
// problem has rate bounds, the last input u_last carried along. With w = [e; r; u_last] the loop is
// autonomous, w+ = Phi w, and every hard bound of the problem (inputs, rates, states, outputs; soft
// bounds are left out) is a row of Y w <= g. The set is
//   O = {w : Y Phi^t w <= g for t = 0, 1, ..., t*}  intersected with  S = {w : Y w_ss(r) <= (1 - eps) g},
// where w_ss(r) = [0; r; Mu r] is the steady state: the constant reference is a mode of Phi on the unit
// circle, and restricting it to steady states strictly inside the bounds makes the set finitely
// determined (Gilbert and Tan's O-tilde). t* is the first t whose rows are all redundant (by LP);
// redundant rows are dropped at the end. A state in O at the end of the horizon stays admissible under
// the LQR forever, so the MPC with x_N in O is recursively feasible on the nominal model.
#include <string>

#include "empc/core/types.hpp"
#include "empc/mpc/mpc_problem.hpp"

namespace empc::mpc {

struct TerminalSetSettings {
  int max_steps = 300;                 ///< largest t tried before giving up
  double steady_state_margin = 1e-2;   ///< eps: steady states keep this fraction clear of every bound
  double redundancy_tolerance = 1e-9;  ///< a row is redundant when its maximum over the others is below g + tol
};

/// Rows Hx (x - x_ref) + Hr r + Hu u_last <= h (Hu has no columns when the problem has no rate bounds).
struct TerminalSet {
  Matrix Hx, Hr, Hu;
  Vector h;
  int steps = 0;          ///< t*: the rows of t = 0 .. steps were needed
  Index rows_before = 0;  ///< rows before the redundant ones were dropped
  Index rows() const { return h.size(); }
};

/// The terminal set of `problem` with the steady-state map (Mx, Mu) of its condensing. The constant
/// "reference" r may be any vector the steady state is affine in: offset-free MPC passes [r; d] with
/// (Mx, Mu) = ([Mx, Mxd], [Mu, Mud]) and `output_offset` = [0, Cd] (y = C x + D u + output_offset r;
/// empty: zero), and Hr then has a column per entry of [r; d]. Throws
/// empc::Error when the LQR does not stabilise, when the problem has no hard bound to keep, or when
/// the set is not determined within max_steps (naming the reason).
TerminalSet lqr_terminal_set(const MpcProblem& problem, const Matrix& Mx, const Matrix& Mu,
                             const TerminalSetSettings& settings = {}, const Matrix& output_offset = Matrix());

}  // namespace empc::mpc
