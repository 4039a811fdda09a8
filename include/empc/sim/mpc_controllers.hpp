#pragma once
// MPC controllers for the closed loop: the online QP (solved at every step, warm-started from the
// previous active set) and the explicit law (located in its table). Both build the parameter
// theta = [x, u_prev, r] from the controller inputs in the layout of the condensed problem; for
// offset-free MPC (a layout with d) their observer estimates [x; d] first, and theta = [x_hat,
// u_prev, r, d_hat].
#include <memory>
#include <optional>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/qp/qp_solver.hpp"
#include "empc/sim/controller.hpp"
#include "empc/sim/disturbance_observer.hpp"

namespace empc::sim {

/// Writes theta from (x, u_prev, r) in `layout`; theta must have layout.size() entries. A layout
/// with d takes it from `d` (nullptr: zeros).
void fill_parameter(const mpc::ParameterLayout& layout, const Eigen::Ref<const Vector>& x, const Vector& u_prev,
                    const Vector& r, Vector& theta, const Vector* d = nullptr);

/// The previous input clipped to [u_min, u_max] (empty bounds: none): the fallback of both.
void hold_input(const Vector& u_prev, const Vector& u_min, const Vector& u_max, Vector& u);

class OnlineMpcController final : public Controller {
public:
  /// u_min/u_max bound the fallback input (empty: none).
  explicit OnlineMpcController(mpc::CondensedMpc problem, Vector u_min = {}, Vector u_max = {},
                               const qp::QpSettings& settings = {});
  std::string name() const override { return "mpc"; }
  Index nu() const override { return cm_.nu; }
  void reset() override {
    warm_.clear();
    if (observer_) observer_->reset();
  }
  ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) override;
  void observe(const Vector& x, const Vector& u_prev) override;
  const qp::QpResult& last_result() const { return result_; }
  const mpc::CondensedMpc& problem() const { return cm_; }
  /// The observer of [x; d]; required when the problem has a disturbance model (sizes checked).
  void set_observer(const mpc::AugmentedObserver& observer);
  const DisturbanceObserver* observer() const { return observer_ ? &*observer_ : nullptr; }
  const Vector* disturbance_estimate() const override { return observer_ ? &d_ : nullptr; }

private:
  mpc::CondensedMpc cm_;
  qp::DualActiveSetSolver solver_;
  qp::QpResult result_;
  Vector theta_, f_, b_, u_min_, u_max_, d_;
  std::vector<int> warm_;
  std::optional<DisturbanceObserver> observer_;
};

class ExplicitMpcController final : public Controller {
public:
  /// `law` evaluates u0 from theta in `layout`; u_min/u_max bound the fallback input.
  ExplicitMpcController(explicit_::ExplicitController law, mpc::ParameterLayout layout, Vector u_min = {},
                        Vector u_max = {});
  std::string name() const override { return "explicit"; }
  Index nu() const override { return law_.n_output(); }
  /// Forgets the previous sample's region (the walk starts over from the fallback).
  void reset() override {
    region_ = -1;
    if (observer_) observer_->reset();
  }
  ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) override;
  void observe(const Vector& x, const Vector& u_prev) override;
  const explicit_::ExplicitController& law() const { return law_; }
  /// As OnlineMpcController::set_observer.
  void set_observer(const mpc::AugmentedObserver& observer);
  const DisturbanceObserver* observer() const { return observer_ ? &*observer_ : nullptr; }
  const Vector* disturbance_estimate() const override { return observer_ ? &d_ : nullptr; }

  /// How compute() finds the region: the neighbour walk from the previous sample's region (the
  /// default: along a closed loop it rarely moves more than a region or two; it falls back to the
  /// law's search tree when one is installed, else to the sequential search), or the sequential
  /// search alone (the method of the paper).
  enum class PointLocation { walk, sequential };
  void set_point_location(PointLocation how) { how_ = how; }
  PointLocation point_location() const { return how_; }

private:
  explicit_::ExplicitController law_;
  mpc::ParameterLayout layout_;
  Vector u_min_, u_max_, theta_, d_;
  std::optional<DisturbanceObserver> observer_;
  PointLocation how_ = PointLocation::walk;
  int region_ = -1;  // the previous sample's region (walk), -1: none
};

}  // namespace empc::sim
