#pragma once
// C99 code of the online MPC (docs/codegen.md, "The online MPC"): the condensed QP's data as static
// const tables and a dual active-set solver that repeats, step for step, the library's
// qp::DualActiveSetSolver on that QP (cold-started). For targets where an explicit law's tables are too
// large. The folder holds the same four files as the explicit law's (generate_c): `<prefix>.h`,
// `<prefix>.c`, `CMakeLists.txt` and `main.c`.
//
//   int <prefix>_evaluate(const <prefix>_real param[N_PARAMETER], <prefix>_real u[N_OUTPUT]);
//
// returns <PREFIX>_FOUND (0) and writes u0 = z.head(N_OUTPUT), or a failure status with u untouched.
// param is the parameter theta of the condensed QP (mpc::ParameterLayout), the same as the explicit
// law's of the same spec.
#include <string>
#include <vector>

#include "empc/codegen/codegen.hpp"
#include "empc/codegen/online_certify.hpp"
#include "empc/codegen/online_iterations.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpc/parametric_qp.hpp"

namespace empc::codegen {

/// The status codes of the generated solver (<PREFIX>_FOUND .. <PREFIX>_NOT_FINITE).
enum class OnlineStatus : int {
  found = 0,            ///< u written
  infeasible = 1,       ///< the QP at this parameter has no solution
  iteration_limit = 2,  ///< <PREFIX>_MAX_ITERATIONS working-set changes without an answer
  numerical_error = 3,  ///< the final working set did not hold to the factor's accuracy
  not_finite = 4,       ///< an entry of param is NaN or infinite
};

struct OnlineCodegenSettings {
  /// C identifier: functions <prefix>_..., macros <PREFIX>_... (the explicit law's default: the online MPC
  /// is a drop-in replacement, with the same evaluate and the same FOUND = 0)
  std::string prefix = "empc_controller";
  RealType real = RealType::float64;
  /// <PREFIX>_MAX_ITERATIONS, the cap on working-set changes (>= 1); the library's QpSettings default,
  /// so that by default the generated code stops where the library does.
  int max_iterations = 1000;
  std::string source = "<memory>";                         ///< what the code is generated from, for the banner
  std::vector<std::string> parameter_names, output_names;  ///< optional, for comments
};

/// Sizes of the generated solver.
struct OnlineCodegenReport {
  Index n_parameter = 0, n_output = 0;
  Index n_variable = 0;             ///< z (the condensed QP's n)
  Index n_constraint = 0;           ///< rows of A with variables (<PREFIX>_N_CONSTRAINT)
  Index n_zero_rows = 0;            ///< rows of A without variables (each checks 0 <= b + B theta)
  std::size_t table_bytes = 0;      ///< bytes of all static const tables
  std::size_t workspace_bytes = 0;  ///< sizeof(<prefix>_workspace) as the generator counts it (ints of 4 bytes)
  /// The tolerances written into the header (double: the library's QpSettings defaults).
  double primal_tolerance = 0, dual_tolerance = 0, pivot_tolerance = 0, accuracy = 0;
  IterationMeasurement iterations;   ///< as given to generate_online_c (empty: not measured)
  IterationCertificate certificate;  ///< as given to generate_online_c (default: not certified, not tried)
  bool certificate_tried = false;
};

struct GeneratedOnlineCode {
  GeneratedCode code;  ///< the four files (code.stats: n_parameter and n_output only)
  OnlineCodegenReport report;
};

/// Generates the online solver of `qp` whose first `n_output` variables are the output. `measured` and
/// `certificate` (optional) go into the header's comment. Throws empc::Error on misuse: an invalid prefix or
/// iteration cap, n_output out of range, a QP that does not validate or has no constraint with
/// variables, numbers that are not finite or overflow float.
GeneratedOnlineCode generate_online_c(const mpc::ParametricQp& qp, Index n_output,
                                      const OnlineCodegenSettings& settings = {},
                                      const IterationMeasurement* measured = nullptr,
                                      const IterationCertificate* certificate = nullptr);
/// For a condensed MPC: the output is u0 (cm.nu entries), the names from the QP and the problem.
GeneratedOnlineCode generate_online_c(const mpc::CondensedMpc& cm, const OnlineCodegenSettings& settings = {},
                                      const IterationMeasurement* measured = nullptr,
                                      const IterationCertificate* certificate = nullptr);

/// The settings' tolerances of the generated solver for a real type: for double the library's
/// (qp::QpSettings defaults, and 1e-8 for the final accuracy check), for float larger ones
/// (docs/codegen.md).
struct OnlineTolerances {
  double primal, dual, pivot, accuracy;
};
OnlineTolerances online_tolerances(RealType real);

/// Writes the four files into `folder` (created when missing), each atomically. Returns their paths.
std::vector<std::string> write_generated(const std::string& folder, const GeneratedOnlineCode& code);

}  // namespace empc::codegen
