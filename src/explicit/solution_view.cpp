#include "empc/explicit/solution_view.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include <nlohmann/json.hpp>

#include "empc/core/error.hpp"
#include "solution_formats.hpp"
#include "solution_metadata.hpp"

namespace empc::explicit_ {

struct SolutionView::Impl {
  binary::Layout L;
  std::vector<std::uint8_t> block_checked;   // per block of the file
  std::vector<std::uint8_t> region_checked;  // per region: its numbers finite, its neighbours in range
  bool all_regions_checked = false;
  std::uint64_t bytes_checked = 0;
  const unsigned char* data = nullptr;  // the map's (a moved view keeps the same map)
  std::string path;

  // Checks the blocks that hold bytes [offset, offset + bytes) once.
  void touch(std::uint64_t offset, std::uint64_t bytes) {
    if (bytes == 0) return;
    const std::uint64_t first = binary::block_of(L, offset), last = binary::block_of(L, offset + bytes - 1) + 1;
    for (std::uint64_t b = first; b < last; ++b) {
      if (block_checked[b]) continue;
      binary::check_blocks(data, L, b, b + 1, path);
      block_checked[b] = 1;
      bytes_checked += std::min(L.block_bytes, L.table_offset - (binary::kHeaderBytes + b * L.block_bytes));
    }
  }
  // Entries [first, first + count) of section s, checked.
  template <class T>
  const T* entries(binary::Section s, std::uint64_t first, std::uint64_t count) {
    const std::uint64_t offset = L.offset[s] + sizeof(T) * first;
    touch(offset, sizeof(T) * count);
    return reinterpret_cast<const T*>(data + offset);  // sections are 8-byte aligned in a page-aligned map
  }
  std::uint64_t row_begin(int r) {
    return entries<std::uint64_t>(binary::row_start, static_cast<std::uint64_t>(r), 1)[0];
  }
  std::uint64_t row_end(int r) {
    return entries<std::uint64_t>(binary::row_start, static_cast<std::uint64_t>(r) + 1, 1)[0];
  }
};

namespace {

[[noreturn]] void region_fail(const std::string& path, int r, const char* key, const std::string& reason) {
  throw InputError(path, fmt::format("regions[{}].{}", r, key), reason);
}

void require_finite(const double* x, std::uint64_t count, const std::string& path, int r, const char* key) {
  for (std::uint64_t i = 0; i < count; ++i)
    if (!std::isfinite(x[i])) region_fail(path, r, key, "not a finite number");
}

// The excess of theta over the rows E theta <= e (p entries each, `rows` of them) within tol, as
// containment_of_excess reads it; theta is finite.
double view_rows_excess(const double* E, const double* e, std::uint64_t rows, std::uint64_t p, const double* theta,
                        double tol) {
  double worst = 0;
  for (std::uint64_t i = 0; i < rows; ++i) {
    double s = -e[i];
    for (std::uint64_t j = 0; j < p; ++j) s += E[i * p + j] * theta[j];
    if (!(s <= tol)) return -1.0;
    worst = std::max(worst, s);
  }
  return worst;
}

}  // namespace

SolutionView::SolutionView(const std::string& path) : map_(path), impl_(std::make_unique<Impl>()) {
  auto& I = *impl_;
  I.data = map_.data();
  I.path = path;
  if (!is_binary_solution(map_.view()))
    throw InputError(path, "", "not a binary empc solution file (a JSON solution is read with load_solution)");
  I.L = binary::read_layout(map_.data(), map_.size(), path);
  I.block_checked.assign(I.L.blocks(), 0);
  I.region_checked.assign(I.L.regions, 0);
  I.bytes_checked = binary::kHeaderBytes + (I.L.file_bytes - I.L.table_offset);
  const char* meta = I.entries<char>(binary::meta, 0, I.L.bytes[binary::meta]);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(std::string_view(meta, I.L.bytes[binary::meta]));
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, "", "the metadata is not valid JSON");
  }
  meta_ = read_solution_metadata(j, path, {});
  const auto& s = meta_.solution;
  if (static_cast<std::uint64_t>(s.n) != I.L.n || static_cast<std::uint64_t>(s.m) != I.L.m ||
      static_cast<std::uint64_t>(s.p) != I.L.p)
    throw InputError(path, "", "the header's n, m or p differs from the metadata's");
  if (I.L.regions != static_cast<std::uint64_t>(s.diagnostics.regions))
    throw InputError(path, "regions",
                     fmt::format("{} regions, but diagnostics.regions says {}", I.L.regions, s.diagnostics.regions));
  if (I.L.problem != binary::problem_hash(meta_.problem))
    throw InputError(path, "problem", "the header's problem hash differs from the metadata's problem");
}

