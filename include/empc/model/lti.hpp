#pragma once
// Linear time-invariant systems, continuous (dx/dt = A x + B u) and discrete (x+ = A x + B u),
// with outputs y = C x + D u, and zero-order-hold discretisation.
#include <complex>

#include "empc/core/types.hpp"

namespace empc::model {

/// The eigenvalues of a square matrix (unordered). Throws empc::Error("A: ...") if the iteration
/// does not converge.
Eigen::VectorXcd eigenvalues_of(const Matrix& A);

/// Continuous-time LTI system. The constructor validates dimensions and finiteness (empc::Error).
struct LtiSystem {
  Matrix A, B, C, D;
  LtiSystem() = default;
  LtiSystem(Matrix A, Matrix B, Matrix C, Matrix D);
  Index nx() const { return A.rows(); }
  Index nu() const { return B.cols(); }
  Index ny() const { return C.rows(); }
  Eigen::VectorXcd eigenvalues() const;
};

/// Discrete-time LTI system with sampling time dt > 0.
struct DiscreteLti {
  Matrix A, B, C, D;
  double dt = 0.0;
  DiscreteLti() = default;
  DiscreteLti(Matrix A, Matrix B, Matrix C, Matrix D, double dt);
  Index nx() const { return A.rows(); }
  Index nu() const { return B.cols(); }
  Index ny() const { return C.rows(); }
  Eigen::VectorXcd eigenvalues() const;
};

/// Zero-order-hold discretisation: exp([A B; 0 0] dt) = [Ad Bd; 0 I]. Throws if dt <= 0 or
/// non-finite.
DiscreteLti discretize_zoh(const LtiSystem& sys, double dt);

}  // namespace empc::model
