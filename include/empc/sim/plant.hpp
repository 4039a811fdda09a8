#pragma once
// Plants for closed-loop simulation: the discrete linear model and the continuous nonlinear
// flexible joint (with optional hub friction) integrated by fixed-step RK4 under zero-order-hold
// input, and a constant disturbance added to any plant's input.
#include <memory>

#include "empc/model/flexible_joint.hpp"
#include "empc/model/lti.hpp"

namespace empc::sim {

class Plant {
public:
  virtual ~Plant() = default;
  virtual void reset(const Vector& x0) = 0;
  /// Advances the true state by one control period `dt` with the input held constant.
  virtual void step(const Vector& u, double dt) = 0;
  virtual const Vector& state() const = 0;
  virtual Index nx() const = 0;
  virtual Index nu() const = 0;
};

/// x+ = A x + B u; step() requires dt equal to the model's dt.
class LinearPlant final : public Plant {
public:
  explicit LinearPlant(model::DiscreteLti sys);
  void reset(const Vector& x0) override;
  void step(const Vector& u, double dt) override;
  const Vector& state() const override { return x_; }
  Index nx() const override { return sys_.nx(); }
  Index nu() const override { return sys_.nu(); }

private:
  model::DiscreteLti sys_;
  Vector x_, next_;
};

/// The flexible joint with the nonlinear spring M(alpha) (Eq. 1-3 in Eq. 5), RK4 with a fixed
/// internal step of at most `max_step` (default 1 ms; dt is split into equal substeps), with the hub
/// friction `friction` (default none).
class NonlinearFlexibleJointPlant final : public Plant {
public:
  NonlinearFlexibleJointPlant(model::FlexibleJointParameters params, model::SpringGeometry spring,
                              double max_step = 1e-3, model::HubFriction friction = {});
  void reset(const Vector& x0) override;
  void step(const Vector& u, double dt) override;
  const Vector& state() const override { return x_; }
  Index nx() const override { return 4; }
  Index nu() const override { return 1; }

private:
  model::FlexibleJointParameters params_;
  model::SpringGeometry spring_;
  double max_step_;
  model::HubFriction friction_;
  Vector x_;
};

/// `plant` driven by gain u + d: a constant input disturbance d (a load or an actuator offset) and an
/// actuator gain (1: as modelled) the controller does not know of.
class InputDisturbedPlant final : public Plant {
public:
  InputDisturbedPlant(std::unique_ptr<Plant> plant, Vector d, double gain = 1.0);
  void reset(const Vector& x0) override { plant_->reset(x0); }
  void step(const Vector& u, double dt) override;
  const Vector& state() const override { return plant_->state(); }
  Index nx() const override { return plant_->nx(); }
  Index nu() const override { return plant_->nu(); }
  const Vector& disturbance() const { return d_; }

private:
  std::unique_ptr<Plant> plant_;
  Vector d_, ud_;
  double gain_ = 1.0;
};

}  // namespace empc::sim
