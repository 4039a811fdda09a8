// empc codegen --controller mpc (codegen_online.hpp).
#include "codegen_online.hpp"

#include <fmt/format.h>

#include <cstdio>

#include "empc/codegen/online_codegen.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/io/spec.hpp"
#include "empc/mpc/fingerprint.hpp"

namespace empc::cli {
namespace {

// The Chebyshev centres of the regions of the solution file `path`, checked to be of this spec's problem.
std::vector<Vector> partition_centres(const std::string& path, const io::Spec& spec, const mpc::CondensedMpc& cm) {
  const explicit_::SolutionFile file = explicit_::load_solution(path);
  if (file.solution.p != cm.qp.p())
    throw InputError(
        path, "parameters",
        fmt::format("the solution has {} parameters, the spec {} has {}", file.solution.p, spec.path, cm.qp.p()));
  if (file.problem.empty()) {
    std::fprintf(stderr,
                 "empc: warning: %s does not record the MPC problem it was made for (an older file): it is not "
                 "checked against %s\n",
                 path.c_str(), spec.path.c_str());
  } else if (const std::string key = mpc::first_difference(file.problem, mpc::fingerprint(spec.mpc)); !key.empty()) {
    throw InputError(path, "problem",
                     fmt::format("the solution was made for another {} than the spec {} has", key, spec.path));
  }
  std::vector<Vector> centres;
  for (const auto& r : file.solution.regions) centres.push_back(r.center);
  return centres;
}

}  // namespace

int run_online_codegen(const OnlineCodegenCliOptions& o) {
  codegen::OnlineCodegenSettings opt;
  opt.prefix = o.prefix;
  opt.real = codegen::parse_real_type(o.real);
  opt.max_iterations = o.max_iterations;
  opt.source = o.spec;
  require(o.max_iterations >= 1, fmt::format("--max-iterations: expected at least 1, got {}", o.max_iterations));
  require(o.samples >= 0, fmt::format("--samples: expected at least 0, got {}", o.samples));
  require(o.certify_pieces >= 1, fmt::format("--certify-pieces: expected at least 1, got {}", o.certify_pieces));
  const io::Spec spec = io::load_spec(o.spec, o.sets);
  const mpc::CondensedMpc cm = mpc::condense(spec.mpc);
  opt.output_names = spec.mpc.input_names;
  codegen::IterationSettings is;
  is.samples = o.samples;
  is.qp.max_iterations = o.max_iterations;
  if (!o.partition.empty()) {
    is.points = partition_centres(o.partition, spec, cm);
    is.points_label = fmt::format("Chebyshev centres of the regions of {}", o.partition);
  }
  // Generated before anything is written, so that misuse stops with no file half-written.
  const codegen::IterationMeasurement measured = codegen::measure_iterations(cm.qp, is);
  codegen::IterationCertificate certificate;
  if (o.certify) {
    // With the generated code's own tolerances and cap.
    codegen::CertifySettings cs;
    const codegen::OnlineTolerances tol = codegen::online_tolerances(opt.real);
    cs.qp.primal_tolerance = tol.primal;
    cs.qp.dual_tolerance = tol.dual;
    cs.qp.pivot_tolerance = tol.pivot;
    cs.qp.max_iterations = o.max_iterations;
    cs.max_pieces = o.certify_pieces;
    certificate = codegen::certify_iterations(cm.qp, cs);
  }
  const codegen::GeneratedOnlineCode code =
      codegen::generate_online_c(cm, opt, &measured, o.certify ? &certificate : nullptr);
  codegen::write_generated(o.output, code);
  const auto& r = code.report;
  fmt::print(
      "{}/{}.h, {}.c, CMakeLists.txt, main.c: the online MPC of a QP of {} variables and {} constraints ({} without "
      "variables) over {} parameters; {} reals: tables {} bytes, workspace {} bytes; at most {} iterations "
      "(--max-iterations)\n",
      o.output, code.code.prefix, code.code.prefix, r.n_variable, r.n_constraint + r.n_zero_rows, r.n_zero_rows,
      r.n_parameter, codegen::to_string(opt.real), r.table_bytes, r.workspace_bytes, opt.max_iterations);
  fmt::print("  iterations: {}\n", measured.statement());
  if (o.certify)
    fmt::print("  certificate: {} ({:.1f} s, {} LPs)\n", certificate.statement(), certificate.seconds, certificate.lps);
  if (measured.feasible() == 0)
    fmt::print(stderr, "empc: warning: no feasible parameter was found to measure the iteration count on\n");
  return 0;
}

}  // namespace empc::cli
