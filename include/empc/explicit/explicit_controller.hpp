#pragma once
// The piecewise-affine law of an explicit solution, ready for online evaluation: the regions'
// half-spaces and the output laws in flat arrays, located by
//   * sequential search (the paper's method: scan the regions in order until one holds the parameter),
//   * a binary search tree over the regions' hyperplanes (search_tree.hpp, build_search_tree), whose
//     leaves are checked, so a parameter outside the feasible set is reported as such,
//   * a warm-started neighbour walk from the previously found region (closed loop), which falls back
//     to the tree (or the sequential search) when it is stuck or runs out of steps.
// Every evaluation path allocates nothing, recurses nowhere and has a stated worst-case cost.
//
// Optionally the law's output is clamped to [out_min, out_max] online (set_output_bounds). That is
// exact for an MPC law whenever each region's stored law equals the original one after clamping,
// which the merging with clipping (merge.hpp) guarantees.
//
// Optionally the controller is point symmetric (set_mirror, made by symmetric_half in symmetry.hpp):
// its regions cover only the half c'theta <= 0 of an odd law u(-theta) = -u(theta), and every
// function that takes a parameter first maps theta to -theta when c'theta > 0 (and negates the
// output). Region indices then refer to the stored half.
#include <functional>
#include <string>
#include <vector>

#include "empc/explicit/search_tree.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::explicit_ {

enum class EvalStatus : int {
  found = 0,
  outside = 1,  ///< the parameter lies in no region: outside the feasible set (or the region of interest)
};

/// How a region holds a parameter: within its rows (every a'theta <= b), only within the tolerance
/// (just past one of its facets), or not. Every search gives a parameter that some region holds within
/// its rows that region's law, not that of a neighbour it is just past (whose law may be steep); and one
/// that regions hold only within the tolerance, the law of the region it is least far past (its largest
/// excess a'theta - b is the least; the first such region on a tie).
enum class Containment : int { outside = 0, tolerated = 1, inside = 2 };

/// The excess of a parameter over a region's rows: the largest a'theta - b, at least 0 (0: within its
/// rows), or a negative value when a row is violated by more than the tolerance (outside).
inline Containment containment_of_excess(double excess) {
  return excess < 0 ? Containment::outside : excess > 0 ? Containment::tolerated : Containment::inside;
}

/// Worst-case work of one evaluation. A half-space test is one row a'theta <= b (p multiply-adds).
struct EvaluationCost {
  int depth = 0;  ///< tree depth (internal nodes on the longest root-leaf path); 0 for sequential
  long max_halfspace_tests =
      0;  ///< tree hyperplanes + leaf-check rows + a lattice leaf's extra laws (sequential: all rows)
  long max_multiply_adds = 0;  ///< p per half-space test plus q p for the law
  long law_multiply_adds = 0;  ///< q p: the affine law alone
};

/// Bytes of the tables that an evaluation needs (reals in double or float, indices as 32-bit ints).
struct Footprint {
  long reals = 0;    ///< number of real entries
  long indices = 0;  ///< number of integer entries
  long bytes_double() const { return 8 * reals + 4 * indices; }
  long bytes_float() const { return 4 * reals + 4 * indices; }
};

/// An affine limit of one output: output <= a'theta + b (upper) or >= a'theta + b (lower).
struct OutputLimit {
  Index output = 0;
  Vector a;  ///< p
  double b = 0.0;
  bool upper = true;
};

/// One region of a piecewise-affine law: {theta : E theta <= e}, output K theta + k.
struct PwaRegion {
  Matrix E;  ///< rows x p
  Vector e;
  Matrix K;  ///< q x p
  Vector k;
  std::vector<int> neighbours;  ///< per row of E: region across that facet, -1 unknown (may be empty: all -1)
};

class ExplicitController {
public:
  ExplicitController() = default;
  /// The law's output is z.head(n_output) of each region.
  ExplicitController(const mpqp::ExplicitSolution& solution, Index n_output);
  /// From regions directly (all of p parameters and q outputs).
  ExplicitController(const std::vector<PwaRegion>& regions, Index p, Index q);

  Index n_parameter() const { return p_; }
  Index n_output() const { return q_; }
  Index n_regions() const { return static_cast<Index>(start_.size()) - 1; }
  /// Total number of half-space rows over all regions.
  Index n_rows() const { return static_cast<Index>(e_.size()); }
  Index region_rows(int r) const {
    return start_[static_cast<std::size_t>(r) + 1] - start_[static_cast<std::size_t>(r)];
  }
  /// Region r as a PwaRegion (allocates; for offline use).
  PwaRegion region(int r) const;

