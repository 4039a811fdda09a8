#include "empc/model/flexible_joint.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "empc/core/error.hpp"

namespace empc::model {
namespace {

// Potential energy of the two springs of Eq. 1-2 (up to a constant): dV/dL_i = K_L (L_i - L) + F_r.
double spring_energy(const SpringGeometry& g, double alpha) {
  const double L1 = std::hypot(g.r - g.R * std::sin(alpha), g.R * std::cos(alpha) - g.d);
  const double L2 = std::hypot(g.r + g.R * std::sin(alpha), g.R * std::cos(alpha) - g.d);
  auto v = [&](double len) { return 0.5 * g.K_L * (len - g.L) * (len - g.L) + g.F_r * len; };
  return v(L1) + v(L2);
}

// Eq. 4 exactly as printed in the paper, D = r^2 - (R - r)^2 (a typo, see docs/model.md).
double eq4_as_printed(const SpringGeometry& g) {
  const double D = g.r * g.r - (g.R - g.r) * (g.R - g.r);
  const double k = g.K_L;
  return 2 * g.R *
         ((g.R * g.r * g.r * g.L - g.d * D * g.L + g.d * std::pow(D, 1.5)) * k + (D * g.d - g.R * g.r * g.r) * g.F_r) /
         std::pow(D, 1.5);
}

std::vector<SpringGeometry> test_geometries() {
  return {
      default_spring_geometry(),
      {0.03, 0.06, 0.02, 0.02, 800.0, 3.0},    // anchors inside the attachment radius
      {0.10, 0.05, 0.05, 0.08, 300.0, 0.0},    // springs horizontal at rest, no pretension
      {0.02, 0.04, 0.09, 0.03, 1500.0, 10.0},  // anchors beyond the attachment point
      {0.05, 0.07, 0.0, 0.04, 250.0, 1.5},     // anchors level with the joint
  };
}

Matrix jacobian_x(const FlexibleJointParameters& p, const SpringGeometry& g, double h) {
  Matrix J(4, 4);
  for (int j = 0; j < 4; ++j) {
    Eigen::Vector4d e = Eigen::Vector4d::Zero();
    e(j) = h;
    J.col(j) = (flexible_joint_rhs(p, g, e, 0.0) - flexible_joint_rhs(p, g, -e, 0.0)) / (2 * h);
  }
  return J;
}

void expect_matrix_near_relative(const Matrix& actual, const Matrix& expected, double rel, double zero_abs) {
  ASSERT_EQ(actual.rows(), expected.rows());
  ASSERT_EQ(actual.cols(), expected.cols());
  for (Index i = 0; i < expected.rows(); ++i)
    for (Index j = 0; j < expected.cols(); ++j) {
      if (expected(i, j) == 0.0)
        EXPECT_LE(std::abs(actual(i, j)), zero_abs) << "entry (" << i << ", " << j << ")";
      else
        EXPECT_LE(std::abs(actual(i, j) - expected(i, j)), rel * std::abs(expected(i, j)))
            << "entry (" << i << ", " << j << "): " << actual(i, j) << " vs " << expected(i, j);
    }
}

}  // namespace

TEST(FlexibleJoint, DefaultsReproducePaperEq7EntryByEntry) {
  const LtiSystem m = flexible_joint();
  const LtiSystem paper = flexible_joint_paper_eq7();
  expect_matrix_near_relative(m.A, paper.A, 1e-3, 1e-12);
  expect_matrix_near_relative(m.B, paper.B, 1e-3, 1e-12);
  EXPECT_EQ(m.C, paper.C);
  EXPECT_EQ(m.D, Matrix::Zero(2, 1));
  EXPECT_EQ(paper.D, Matrix::Zero(2, 1));
  // The benchmark's derivation: A42 = -K_s (1/J_hub + 1/J_arm) computes to about -2164.0 (printed -2163.85).
  const FlexibleJointParameters p;
  EXPECT_DOUBLE_EQ(m.A(3, 1), -p.K_s * (1 / p.J_hub + 1 / p.J_arm));
  EXPECT_DOUBLE_EQ(m.A(2, 1), p.K_s / p.J_hub);
  EXPECT_DOUBLE_EQ(m.A(2, 2), -p.B_eq / p.J_hub);
  EXPECT_DOUBLE_EQ(m.A(3, 2), p.B_eq / p.J_hub);
  EXPECT_DOUBLE_EQ(m.B(2, 0), 1 / p.J_hub);
  EXPECT_NEAR(m.A(3, 1), -2164.0, 0.05);
  EXPECT_GT(std::abs(m.A(3, 1) - (-2163.85)), 0.1);  // the printed value is off by about 7e-5 relative
}

TEST(FlexibleJoint, PaperEq7IsAsPrinted) {
  const LtiSystem paper = flexible_joint_paper_eq7();
  EXPECT_EQ(paper.A(2, 1), 982.8149);
  EXPECT_EQ(paper.A(2, 2), -1.7517);
  EXPECT_EQ(paper.A(3, 1), -2163.85);
  EXPECT_EQ(paper.A(3, 2), 1.7518);
  EXPECT_EQ(paper.B(2, 0), 437.9316);
  EXPECT_EQ(paper.B(3, 0), -437.9316);
  EXPECT_EQ(paper.A(0, 2), 1.0);
  EXPECT_EQ(paper.A(1, 3), 1.0);
  EXPECT_EQ(paper.A.cwiseAbs().sum(), 2 + 982.8149 + 1.7517 + 2163.85 + 1.7518);
}

TEST(FlexibleJoint, SatisfiesTheEulerLagrangeEquations) {
  // For random states, the mass matrix times the accelerations must equal the generalised forces of
  // Eq. 5 (independent of the closed-form inverse used in the model).
  FlexibleJointParameters p;
  p.J_hub = 0.0031;
  p.J_arm = 0.0012;
  p.K_s = 1.7;
  p.B_eq = 0.01;
  p.torque_gain = 0.8;
  const LtiSystem m = flexible_joint(p);
  Eigen::Matrix2d mass;
  mass << p.J_hub + p.J_arm, p.J_arm, p.J_arm, p.J_arm;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::Vector4d x = Eigen::Vector4d::Random();
    const double u = 0.3 * trial - 0.5;
    const Vector dx = m.A * x + m.B * u;
    EXPECT_NEAR(dx(0), x(2), 1e-14);
    EXPECT_NEAR(dx(1), x(3), 1e-14);
    const Eigen::Vector2d forces = mass * dx.tail<2>();
    EXPECT_NEAR(forces(0), p.torque_gain * u - p.B_eq * x(2), 1e-12);
    EXPECT_NEAR(forces(1), -p.K_s * x(1), 1e-12);
  }
}

