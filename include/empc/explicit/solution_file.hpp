#pragma once
// The solution file: an explicit solution with what it was made from, versioned and checksummed, in
// one of two formats (docs/formats.md):
//   * JSON text (version 1): a first line with a small JSON header {"format": "empc-solution",
//     "version": 1, "bytes": N, "checksum": "fnv1a64:<16 hex digits>"} and then exactly N bytes of
//     JSON payload, whose FNV-1a 64-bit hash is the checksum;
//   * binary (version 2): little-endian, a fixed header, the metadata as JSON, then flat arrays of the
//     regions' rows, laws, neighbours and active sets, checksummed block by block, so that a reader can
//     map the file and check only the parts it reads (solution_view.hpp).
// Both carry the same content and read back bit for bit. A truncated, corrupted or wrong-version file
// is rejected with an empc::InputError naming the file and the reason. Files are written atomically.
#include <string>
#include <string_view>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpc/fingerprint.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {

inline constexpr int kSolutionJsonVersion = 1;
inline constexpr int kSolutionBinaryVersion = 2;

enum class SolutionFormat { json, binary };
std::string_view to_string(SolutionFormat format);  ///< "json" / "binary"
/// Parses "json" / "binary"; throws empc::Error naming the choices.
SolutionFormat parse_solution_format(std::string_view name);
/// The format a path asks for: JSON for a name ending in ".json", binary otherwise.
SolutionFormat solution_format_for(const std::string& path);
/// Whether bytes start as a binary solution file does (its magic number).
bool is_binary_solution(std::string_view bytes);

struct SolutionFile {
  mpqp::ExplicitSolution solution;
  std::string kind;    ///< "mpc" (made from an MPC spec) or "mpqp" (from an mpQP file)
  std::string source;  ///< path of the spec or mpQP file it was made from
  std::string name;
  Index n_output = 0;  ///< the law's output: z.head(n_output) (u0 for "mpc", all of z for "mpqp")
  std::vector<std::string> output_names;
  mpc::ParameterLayout layout;  ///< for "mpc": where x, u_prev, r and d live in theta
  Vector u_min, u_max;          ///< for "mpc": input bounds (empty: none)
  Vector du_min, du_max;        ///< for "mpc": move-rate bounds on u0 - u_prev (empty: none; optional in files)
  double dt = 0.0;              ///< for "mpc": sampling time
  /// for "mpc": the fingerprint of the MPC problem it was computed for (mpc/fingerprint.hpp; empty in
  /// files written before it was recorded)
  std::vector<mpc::FingerprintPart> problem;
  /// for an offset-free "mpc" (a layout with d): the observer of [x; d] (empty otherwise)
  mpc::AugmentedObserver observer;
};

/// The file's bytes in `format`. The binary format refuses (empc::Error) a solution whose regions
/// carry multipliers' laws (K_dual) only in part.
std::string serialize_solution(const SolutionFile& file, SolutionFormat format = SolutionFormat::json);
/// Reads either format (told apart by the first bytes).
SolutionFile parse_solution(std::string_view bytes, const std::string& path);
/// Writes atomically, in solution_format_for(path).
void save_solution(const std::string& path, const SolutionFile& file);
void save_solution(const std::string& path, const SolutionFile& file, SolutionFormat format);
/// Reads either format; a binary file is mapped, not copied.
SolutionFile load_solution(const std::string& path);

/// For an "mpc" solution: the first move's own constraints as clamps of `law` (the controller of
/// this file's solution), exact because the law satisfies them: the input bounds as output bounds
/// and, when u_prev is a parameter, the move-rate bounds as affine limits u_prev + du_min <= u0 <=
/// u_prev + du_max. They let the search tree leave saturated regions to the clamp
/// (build_search_tree). Does nothing for an "mpqp" solution or when the bounds are absent.
void install_mpc_limits(const SolutionFile& file, ExplicitController& law);
/// The same from the MPC problem and the parameter layout of its condensed QP (mpc::condense).
void install_mpc_limits(const mpc::MpcProblem& problem, const mpc::ParameterLayout& layout, ExplicitController& law);

/// FNV-1a, 64 bit.
std::uint64_t fnv1a64(std::string_view bytes);

}  // namespace empc::explicit_
