#include "empc/mpc/disturbance.hpp"

#include <fmt/format.h>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <cmath>

#include "empc/core/error.hpp"
#include "empc/model/lqr.hpp"

namespace empc::mpc {

DisturbanceModel disturbance_model(const model::DiscreteLti& sys, const std::string& kind) {
  DisturbanceModel dm;
  dm.kind = kind;
  const Index nx = sys.nx(), ny = sys.ny();
  if (kind == "none") {
    dm.Bd = Matrix::Zero(nx, 0);
    dm.Cd = Matrix::Zero(ny, 0);
  } else if (kind == "input") {
    dm.Bd = sys.B;
    dm.Cd = sys.D;
  } else if (kind == "output") {
    dm.Bd = Matrix::Zero(nx, ny);
    dm.Cd = Matrix::Identity(ny, ny);
  } else {
    throw Error(fmt::format("mpc.disturbance: expected \"none\", \"input\" or \"output\", got \"{}\"", kind));
  }
  return dm;
}

DisturbanceCheck check_disturbance_model(const model::DiscreteLti& sys, const DisturbanceModel& dm,
                                         const std::string& measure) {
  if (measure != "outputs" && measure != "states")
    throw Error(fmt::format("mpc.observer.measure: expected \"outputs\" or \"states\", got \"{}\"", measure));
  if (measure == "states" && dm.kind == "output")
    throw Error(
        "mpc.observer.measure = \"states\" measures the states, not the outputs an output disturbance adds "
        "to: use it with mpc.disturbance = \"input\"");
  const bool states = measure == "states";
  const Matrix Cm = states ? Matrix(Matrix::Identity(sys.nx(), sys.nx())) : sys.C;
  const Matrix Cdm = states ? Matrix(Matrix::Zero(sys.nx(), dm.size())) : dm.Cd;
  const Index nx = sys.nx(), ny = Cm.rows(), nd = dm.size();
  DisturbanceCheck c;
  c.nd = nd;
  c.ny = ny;
  c.required = nx + nd;
  Matrix M(nx + ny, nx + nd);
  M.topLeftCorner(nx, nx) = sys.A - Matrix::Identity(nx, nx);
  M.topRightCorner(nx, nd) = dm.Bd;
  M.bottomLeftCorner(ny, nx) = Cm;
  M.bottomRightCorner(ny, nd) = Cdm;
  Eigen::ColPivHouseholderQR<Matrix> qr(M);
  qr.setThreshold(1e-10);
  c.rank = qr.rank();
  // (A, C) detectable iff (A', C') stabilisable.
  c.pair_detectable = ny > 0 && model::is_stabilisable(sys.A.transpose(), Cm.transpose());
  c.detectable = c.pair_detectable && c.rank == c.required;
  if (ny == 0) {
    c.message = "the model has no outputs to measure";
  } else if (!c.pair_detectable) {
    c.message = "(A, C) is not detectable: a mode on or outside the unit circle is not seen by the outputs";
  } else if (c.rank < c.required) {
    c.message = fmt::format(
        "rank [A - I, Bd; C, Cd] = {} < nx + nd = {}: a constant disturbance cannot be told apart from a steady "
        "state of the model{}",
        c.rank, c.required,
        nd > ny ? fmt::format(" (it has {} entries, the outputs {})", nd, ny)
                : " (the model has a pole at 1, e.g. an integrator, that the disturbance mimics)");
  }
  return c;
}

void ObserverSettings::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0))
      throw Error(fmt::format("mpc.observer.{}: must be positive and finite, got {}", name, v));
  };
  positive(state_noise, "state_noise");
  positive(disturbance_noise, "disturbance_noise");
  positive(measurement_noise, "measurement_noise");
  if (measure != "outputs" && measure != "states")
    throw Error(fmt::format("mpc.observer.measure: expected \"outputs\" or \"states\", got \"{}\"", measure));
}

void AugmentedObserver::validate() const {
  const Index n = nx + nd;
  require(nx > 0 && nd >= 0, "observer: needs states");
  check_shape(A, n, n, "observer.A");
  require(B.rows() == n, fmt::format("observer.B: expected {} rows, got {}", n, B.rows()));
  require(C.cols() == n, fmt::format("observer.C: expected {} columns, got {}", n, C.cols()));
  check_shape(L, n, C.rows(), "observer.L");
  check_finite(A, "observer.A");
  check_finite(B, "observer.B");
  check_finite(C, "observer.C");
  check_finite(L, "observer.L");
}

double AugmentedObserver::error_radius() const {
  const Index n = nx + nd;
  const Matrix E = (Matrix::Identity(n, n) - L * C) * A;
  return E.eigenvalues().cwiseAbs().maxCoeff();
}

AugmentedObserver design_observer(const model::DiscreteLti& sys, const DisturbanceModel& dm,
                                  const ObserverSettings& settings) {
  settings.validate();
  const DisturbanceCheck check = check_disturbance_model(sys, dm, settings.measure);
  if (!check.detectable)
    throw Error(
        fmt::format("mpc.disturbance = \"{}\": the augmented model is not detectable: {}", dm.kind, check.message));
  const bool states = settings.measure == "states";
  const Index nx = sys.nx(), nd = dm.size(), ny = states ? nx : sys.ny(), n = nx + nd;
  AugmentedObserver o;
  o.nx = nx;
  o.nd = nd;
  o.A = Matrix::Identity(n, n);
  o.A.topLeftCorner(nx, nx) = sys.A;
  o.A.topRightCorner(nx, nd) = dm.Bd;
  o.B = Matrix::Zero(n, sys.nu());
  o.B.topRows(nx) = sys.B;
  o.C.resize(ny, n);
  if (states) {
    o.C.leftCols(nx).setIdentity();
    o.C.rightCols(nd).setZero();
  } else {
    o.C.leftCols(nx) = sys.C;
    o.C.rightCols(nd) = dm.Cd;
  }
  Matrix W = Matrix::Zero(n, n);
  W.topLeftCorner(nx, nx).diagonal().setConstant(settings.state_noise);
  W.bottomRightCorner(nd, nd).diagonal().setConstant(settings.disturbance_noise);
  const Matrix V = settings.measurement_noise * Matrix::Identity(ny, ny);
  // The a-priori covariance solves the filter DARE, the dual of the control one.
  const Matrix P = model::solve_dare(o.A.transpose(), o.C.transpose(), W, V);
  const Matrix S = o.C * P * o.C.transpose() + V;
  o.L = P * o.C.transpose() * S.ldlt().solve(Matrix::Identity(ny, ny));
  o.validate();
  const double radius = o.error_radius();
  if (!(radius < 1.0))
    throw Error(
        fmt::format("mpc.observer: the Kalman gain does not stabilise the estimation error (radius {})", radius));
  return o;
}

}  // namespace empc::mpc