TEST(FlexibleJoint, MotorModelOfEq6) {
  FlexibleJointParameters p;
  p.J_hub = 0.0021;  // as listed in the paper
  p.motor_model = true;
  const MotorGains g = motor_gains(p);
  EXPECT_NEAR(g.gain_u, 0.69 * 0.9 * 0.0077 * 70 / 2.6, 1e-15);
  EXPECT_NEAR(g.gain_dtheta, 0.69 * 0.9 * 0.0077 * 0.0077 * 70 * 70 / 2.6, 1e-15);
  const LtiSystem m = flexible_joint(p);
  // The benchmark's "voltage-driven" model: input gain 61.3, damping -34.9.
  EXPECT_NEAR(m.B(2, 0), 61.3, 0.05);
  EXPECT_NEAR(m.B(3, 0), -61.3, 0.05);
  EXPECT_NEAR(m.A(2, 2), -34.9, 0.1);
  EXPECT_NEAR(m.A(3, 2), 34.9, 0.1);
  EXPECT_NEAR(m.A(2, 2), -(p.B_eq + g.gain_dtheta) / p.J_hub, 1e-12);
  EXPECT_NEAR(m.B(2, 0), g.gain_u / p.J_hub, 1e-12);
  // The spring terms do not depend on the motor model.
  EXPECT_NEAR(m.A(2, 1), p.K_s / p.J_hub, 1e-9);
  EXPECT_NEAR(m.A(3, 1), -p.K_s * (1 / p.J_hub + 1 / p.J_arm), 1e-9);
}

TEST(FlexibleJoint, ValidatesParameters) {
  auto message = [](FlexibleJointParameters p) -> std::string {
    try {
      flexible_joint(p);
    } catch (const Error& e) {
      return e.what();
    }
    return "no error";
  };
  FlexibleJointParameters p;
  p.J_hub = 0.0;
  EXPECT_EQ(message(p), "J_hub: expected a positive value, got 0");
  p = {};
  p.J_arm = std::nan("");
  EXPECT_NE(message(p).find("J_arm"), std::string::npos);
  p = {};
  p.B_eq = -1;
  EXPECT_NE(message(p).find("B_eq"), std::string::npos);
  p = {};
  p.K_s = -2;
  EXPECT_NE(message(p).find("K_s"), std::string::npos);
  p = {};
  p.torque_gain = 0;
  EXPECT_NE(message(p).find("torque_gain"), std::string::npos);
  p = {};
  p.motor_model = true;
  p.eta_m = 1.5;
  EXPECT_NE(message(p).find("eta_m"), std::string::npos);
  p.eta_m = 0.69;
  p.R_m = 0;
  EXPECT_NE(message(p).find("R_m"), std::string::npos);
  p = {};
  EXPECT_EQ(message(p), "no error");
}

