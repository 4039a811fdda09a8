#include "empc/core/error.hpp"

#include <fmt/format.h>

#include <cmath>

#include "empc/core/types.hpp"

namespace empc {

namespace {
std::string compose(const std::string& file, const std::string& key, const std::string& reason) {
  std::string out;
  if (!file.empty()) out += file + ": ";
  if (!key.empty()) out += key + ": ";
  return out + reason;
}
}  // namespace

InputError::InputError(std::string file, std::string key, std::string reason)
    : Error(compose(file, key, reason)), file_(std::move(file)), key_(std::move(key)), reason_(std::move(reason)) {}

void check_shape(const Matrix& m, Index rows, Index cols, const std::string& what) {
  if (m.rows() != rows || m.cols() != cols)
    throw Error(fmt::format("{}: expected a {}x{} matrix, got {}x{}", what, rows, cols, m.rows(), m.cols()));
}

void check_size(const Vector& v, Index size, std::string_view what) {
  if (v.size() != size) throw Error(fmt::format("{}: expected {} entries, got {}", what, size, v.size()));
}

void check_finite(const Matrix& m, const std::string& what) {
  for (Index j = 0; j < m.cols(); ++j)
    for (Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j))) throw Error(fmt::format("{}: entry ({}, {}) is not finite", what, i, j));
}

}  // namespace empc