  /// Region holding theta by sequential search: the first region that holds it within its rows, else
  /// the one it is least far past of those that hold it within `tol_`, else -1. Allocates nothing.
  int locate_sequential(const double* theta) const;
  /// Whether region r holds theta within `tol_` (mirrored first when the controller is point symmetric).
  bool contains(int r, const double* theta) const;
  /// Whether the stored rows of region r hold at theta within `tol_`, never mirrored (offline geometry).
  bool contains_stored(int r, const double* theta) const {
    return containment_stored(r, theta) != Containment::outside;
  }
  /// How region r holds theta (mirrored first when the controller is point symmetric).
  Containment containment(int r, const double* theta) const;
  /// How the stored rows of region r hold theta, never mirrored. A NaN or infinite theta is outside.
  Containment containment_stored(int r, const double* theta) const {
    return containment_of_excess(excess_stored(r, theta));
  }
  /// The excess of theta over region r's stored rows (containment_of_excess), never mirrored.
  double excess_stored(int r, const double* theta) const;
  /// The excess of theta over region r (mirrored first when the controller is point symmetric).
  double excess(int r, const double* theta) const;
  /// Writes the law of region r at theta into out (n_output entries), clamped when output bounds are
  /// set; for a point-symmetric controller, at -theta and negated when c'theta > 0.
  void apply_law(int r, const double* theta, double* out) const;
  /// locate_sequential + apply_law.
  EvalStatus evaluate(const double* theta, double* out) const;
  EvalStatus evaluate(const Vector& theta, Vector& out) const;

  // ---- Search tree
  /// Installs a tree (from build_search_tree on this controller); throws empc::Error naming the first
  /// fault (SearchTree::fault) if it does not fit.
  void set_search_tree(SearchTree tree);
  bool has_search_tree() const { return has_tree_; }
  const SearchTree& search_tree() const { return tree_; }
  /// Region holding theta via the tree and its leaf check, or -1. At a law leaf the region returned
  /// has the law of the region holding theta (and may not hold theta itself). Without a tree:
  /// sequential. Allocates nothing.
  int locate_tree(const double* theta) const;
  EvalStatus evaluate_tree(const double* theta, double* out) const;

  // ---- Neighbour walk
  /// Walks from region `start` across the most violated facet towards theta, at most `max_walk_steps()`
  /// steps; falls back to the tree (or the sequential search) when stuck (unknown neighbour, cycle,
  /// step limit) or when start < 0. Returns the region or -1. `steps` (optional) receives the walk's
  /// steps (-1 when it fell back; a fallback to a tree's law leaf returns a region with theta's law,
  /// which need not hold theta). A walk that reaches a region holding theta only within the tolerance
  /// returns the region across its most violated facet when that one holds theta within its rows, and
  /// otherwise falls back. Allocates nothing.
  int locate_walk(const double* theta, int start, int* steps = nullptr) const;
  /// locate_walk from `region` (in: the previous region or -1; out: the region found or -1) + apply_law.
  EvalStatus evaluate_walk(const double* theta, double* out, int& region) const;
  int max_walk_steps() const { return max_walk_steps_; }
  void set_max_walk_steps(int steps);
  /// Region across row `row` of region r (-1: unknown or boundary); row counts from 0 within r.
  int neighbour(int r, Index row) const;

  // ---- Output clamping (see the file comment)
  void set_output_bounds(const Vector& out_min, const Vector& out_max);
  /// Affine limits on the output, applied after the constant bounds: an upper limit caps output i at
  /// a'theta + b, a lower one raises it to that (e.g. the move-rate bounds u_prev + du_min <= u0 <=
  /// u_prev + du_max of an MPC law, with a the unit vector of u_prev). Exact when the stored laws
  /// satisfy them, as the first move of an MPC law satisfies its own constraints. Empty: none.
  void set_output_limits(std::vector<OutputLimit> limits);
  const std::vector<OutputLimit>& output_limits() const { return limits_; }
  bool clamps_output() const { return clamp_; }
  const Vector& output_min() const { return out_min_; }
  const Vector& output_max() const { return out_max_; }

