#pragma once
// Distance from a parameter to the nearest hyperplane of an explicit law's rows: tests excuse a
// disagreement between two evaluations only this close to a facet.
#include <cmath>
#include <limits>

#include "empc/explicit/explicit_controller.hpp"

namespace empc::testing {

inline double facet_distance(const explicit_::ExplicitController& law, const Vector& theta) {
  double d = std::numeric_limits<double>::infinity();
  const auto& E = law.E_table();
  const auto& e = law.e_table();
  const auto p = static_cast<std::size_t>(law.n_parameter());
  for (std::size_t i = 0; i < e.size(); ++i) {
    double s = 0, nrm = 0;
    for (std::size_t j = 0; j < p; ++j) {
      s += E[i * p + j] * theta(static_cast<Index>(j));
      nrm += E[i * p + j] * E[i * p + j];
    }
    if (nrm > 0) d = std::min(d, std::abs(s - e[i]) / std::sqrt(nrm));
  }
  return d;
}

}  // namespace empc::testing
