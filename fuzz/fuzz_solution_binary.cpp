// libFuzzer target: the binary solution format past its checksums. An input that starts as a binary
// file gets its block table and header checksums recomputed (from its own header), so that the
// fuzzer reaches the checks of the content; then it must load or throw an empc::InputError naming
// the file. A loaded file must serialize and load again, and its mapped view (SolutionView) must answer
// as the loaded law does, without an error, at the origin and at region 0's centre.
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/core/hash.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/solution_view.hpp"
#include "explicit/solution_formats.hpp"

namespace {

namespace ex = empc::explicit_;

template <class T>
T get(const std::string& b, std::size_t at) {
  T v;
  std::memcpy(&v, b.data() + at, sizeof v);
  return v;
}

// The checksums of a header whose sizes make a layout of exactly this length; otherwise unchanged.
void reseal(std::string& b) {
  if (!ex::is_binary_solution(b) || b.size() < ex::binary::kHeaderBytes) return;
  ex::binary::Layout L;
  try {
    L = ex::binary::make_layout(get<std::uint64_t>(b, 104), get<std::uint64_t>(b, 56), get<std::uint64_t>(b, 64),
                                get<std::uint64_t>(b, 72), get<std::uint32_t>(b, 80), get<std::uint32_t>(b, 84),
                                get<std::uint32_t>(b, 88), get<std::uint32_t>(b, 92));
  } catch (const empc::Error&) {
    return;
  }
  if (L.file_bytes != b.size()) return;
  auto* d = reinterpret_cast<unsigned char*>(b.data());
  for (std::uint64_t k = 0; k < L.blocks(); ++k) {
    const std::uint64_t begin = ex::binary::kHeaderBytes + k * L.block_bytes;
    const std::uint64_t sum = empc::hash64(d + begin, std::min(L.block_bytes, L.table_offset - begin));
    std::memcpy(d + L.table_offset + 8 * k, &sum, 8);
  }
  ex::binary::write_header(L, empc::hash64(d + L.table_offset, L.file_bytes - L.table_offset), d);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::string bytes(reinterpret_cast<const char*>(data), size);
  reseal(bytes);
  ex::SolutionFile file;
  try {
    file = ex::parse_solution(bytes, "fuzz.solution");
  } catch (const empc::InputError& e) {
    if (e.file() != "fuzz.solution") __builtin_trap();
    return 0;
  }
  const std::string again = ex::serialize_solution(file, ex::SolutionFormat::binary);
  if (ex::serialize_solution(ex::parse_solution(again, "again.solution"), ex::SolutionFormat::binary) != again)
    __builtin_trap();
  if (!ex::is_binary_solution(bytes)) return 0;
  static const std::string path = "/tmp/empc_fuzz_view_" + std::to_string(::getpid()) + ".solution";
  std::ofstream(path, std::ios::binary | std::ios::trunc) << bytes;
  const ex::SolutionView view(path);  // the same bytes loaded above: no error
  ex::ExplicitController law;
  try {
    law = ex::ExplicitController(file.solution, file.n_output);
  } catch (const empc::Error&) {
    return 0;
  }
  std::vector<double> theta(static_cast<std::size_t>(law.n_parameter()), 0.0), a(law.n_output()), b(law.n_output());
  for (int k = 0; k < 2; ++k) {
    if (k == 1 && !file.solution.regions.empty())
      std::copy(file.solution.regions[0].center.data(), file.solution.regions[0].center.data() + law.n_parameter(),
                theta.begin());
    if ((view.evaluate(theta.data(), a.data()) == ex::EvalStatus::found) !=
        (law.evaluate(theta.data(), b.data()) == ex::EvalStatus::found))
      __builtin_trap();
  }
  return 0;
}
