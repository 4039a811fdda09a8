#pragma once
// The tables of the generated online MPC (internal): the condensed QP put into the least-distance form
// that qp::DualActiveSetSolver::setup computes, with the parametric parts folded in, rounded to the
// real type. Read by the writers of the header and the source (online_writers.hpp).
#include <vector>

#include "empc/codegen/online_codegen.hpp"

namespace empc::codegen {

struct OnlineTables {
  Index n = 0, m = 0, p = 0, q = 0;  ///< variables, constraint rows with variables, parameters, outputs
  /// Unit rows M_i = (A R^{-1})_i / |(A R^{-1})_i| of the rows with variables (H = R'R), m x n.
  std::vector<std::vector<double>> M;
  /// [D d0] per row (m x (p + 1)): the offsets d = D theta + d0 of M u <= d, i.e.
  /// d_i = (b_i + B_i theta) / |(A R^{-1})_i| + M_i R^{-T} (f + F theta).
  std::vector<std::vector<double>> d;
  /// The first q rows of R^{-1} (q x n) and [G g0] (q x (p + 1)) with G theta + g0 = (H^{-1} (F theta +
  /// f)).head(q): u0 = out_u u - (G theta + g0) for the least-distance solution u.
  std::vector<std::vector<double>> out_u, out_p;
  /// [B_i b_i] of the rows without variables (each requires 0 <= b_i + B_i theta).
  std::vector<std::vector<double>> zero_row_b;
  std::vector<Index> rows;  ///< the row of A of each row of M
  /// An interior-ish example parameter for main.c: the middle of the finite parameter bounds (0 where
  /// unbounded).
  std::vector<double> example_param;
  OnlineCodegenReport report;
};

/// Builds the tables and checks the input (see generate_online_c); every number is checked to be
/// finite and, for float, within float's range.
OnlineTables make_online_tables(const mpc::ParametricQp& qp, Index n_output, const OnlineCodegenSettings& settings);

/// The parameter box of the QP: its bounds, its feasible extent (LPs) where a bound is infinite; throws
/// empc::Error naming `who` when a parameter is unbounded over the feasible set.
void parameter_box(const mpc::ParametricQp& qp, Vector& lo, Vector& hi, const char* who);

/// <prefix>.h, <prefix>.c, main.c and CMakeLists.txt of the online MPC.
std::string write_online_header(const OnlineTables& t, const OnlineCodegenSettings& settings);
std::string write_online_source(const OnlineTables& t, const OnlineCodegenSettings& settings);
std::string write_online_example(const OnlineTables& t, const OnlineCodegenSettings& settings);
std::string write_online_cmake(const OnlineTables& t, const OnlineCodegenSettings& settings);

}  // namespace empc::codegen
