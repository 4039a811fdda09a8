#include "empc/explicit/partition_slice.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "empc/core/error.hpp"
#include "empc/explicit/timing.hpp"

namespace empc::explicit_ {

namespace {

// Drops vertices within `tol` of their predecessor (clipping at a vertex repeats it), cyclically.
void drop_repeated_vertices(Polygon2& P, double tol) {
  Polygon2 out;
  for (const auto& v : P)
    if (out.empty() || std::hypot(v[0] - out.back()[0], v[1] - out.back()[1]) > tol) out.push_back(v);
  while (out.size() > 1 && std::hypot(out.front()[0] - out.back()[0], out.front()[1] - out.back()[1]) <= tol)
    out.pop_back();
  P = std::move(out);
}

}  // namespace

Polygon2 clip_polygon(const Polygon2& P, double a0, double a1, double b, double tol) {
  Polygon2 out;
  const std::size_t n = P.size();
  for (std::size_t i = 0; i < n; ++i) {
    const auto& u = P[i];
    const auto& v = P[(i + 1) % n];
    const double su = a0 * u[0] + a1 * u[1] - b, sv = a0 * v[0] + a1 * v[1] - b;
    if (su <= tol) out.push_back(u);
    if ((su <= tol) != (sv <= tol)) {
      const double w = su / (su - sv);
      out.push_back({u[0] + w * (v[0] - u[0]), u[1] + w * (v[1] - u[1])});
    }
  }
  return out;
}

double polygon_area(const Polygon2& P) {
  double s = 0;
  for (std::size_t i = 0; i < P.size(); ++i) {
    const auto& u = P[i];
    const auto& v = P[(i + 1) % P.size()];
    s += u[0] * v[1] - v[0] * u[1];
  }
  return 0.5 * std::abs(s);
}

bool polygon_contains(const Polygon2& P, double x, double y, double margin) {
  for (std::size_t k = 0; k < P.size(); ++k) {
    const auto& u = P[k];
    const auto& v = P[(k + 1) % P.size()];
    const double ex = v[0] - u[0], ey = v[1] - u[1], len = std::hypot(ex, ey);
    if (len == 0) continue;
    if ((ex * (y - u[1]) - ey * (x - u[0])) / len < -margin) return false;
  }
  return true;
}

Polygon2 slice_polytope(const Matrix& E, const Vector& e, Index x, Index y, const Vector& fixed, const SliceBox& box) {
  const Index p = E.cols();
  if (x < 0 || y < 0 || x >= p || y >= p || x == y)
    throw Error(fmt::format("slice: expected two different parameter indices in 0..{}, got {} and {}", p - 1, x, y));
  if (e.size() != E.rows())
    throw Error(fmt::format("slice: expected {} right-hand sides (the rows of E), got {}", E.rows(), e.size()));
  if (fixed.size() != p) throw Error(fmt::format("slice: expected {} fixed parameters, got {}", p, fixed.size()));
  if (!(box.x_max > box.x_min && box.y_max > box.y_min) ||
      !std::isfinite(box.x_max - box.x_min + box.y_max - box.y_min))
    throw Error(
        fmt::format("slice: expected a finite box with x_min < x_max and y_min < y_max, got [{}, {}] x [{}, {}]",
                    box.x_min, box.x_max, box.y_min, box.y_max));
  const double scale = std::max(box.x_max - box.x_min, box.y_max - box.y_min);
  Polygon2 P{{box.x_min, box.y_min}, {box.x_max, box.y_min}, {box.x_max, box.y_max}, {box.x_min, box.y_max}};
  for (Index row = 0; row < E.rows() && P.size() >= 3; ++row) {
    const double a0 = E(row, x), a1 = E(row, y);
    double b = e(row), slope = 0;
    for (Index c = 0; c < p; ++c)
      if (c != x && c != y) {
        b -= E(row, c) * fixed(c);
        slope += E(row, c) / (static_cast<double>(c) + 1.37);  // the symbolic perturbation's direction
      }
    if (std::hypot(a0, a1) < 1e-9) {
      if (b < -1e-9 || (b <= 1e-9 && slope >= 0)) P.clear();
      continue;
    }
    P = clip_polygon(P, a0, a1, b, 1e-12 * scale);
    drop_repeated_vertices(P, 1e-12 * scale);
  }
  if (P.size() < 3) P.clear();
  return P;
}

std::vector<SlicePolygon> slice_partition(const mpqp::ExplicitSolution& solution, Index x, Index y, const Vector& fixed,
                                          const SliceBox& box, double min_area_fraction) {
  const double box_area = (box.x_max - box.x_min) * (box.y_max - box.y_min);
  std::vector<SlicePolygon> out;
  for (std::size_t k = 0; k < solution.regions.size(); ++k) {
    const auto& reg = solution.regions[k];
    Polygon2 P = slice_polytope(reg.E, reg.e, x, y, fixed, box);
    if (P.empty() || polygon_area(P) <= min_area_fraction * box_area) continue;
    out.push_back({static_cast<int>(k), std::move(P)});
  }
  return out;
}

SliceBox sampling_slice_box(const mpqp::ExplicitSolution& solution, Index x, Index y) {
  Vector lo, hi;
  sampling_box(solution, lo, hi);
  return {lo(x), hi(x), lo(y), hi(y)};
}

}  // namespace empc::explicit_
