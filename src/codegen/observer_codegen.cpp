#include "empc/codegen/observer_codegen.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <utility>

#include "empc/core/atomic_file.hpp"
#include "codegen/c_names.hpp"
#include "empc/core/error.hpp"
#include "empc/core/version.hpp"

namespace empc::codegen {

// File-local helpers in a namespace of their own: the unity build puts this file and codegen.cpp into
// one translation unit, whose anonymous namespace already has helpers with the obvious names.
namespace observer_c_detail {

// Text safe inside a C block comment on one line.
std::string observer_comment_text(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    if (c == '\n' || c == '\r' || c == '\t')
      out += ' ';
    else if (c == '*' && i + 1 < s.size() && s[i + 1] == '/')
      out += "* ";
    else if (c == '/' && i + 1 < s.size() && s[i + 1] == '*')
      out += "/ ";
    else
      out += c;
  }
  return out;
}

// The parts of theta must tile [0, size) without overlap; each present part has the observer's size.
void check_observer_layout(const mpc::AugmentedObserver& ob, const mpc::ParameterLayout& lay) {
  const Index nu = ob.B.cols();
  require(lay.nx == ob.nx, fmt::format("observer codegen: the layout has {} states, the observer {}", lay.nx, ob.nx));
  require(lay.nd == ob.nd,
          fmt::format("observer codegen: the layout has {} disturbances, the observer {}", lay.nd, ob.nd));
  require(lay.x_offset >= 0, fmt::format("observer codegen: the layout's x_offset is {}", lay.x_offset));
  require(lay.d_offset >= 0, "observer codegen: the layout has no disturbance (d_offset -1)");
  require((lay.u_prev_offset < 0) == (lay.nu_prev == 0),
          fmt::format("observer codegen: the layout's u_prev has offset {} and {} entries", lay.u_prev_offset,
                      lay.nu_prev));
  require(lay.nu_prev == 0 || lay.nu_prev == nu,
          fmt::format("observer codegen: the layout's u_prev has {} entries, the observer {} inputs", lay.nu_prev, nu));
  require((lay.r_offset < 0) == (lay.nr == 0), fmt::format("observer codegen: the layout's r has offset {} and {} "
                                                           "entries",
                                                           lay.r_offset, lay.nr));
  const Index size = lay.size();
  std::vector<int> used(static_cast<std::size_t>(size), 0);
  const std::array<std::pair<Index, Index>, 4> parts = {
      {{lay.x_offset, lay.nx}, {lay.u_prev_offset, lay.nu_prev}, {lay.r_offset, lay.nr}, {lay.d_offset, lay.nd}}};
  for (const auto& [offset, n] : parts) {
    if (n == 0) continue;
    require(offset >= 0 && n > 0 && offset + n <= size,
            fmt::format("observer codegen: the layout's part at {} of {} entries is outside theta ({} entries)", offset,
                        n, size));
    for (Index i = offset; i < offset + n; ++i) {
      require(used[static_cast<std::size_t>(i)] == 0,
              fmt::format("observer codegen: the layout's parts overlap at theta[{}]", i));
      used[static_cast<std::size_t>(i)] = 1;
    }
  }
}

// `static const REAL NAME[R][C] = {{...}, ...};` with exact literals.
std::string observer_matrix_table(const Matrix& M, const std::string& what, const std::string& decl, bool as_float) {
  std::string out = decl + " = {\n";
  for (Index i = 0; i < M.rows(); ++i) {
    std::string line = "  {";
    for (Index j = 0; j < M.cols(); ++j) {
      std::string lit;
      try {
        lit = c_literal(M(i, j), as_float);
      } catch (const Error& e) {
        throw Error(fmt::format("observer codegen: {}({}, {}): {}", what, i, j, e.what()));
      }
      if (j) line += ", ";
      line += lit;
    }
    line += i + 1 < M.rows() ? "},\n" : "}\n";
    out += line;
  }
  out += "};\n";
  return out;
}

}  // namespace observer_c_detail

