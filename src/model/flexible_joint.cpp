#include "empc/model/flexible_joint.hpp"

#include <fmt/format.h>

#include <cmath>
#include <string>

#include "empc/core/error.hpp"

namespace empc::model {

namespace {

void require_finite(double value, const char* name) {
  if (!std::isfinite(value)) throw Error(fmt::format("{}: expected a finite number, got {}", name, value));
}

void require_positive(double value, const char* name) {
  require_finite(value, name);
  if (value <= 0.0) throw Error(fmt::format("{}: expected a positive value, got {}", name, value));
}

void require_nonnegative(double value, const char* name) {
  require_finite(value, name);
  if (value < 0.0) throw Error(fmt::format("{}: expected a nonnegative value, got {}", name, value));
}

// Hub torque tau = tau_u * u - tau_dtheta * dtheta (Eq. 6 when the motor model is on, else tau = gain * u).
struct TorqueModel {
  double tau_u, tau_dtheta;
};

TorqueModel torque_model(const FlexibleJointParameters& p) {
  if (!p.motor_model) return {p.torque_gain, 0.0};
  const MotorGains g = motor_gains(p);
  return {g.gain_u, g.gain_dtheta};
}

// Accelerations from the generalised forces f_theta (on theta) and f_alpha (on alpha) of Eq. 5,
// with the mass matrix [[J_hub + J_arm, J_arm], [J_arm, J_arm]] inverted in closed form:
// det = J_hub J_arm, inverse = [[1/J_hub, -1/J_hub], [-1/J_hub, 1/J_hub + 1/J_arm]].
Eigen::Vector2d accelerations(const FlexibleJointParameters& p, double f_theta, double f_alpha) {
  const double inv_hub = 1.0 / p.J_hub, inv_arm = 1.0 / p.J_arm;
  return {inv_hub * (f_theta - f_alpha), -inv_hub * f_theta + (inv_hub + inv_arm) * f_alpha};
}

struct SpringState {
  double L1x, L1y, L1, L2x, L2y, L2;
};

SpringState spring_state(const SpringGeometry& g, double alpha) {
  SpringState s{};
  const double s_a = std::sin(alpha), c_a = std::cos(alpha);
  s.L1x = g.r - g.R * s_a;
  s.L1y = g.R * c_a - g.d;
  s.L2x = g.r + g.R * s_a;
  s.L2y = g.R * c_a - g.d;
  s.L1 = std::hypot(s.L1x, s.L1y);
  s.L2 = std::hypot(s.L2x, s.L2y);
  return s;
}

// dM/dalpha(0) = 2 R (c1 K_L + c2 F_r) / D^{3/2} (Eq. 4 with the corrected D = r^2 + (R - d)^2 = L1(0)^2).
struct Eq4Terms {
  double D, sqrt_D, c1, c2;
};

Eq4Terms eq4_terms(const SpringGeometry& g) {
  Eq4Terms t{};
  t.D = g.r * g.r + (g.R - g.d) * (g.R - g.d);
  t.sqrt_D = std::sqrt(t.D);
  t.c1 = g.R * g.r * g.r * g.L - g.d * t.D * g.L + g.d * t.D * t.sqrt_D;
  t.c2 = t.D * g.d - g.R * g.r * g.r;
  return t;
}

}  // namespace

void FlexibleJointParameters::validate() const {
  require_positive(J_hub, "J_hub");
  require_positive(J_arm, "J_arm");
  require_positive(K_s, "K_s");
  require_nonnegative(B_eq, "B_eq");
  if (!motor_model) {
    require_finite(torque_gain, "torque_gain");
    if (torque_gain == 0.0) throw Error("torque_gain: expected a nonzero gain, got 0");
    return;
  }
  require_positive(K_t, "K_t");
  require_positive(K_m, "K_m");
  require_positive(K_g, "K_g");
  require_positive(R_m, "R_m");
  require_positive(eta_g, "eta_g");
  require_positive(eta_m, "eta_m");
  if (eta_g > 1.0) throw Error(fmt::format("eta_g: expected an efficiency in (0, 1], got {}", eta_g));
  if (eta_m > 1.0) throw Error(fmt::format("eta_m: expected an efficiency in (0, 1], got {}", eta_m));
}

MotorGains motor_gains(const FlexibleJointParameters& p) {
  const double common = p.eta_m * p.eta_g * p.K_t * p.K_g / p.R_m;
  return {common, common * p.K_m * p.K_g};
}

LtiSystem flexible_joint(const FlexibleJointParameters& p) {
  p.validate();
  const TorqueModel tm = torque_model(p);
  // Generalised forces: f_theta = tau_u u - (B_eq + tau_dtheta) dtheta, f_alpha = -K_s alpha.
  // Each column of [A | B] is the acceleration produced by a unit change of one variable.
  const double damping = p.B_eq + tm.tau_dtheta;
  const Eigen::Vector2d from_alpha = accelerations(p, 0.0, -p.K_s);
  const Eigen::Vector2d from_dtheta = accelerations(p, -damping, 0.0);
  const Eigen::Vector2d from_u = accelerations(p, tm.tau_u, 0.0);
  Matrix A = Matrix::Zero(4, 4), B = Matrix::Zero(4, 1), C = Matrix::Zero(2, 4);
  A(0, 2) = 1.0;
  A(1, 3) = 1.0;
  A.block(2, 1, 2, 1) = from_alpha;
  A.block(2, 2, 2, 1) = from_dtheta;
  B.block(2, 0, 2, 1) = from_u;
  C(0, 0) = 1.0;
  C(1, 1) = 1.0;
  return LtiSystem(std::move(A), std::move(B), std::move(C), Matrix::Zero(2, 1));
}

LtiSystem flexible_joint_paper_eq7() {
  Matrix A(4, 4), B(4, 1), C(2, 4);
  A << 0, 0, 1, 0,              //
      0, 0, 0, 1,               //
      0, 982.8149, -1.7517, 0,  //
      0, -2163.85, 1.7518, 0;
  B << 0, 0, 437.9316, -437.9316;
  C << 1, 0, 0, 0,  //
      0, 1, 0, 0;
  return LtiSystem(std::move(A), std::move(B), std::move(C), Matrix::Zero(2, 1));
}

void SpringGeometry::validate() const {
  require_positive(r, "SpringGeometry.r");
  require_positive(R, "SpringGeometry.R");
  require_nonnegative(d, "SpringGeometry.d");
  require_positive(L, "SpringGeometry.L");
  require_positive(K_L, "SpringGeometry.K_L");
  require_nonnegative(F_r, "SpringGeometry.F_r");
  // A spring length L1 or L2 vanishes for some alpha exactly when the anchor (r, d) lies on the circle
  // of radius R that the attachment point travels; then Eq. 2 divides by zero.
  const double gap = std::abs(r * r + d * d - R * R);
  if (gap <= 1e-9 * (r * r + d * d + R * R))
    throw Error(fmt::format("SpringGeometry: r^2 + d^2 = R^2 ({}, {}, {}): a spring length reaches zero", r, d, R));
}

SpringGeometry default_spring_geometry(double K_s) {
  require_positive(K_s, "K_s");
  // Rig dimensions (see docs/model.md): springs anchored 8 cm either side of the arm axis, 4 cm out from
  // the joint, attached to the arm 5 cm from the joint; 5 cm free length, 2 N initial coil tension.
  SpringGeometry g{0.08, 0.05, 0.04, 0.05, 1.0, 2.0};
  // dM/dalpha(0) = 2R (c1 K_L + c2 F_r) / D^{3/2} is affine in K_L (c1, c2, D do not depend on K_L): solve it.
  const Eq4Terms t = eq4_terms(g);
  g.K_L = (K_s * t.D * t.sqrt_D / (2.0 * g.R) - t.c2 * g.F_r) / t.c1;
  if (!(g.K_L > 0.0))
    throw Error(fmt::format("K_s: {} is too small for the default spring geometry (needs K_L = {} <= 0)", K_s, g.K_L));
  g.validate();
  return g;
}

double spring_torque(const SpringGeometry& g, double alpha) {
  g.validate();
  require_finite(alpha, "alpha");
  const SpringState s = spring_state(g, alpha);
  // Eq. 2: tensions along each spring, and their components.
  const double F1 = g.K_L * (s.L1 - g.L) + g.F_r, F2 = g.K_L * (s.L2 - g.L) + g.F_r;
  const double F1x = F1 * s.L1x / s.L1, F1y = F1 * s.L1y / s.L1;
  const double F2x = F2 * s.L2x / s.L2, F2y = F2 * s.L2y / s.L2;
  // Eq. 3. It equals F1 dL1/dalpha + F2 dL2/dalpha = dV/dalpha (V the springs' potential energy), so it is
  // the restoring torque along +alpha that enters the arm equation with a plus sign.
  return g.R * std::cos(alpha) * (F2x - F1x) - g.R * std::sin(alpha) * (F2y + F1y);
}

double spring_stiffness_numeric(const SpringGeometry& g, double alpha, double h) {
  require_positive(h, "h");
  return (spring_torque(g, alpha + h) - spring_torque(g, alpha - h)) / (2.0 * h);
}

double spring_stiffness_eq4(const SpringGeometry& g) {
  g.validate();
  // Eq. 4 with the corrected D = r^2 + (R - d)^2 = L1(0)^2 (the paper prints D = r^2 - (R - r)^2).
  const Eq4Terms t = eq4_terms(g);
  return 2.0 * g.R * (t.c1 * g.K_L + t.c2 * g.F_r) / (t.D * t.sqrt_D);
}

double HubFriction::torque(double dtheta) const { return coulomb * std::tanh(dtheta / velocity) + viscous * dtheta; }

void HubFriction::validate() const {
  if (!(std::isfinite(coulomb) && coulomb >= 0))
    throw Error(fmt::format("friction.coulomb: must be non-negative and finite, got {}", coulomb));
  if (!(std::isfinite(viscous) && viscous >= 0))
    throw Error(fmt::format("friction.viscous: must be non-negative and finite, got {}", viscous));
  if (!(std::isfinite(velocity) && velocity > 0))
    throw Error(fmt::format("friction.velocity: must be positive and finite, got {}", velocity));
}

Eigen::Vector4d flexible_joint_rhs(const FlexibleJointParameters& p, const SpringGeometry& g,
                                   const HubFriction& friction, const Eigen::Vector4d& x, double u) {
  Eigen::Vector4d dx = flexible_joint_rhs(p, g, x, u);
  if (friction.none()) return dx;
  // The friction torque enters the hub's equation beside tau; its share of each acceleration is that of
  // a hub torque.
  const Eigen::Vector2d acc = accelerations(p, -friction.torque(x(2)), 0.0);
  dx(2) += acc(0);
  dx(3) += acc(1);
  return dx;
}

Eigen::Vector4d flexible_joint_rhs(const FlexibleJointParameters& p, const SpringGeometry& g, const Eigen::Vector4d& x,
                                   double u) {
  p.validate();
  if (!x.allFinite()) check_finite(Matrix(x), "x");  // converted only on failure: the RK4 path allocates nothing
  require_finite(u, "u");
  const TorqueModel tm = torque_model(p);
  const double dtheta = x(2);
  const double f_theta = tm.tau_u * u - (p.B_eq + tm.tau_dtheta) * dtheta;
  const double f_alpha = -spring_torque(g, x(1));
  const Eigen::Vector2d acc = accelerations(p, f_theta, f_alpha);
  return {x(2), x(3), acc(0), acc(1)};
}

}  // namespace empc::model
