#pragma once
// The MPC specification and its condensing into a ParametricQp.
//
// Prediction model x_{i+1} = A x_i + B u_i (discrete), outputs y_i = C x_i + D u_i.
// Cost   sum_{i=0}^{N-1} (x_i - x_ref)'Q(x_i - x_ref) + (u_i - u_ref)'R(u_i - u_ref)
//        + (x_N - x_ref)'P(x_N - x_ref)  + rho_2 eps^2 + rho_1 eps
// where (x_ref, u_ref) = (Mx r, Mu r) is the steady state at which the tracked outputs equal the
// reference r (held over the horizon), or the origin when nothing is tracked.
// Constraints: u_min <= u_i <= u_max (i = 0..N-1); du_min <= u_i - u_{i-1} <= du_max (i = 0..N-1,
// u_{-1} = u_prev, a parameter); x_min <= x_i <= x_max and y_min <= y_i <= y_max (i = 1..N), each
// hard, or soft: relaxed by the single slack eps >= 0 shared by all soft rows. With terminal_set
// "lqr", also x_N in the LQR's maximal output-admissible set (rows on x_N, u_{N-1} and r).
// Move blocking: the horizon splits into blocks of given lengths over which the input is constant.
// Offset-free tracking (disturbance "input" or "output", disturbance.hpp): the model carries a
// constant disturbance d, x+ = A x + B u + Bd d, y = C x + D u + Cd d, and (x_ref, u_ref) =
// (Mx r + Mxd d, Mu r + Mud d) is the steady state that tracks r under d.
//
// Parameters theta = [x (nx), u_prev (nu, only when du bounds exist), r (tracked outputs),
// d (nd, only with a disturbance model)].
// Decision z = [v_1 .. v_nb (nu each, one per block), eps (when any soft constraint exists)];
// z's first nu entries are the first move u_0.
#include <string>
#include <vector>

#include "empc/model/lti.hpp"
#include "empc/mpc/disturbance.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::mpc {

struct MpcProblem {
  model::DiscreteLti model;
  int horizon = 0;
  Matrix Q;                          ///< nx x nx, symmetric positive semidefinite
  Matrix R;                          ///< nu x nu, symmetric positive definite
  Matrix P;                          ///< nx x nx terminal weight; empty: the DARE solution for (A, B, Q, R)
  std::vector<int> tracked_outputs;  ///< rows of C whose reference is a parameter; empty: regulate to 0
  Vector u_min, u_max;               ///< nu each (+-inf: unbounded); empty: none
  Vector du_min, du_max;             ///< nu each; empty: no rate bounds (then u_prev is no parameter)
  Vector x_min, x_max;               ///< nx each, on x_1 .. x_N; empty: none
  Vector y_min, y_max;               ///< ny each, on y_1 .. y_N; empty: none
  bool soft_states = false, soft_outputs = false;  ///< relax state / output bounds with the slack
  double soft_quadratic_weight = 1e4;              ///< rho_2 > 0
  double soft_linear_weight = 1e3;                 ///< rho_1 >= 0
  std::vector<int> move_blocks;                    ///< block lengths summing to horizon; empty: all ones
  /// "none", or "lqr": x_N in the maximal output-admissible set of the LQR loop (terminal_set.hpp),
  /// which makes the MPC recursively feasible on the nominal model.
  std::string terminal_set = "none";
  /// "none", "input" or "output": the disturbance model of offset-free tracking (disturbance.hpp);
  /// its estimate d is a parameter.
  std::string disturbance = "none";
  /// Region of interest of the parameters. Empty vectors take defaults: states from x_min/x_max and
  /// the state rows of y_min/y_max where an output is a single state (else unbounded), u_prev from
  /// u_min/u_max, r from the bounds of the tracked outputs, d within a quarter of the half-range of
  /// the inputs ("input") or outputs ("output") it acts on, about zero (unbounded where that is).
  Vector x_lb, x_ub, u_prev_lb, u_prev_ub, r_lb, r_ub, d_lb, d_ub;
  std::vector<std::string> state_names, input_names, output_names;  ///< optional, for parameter names

  Index nx() const { return model.nx(); }
  Index nu() const { return model.nu(); }
  Index ny() const { return model.ny(); }
  /// Throws empc::Error naming the field and reason (sizes, definiteness, min > max, blocks, N).
  void validate() const;
};

/// Where each part of theta lives.
struct ParameterLayout {
  Index x_offset = 0, nx = 0;
  Index u_prev_offset = -1, nu_prev = 0;  ///< -1 when u_prev is not a parameter
  Index r_offset = -1, nr = 0;            ///< -1 when nothing is tracked
  Index d_offset = -1, nd = 0;            ///< -1 without a disturbance model
  Index size() const { return nx + nu_prev + nr + nd; }
};

struct CondensedMpc {
  ParametricQp qp;
  ParameterLayout layout;
  Index nu = 0;                  ///< z.head(nu) is u_0
  Index n_blocks = 0;            ///< number of input blocks
  bool has_slack = false;        ///< z(n-1) is eps
  Matrix Mx, Mu;                 ///< x_ref = Mx r, u_ref = Mu r (nx x nr, nu x nr)
  DisturbanceModel disturbance;  ///< kind "none": no d
  Matrix Mxd, Mud;               ///< the disturbance's part of the target: x_ref += Mxd d, u_ref += Mud d
  Matrix P;                      ///< terminal weight used
  Index terminal_set_rows = 0;   ///< rows of the terminal set on x_N (0: none)
  int terminal_set_steps = -1;   ///< t* of the terminal set (-1: none)
  /// theta from its parts (sizes checked for the parts that are parameters; a part that is no
  /// parameter, e.g. u_prev without rate bounds, is ignored and may be empty).
  Vector parameter(const Vector& x, const Vector& u_prev, const Vector& r, const Vector& d = {}) const;
};

/// Steady state (x_ref, u_ref) = (Mx r, Mu r) with (A - I) x + B u = 0 and C_t x + D_t u = r for
/// the tracked output rows (least-norm solution; throws if no exact solution exists for all r).
void tracking_target(const model::DiscreteLti& sys, const std::vector<int>& tracked, Matrix& Mx, Matrix& Mu);

/// The disturbance's part of the steady state: [A - I, B; C_t, D_t] [Mxd; Mud] = [-Bd; -Cd_t] (least
/// norm; throws if the inputs cannot cancel some disturbance at the tracked outputs).
void disturbance_target(const model::DiscreteLti& sys, const std::vector<int>& tracked, const DisturbanceModel& dm,
                        Matrix& Mxd, Matrix& Mud);

/// Condenses the MPC problem into a parametric QP (validates first).
CondensedMpc condense(const MpcProblem& problem);

/// Benchmark FJ-N (shared/benchmarks/flexible-joint.md): the paper's Eq. 7 discretised by ZOH with
/// `dt`, Q = diag(10, 1, 1, 1), R = 1, P from the DARE (left empty), theta tracked, |u| <= 1.65,
/// |du| <= 1.2, |theta| <= 0.87, |alpha| <= 0.61 (output bounds, hard), names set so that the
/// parameters read [theta, alpha, dtheta, dalpha, u_prev, r].
MpcProblem flexible_joint_benchmark(int horizon, double dt = 0.02);

}  // namespace empc::mpc
