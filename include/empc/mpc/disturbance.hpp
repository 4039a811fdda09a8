#pragma once
// Offset-free MPC: the disturbance model, its detectability, and the observer of the augmented state
// (Pannocchia and Rawlings 2003; Maeder, Borrelli and Morari 2009; docs/mpc.md, "Offset-free tracking").
//
// The prediction model is augmented by a constant disturbance d (nd entries):
//   x+ = A x + B u + Bd d,   d+ = d,   y = C x + D u + Cd d.
//   "input":  d acts on the inputs, Bd = B, Cd = D (nd = nu): a load, an actuator offset, friction;
//   "output": d adds to the outputs, Bd = 0, Cd = I (nd = ny): a model error seen at the outputs.
// The observer estimates z = [x; d] from the measured outputs y_m = C x (+ Cd d), the rows of the
// model's C (or, with measure = "states", from every state the sensor gives: y_m = x), with the
// steady-state Kalman gain of the augmented model; the MPC takes d_hat as a parameter and steers to
// the steady state that cancels it.
#include <string>

#include "empc/model/lti.hpp"

namespace empc::mpc {

struct DisturbanceModel {
  std::string kind = "none";  ///< "none" | "input" | "output"
  Matrix Bd;                  ///< nx x nd
  Matrix Cd;                  ///< ny x nd
  Index size() const { return Bd.cols(); }
};

/// The disturbance model `kind` of `sys`; throws empc::Error for an unknown kind.
DisturbanceModel disturbance_model(const model::DiscreteLti& sys, const std::string& kind);

/// The conditions of offset-free estimation: the augmented pair ([A, Bd; 0, I], [C, Cd]) is
/// detectable iff (A, C) is detectable and rank [A - I, Bd; C, Cd] = nx + nd (Pannocchia and
/// Rawlings 2003, Lemma 1). Offset-free tracking of every tracked output under every constant
/// disturbance needs nd = ny as well (Maeder et al. 2009); with nd < ny it holds for the disturbances
/// the model describes.
struct DisturbanceCheck {
  Index rank = 0;                ///< rank [A - I, Bd; C, Cd]
  Index required = 0;            ///< nx + nd
  bool pair_detectable = false;  ///< (A, C) detectable
  bool detectable = false;       ///< both conditions
  Index nd = 0, ny = 0;
  std::string message;  ///< why not, or "" when detectable
};
/// `measure`: "outputs" (C, Cd of the model) or "states" (C = I, Cd = 0: the whole state measured;
/// input disturbances only).
DisturbanceCheck check_disturbance_model(const model::DiscreteLti& sys, const DisturbanceModel& dm,
                                         const std::string& measure = "outputs");

struct ObserverSettings {
  /// Kalman covariances: process noise on the states and on the disturbance, measurement noise
  /// (each times the identity); their ratios set how fast d_hat follows a change.
  double state_noise = 1e-6;
  double disturbance_noise = 1e-4;
  double measurement_noise = 1e-6;
  /// What the observer measures: "outputs" (y_m = C x + Cd d from the sensor's state) or "states"
  /// (y_m = x: every state the sensor gives, e.g. the flexible joint's encoder angles and observed
  /// velocities; an input disturbance model only).
  std::string measure = "outputs";
  void validate() const;  ///< throws empc::Error naming the setting
};

/// The augmented model and the observer's gain: z = [x; d], z+ = A z + B u, y_m = C z, with the
/// correction z_k|k = z_k|k-1 + L (y_m,k - C z_k|k-1) (the filtered form: the estimate uses the
/// measurement of its own sample).
struct AugmentedObserver {
  Matrix A, B, C, L;
  Index nx = 0, nd = 0;
  bool empty() const { return nd == 0; }
  /// Throws empc::Error when the sizes disagree or an entry is not finite.
  void validate() const;
  /// Spectral radius of (I - L C) A, the estimation error's dynamics (< 1: the estimate converges).
  double error_radius() const;
};

/// Designs the observer of `sys` with `dm` (throws empc::Error with the check's message when the
/// augmented model is not detectable).
AugmentedObserver design_observer(const model::DiscreteLti& sys, const DisturbanceModel& dm,
                                  const ObserverSettings& settings = {});

}  // namespace empc::mpc
