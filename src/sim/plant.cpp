#include "empc/sim/plant.hpp"

#include <fmt/format.h>

#include <cmath>
#include <utility>

#include "empc/core/error.hpp"

namespace empc::sim {

// ---------------------------------------------------------------------------------------------
// LinearPlant

LinearPlant::LinearPlant(model::DiscreteLti sys) : sys_(std::move(sys)) {
  const Index nx = sys_.A.rows();
  require(nx > 0, "LinearPlant: the model has no states");
  check_shape(sys_.A, nx, nx, "LinearPlant: A");
  require(sys_.B.rows() == nx && sys_.B.cols() > 0,
          fmt::format("LinearPlant: B: expected {} rows and at least one column, got {}x{}", nx, sys_.B.rows(),
                      sys_.B.cols()));
  require(std::isfinite(sys_.dt) && sys_.dt > 0.0,
          fmt::format("LinearPlant: dt must be positive and finite, got {}", sys_.dt));
  check_finite(sys_.A, "LinearPlant: A");
  check_finite(sys_.B, "LinearPlant: B");
  x_ = Vector::Zero(nx);
  next_ = Vector::Zero(nx);
}

void LinearPlant::reset(const Vector& x0) {
  check_size(x0, sys_.nx(), "LinearPlant::reset: x0");
  check_finite(x0, "LinearPlant::reset: x0");
  x_ = x0;
}

void LinearPlant::step(const Vector& u, double dt) {
  check_size(u, sys_.nu(), "LinearPlant::step: u");
  if (!(std::abs(dt - sys_.dt) <= 1e-12 * std::abs(dt)))
    throw Error(fmt::format("LinearPlant::step: dt = {} differs from the model's sampling time {}", dt, sys_.dt));
  next_.noalias() = sys_.A * x_;
  next_.noalias() += sys_.B * u;
  x_.swap(next_);
}

// ---------------------------------------------------------------------------------------------
// NonlinearFlexibleJointPlant

NonlinearFlexibleJointPlant::NonlinearFlexibleJointPlant(model::FlexibleJointParameters params,
                                                         model::SpringGeometry spring, double max_step,
                                                         model::HubFriction friction)
    : params_(params), spring_(spring), max_step_(max_step), friction_(friction), x_(Vector::Zero(4)) {
  params_.validate();
  spring_.validate();
  friction_.validate();
  require(std::isfinite(max_step) && max_step > 0.0,
          fmt::format("NonlinearFlexibleJointPlant: max_step must be positive and finite, got {}", max_step));
}

void NonlinearFlexibleJointPlant::reset(const Vector& x0) {
  check_size(x0, 4, "NonlinearFlexibleJointPlant::reset: x0");
  check_finite(x0, "NonlinearFlexibleJointPlant::reset: x0");
  x_ = x0;
}

void NonlinearFlexibleJointPlant::step(const Vector& u, double dt) {
  check_size(u, 1, "NonlinearFlexibleJointPlant::step: u");
  if (!(std::isfinite(dt) && dt > 0.0))  // the message is only formatted on failure: step() allocates nothing
    throw Error(fmt::format("NonlinearFlexibleJointPlant::step: dt must be positive and finite, got {}", dt));
  require(std::isfinite(u[0]), "NonlinearFlexibleJointPlant::step: u is not finite");
  // Equal substeps no longer than max_step; the 1e-9 keeps dt = k * max_step (up to rounding) at k.
  const double ratio = std::ceil(dt / max_step_ - 1e-9);
  const long k = ratio < 1.0 ? 1L : static_cast<long>(ratio);
  const double h = dt / static_cast<double>(k);
  const double uk = u[0];  // zero-order hold over the whole period
  Eigen::Vector4d x = x_;
  for (long i = 0; i < k; ++i) {
    const Eigen::Vector4d k1 = model::flexible_joint_rhs(params_, spring_, friction_, x, uk);
    const Eigen::Vector4d k2 = model::flexible_joint_rhs(params_, spring_, friction_, x + 0.5 * h * k1, uk);
    const Eigen::Vector4d k3 = model::flexible_joint_rhs(params_, spring_, friction_, x + 0.5 * h * k2, uk);
    const Eigen::Vector4d k4 = model::flexible_joint_rhs(params_, spring_, friction_, x + h * k3, uk);
    x += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  x_ = x;
}

// ---------------------------------------------------------------------------------------------
// InputDisturbedPlant

InputDisturbedPlant::InputDisturbedPlant(std::unique_ptr<Plant> plant, Vector d, double gain)
    : plant_(std::move(plant)), d_(std::move(d)), gain_(gain) {
  require(std::isfinite(gain) && gain != 0.0,
          fmt::format("InputDisturbedPlant: gain must be finite and non-zero, got {}", gain));
  require(plant_ != nullptr, "InputDisturbedPlant: no plant");
  check_size(d_, plant_->nu(), "InputDisturbedPlant: d");
  check_finite(d_, "InputDisturbedPlant: d");
  ud_ = Vector::Zero(plant_->nu());
}

void InputDisturbedPlant::step(const Vector& u, double dt) {
  check_size(u, plant_->nu(), "InputDisturbedPlant::step: u");
  ud_ = gain_ * u;
  ud_ += d_;
  plant_->step(ud_, dt);
}

}  // namespace empc::sim
