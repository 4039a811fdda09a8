#pragma once
// The observer of offset-free MPC at run time: the estimate z = [x_hat; d_hat] of the augmented model
// (mpc/disturbance.hpp), one update per control period from the sensor's state and the input applied
// over the last period.
#include "empc/mpc/disturbance.hpp"

namespace empc::sim {

class DisturbanceObserver {
public:
  explicit DisturbanceObserver(mpc::AugmentedObserver model);
  /// Forgets the estimate: the next update starts at [x_meas; 0].
  void reset() { started_ = false; }
  /// One sample. Predicts z from the previous estimate and u_prev (the input applied since), then
  /// corrects it with the measured outputs y_m = C_x x_meas (C_x: the state columns of the
  /// model's C; the sensor's other entries are not used). The first update after reset() takes
  /// x_hat = x_meas and d_hat = 0. Allocates nothing once constructed.
  void update(const Vector& x_meas, const Vector& u_prev);
  /// Sets the estimate (e.g. to resume a run).
  void set_estimate(const Vector& x_hat, const Vector& d_hat);
  auto x_hat() const { return z_.head(m_.nx); }
  auto d_hat() const { return z_.tail(m_.nd); }
  const Vector& estimate() const { return z_; }
  const mpc::AugmentedObserver& model() const { return m_; }

private:
  mpc::AugmentedObserver m_;
  Vector z_, pred_, y_;
  bool started_ = false;
};

}  // namespace empc::sim