TEST(Spring, TorqueIsTheRestoringTorqueOfTheSpringPotential) {
  // M(alpha) = dV/dalpha: the arm equation J_arm (ddtheta + ddalpha) + M(alpha) = 0 is Lagrange's.
  for (const SpringGeometry& g : test_geometries())
    for (double alpha : {-0.6, -0.2, 0.0, 0.05, 0.3, 0.61}) {
      const double h = 1e-5;
      const double dV = (spring_energy(g, alpha + h) - spring_energy(g, alpha - h)) / (2 * h);
      EXPECT_NEAR(spring_torque(g, alpha), dV, 1e-7 * std::max(1.0, std::abs(dV))) << "alpha " << alpha;
    }
}

TEST(Spring, TorqueIsOddAndRestoringNearZero) {
  const SpringGeometry g = default_spring_geometry();
  EXPECT_NEAR(spring_torque(g, 0.0), 0.0, 1e-14);
  for (double alpha : {1e-4, 0.01, 0.2, 0.5}) {
    EXPECT_NEAR(spring_torque(g, -alpha), -spring_torque(g, alpha), 1e-12);
    EXPECT_GT(spring_torque(g, alpha), 0.0);
  }
  const double K_s = FlexibleJointParameters{}.K_s;
  EXPECT_NEAR(spring_torque(g, 1e-4) / 1e-4, K_s, 1e-6 * K_s);
}

TEST(Spring, ClosedFormStiffnessMatchesCentralDifferences) {
  for (const SpringGeometry& g : test_geometries()) {
    const double numeric = spring_stiffness_numeric(g, 0.0);
    const double closed = spring_stiffness_eq4(g);
    EXPECT_GT(closed, 0.0);
    EXPECT_NEAR(closed, numeric, 1e-6 * std::abs(numeric)) << "r " << g.r << " R " << g.R << " d " << g.d;
  }
}

TEST(Spring, PrintedEq4DiffersFromTheDerivative) {
  // The printed D = r^2 - (R - r)^2 gives a visibly wrong stiffness; D = r^2 + (R - d)^2 is right.
  const SpringGeometry g = default_spring_geometry();
  const double numeric = spring_stiffness_numeric(g, 0.0);
  EXPECT_GT(std::abs(eq4_as_printed(g) - numeric), 0.05 * numeric);
}

TEST(Spring, DefaultGeometryHitsTheRequestedStiffness) {
  for (double K_s : {FlexibleJointParameters{}.K_s, 0.5, 5.0}) {
    const SpringGeometry g = default_spring_geometry(K_s);
    EXPECT_NO_THROW(g.validate());
    EXPECT_NEAR(spring_stiffness_eq4(g), K_s, 1e-12 * K_s);
    EXPECT_NEAR(spring_stiffness_numeric(g, 0.0), K_s, 1e-7 * K_s);
    // Plausible rig: a few centimetres, springs in tension over the whole |alpha| <= 0.61 range.
    for (double len : {g.r, g.R, g.d, g.L}) {
      EXPECT_GT(len, 0.005);
      EXPECT_LT(len, 0.2);
    }
    for (double alpha : {-0.61, 0.0, 0.61}) {
      const double L1 = std::hypot(g.r - g.R * std::sin(alpha), g.R * std::cos(alpha) - g.d);
      EXPECT_GT(g.K_L * (L1 - g.L) + g.F_r, 0.0);
    }
  }
  EXPECT_THROW(default_spring_geometry(0.0), Error);
  EXPECT_THROW(default_spring_geometry(-1.0), Error);
}

