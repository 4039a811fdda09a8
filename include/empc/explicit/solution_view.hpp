#pragma once
// A binary solution file (format version 2, solution_file.hpp) evaluated in place: the file is mapped,
// not read, and an evaluation touches only what it needs:
//   * a short walk from the previous evaluation's region (a trajectory's next parameter is near it),
//   * else the regions' Chebyshev centres, to start from the region whose centre is nearest the parameter,
//   * the regions on a walk from there across the most violated facet to a region that holds the
//     parameter (a subdivision walk, Wang, Jones and Maciejowski 2007, as
//     ExplicitController::locate_walk),
//   * that region's law.
// When the walk is stuck (a facet without a known neighbour, a cycle, the step limit), every region is
// scanned in order, which also decides that a parameter lies in no region. Each 64 KiB block of the
// file is checked against its checksum the first time it is read, and each region's numbers are
// checked finite when it is first used, so a corrupted file fails with an InputError naming the file
// instead of answering. Not thread-safe (the checks are recorded in place); one view per thread.
#include <cstdint>
#include <memory>
#include <string>

#include "empc/core/mapped_file.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/solution_file.hpp"

namespace empc::explicit_ {

class SolutionView {
public:
  /// Maps a binary solution file and checks its header, its block table and its metadata. Throws
  /// InputError naming the file (also for a JSON file: load_solution reads those).
  explicit SolutionView(const std::string& path);
  ~SolutionView();
  SolutionView(SolutionView&&) noexcept;
  SolutionView& operator=(SolutionView&&) noexcept;

  /// Everything but the regions (solution.regions is empty).
  const SolutionFile& metadata() const { return meta_; }
  Index n_regions() const;
  Index n_parameter() const { return meta_.solution.p; }
  Index n_output() const { return meta_.n_output; }
  /// Half-space tolerance of containment, as ExplicitController's.
  double tolerance() const { return tol_; }

  /// A region that holds theta (within the tolerance), or -1 when none does; one that holds it within
  /// its rows when there is one (ExplicitController::locate_sequential's rule).
  int locate(const double* theta) const;
  /// locate, then the region's law: z.head(n_output) = K theta + k (no clamping).
  EvalStatus evaluate(const double* theta, double* out) const;
  /// Whether region r holds theta within the tolerance (false for an index out of range).
  bool contains(int r, const double* theta) const { return containment(r, theta) != Containment::outside; }
  /// How region r holds theta (outside for an index out of range).
  Containment containment(int r, const double* theta) const;

  /// Of the last locate: the walk's steps (-1: it fell back to the scan of every region).
  int last_walk_steps() const { return last_steps_; }
  /// Bytes of the file checked so far (read and hashed): the header, the table, the blocks touched.
  std::uint64_t bytes_checked() const;
  std::uint64_t file_bytes() const;
  /// The header's hash of the problem the solution was made for (docs/formats.md; 0: none recorded).
  std::uint64_t problem_hash() const;

  /// The walk's step limits: from the previous answer (then from the nearest centre), and from the
  /// nearest centre (then the scan of every region).
  static constexpr int kWarmWalkSteps = 8;
  static constexpr int kMaxWalkSteps = 100000;

private:
  struct Impl;  // the layout and what has been checked
  int nearest_centre(const double* theta) const;
  int walk(const double* theta, int start, int max_steps) const;
  int scan(const double* theta) const;
  void check_region(int r) const;  // its row starts in order, its numbers finite, its neighbours in range
  MappedFile map_;
  SolutionFile meta_;
  double tol_ = 1e-9;
  std::unique_ptr<Impl> impl_;
  mutable int last_steps_ = -1;
  mutable int previous_ = -1;  // the last region found
};

}  // namespace empc::explicit_
