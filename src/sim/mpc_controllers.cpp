#include "empc/sim/mpc_controllers.hpp"

#include <fmt/format.h>

#include "empc/core/error.hpp"

namespace empc::sim {

void fill_parameter(const mpc::ParameterLayout& layout, const Eigen::Ref<const Vector>& x, const Vector& u_prev,
                    const Vector& r, Vector& theta, const Vector* d) {
  theta.segment(layout.x_offset, layout.nx) = x.head(layout.nx);
  if (layout.u_prev_offset >= 0) theta.segment(layout.u_prev_offset, layout.nu_prev) = u_prev.head(layout.nu_prev);
  if (layout.r_offset >= 0) theta.segment(layout.r_offset, layout.nr) = r.head(layout.nr);
  if (layout.d_offset >= 0) {
    if (d)
      theta.segment(layout.d_offset, layout.nd) = d->head(layout.nd);
    else
      theta.segment(layout.d_offset, layout.nd).setZero();
  }
}

namespace {

// The observer for `layout` (throws when its sizes do not match).
DisturbanceObserver make_observer(const mpc::ParameterLayout& layout, Index nu, const mpc::AugmentedObserver& o,
                                  const char* who) {
  require(layout.nd > 0, fmt::format("{}: the problem has no disturbance model to observe", who));
  require(o.nx == layout.nx && o.nd == layout.nd && o.B.cols() == nu,
          fmt::format("{}: the observer has {} states, {} disturbances and {} inputs; the problem {}, {} and {}", who,
                      o.nx, o.nd, o.B.cols(), layout.nx, layout.nd, nu));
  return DisturbanceObserver(o);
}

// theta from the controller's inputs, through the observer when there is one.
void observed_parameter(const mpc::ParameterLayout& layout, std::optional<DisturbanceObserver>& observer,
                        const Vector& x, const Vector& u_prev, const Vector& r, Vector& d, Vector& theta,
                        const char* who) {
  if (layout.nd == 0) {
    fill_parameter(layout, x, u_prev, r, theta);
    return;
  }
  if (!observer)
    throw Error(fmt::format("{}: the problem has a disturbance model, but no observer was set (set_observer)", who));
  observer->update(x, u_prev);
  d = observer->d_hat();
  fill_parameter(layout, observer->estimate().head(layout.nx), u_prev, r, theta, &d);
}

}  // namespace

void hold_input(const Vector& u_prev, const Vector& u_min, const Vector& u_max, Vector& u) {
  u = u_prev;
  if (u_min.size() == u.size()) u = u.cwiseMax(u_min);
  if (u_max.size() == u.size()) u = u.cwiseMin(u_max);
}

OnlineMpcController::OnlineMpcController(mpc::CondensedMpc problem, Vector u_min, Vector u_max,
                                         const qp::QpSettings& settings)
    : cm_(std::move(problem)),
      solver_(cm_.qp.H, cm_.qp.A, settings),
      u_min_(std::move(u_min)),
      u_max_(std::move(u_max)) {
  theta_.resize(cm_.layout.size());
  f_.resize(cm_.qp.n());
  b_.resize(cm_.qp.m());
  warm_.reserve(static_cast<std::size_t>(cm_.qp.m()));
}

void OnlineMpcController::observe(const Vector& x, const Vector& u_prev) {
  if (!observer_) return;
  observer_->update(x, u_prev);
  d_ = observer_->d_hat();
}

void OnlineMpcController::set_observer(const mpc::AugmentedObserver& observer) {
  observer_.emplace(make_observer(cm_.layout, cm_.nu, observer, "OnlineMpcController"));
  d_ = Vector::Zero(cm_.layout.nd);
}

ControlStatus OnlineMpcController::compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) {
  observed_parameter(cm_.layout, observer_, x, u_prev, r, d_, theta_, "OnlineMpcController");
  f_.noalias() = cm_.qp.F * theta_;
  f_ += cm_.qp.f;
  b_.noalias() = cm_.qp.B * theta_;
  b_ += cm_.qp.b;
  const qp::QpStatus st = solver_.solve(f_, b_, result_, warm_);
  if (st == qp::QpStatus::optimal) {
    u = result_.z.head(cm_.nu);
    warm_.assign(result_.active_set.begin(), result_.active_set.end());
    return ControlStatus::ok;
  }
  warm_.clear();
  hold_input(u_prev, u_min_, u_max_, u);
  return st == qp::QpStatus::infeasible ? ControlStatus::infeasible : ControlStatus::failed;
}

ExplicitMpcController::ExplicitMpcController(explicit_::ExplicitController law, mpc::ParameterLayout layout,
                                             Vector u_min, Vector u_max)
    : law_(std::move(law)), layout_(layout), u_min_(std::move(u_min)), u_max_(std::move(u_max)) {
  require(layout_.size() == law_.n_parameter(),
          "ExplicitMpcController: the layout does not match the law's parameters");
  theta_.resize(layout_.size());
}

void ExplicitMpcController::observe(const Vector& x, const Vector& u_prev) {
  if (!observer_) return;
  observer_->update(x, u_prev);
  d_ = observer_->d_hat();
}

void ExplicitMpcController::set_observer(const mpc::AugmentedObserver& observer) {
  observer_.emplace(make_observer(layout_, law_.n_output(), observer, "ExplicitMpcController"));
  d_ = Vector::Zero(layout_.nd);
}

ControlStatus ExplicitMpcController::compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) {
  observed_parameter(layout_, observer_, x, u_prev, r, d_, theta_, "ExplicitMpcController");
  if (u.size() != law_.n_output()) u.resize(law_.n_output());
  const explicit_::EvalStatus st = how_ == PointLocation::walk ? law_.evaluate_walk(theta_.data(), u.data(), region_)
                                                               : law_.evaluate(theta_.data(), u.data());
  if (st == explicit_::EvalStatus::found) return ControlStatus::ok;  // (outside: the walk's region is -1)
  hold_input(u_prev, u_min_, u_max_, u);
  return ControlStatus::infeasible;
}

}  // namespace empc::sim