SolutionView::~SolutionView() = default;
SolutionView::SolutionView(SolutionView&&) noexcept = default;
SolutionView& SolutionView::operator=(SolutionView&&) noexcept = default;

Index SolutionView::n_regions() const { return static_cast<Index>(impl_->L.regions); }
std::uint64_t SolutionView::bytes_checked() const { return impl_->bytes_checked; }
std::uint64_t SolutionView::file_bytes() const { return impl_->L.file_bytes; }
std::uint64_t SolutionView::problem_hash() const { return impl_->L.problem; }

void SolutionView::check_region(int r) const {
  auto& I = *impl_;
  if (I.region_checked[static_cast<std::size_t>(r)]) return;
  const std::uint64_t p = I.L.p, r0 = I.row_begin(r), r1 = I.row_end(r);
  if (r1 < r0 || r1 > I.L.rows) region_fail(map_.path(), r, "E", "its row starts are out of order");
  require_finite(I.entries<double>(binary::E, r0 * p, (r1 - r0) * p), (r1 - r0) * p, map_.path(), r, "E");
  require_finite(I.entries<double>(binary::e, r0, r1 - r0), r1 - r0, map_.path(), r, "e");
  const std::int32_t* nb = I.entries<std::int32_t>(binary::neighbours, r0, r1 - r0);
  for (std::uint64_t q = 0; q < r1 - r0; ++q)
    if (nb[q] < -1 || static_cast<std::int64_t>(nb[q]) >= static_cast<std::int64_t>(I.L.regions))
      throw InputError(map_.path(), fmt::format("regions[{}].neighbours[{}]", r, q),
                       fmt::format("must be between -1 and {}", static_cast<long>(I.L.regions) - 1));
  I.region_checked[static_cast<std::size_t>(r)] = 1;
}

Containment SolutionView::containment(int r, const double* theta) const {
  auto& I = *impl_;
  if (r < 0 || static_cast<std::uint64_t>(r) >= I.L.regions) return Containment::outside;
  for (std::uint64_t j = 0; j < I.L.p; ++j)
    if (!std::isfinite(theta[j])) return Containment::outside;
  check_region(r);
  const std::uint64_t p = I.L.p, r0 = I.row_begin(r), r1 = I.row_end(r);
  return containment_of_excess(view_rows_excess(I.entries<double>(binary::E, r0 * p, (r1 - r0) * p),
                                                I.entries<double>(binary::e, r0, r1 - r0), r1 - r0, p, theta, tol_));
}

int SolutionView::nearest_centre(const double* theta) const {
  auto& I = *impl_;
  const std::uint64_t p = I.L.p;
  const double* c = I.entries<double>(binary::center, 0, I.L.regions * p);
  int best = -1;
  double best_d = std::numeric_limits<double>::infinity();
  for (std::uint64_t r = 0; r < I.L.regions; ++r) {
    double d = 0;
    for (std::uint64_t j = 0; j < p; ++j) d += (c[r * p + j] - theta[j]) * (c[r * p + j] - theta[j]);
    if (d < best_d) best_d = d, best = static_cast<int>(r);
  }
  return best;
}

