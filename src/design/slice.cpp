// empc design, step 8: a 2-D slice of the partition (explicit_::slice_partition), checked against point
// location on a grid.
#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "design/context.hpp"
#include "empc/core/atomic_file.hpp"
#include "empc/explicit/partition_slice.hpp"
#include "empc/sim/reference.hpp"

namespace empc::design {

// ---- Step 8: a 2-D slice of the partition ----------------------------------------------------------

namespace {

// The slice of law L through parameters i (x axis) and j (y axis), the others fixed: velocities and
// u_prev at 0, r at the step amplitude (the parameter at the start of the step response).
json slice(Context& ctx, const ExplicitLaw& L, Index i, Index j) {
  const auto& sol = L.file.solution;
  const auto& layout = L.file.layout;
  const Index p = sol.p;
  Vector fixed = Vector::Zero(p);
  const sim::Reference ref = sim::Reference::parse(L.spec.simulation.reference);
  const double r = ref.kind == sim::Reference::Kind::step ? ref.amplitude : 0.0;
  if (layout.r_offset >= 0) fixed.segment(layout.r_offset, layout.nr).setConstant(r);
  const explicit_::SliceBox box = explicit_::sampling_slice_box(sol, i, j);
  const double x0 = box.x_min, x1 = box.x_max, y0 = box.y_min, y1 = box.y_max;
  const double box_area = (x1 - x0) * (y1 - y0);
  const double scale = std::max(x1 - x0, y1 - y0);
  std::vector<explicit_::Polygon2> polys(sol.regions.size());
  std::string csv = "region,active_constraints,vertex,x,y\n";
  long count = 0;
  double total = 0;
  for (auto& sp : explicit_::slice_partition(sol, i, j, fixed, box)) {
    const auto& P = sp.vertices;
    ++count;
    total += explicit_::polygon_area(P);
    for (std::size_t v = 0; v < P.size(); ++v)
      csv +=
          fmt::format("{},{},{},{},{}\n", sp.region, sol.regions[static_cast<std::size_t>(sp.region)].active_set.size(),
                      v, format_double(P[v][0]), format_double(P[v][1]));
    polys[static_cast<std::size_t>(sp.region)] = std::move(sp.vertices);
  }
  const std::string xn = sol.parameter_names[static_cast<std::size_t>(i)];
  const std::string yn = sol.parameter_names[static_cast<std::size_t>(j)];
  const std::string file = fmt::format("slice_N{}_{}_{}.csv", L.horizon, xn, yn);
  ctx.write(file, csv);

  // Check against point location on a grid of cell centres: a parameter that the law finds lies in the
  // polygon of its region (or, on a facet shared with the region that was kept, in that region's polygon),
  // and one that it does not find lies in no polygon.
  const int G = 100;
  long found = 0, mismatches = 0;
  Vector th = fixed;
  for (int a = 0; a < G; ++a)
    for (int b = 0; b < G; ++b) {
      th(i) = x0 + (a + 0.5) * (x1 - x0) / G;
      th(j) = y0 + (b + 0.5) * (y1 - y0) / G;
      const int reg = L.law.locate_sequential(th.data());
      if (reg >= 0) {
        ++found;
        const auto& P = polys[static_cast<std::size_t>(reg)];
        bool ok = !P.empty() && explicit_::polygon_contains(P, th(i), th(j), 1e-7 * scale);
        for (std::size_t k = 0; k < polys.size() && !ok; ++k)
          ok = !polys[k].empty() && explicit_::polygon_contains(polys[k], th(i), th(j), 1e-7 * scale) &&
               L.law.contains(static_cast<int>(k), th.data());
        if (!ok) ++mismatches;
      } else {
        for (const auto& P : polys)
          if (!P.empty() && explicit_::polygon_contains(P, th(i), th(j), -1e-7 * scale)) {
            ++mismatches;
            break;
          }
      }
    }
  json fixed_j = json::object();
  for (Index c = 0; c < p; ++c)
    if (c != i && c != j) fixed_j[sol.parameter_names[static_cast<std::size_t>(c)]] = fixed(c);
  return {{"N", L.horizon},
          {"x", xn},
          {"y", yn},
          {"fixed", fixed_j},
          {"box", {x0, x1, y0, y1}},
          {"polygons", count},
          {"regions", sol.regions.size()},
          {"area", total},
          {"box_area", box_area},
          {"area_fraction", box_area > 0 ? total / box_area : 0.0},
          {"grid", {{"points", G * G}, {"found", found}, {"mismatches", mismatches}}},
          {"file", file}};
}

}  // namespace

void step_slice(Context& ctx) {
  json rows = json::array();
  for (const ExplicitLaw& L : ctx.laws) {
    const Index x = L.file.layout.x_offset, nx = L.file.layout.nx;
    if (nx < 2) continue;
    rows.push_back(slice(ctx, L, x, x + 1));               // theta-alpha for the flexible joint
    if (nx >= 3) rows.push_back(slice(ctx, L, x, x + 2));  // theta-dtheta
  }
  ctx.summary["slice"] = {{"cases", rows}};
}

}  // namespace empc::design