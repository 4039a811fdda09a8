#include "empc/sim/backup_controller.hpp"

#include <algorithm>
#include <cmath>

#include "empc/core/error.hpp"
#include "empc/sim/mpc_controllers.hpp"

namespace empc::sim {

bool all_finite(const Vector& u) {
  for (Index i = 0; i < u.size(); ++i)
    if (!std::isfinite(u(i))) return false;
  return true;
}

BackupController::BackupController(std::unique_ptr<Controller> primary, std::unique_ptr<Controller> backup,
                                   FailurePolicy policy, Vector u_min, Vector u_max, Vector du_min, Vector du_max)
    : primary_(std::move(primary)),
      backup_(std::move(backup)),
      policy_(policy),
      u_min_(std::move(u_min)),
      u_max_(std::move(u_max)),
      du_min_(std::move(du_min)),
      du_max_(std::move(du_max)) {
  require(primary_ != nullptr, "BackupController: no primary controller");
  require(backup_ == nullptr || backup_->nu() == primary_->nu(),
          "BackupController: the backup has another number of inputs");
}

void BackupController::reset() {
  primary_->reset();
  if (backup_) backup_->reset();
  backup_steps_ = 0;
}

ControlStatus BackupController::compute(const Vector& x, const Vector& u_prev, const Vector& r, Vector& u) {
  ControlStatus st = primary_->compute(x, u_prev, r, u);
  if (st == ControlStatus::ok && all_finite(u)) {
    if (backup_) backup_->observe(x, u_prev);  // its estimate follows every sample, used or not
    return st;
  }
  if (st == ControlStatus::ok) st = ControlStatus::failed;  // a non-finite output
  if (backup_ && backup_->compute(x, u_prev, r, u) == ControlStatus::ok && all_finite(u)) {
    ++backup_steps_;
    // saturated at the input and rate bounds
    const Index n = u.size();
    for (Index i = 0; i < n; ++i) {
      double v = u(i);
      if (du_min_.size() == n && std::isfinite(du_min_(i))) v = std::max(v, u_prev(i) + du_min_(i));
      if (du_max_.size() == n && std::isfinite(du_max_(i))) v = std::min(v, u_prev(i) + du_max_(i));
      if (u_min_.size() == n) v = std::max(v, u_min_(i));
      if (u_max_.size() == n) v = std::min(v, u_max_(i));
      u(i) = v;
    }
    return st;
  }
  hold_input(u_prev, u_min_, u_max_, u);
  return st;
}

}  // namespace empc::sim
