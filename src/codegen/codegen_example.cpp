// main.c of a generated law: evaluates it at the Chebyshev centre of region 0 and prints u.
#include <fmt/format.h>

#include "codegen/c_names.hpp"
#include "codegen/codegen_writers.hpp"

namespace empc::codegen {

std::string write_example(const CodegenTables& t, const CodegenSettings& settings) {
  const std::string& prefix = settings.prefix;
  const std::string P = detail::upper_case(prefix);
  const std::string real_t = prefix + "_real";
  std::string m = writer_text::banner(t, settings);
  m += fmt::format("#include <stdio.h>\n\n#include \"{}.h\"\n\n", prefix);
  m += fmt::format(
      "int main(void) {{\n  /* The Chebyshev centre of region 0. */\n  const {} param[{}_N_PARAMETER] = {{", real_t, P);
  for (std::size_t j = 0; j < t.example_param.size(); ++j)
    m += (j ? ", " : "") + c_literal(t.example_param[j], settings.real == RealType::float32);
  m += fmt::format(
      "}};\n"
      "  {0} u[{1}_N_OUTPUT];\n"
      "  int i;\n"
      "  if ({2}_evaluate(param, u) == {1}_OUTSIDE) {{\n"
      "    printf(\"outside the feasible set\\n\");\n"
      "    return 1;\n"
      "  }}\n"
      "  for (i = 0; i < {1}_N_OUTPUT; ++i) printf(\"u[%d] = %.9g\\n\", i, (double)u[i]);\n"
      "  return 0;\n"
      "}}\n",
      real_t, P, prefix);
  return m;
}

}  // namespace empc::codegen
