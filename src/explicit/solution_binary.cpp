// The binary solution format (version 2; docs/formats.md): serialize and parse whole files.
#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <exception>
#include <functional>
#include <limits>

#include <nlohmann/json.hpp>

#include "empc/core/error.hpp"
#include "empc/core/hash.hpp"
#include "mpqp/work_pool.hpp"
#include "solution_formats.hpp"
#include "solution_metadata.hpp"

namespace empc::explicit_ {
namespace {

using binary::Layout;
using binary::Section;

// Files larger than this are checksummed, checked and converted on every core (threads cost more than
// they save on small ones).
constexpr std::size_t kParallelBytes = std::size_t{8} << 20;

// A section of the file being written, filled front to back.
template <class T>
class Writer {
public:
  Writer(std::string& out, const Layout& L, Section s) : p_(out.data() + L.offset[s]) {}
  void put(T v) {
    std::memcpy(p_, &v, sizeof v);
    p_ += sizeof v;
  }
  // A matrix row by row (the file is row-major, Eigen's default column-major).
  void put_rows(const Matrix& a) {
    for (Index i = 0; i < a.rows(); ++i)
      for (Index j = 0; j < a.cols(); ++j) put(a(i, j));
  }
  void put_all(const Vector& v) {
    if (v.size() == 0) return;  // (an empty vector's data() may be null, which memcpy must not get)
    std::memcpy(p_, v.data(), sizeof(double) * static_cast<std::size_t>(v.size()));
    p_ += sizeof(double) * static_cast<std::size_t>(v.size());
  }

private:
  char* p_;
};

// Whether the regions carry the multipliers' laws: all regions with active constraints do, or none.
bool duals_flag(const mpqp::ExplicitSolution& s) {
  std::size_t with = 0, could = 0;
  for (const auto& r : s.regions) {
    with += r.K_dual.size() > 0 || r.k_dual.size() > 0 ? 1 : 0;
    could += r.active_set.empty() ? 0 : 1;
  }
  if (with != 0 && with != could)
    throw Error(
        fmt::format("binary solution: {} of {} regions with active constraints carry the multipliers' "
                    "law (K_dual); the binary format stores it for all of them or none (write JSON instead)",
                    with, could));
  return with != 0;
}

}  // namespace

std::string serialize_solution_binary(const SolutionFile& f) {
  const auto& s = f.solution;
  const bool duals = duals_flag(s);
  std::uint64_t rows = 0, actives = 0;
  for (const auto& r : s.regions) {
    if (r.E.cols() != s.p || r.e.size() != r.E.rows() || r.K.rows() != s.n || r.K.cols() != s.p || r.k.size() != s.n ||
        r.center.size() != s.p || static_cast<Index>(r.neighbours.size()) != r.E.rows() ||
        (duals && !r.active_set.empty() &&
         (r.K_dual.rows() != static_cast<Index>(r.active_set.size()) || r.K_dual.cols() != s.p ||
          r.k_dual.size() != r.K_dual.rows())))
      throw Error("binary solution: a region's sizes do not match n and p");
    rows += static_cast<std::uint64_t>(r.E.rows());
    actives += r.active_set.size();
  }
  const std::string meta = solution_metadata(f).dump();
  Layout L = binary::make_layout(meta.size(), s.regions.size(), rows, actives, static_cast<std::uint32_t>(s.n),
                                 static_cast<std::uint32_t>(s.m), static_cast<std::uint32_t>(s.p),
                                 duals ? binary::kFlagDuals : 0);
  L.problem = binary::problem_hash(f.problem);
  std::string out(L.file_bytes, '\0');
  std::memcpy(out.data() + L.offset[binary::meta], meta.data(), meta.size());
  Writer<std::uint64_t> row_start(out, L, binary::row_start), active_start(out, L, binary::active_start);
  Writer<double> E(out, L, binary::E), e(out, L, binary::e), K(out, L, binary::K), k(out, L, binary::k),
      center(out, L, binary::center), radius(out, L, binary::radius), K_dual(out, L, binary::K_dual),
      k_dual(out, L, binary::k_dual);
  Writer<std::int32_t> neighbours(out, L, binary::neighbours), active(out, L, binary::active);
  std::uint64_t at_row = 0, at_active = 0;
  for (const auto& r : s.regions) {
    row_start.put(at_row);
    active_start.put(at_active);
    at_row += static_cast<std::uint64_t>(r.E.rows());
    at_active += r.active_set.size();
    E.put_rows(r.E);
    e.put_all(r.e);
    for (int q : r.neighbours) neighbours.put(q);
    for (int a : r.active_set) active.put(a);
    K.put_rows(r.K);
    k.put_all(r.k);
    center.put_all(r.center);
    radius.put(r.radius);
    if (duals && !r.active_set.empty()) {
      K_dual.put_rows(r.K_dual);
      k_dual.put_all(r.k_dual);
    }
  }
  row_start.put(at_row);
  active_start.put(at_active);
  auto* data = reinterpret_cast<unsigned char*>(out.data());
  // The blocks' checksums, on every core for a large file.
  mpqp::WorkPool pool(out.size() > kParallelBytes ? mpqp::thread_count(0) : 1);
  pool.run(L.blocks(), [&](int, std::size_t b) {
    const std::uint64_t begin = binary::kHeaderBytes + b * L.block_bytes;
    const std::uint64_t sum = hash64(data + begin, std::min(L.block_bytes, L.table_offset - begin));
    std::memcpy(data + L.table_offset + 8 * b, &sum, 8);
  });
  binary::write_header(L, hash64(data + L.table_offset, L.file_bytes - L.table_offset), data);
  return out;
}

namespace {

using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The sections of a checked file, read region by region (sections are 8-byte aligned in a buffer
// that is, as a map is, page aligned, or copied to one).
class Reader {
public:
  Reader(const unsigned char* data, const Layout& L, const std::string& path) : d_(data), L_(L), path_(path) {}
  template <class T>
  const T* at(Section s, std::uint64_t i) const {
    return reinterpret_cast<const T*>(d_ + L_.offset[s]) + i;
  }
  // `count` rows of `cols` doubles of section s from entry `first`, all finite.
  Matrix rows(Section s, std::uint64_t first, Index count, Index cols, std::size_t region, const char* key) const {
    const Eigen::Map<const RowMajor> m(at<double>(s, first), count, cols);
    if (!m.allFinite()) fail(region, key, "not a finite number");
    return m;
  }
  Vector vector(Section s, std::uint64_t first, Index count, std::size_t region, const char* key) const {
    const Eigen::Map<const Vector> v(at<double>(s, first), count);
    if (!v.allFinite()) fail(region, key, "not a finite number");
    return v;
  }
  [[noreturn]] void fail(std::size_t region, const char* key, const std::string& reason) const {
    throw InputError(path_, fmt::format("regions[{}].{}", region, key), reason);
  }
  const Layout& layout() const { return L_; }
  const std::string& path() const { return path_; }

private:
  const unsigned char* d_;
  const Layout& L_;
  const std::string& path_;
};

// The start of each region's entries in a section: 0 first, non-decreasing, `total` last.
void check_starts(const Reader& in, Section s, std::uint64_t regions, std::uint64_t total) {
  const std::uint64_t* v = in.at<std::uint64_t>(s, 0);
  for (std::uint64_t i = 0; i <= regions; ++i)
    if ((i == 0 && v[i] != 0) || (i > 0 && v[i] < v[i - 1]) || v[i] > total || (i == regions && v[i] != total))
      throw InputError(in.path(), binary::kSectionName[s], fmt::format("entry {} ({}) is out of order", i, v[i]));
}

mpqp::CriticalRegion read_binary_region(const Reader& in, std::size_t i, Index n, Index p, bool duals) {
  const Layout& L = in.layout();
  mpqp::CriticalRegion reg;
  const std::uint64_t r0 = *in.at<std::uint64_t>(binary::row_start, i),
                      r1 = *in.at<std::uint64_t>(binary::row_start, i + 1);
  const std::uint64_t a0 = *in.at<std::uint64_t>(binary::active_start, i),
                      a1 = *in.at<std::uint64_t>(binary::active_start, i + 1);
  const auto rows = static_cast<Index>(r1 - r0), actives = static_cast<Index>(a1 - a0);
  const std::int32_t* act = in.at<std::int32_t>(binary::active, a0);
  reg.active_set.assign(act, act + actives);
  for (int v : reg.active_set)
    if (v < 0 || static_cast<std::uint32_t>(v) >= L.m)
      in.fail(i, "active_set", fmt::format("{} is not between 0 and {}", v, static_cast<long>(L.m) - 1));
  reg.E = in.rows(binary::E, r0 * L.p, rows, p, i, "E");
  reg.e = in.vector(binary::e, r0, rows, i, "e");
  reg.K = in.rows(binary::K, i * L.n * L.p, n, p, i, "K");
  reg.k = in.vector(binary::k, i * L.n, n, i, "k");
  if (duals && actives > 0) {
    reg.K_dual = in.rows(binary::K_dual, a0 * L.p, actives, p, i, "K_dual");
    reg.k_dual = in.vector(binary::k_dual, a0, actives, i, "k_dual");
  }
  reg.center = in.vector(binary::center, i * L.p, p, i, "center");
  reg.radius = in.vector(binary::radius, i, 1, i, "radius")(0);
  const std::int32_t* nb = in.at<std::int32_t>(binary::neighbours, r0);
  reg.neighbours.assign(nb, nb + rows);
  for (Index q = 0; q < rows; ++q)
    if (nb[q] < -1 || static_cast<std::int64_t>(nb[q]) >= static_cast<std::int64_t>(L.regions))
      throw InputError(in.path(), fmt::format("regions[{}].neighbours[{}]", i, q),
                       fmt::format("must be between -1 and {}", static_cast<std::int64_t>(L.regions) - 1));
  return reg;
}

// fn(item) for items [0, count) on the pool; the error of the lowest item that failed is rethrown, so
// the message does not depend on the threads.
void run_checked(mpqp::WorkPool& pool, std::size_t count, const std::function<void(std::size_t)>& fn) {
  std::vector<std::exception_ptr> errors(count);
  pool.run(count, [&](int, std::size_t item) {
    try {
      fn(item);
    } catch (...) {
      errors[item] = std::current_exception();
    }
  });
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace

SolutionFile parse_solution_binary(std::string_view bytes, const std::string& path) {
  // A buffer that is not 8-byte aligned (a string, not a map) is copied to one that is.
  std::vector<std::uint64_t> aligned;
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  if (reinterpret_cast<std::uintptr_t>(data) % 8 != 0) {
    aligned.resize((bytes.size() + 7) / 8);
    std::memcpy(aligned.data(), bytes.data(), bytes.size());
    data = reinterpret_cast<const unsigned char*>(aligned.data());
  }
  const Layout L = binary::read_layout(data, bytes.size(), path);
  mpqp::WorkPool pool(bytes.size() > kParallelBytes ? mpqp::thread_count(0) : 1);
  constexpr std::uint64_t kBlocksPerItem = 64;
  run_checked(pool, (L.blocks() + kBlocksPerItem - 1) / kBlocksPerItem, [&](std::size_t item) {
    const std::uint64_t first = item * kBlocksPerItem;
    binary::check_blocks(data, L, first, std::min(first + kBlocksPerItem, L.blocks()), path);
  });
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(bytes.substr(L.offset[binary::meta], L.bytes[binary::meta]));
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, "", "the metadata is not valid JSON");
  }
  SolutionFile f = read_solution_metadata(j, path, {});
  auto& s = f.solution;
  if (static_cast<std::uint64_t>(s.n) != L.n || static_cast<std::uint64_t>(s.m) != L.m ||
      static_cast<std::uint64_t>(s.p) != L.p)
    throw InputError(path, "", "the header's n, m or p differs from the metadata's");
  if (L.regions != static_cast<std::uint64_t>(s.diagnostics.regions))
    throw InputError(path, "regions",
                     fmt::format("{} regions, but diagnostics.regions says {}", L.regions, s.diagnostics.regions));
  if (L.problem != binary::problem_hash(f.problem))
    throw InputError(path, "problem", "the header's problem hash differs from the metadata's problem");
  const Reader in(data, L, path);
  check_starts(in, binary::row_start, L.regions, L.rows);
  check_starts(in, binary::active_start, L.regions, L.actives);
  const bool duals = (L.flags & binary::kFlagDuals) != 0;
  s.regions.resize(L.regions);
  constexpr std::size_t kRegionsPerItem = 2048;
  run_checked(pool, (L.regions + kRegionsPerItem - 1) / kRegionsPerItem, [&](std::size_t item) {
    const std::size_t end = std::min<std::size_t>((item + 1) * kRegionsPerItem, L.regions);
    for (std::size_t i = item * kRegionsPerItem; i < end; ++i)
      s.regions[i] = read_binary_region(in, i, s.n, s.p, duals);
  });
  return f;
}

}  // namespace empc::explicit_