TEST(Spring, ValidatesGeometry) {
  SpringGeometry g = default_spring_geometry();
  g.r = -0.01;
  EXPECT_THROW(g.validate(), Error);
  EXPECT_THROW(spring_torque(g, 0.1), Error);
  g = default_spring_geometry();
  g.L = 0.0;
  EXPECT_THROW(g.validate(), Error);
  g = default_spring_geometry();
  g.K_L = std::nan("");
  EXPECT_THROW(g.validate(), Error);
  g = default_spring_geometry();
  g.F_r = -1.0;
  EXPECT_THROW(g.validate(), Error);
  g = {0.03, 0.05, 0.04, 0.02, 100.0, 1.0};  // r^2 + d^2 = R^2: a spring length reaches zero
  EXPECT_THROW(g.validate(), Error);
  EXPECT_THROW(spring_stiffness_numeric(default_spring_geometry(), 0.0, 0.0), Error);
  EXPECT_THROW(spring_torque(default_spring_geometry(), INFINITY), Error);
}

TEST(FlexibleJointRhs, JacobianAtZeroIsTheLinearModel) {
  const SpringGeometry g = default_spring_geometry();
  for (bool motor : {false, true}) {
    FlexibleJointParameters p;
    p.motor_model = motor;
    const LtiSystem lin = flexible_joint(p);
    const Matrix J = jacobian_x(p, g, 1e-6);
    const Eigen::Vector4d zero = Eigen::Vector4d::Zero();
    const Vector Ju = (flexible_joint_rhs(p, g, zero, 1e-6) - flexible_joint_rhs(p, g, zero, -1e-6)) / 2e-6;
    expect_matrix_near_relative(J, lin.A, 1e-6, 1e-9);
    expect_matrix_near_relative(Ju, lin.B, 1e-6, 1e-9);
    EXPECT_EQ(flexible_joint_rhs(p, g, zero, 0.0), zero);
  }
}

TEST(FlexibleJointRhs, ConservesEnergyWithoutDampingAndInput) {
  // B_eq = 0, u = 0: T + V is conserved along the nonlinear motion (RK4, 0.1 ms steps, 1 s).
  FlexibleJointParameters p;
  p.B_eq = 0.0;
  const SpringGeometry g = default_spring_geometry();
  auto energy = [&](const Eigen::Vector4d& x) {
    return 0.5 * p.J_hub * x(2) * x(2) + 0.5 * p.J_arm * (x(2) + x(3)) * (x(2) + x(3)) + spring_energy(g, x(1));
  };
  Eigen::Vector4d x(0.1, 0.5, 0.0, 0.0);
  const double e0 = energy(x), h = 1e-4;
  double max_alpha = 0.0;
  for (int i = 0; i < 10000; ++i) {
    const Eigen::Vector4d k1 = flexible_joint_rhs(p, g, x, 0.0);
    const Eigen::Vector4d k2 = flexible_joint_rhs(p, g, x + 0.5 * h * k1, 0.0);
    const Eigen::Vector4d k3 = flexible_joint_rhs(p, g, x + 0.5 * h * k2, 0.0);
    const Eigen::Vector4d k4 = flexible_joint_rhs(p, g, x + h * k3, 0.0);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    max_alpha = std::max(max_alpha, std::abs(x(1)));
  }
  EXPECT_NEAR(energy(x), e0, 1e-8 * std::abs(e0));
  EXPECT_NEAR(max_alpha, 0.5, 0.01);  // it oscillates with its initial amplitude
  // Total angular momentum (J_hub + J_arm) dtheta + J_arm dalpha is conserved too (no external torque).
  EXPECT_NEAR((p.J_hub + p.J_arm) * x(2) + p.J_arm * x(3), 0.0, 1e-12);
}

TEST(FlexibleJointRhs, MatchesTheLinearModelForSmallDeflections) {
  FlexibleJointParameters p;
  const SpringGeometry g = default_spring_geometry();
  const LtiSystem lin = flexible_joint(p);
  const Eigen::Vector4d x(0.2, 1e-3, 0.5, -0.3);
  const Vector lin_dx = lin.A * x + lin.B * 0.7;
  const Eigen::Vector4d dx = flexible_joint_rhs(p, g, x, 0.7);
  EXPECT_LT((dx - lin_dx).norm(), 1e-5 * lin_dx.norm());
  // Large deflection: the spring softens (secant stiffness below K_s), so |ddalpha| is smaller.
  const Eigen::Vector4d big(0.0, 0.6, 0.0, 0.0);
  const Eigen::Vector4d lin_big = lin.A * big;
  EXPECT_LT(std::abs(flexible_joint_rhs(p, g, big, 0.0)(3)), std::abs(lin_big(3)));
}

}  // namespace empc::model