namespace {

// The names of the generated observer: PREFIX_OBSERVER (macros), prefix_observer (functions, types).
struct ObserverNames {
  std::string prefix, P, pre, real_t, state_t, zero;
};

ObserverNames observer_names(const CodegenSettings& options) {
  ObserverNames n;
  n.prefix = options.prefix;
  n.P = detail::upper_case(n.prefix) + "_OBSERVER";
  n.pre = n.prefix + "_observer";
  n.real_t = n.pre + "_real";
  n.state_t = n.pre + "_state";
  n.zero = c_literal(0.0, options.real == RealType::float32);
  return n;
}

// <prefix>_observer.h: sizes, the layout of theta, the state type and the three functions.
std::string write_observer_header(const mpc::AugmentedObserver& observer, const mpc::ParameterLayout& layout,
                                  const CodegenSettings& options, const ObserverNames& names,
                                  const std::string& banner) {
  const std::string &prefix = names.prefix, &P = names.P, &pre = names.pre, &real_t = names.real_t,
                    &state_t = names.state_t;
  const Index nx = observer.nx, nd = observer.nd, ny = observer.C.rows(), nu = observer.B.cols();
  std::string h;
  h += banner;
  h += fmt::format("#ifndef {0}_H\n#define {0}_H\n\n", P);
  h += "/* The estimate z = [x_hat; d_hat] of the augmented model z+ = A z + B u, y_m = C z, and the parameter\n"
       "   theta of the explicit law built from it; see the empc documentation, docs/codegen.md. Per sample:\n";
  h += fmt::format("   {0}_update(&s, x_meas, u_prev); {0}_parameter(&s, u_prev, r, theta);\n", pre) +
       fmt::format("   then {}_evaluate(theta, u) of the law generated with the same prefix. */\n\n", prefix);
  h += "#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n";
  h += fmt::format("#define {}_NX {} /* states x_hat */\n", P, nx);
  h += fmt::format("#define {}_ND {} /* disturbances d_hat */\n", P, nd);
  h += fmt::format("#define {}_NY {} /* measured outputs y_m = C_x x */\n", P, ny);
  h += fmt::format("#define {}_NU {} /* inputs */\n", P, nu);
  h += fmt::format("#define {}_N_THETA {} /* entries of theta: the law's {}_N_PARAMETER */\n\n", P, layout.size(),
                   detail::upper_case(prefix));
  h += "/* Where the parts of theta live (offset -1: not a part). */\n";
  h += fmt::format("#define {}_X_OFFSET {}\n", P, layout.x_offset);
  h += fmt::format("#define {}_U_PREV_OFFSET {}\n#define {}_NU_PREV {}\n", P, layout.u_prev_offset, P, layout.nu_prev);
  h += fmt::format("#define {}_R_OFFSET {}\n#define {}_NR {}\n", P, layout.r_offset, P, layout.nr);
  h += fmt::format("#define {}_D_OFFSET {}\n\n", P, layout.d_offset);
  h += fmt::format(
      "/* With the controller's header included first: its parameter must be this theta. */\n"
      "#if defined({0}_N_PARAMETER) && {0}_N_PARAMETER != {1}_N_THETA\n"
      "#error \"{2}_observer.h: the controller's {0}_N_PARAMETER is not the observer's {1}_N_THETA\"\n"
      "#endif\n\n",
      detail::upper_case(prefix), P, prefix);
  h += fmt::format("typedef {} {};\n\n", to_string(options.real), real_t);
  h += fmt::format(
      "/* The estimate z = [x_hat; d_hat]; started is 0 until the first update after a reset. */\n"
      "typedef struct {{\n  {0} z[{1}_NX + {1}_ND];\n  int started;\n}} {2};\n\n",
      real_t, P, state_t);
  h += fmt::format(
      "/* Forgets the estimate: the next update starts at z = [x_meas; 0]. */\n"
      "void {0}_reset({1}* s);\n\n"
      "/* One sample. The first update after a reset sets z = [x_meas; 0] (u_prev is not read). Afterwards\n"
      "   it predicts pred = A z + B u_prev (u_prev: the input applied since the last update) and corrects\n"
      "   z = pred + L (C_x x_meas - C pred), C_x the first {2}_NX columns of C. */\n"
      "void {0}_update({1}* s, const {3} x_meas[{2}_NX], const {3} u_prev[{2}_NU]);\n\n"
      "/* Writes theta = [x_hat, u_prev, r, d_hat] in the law's layout (the offsets above). u_prev ({2}_NU_PREV\n"
      "   entries) and r ({2}_NR entries) are read only when they are parts of theta (else they may be 0). */\n"
      "void {0}_parameter(const {1}* s, const {3} u_prev[], const {3} r[], {3} theta[{2}_N_THETA]);\n\n",
      pre, state_t, P, real_t);
  h += fmt::format("#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {}_H */\n", P);
  return h;
}

// <prefix>_observer.c: the model's tables, reset, update (predict and correct) and parameter.
std::string write_observer_source(const mpc::AugmentedObserver& observer, const mpc::ParameterLayout& layout,
                                  bool as_float, const ObserverNames& names, const std::string& banner) {
  namespace d = observer_c_detail;
  const std::string &P = names.P, &pre = names.pre, &real_t = names.real_t, &state_t = names.state_t,
                    &zero = names.zero;
  std::string c;
  c += banner;
  c += fmt::format("#include \"{}.h\"\n\n", pre);
  c += "/* The augmented model and the filter gain (row-major). */\n";
  c += d::observer_matrix_table(
      observer.A, "A", fmt::format("static const {} {}_A[{}_NX + {}_ND][{}_NX + {}_ND]", real_t, pre, P, P, P, P),
      as_float);
  c += d::observer_matrix_table(
      observer.B, "B", fmt::format("static const {} {}_B[{}_NX + {}_ND][{}_NU]", real_t, pre, P, P, P), as_float);
  c += d::observer_matrix_table(
      observer.C, "C", fmt::format("static const {} {}_C[{}_NY][{}_NX + {}_ND]", real_t, pre, P, P, P), as_float);
  c += d::observer_matrix_table(
      observer.L, "L", fmt::format("static const {} {}_L[{}_NX + {}_ND][{}_NY]", real_t, pre, P, P, P), as_float);
  c += "\n";
  c += fmt::format(
      "void {0}_reset({1}* s) {{\n"
      "  unsigned long i;\n"
      "  for (i = 0; i < {2}_NX + {2}_ND; ++i) s->z[i] = {3};\n"
      "  s->started = 0;\n"
      "}}\n\n",
      pre, state_t, P, zero);
  c += fmt::format(
      "void {0}_update({1}* s, const {3} x_meas[{2}_NX], const {3} u_prev[{2}_NU]) {{\n"
      "  {3} pred[{2}_NX + {2}_ND], innovation[{2}_NY], az, bu;\n"
      "  unsigned long i, j;\n"
      "  if (!s->started) {{\n"
      "    for (i = 0; i < {2}_NX; ++i) s->z[i] = x_meas[i];\n"
      "    for (i = 0; i < {2}_ND; ++i) s->z[{2}_NX + i] = {4};\n"
      "    s->started = 1;\n"
      "    return;\n"
      "  }}\n"
      "  /* pred = A z + B u_prev */\n"
      "  for (i = 0; i < {2}_NX + {2}_ND; ++i) {{\n"
      "    az = {4};\n"
      "    for (j = 0; j < {2}_NX + {2}_ND; ++j) az += {0}_A[i][j] * s->z[j];\n"
      "    bu = {4};\n"
      "    for (j = 0; j < {2}_NU; ++j) bu += {0}_B[i][j] * u_prev[j];\n"
      "    pred[i] = az + bu;\n"
      "  }}\n"
      "  /* innovation = C_x x_meas - C pred */\n"
      "  for (i = 0; i < {2}_NY; ++i) {{\n"
      "    az = {4};\n"
      "    for (j = 0; j < {2}_NX; ++j) az += {0}_C[i][j] * x_meas[j];\n"
      "    bu = {4};\n"
      "    for (j = 0; j < {2}_NX + {2}_ND; ++j) bu += {0}_C[i][j] * pred[j];\n"
      "    innovation[i] = az - bu;\n"
      "  }}\n"
      "  /* z = pred + L innovation */\n"
      "  for (i = 0; i < {2}_NX + {2}_ND; ++i) {{\n"
      "    az = {4};\n"
      "    for (j = 0; j < {2}_NY; ++j) az += {0}_L[i][j] * innovation[j];\n"
      "    s->z[i] = pred[i] + az;\n"
      "  }}\n"
      "}}\n\n",
      pre, state_t, P, real_t, zero);
  c += fmt::format(
      "void {0}_parameter(const {1}* s, const {3} u_prev[], const {3} r[], {3} theta[{2}_N_THETA]) {{\n"
      "  unsigned long i;\n",
      pre, state_t, P, real_t);
  c += fmt::format("  for (i = 0; i < {0}_NX; ++i) theta[{0}_X_OFFSET + i] = s->z[i];\n", P);
  if (layout.nu_prev > 0)
    c += fmt::format("  for (i = 0; i < {0}_NU_PREV; ++i) theta[{0}_U_PREV_OFFSET + i] = u_prev[i];\n", P);
  else
    c += "  (void)u_prev; /* not a part of theta */\n";
  if (layout.nr > 0)
    c += fmt::format("  for (i = 0; i < {0}_NR; ++i) theta[{0}_R_OFFSET + i] = r[i];\n", P);
  else
    c += "  (void)r; /* nothing is tracked */\n";
  c += fmt::format("  for (i = 0; i < {0}_ND; ++i) theta[{0}_D_OFFSET + i] = s->z[{0}_NX + i];\n}}\n", P);
  return c;
}

}  // namespace

