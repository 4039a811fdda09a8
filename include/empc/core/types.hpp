#pragma once
// Dense linear-algebra types used across the library (Eigen, column-major, double precision).
#include <Eigen/Dense>
#include <string>
#include <string_view>
#include <vector>

namespace empc {

using Matrix = Eigen::MatrixXd;
using Vector = Eigen::VectorXd;
using Index = Eigen::Index;

/// Throws empc::Error naming `what` unless `m` has the expected shape.
void check_shape(const Matrix& m, Index rows, Index cols, const std::string& what);
/// Throws empc::Error naming `what` unless `v` has the expected length. Allocates nothing when the size
/// is right (it is called on online paths).
void check_size(const Vector& v, Index size, std::string_view what);
/// Throws empc::Error naming `what` unless every entry is finite.
void check_finite(const Matrix& m, const std::string& what);

}  // namespace empc
