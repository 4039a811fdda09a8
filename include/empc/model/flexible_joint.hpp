#pragma once
// The flexible robot joint of the paper (Euler-Lagrange model, Eq. 5; motor model, Eq. 6; the
// nonlinear spring of Eq. 1-4). States x = [theta, alpha, dtheta, dalpha], input u.
#include "empc/model/lti.hpp"

namespace empc::model {

/// Physical parameters of Eq. 5 and Eq. 6. Defaults reproduce the paper's Eq. 7 (unit torque gain,
/// no motor model): J_hub = B_eq / 1.7517.
struct FlexibleJointParameters {
  double J_hub = 0.0022835;  ///< hub inertia [kg m^2]
  double J_arm = 0.0019;     ///< arm inertia [kg m^2]
  double K_s = 2.2443;       ///< torsional stiffness at alpha = 0 [N m / rad]
  double B_eq = 0.004;       ///< viscous damping of the hub [N m s / rad]
  double torque_gain = 1.0;  ///< tau = torque_gain * u when the motor model is off
  bool motor_model = false;  ///< use Eq. 6 (voltage input with back-EMF) instead of torque_gain
  double K_t = 0.0077, K_m = 0.0077, K_g = 70.0, R_m = 2.6, eta_g = 0.9, eta_m = 0.69;  ///< Eq. 6
  void validate() const;  ///< throws empc::Error naming the offending parameter
};

/// Linearised model of Eq. 5 (and Eq. 6 when motor_model), outputs y = [theta, alpha].
LtiSystem flexible_joint(const FlexibleJointParameters& p = {});

/// The matrices of the paper's Eq. 7 exactly as printed.
LtiSystem flexible_joint_paper_eq7();

/// Input gain and back-EMF damping of Eq. 6: tau = gain_u * u - gain_dtheta * dtheta.
struct MotorGains {
  double gain_u, gain_dtheta;
};
MotorGains motor_gains(const FlexibleJointParameters& p);

/// Spring geometry of Eq. 1-3 (Fig. 1c): lengths in metres, K_L in N/m, F_r in N.
struct SpringGeometry {
  double r, R, d, L, K_L, F_r;
  void validate() const;
};

/// Default geometry: a plausible rig geometry whose K_L is chosen so that dM/dalpha(0) = K_s
/// (see docs/model.md).
SpringGeometry default_spring_geometry(double K_s = FlexibleJointParameters{}.K_s);

/// Spring torque M(alpha) of Eq. 1-3. Sign convention: M is the restoring torque's magnitude along
/// +alpha, so that the arm equation reads J_arm (ddtheta + ddalpha) + M(alpha) = 0 and
/// M(alpha) ~ K_s alpha for small alpha.
double spring_torque(const SpringGeometry& g, double alpha);
/// dM/dalpha by central differences.
double spring_stiffness_numeric(const SpringGeometry& g, double alpha, double h = 1e-6);
/// Closed form of Eq. 4: dM/dalpha at alpha = 0, with the corrected D = r^2 + (R - d)^2 (see docs/model.md).
double spring_stiffness_eq4(const SpringGeometry& g);

/// Friction on the motor side (the hub), beyond the model's B_eq: a smooth Coulomb term and a viscous
/// one, tau_f = coulomb tanh(dtheta / velocity) + viscous dtheta [N m], opposing the hub's motion. The
/// tanh makes the Coulomb friction continuous (no stiction): within |dtheta| < velocity it acts as a
/// steep viscous friction.
struct HubFriction {
  double coulomb = 0.0;    ///< [N m]
  double viscous = 0.0;    ///< [N m s / rad]
  double velocity = 0.05;  ///< [rad/s], the tanh's width
  bool none() const { return coulomb == 0.0 && viscous == 0.0; }
  double torque(double dtheta) const;
  void validate() const;  ///< throws empc::Error naming the parameter
};

/// Right-hand side of the nonlinear continuous model (Eq. 5 with M(alpha) in place of K_s alpha):
/// returns dx/dt for state x (4) and input u.
Eigen::Vector4d flexible_joint_rhs(const FlexibleJointParameters& p, const SpringGeometry& g, const Eigen::Vector4d& x,
                                   double u);
/// The same with hub friction.
Eigen::Vector4d flexible_joint_rhs(const FlexibleJointParameters& p, const SpringGeometry& g,
                                   const HubFriction& friction, const Eigen::Vector4d& x, double u);

}  // namespace empc::model
