#include "empc/sim/disturbance_observer.hpp"

#include <fmt/format.h>

#include <utility>

#include "empc/core/error.hpp"

namespace empc::sim {

DisturbanceObserver::DisturbanceObserver(mpc::AugmentedObserver model) : m_(std::move(model)) {
  m_.validate();
  z_ = Vector::Zero(m_.nx + m_.nd);
  pred_ = z_;
  y_ = Vector::Zero(m_.C.rows());
}

void DisturbanceObserver::update(const Vector& x_meas, const Vector& u_prev) {
  if (x_meas.size() < m_.nx)
    throw Error(
        fmt::format("DisturbanceObserver: the measurement has {} entries, the model {} states", x_meas.size(), m_.nx));
  if (!started_) {
    z_.head(m_.nx) = x_meas.head(m_.nx);
    z_.tail(m_.nd).setZero();
    started_ = true;
    return;
  }
  if (u_prev.size() != m_.B.cols())
    throw Error(
        fmt::format("DisturbanceObserver: u_prev has {} entries, the model {} inputs", u_prev.size(), m_.B.cols()));
  pred_.noalias() = m_.A * z_;
  pred_.noalias() += m_.B * u_prev;
  y_.noalias() = m_.C.leftCols(m_.nx) * x_meas.head(m_.nx);  // what is measured: C x of the sensor's state
  y_.noalias() -= m_.C * pred_;
  z_ = pred_;
  z_.noalias() += m_.L * y_;
}

void DisturbanceObserver::set_estimate(const Vector& x_hat, const Vector& d_hat) {
  check_size(x_hat, m_.nx, "DisturbanceObserver: x_hat");
  check_size(d_hat, m_.nd, "DisturbanceObserver: d_hat");
  z_.head(m_.nx) = x_hat;
  z_.tail(m_.nd) = d_hat;
  started_ = true;
}

}  // namespace empc::sim
