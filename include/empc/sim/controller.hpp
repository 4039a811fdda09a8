#pragma once
// Controllers behind one small interface: state estimate, previous input and reference in, input
// out. A controller that cannot produce an optimal input (infeasible QP, parameter outside the
// explicit law's domain) says so in its status and still writes an input (its fallback).
#include <string>
#include <string_view>

#include "empc/core/types.hpp"

namespace empc::sim {

enum class ControlStatus : int {
  ok = 0,
  infeasible = 1,  ///< fallback input applied: the previous input, clipped to the bounds
  failed = 2,      ///< solver failure (iteration limit, numerical); fallback applied
};
std::string_view to_string(ControlStatus status);

class Controller {
public:
  virtual ~Controller() = default;
  virtual std::string name() const = 0;
  virtual Index nu() const = 0;
  virtual void reset() {}
  /// Computes u from the state estimate x, the previously applied input u_prev and the reference r
  /// (one entry per tracked output). Must not allocate once u has the right size.
  virtual ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) = 0;
  /// Advances the controller's own state estimate by one sample without computing an input (offset-free
  /// MPC: its observer), so that a backup that is not asked for an input keeps its estimate current.
  /// compute() does the same step itself; a controller without such a state ignores the call.
  virtual void observe(const Vector& x, const Vector& u_prev) {
    (void)x;
    (void)u_prev;
  }
  /// The estimate of a constant disturbance made by the last compute() (offset-free MPC), or nullptr
  /// when the controller makes none.
  virtual const Vector* disturbance_estimate() const { return nullptr; }
};

/// DLQR tracking u = u_ref - K (x - x_ref), with (x_ref, u_ref) = (Mx r, Mu r).
class LqrController final : public Controller {
public:
  LqrController(Matrix K, Matrix Mx, Matrix Mu);
  std::string name() const override { return "lqr"; }
  Index nu() const override { return K_.rows(); }
  ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) override;

private:
  Matrix K_, Mx_, Mu_;
  Vector dx_;
};

}  // namespace empc::sim
