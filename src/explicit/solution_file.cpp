#include "empc/explicit/solution_file.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstring>
#include <vector>

#include "empc/core/atomic_file.hpp"
#include "empc/core/error.hpp"
#include "empc/core/mapped_file.hpp"
#include "solution_formats.hpp"

namespace empc::explicit_ {

std::uint64_t fnv1a64(std::string_view bytes) {
  std::uint64_t h = 14695981039346656037ULL;
  for (unsigned char c : bytes) h = (h ^ c) * 1099511628211ULL;
  return h;
}

std::string_view to_string(SolutionFormat format) { return format == SolutionFormat::json ? "json" : "binary"; }

SolutionFormat parse_solution_format(std::string_view name) {
  if (name == "json") return SolutionFormat::json;
  if (name == "binary") return SolutionFormat::binary;
  throw Error(fmt::format("unknown solution format '{}' (expected json or binary)", name));
}

SolutionFormat solution_format_for(const std::string& path) {
  constexpr std::string_view kJson = ".json";
  return path.size() >= kJson.size() && path.compare(path.size() - kJson.size(), kJson.size(), kJson) == 0
             ? SolutionFormat::json
             : SolutionFormat::binary;
}

bool is_binary_solution(std::string_view bytes) {
  return bytes.size() >= binary::kMagic.size() && std::memcmp(bytes.data(), binary::kMagic.data(), 8) == 0;
}

std::string serialize_solution(const SolutionFile& file, SolutionFormat format) {
  return format == SolutionFormat::json ? serialize_solution_json(file) : serialize_solution_binary(file);
}

SolutionFile parse_solution(std::string_view bytes, const std::string& path) {
  return is_binary_solution(bytes) ? parse_solution_binary(bytes, path) : parse_solution_json(bytes, path);
}

void save_solution(const std::string& path, const SolutionFile& file) {
  save_solution(path, file, solution_format_for(path));
}

void save_solution(const std::string& path, const SolutionFile& file, SolutionFormat format) {
  write_file_atomic(path, serialize_solution(file, format));
}

SolutionFile load_solution(const std::string& path) {
  const MappedFile map(path);
  return parse_solution(map.view(), path);
}

namespace {

void install_limits(const Vector& u_min, const Vector& u_max, const Vector& du_min, const Vector& du_max,
                    const mpc::ParameterLayout& L, ExplicitController& law) {
  const Index q = law.n_output();
  if (u_min.size() == q && u_max.size() == q) law.set_output_bounds(u_min, u_max);
  std::vector<OutputLimit> limits;
  if (L.nu_prev == q && L.u_prev_offset >= 0) {
    for (Index i = 0; i < q; ++i) {
      Vector a = Vector::Zero(law.n_parameter());
      a(L.u_prev_offset + i) = 1.0;
      if (du_max.size() == q && std::isfinite(du_max(i))) limits.push_back({i, a, du_max(i), true});
      if (du_min.size() == q && std::isfinite(du_min(i))) limits.push_back({i, a, du_min(i), false});
    }
  }
  law.set_output_limits(std::move(limits));
}

}  // namespace

void install_mpc_limits(const SolutionFile& file, ExplicitController& law) {
  if (file.kind != "mpc") return;
  install_limits(file.u_min, file.u_max, file.du_min, file.du_max, file.layout, law);
}

void install_mpc_limits(const mpc::MpcProblem& problem, const mpc::ParameterLayout& layout, ExplicitController& law) {
  install_limits(problem.u_min, problem.u_max, problem.du_min, problem.du_max, layout, law);
}

}  // namespace empc::explicit_
