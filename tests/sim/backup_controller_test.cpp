#include "empc/sim/backup_controller.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

namespace empc::sim {
namespace {

// A controller that fails at the steps listed (by call count), else outputs `value`.
class Scripted final : public Controller {
public:
  Scripted(double value, std::vector<int> fail, bool nan = false) : value_(value), fail_(std::move(fail)), nan_(nan) {}
  std::string name() const override { return "scripted"; }
  Index nu() const override { return 1; }
  ControlStatus compute(const Vector&, const Vector&, const Vector&, Vector& u) override {
    const int k = calls_++;
    u = Vector::Constant(1, value_);
    for (int f : fail_)
      if (f == k) {
        if (nan_) {
          u(0) = NAN;
          return ControlStatus::ok;  // (a non-finite output reported as ok)
        }
        return ControlStatus::infeasible;
      }
    return ControlStatus::ok;
  }

private:
  double value_;
  std::vector<int> fail_;
  bool nan_;
  int calls_ = 0;
};

TEST(BackupController, UsesTheBackupOnFailureAndKeepsThePrimarysStatus) {
  BackupController c(std::make_unique<Scripted>(0.3, std::vector<int>{1, 2}),
                     std::make_unique<Scripted>(5.0, std::vector<int>{}), FailurePolicy::lqr, Vector::Constant(1, -1.0),
                     Vector::Constant(1, 1.0), Vector::Constant(1, -0.5), Vector::Constant(1, 0.5));
  const Vector x = Vector::Zero(1), r = Vector::Zero(1);
  Vector u_prev = Vector::Constant(1, 0.2), u;
  EXPECT_EQ(c.compute(x, u_prev, r, u), ControlStatus::ok);
  EXPECT_EQ(u(0), 0.3);
  // The backup's 5.0 saturated: the rate bound u_prev + 0.5 = 0.7, within the input bound 1.
  EXPECT_EQ(c.compute(x, u_prev, r, u), ControlStatus::infeasible);
  EXPECT_DOUBLE_EQ(u(0), 0.7);
  u_prev(0) = 0.9;  // rate bound 1.4, input bound 1.0
  EXPECT_EQ(c.compute(x, u_prev, r, u), ControlStatus::infeasible);
  EXPECT_DOUBLE_EQ(u(0), 1.0);
  EXPECT_EQ(c.backup_steps(), 2);
  EXPECT_EQ(c.name(), "scripted");
}

TEST(BackupController, HoldsWithoutABackupOrWhenTheBackupFailsAndCatchesNonFiniteOutputs) {
  const Vector x = Vector::Zero(1), r = Vector::Zero(1), u_prev = Vector::Constant(1, 1.5);
  Vector u;
  BackupController hold(std::make_unique<Scripted>(0.3, std::vector<int>{0}), nullptr, FailurePolicy::hold,
                        Vector::Constant(1, -1.0), Vector::Constant(1, 1.0), Vector(), Vector());
  EXPECT_EQ(hold.compute(x, u_prev, r, u), ControlStatus::infeasible);
  EXPECT_EQ(u(0), 1.0);  // u_prev clipped to the input bound
  BackupController both(std::make_unique<Scripted>(0.3, std::vector<int>{0}),
                        std::make_unique<Scripted>(0.1, std::vector<int>{0}), FailurePolicy::soft, Vector(), Vector(),
                        Vector(), Vector());
  EXPECT_EQ(both.compute(x, u_prev, r, u), ControlStatus::infeasible);
  EXPECT_EQ(u(0), 1.5);
  EXPECT_EQ(both.backup_steps(), 0);
  BackupController nan(std::make_unique<Scripted>(0.3, std::vector<int>{0}, true),
                       std::make_unique<Scripted>(0.1, std::vector<int>{}), FailurePolicy::soft, Vector(), Vector(),
                       Vector(), Vector());
  EXPECT_EQ(nan.compute(x, u_prev, r, u), ControlStatus::failed);
  EXPECT_EQ(u(0), 0.1);
  EXPECT_EQ(to_string(FailurePolicy::soft), "soft");
}

}  // namespace
}  // namespace empc::sim