GeneratedObserver generate_observer_c(const mpc::AugmentedObserver& observer, const mpc::ParameterLayout& layout,
                                      const CodegenSettings& options) {
  namespace d = observer_c_detail;
  const std::string& prefix = options.prefix;
  require(detail::is_c_identifier(prefix),
          fmt::format("codegen: prefix '{}' is not a C identifier (letters, digits and _, not starting with "
                      "a digit, at most 40 characters, no C keyword)",
                      prefix));
  require(!observer.empty(), "observer codegen: the observer is empty (an MPC without a disturbance model has none)");
  observer.validate();
  require(observer.B.cols() >= 1, "observer codegen: the observer has no inputs");
  require(observer.C.rows() >= 1, "observer codegen: the observer has no measured outputs");
  d::check_observer_layout(observer, layout);

  const bool as_float = options.real == RealType::float32;
  const ObserverNames names = observer_names(options);
  const Index nx = observer.nx, nd = observer.nd, ny = observer.C.rows(), nu = observer.B.cols();

  GeneratedObserver out;
  out.prefix = prefix;
  out.nx = nx;
  out.nd = nd;
  out.ny = ny;
  out.nu = nu;
  out.n_theta = layout.size();
  out.table_bytes = (as_float ? 4u : 8u) * static_cast<std::size_t>(observer.A.size() + observer.B.size() +
                                                                    observer.C.size() + observer.L.size());

  const std::string banner = fmt::format(
      "/* generated by empc {} from {}: the observer of offset-free MPC ({} states, {} disturbance{}, {} "
      "measured output{}); do not edit */\n",
      kVersion, d::observer_comment_text(options.source), nx, nd, nd == 1 ? "" : "s", ny, ny == 1 ? "" : "s");

  out.header = write_observer_header(observer, layout, options, names, banner);
  out.source = write_observer_source(observer, layout, as_float, names, banner);
  return out;
}

std::vector<std::string> write_generated_observer(const std::string& folder, const GeneratedObserver& code) {
  require(detail::is_c_identifier(code.prefix),
          fmt::format("observer codegen: prefix '{}' is not a C identifier", code.prefix));
  return detail::write_files(
      folder, {{code.prefix + "_observer.h", &code.header}, {code.prefix + "_observer.c", &code.source}});
}

}  // namespace empc::codegen