  // ---- Point symmetry (see the file comment)
  static constexpr Index kMaxMirroredParameters = 64;  ///< set_mirror refuses more parameters
  /// Declares the stored regions to be the half normal'theta <= 0 of an odd law (normal: p entries,
  /// unit length); an empty vector removes it. Offline: does not check the regions (symmetric_half does).
  void set_mirror(const Vector& normal);
  bool mirrored() const { return mirror_.size() > 0; }
  /// The mirror's unit normal c (empty when not point symmetric).
  const Vector& mirror() const { return mirror_; }
  /// -1 when theta is mirrored (c'theta > 0), else +1 (also when not point symmetric).
  double mirror_sign(const double* theta) const;
  /// Why clamps (constant bounds when `clamp`, affine limits) are not odd, as a point-symmetric
  /// controller needs them; empty when they are.
  static std::string odd_clamps_fault(bool clamp, const Vector& lo, const Vector& hi,
                                      const std::vector<OutputLimit>& limits);

  // ---- Cost and size
  /// Worst case of the sequential search: all rows of all regions, plus the law (a point-symmetric
  /// controller adds its mirror test, one half-space test, to every cost).
  EvaluationCost sequential_cost() const;
  /// Worst case of the tree: max over root-leaf paths of its depth plus its leaf-check rows, plus the law.
  /// Without a tree: the sequential cost.
  EvaluationCost tree_cost() const;
  /// Worst case of the walk: max_walk_steps() + 2 regions of the largest size (the last one across a
  /// facet that theta is just past), then the tree's worst case.
  EvaluationCost walk_cost() const;
  /// Region tables (E, e, laws, row starts, the mirror's normal; the neighbour table of the walk counts
  /// as indices).
  Footprint footprint() const;
  /// The tree tables (hyperplanes, offsets, nodes, leaf lists); empty without a tree.
  Footprint tree_footprint() const;

  double tolerance() const { return tol_; }
  /// Whether the regions partition the whole feasible set, a convex set (an mpQP solution with
  /// status solved, or a merge of one): what law leaves with boundary checks need.
  bool complete() const { return complete_; }
  void set_complete(bool complete) { complete_ = complete; }

  /// Raw tables (row-major): rows of region r are start()[r] .. start()[r+1] of E (p each) and e.
  const std::vector<double>& E_table() const { return E_; }
  const std::vector<double>& e_table() const { return e_; }
  const std::vector<Index>& start_table() const { return start_; }
  /// Per region q x (p + 1), row-major [K k].
  const std::vector<double>& law_table() const { return law_; }
  /// Whether regions a and b have the same stored law within a relative 1e-10.
  bool same_law(int a, int b) const;

private:
  // The operations on a parameter of the stored half (never mirrored).
  int locate_sequential_raw(const double* theta) const;
  void apply_law_raw(int r, const double* theta, double* out) const;
  int locate_tree_raw(const double* theta) const;
  int locate_walk_raw(const double* theta, int start, int* steps = nullptr) const;
  int walk_fallback(const double* theta) const;
  template <int P>
  int locate_tree_fixed(const double* theta) const;
  const double* to_half(const double* theta, double* buf, bool& flip) const;
  void negate_if(bool flip, double* out) const;
  static void require_odd_clamps(bool clamp, const Vector& lo, const Vector& hi,
                                 const std::vector<OutputLimit>& limits);

  Index p_ = 0, q_ = 0;
  double tol_ = 1e-9;
  std::vector<double> E_;  // all rows, row-major, p_ each
  std::vector<double> e_;
  std::vector<Index> start_;  // region r: rows start_[r] .. start_[r+1]
  std::vector<double> law_;   // per region: q_ x (p_ + 1), row-major [K k]
  std::vector<int> neigh_;    // per row: region across it, -1 unknown
  int max_walk_steps_ = 32;
  bool complete_ = false;

  bool clamp_ = false;
  Vector out_min_, out_max_;
  std::vector<OutputLimit> limits_;

  Vector mirror_;  // point symmetry: unit normal of the stored half's boundary (empty: none)

  bool has_tree_ = false;
  SearchTree tree_;
  std::vector<double> tree_planes_;  // per hyperplane: p_ coefficients then the offset
  std::vector<int> tree_nodes_;      // per node: hyperplane, true child, false child
  std::vector<int> leaf_start_, leaf_list_;
  std::vector<int> leaf_law_;                      // per leaf: law region, -1 region leaf (empty: none)
  std::vector<int> check_start_, check_list_;      // per leaf: codes 2 h + s of its checks
  std::vector<int> lattice_start_, lattice_list_;  // per leaf: a lattice leaf's law regions
  std::vector<int> term_start_;                    // per leaf: its terms, indices into term_begin_
  std::vector<int> term_begin_, term_entry_;       // per term: its laws (positions in the leaf's list)
};

}  // namespace empc::explicit_
