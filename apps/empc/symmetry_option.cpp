// --symmetry auto|on|off of empc codegen and empc bench.
#include <fmt/format.h>

#include "command.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/symmetry.hpp"

namespace empc::cli {

std::string apply_symmetry_option(const std::string& mode, const std::string& path,
                                  explicit_::ExplicitController& law) {
  if (mode != "auto" && mode != "on" && mode != "off")
    throw Error(fmt::format("--symmetry: expected auto, on or off, got '{}'", mode));
  if (mode == "off") return {};
  try {
    explicit_::SymmetryReport rep;
    law = explicit_::symmetric_half(law, {}, &rep);  // checks the symmetry itself
    return fmt::format("its point-symmetric half stored, {} regions cut by the mirror's plane", rep.cut_regions);
  } catch (const Error& e) {
    if (mode == "on") throw InputError(path, "--symmetry", e.what());
  }
  return {};  // auto: the whole law (not odd, or no half can be made, e.g. an unbounded region)
}

}  // namespace empc::cli