int SolutionView::walk(const double* theta, int r, int max_steps) const {
  auto& I = *impl_;
  const std::uint64_t p = I.L.p;
  int prev = -1;
  for (int step = 0; step <= max_steps; ++step) {
    const Containment c = containment(r, theta);  // also checks the region's numbers and neighbours
    if (c == Containment::inside) {
      last_steps_ = step;
      return r;
    }
    const std::uint64_t r0 = I.row_begin(r), r1 = I.row_end(r);
    const double* E = I.entries<double>(binary::E, r0 * p, (r1 - r0) * p);
    const double* e = I.entries<double>(binary::e, r0, r1 - r0);
    double worst = 0;
    std::int64_t worst_row = -1;
    for (std::uint64_t i = 0; i < r1 - r0; ++i) {
      double s = -e[i];
      for (std::uint64_t j = 0; j < p; ++j) s += E[i * p + j] * theta[j];
      if (s > worst) worst = s, worst_row = static_cast<std::int64_t>(i);
    }
    if (worst_row < 0) break;  // NaN rows: no facet to cross
    const int next = I.entries<std::int32_t>(binary::neighbours, r0 + static_cast<std::uint64_t>(worst_row), 1)[0];
    if (c == Containment::tolerated) {
      // Just past a facet: the region across it when that one holds theta within its rows, else the
      // scan, which prefers such a region.
      if (next < 0 || containment(next, theta) != Containment::inside) break;
      last_steps_ = step + 1;
      return next;
    }
    if (next < 0 || next == prev) break;  // boundary or unknown neighbour, or a two-cycle
    prev = r;
    r = next;
  }
  return -2;  // stuck
}

int SolutionView::scan(const double* theta) const {
  last_steps_ = -1;
  auto& I = *impl_;
  // The first scan checks every region (it reads them all); then the rows are read in place.
  if (!I.all_regions_checked) {
    for (Index r = 0; r < n_regions(); ++r) check_region(static_cast<int>(r));
    I.all_regions_checked = true;
  }
  const std::uint64_t p = I.L.p, regions = I.L.regions;
  const std::uint64_t* starts = I.entries<std::uint64_t>(binary::row_start, 0, regions + 1);
  const double* E = I.entries<double>(binary::E, 0, I.L.rows * p);
  const double* e = I.entries<double>(binary::e, 0, I.L.rows);
  int tolerated = -1;  // the region theta is least far past, of those that hold it within the tolerance
  double least = 0;
  for (std::uint64_t r = 0; r < regions; ++r) {
    const double x = view_rows_excess(E + starts[r] * p, e + starts[r], starts[r + 1] - starts[r], p, theta, tol_);
    if (x == 0) return static_cast<int>(r);
    if (x > 0 && (tolerated < 0 || x < least)) tolerated = static_cast<int>(r), least = x;
  }
  return tolerated;
}

int SolutionView::locate(const double* theta) const {
  last_steps_ = -1;
  for (Index j = 0; j < n_parameter(); ++j)
    if (!std::isfinite(theta[j])) return -1;
  if (n_regions() == 0) return -1;
  // From the previous answer (a trajectory's next parameter is near it), briefly; then from the nearest
  // centre; then every region.
  int r = previous_ >= 0 ? walk(theta, previous_, kWarmWalkSteps) : -2;
  if (r < 0) {
    const int start = nearest_centre(theta);
    r = start >= 0 ? walk(theta, start, kMaxWalkSteps) : -2;
  }
  if (r < 0) r = scan(theta);
  if (r >= 0) previous_ = r;
  return r;
}

EvalStatus SolutionView::evaluate(const double* theta, double* out) const {
  const int r = locate(theta);
  if (r < 0) return EvalStatus::outside;
  auto& I = *impl_;
  const std::uint64_t n = I.L.n, p = I.L.p, q = static_cast<std::uint64_t>(n_output());
  const auto ru = static_cast<std::uint64_t>(r);
  const double* K = I.entries<double>(binary::K, ru * n * p, q * p);
  const double* k = I.entries<double>(binary::k, ru * n, q);
  require_finite(K, q * p, map_.path(), r, "K");
  require_finite(k, q, map_.path(), r, "k");
  for (std::uint64_t i = 0; i < q; ++i) {
    double s = k[i];
    for (std::uint64_t j = 0; j < p; ++j) s += K[i * p + j] * theta[j];
    out[i] = s;
  }
  return EvalStatus::found;
}

}  // namespace empc::explicit_
