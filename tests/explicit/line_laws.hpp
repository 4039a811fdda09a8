#pragma once
// Laws of one parameter made by hand, and the value of a lattice leaf read from the tree's own arrays:
// for the tests of lattice leaves and of the search tree's passes over hand-made trees.
#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"

namespace empc::explicit_::cases {

/// A controller from 1-D regions [lo, hi] with laws u = K theta + k, in order (complete: law leaves).
inline ExplicitController line_law(const std::vector<std::array<double, 4>>& pieces) {
  std::vector<PwaRegion> regions;
  for (const auto& [lo, hi, K, k] : pieces) {
    PwaRegion r;
    r.E = Matrix(2, 1);
    r.E << 1.0, -1.0;
    r.e = Vector(2);
    r.e << hi, -lo;
    r.K = Matrix::Constant(1, 1, K);
    r.k = Vector::Constant(1, k);
    regions.push_back(r);
  }
  ExplicitController law(regions, 1, 1);
  law.set_complete(true);
  return law;
}

/// The value of lattice leaf `leaf` at theta, from the tree's arrays: max over terms of min over laws.
inline double lattice_value(const ExplicitController& law, const SearchTree& t, std::size_t leaf, const Vector& theta) {
  std::vector<double> v;
  for (int r : t.leaf_lattice[leaf]) {
    const PwaRegion reg = law.region(r);
    v.push_back(reg.K.row(0).dot(theta) + reg.k(0));
  }
  double best = -INFINITY;
  for (unsigned m : t.leaf_lattice_terms[leaf]) {
    double low = INFINITY;
    for (std::size_t i = 0; i < v.size(); ++i)
      if ((m >> i) & 1u) low = std::min(low, v[i]);
    best = std::max(best, low);
  }
  return best;
}

}  // namespace empc::explicit_::cases
