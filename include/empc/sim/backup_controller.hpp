#pragma once
// What a controller does when it cannot produce an optimal input (an infeasible QP, a parameter
// outside every region of the explicit law, a solver failure or a non-finite output): the policy on
// failure, chosen in the spec (`mpc.on_failure`, docs/spec.md):
//   * hold: the previous input, clipped to the input bounds;
//   * lqr:  the DLQR tracking law, saturated at the input and rate bounds;
//   * soft: the online MPC of the same problem with every state and output bound softened (one slack,
//           heavily weighted), which keeps the input and rate bounds and is feasible whenever they are
//           (the default: it keeps to the limits it can and violates the others as little as it can).
// The status stays the primary controller's, so that a failure is counted even when the backup
// covers it.
#include <memory>
#include <string_view>

#include "empc/sim/controller.hpp"
#include "empc/sim/failure_policy.hpp"

namespace empc::sim {

class BackupController final : public Controller {
public:
  /// `backup` may be null (hold). Bounds may be empty (none); the rate bounds apply to u - u_prev.
  BackupController(std::unique_ptr<Controller> primary, std::unique_ptr<Controller> backup, FailurePolicy policy,
                   Vector u_min, Vector u_max, Vector du_min, Vector du_max);
  std::string name() const override { return primary_->name(); }
  Index nu() const override { return primary_->nu(); }
  void reset() override;
  ControlStatus compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) override;
  const Vector* disturbance_estimate() const override { return primary_->disturbance_estimate(); }
  void observe(const Vector& x, const Vector& u_prev) override {
    primary_->observe(x, u_prev);
    if (backup_) backup_->observe(x, u_prev);
  }

  FailurePolicy policy() const { return policy_; }
  const Controller& primary() const { return *primary_; }
  const Controller* backup() const { return backup_.get(); }
  /// Steps at which the backup's input was applied (its own failures fall back to holding).
  long backup_steps() const { return backup_steps_; }

private:
  std::unique_ptr<Controller> primary_, backup_;
  FailurePolicy policy_;
  Vector u_min_, u_max_, du_min_, du_max_;
  long backup_steps_ = 0;
};

/// Whether every entry is finite (a controller's output that is not is a failure).
bool all_finite(const Vector& u);

}  // namespace empc::sim
