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
  std::string why;
  if (explicit_::is_point_symmetric(law, &why)) {
    try {
      explicit_::SymmetryReport rep;
      law = explicit_::symmetric_half(law, {}, &rep);
      return fmt::format("the point-symmetric half of {} regions ({} cut by the mirror's plane)", rep.regions_before,
                         rep.cut_regions);
    } catch (const Error& e) {
      why = e.what();  // e.g. an unbounded region: the half cannot be cut
    }
  }
  if (mode == "on") throw InputError(path, "--symmetry", "the law is not point symmetric: " + why);
  return {};  // auto: the whole law
}

}  // namespace empc::cli
