#pragma once
// The builder of the binary search tree (Tondel, Johansen and Bemporad 2003) with law leaves, see
// search_tree.hpp and build_search_tree. Internal to the library.
//
// A node is a cell C (the half-spaces on its path) and the parts R n C of the regions R that meet C
// with an interior. Every part carries points inside it (witnesses): at the root the Chebyshev
// centre and the LP maximisers along +-each axis, further down the parent's witnesses that lie on
// the child's side plus the maximisers of the LPs that proved a part straddles a plane (any plane
// settled for the node, chosen or not). The side of a part
// with respect to a hyperplane h is
//   * known exactly when R has a row on h, or R's bounding box lies on one side of h;
//   * "both" for sure when two witnesses lie strictly on opposite sides;
//   * otherwise estimated from the witnesses while scoring, and settled by one or two LPs over R n C
//     for the shortlisted hyperplanes (an LP that finds the part crossing h adds a witness).
// The children receive exactly the parts that meet them with an interior (up to the tolerance).
//
// The builder's steps, each in a file named after it:
//   tree_builder.cpp      the algorithm: run, the recursive build (a leaf, or the best split and both
//                         children), the choice of the split (candidates, estimates, exact scores)
//   tree_tasks.cpp        the subtrees built in parallel below the top of the tree, and the
//                         assembly of the finished tree in depth-first order
//   tree_prepare.cpp      preparation: the regions' planes, laws, boxes and witnesses, the saturated
//                         regions, the boundary rows and the rows across which the law changes
//   tree_sides.cpp        the side of a part with respect to a plane: known, estimated, exact
//   tree_leaf_checks.cpp  leaves: the law of a law leaf, its boundary checks (pruned, or split
//                         between two children when its path grows too long), region leaves
//   tree_lattice.cpp      lattice leaves: a pass over the finished tree (tree_lattice.hpp)
//   tree_hoist.cpp        hoisting shared boundary checks: a pass over the finished tree (tree_hoist.hpp)
#include <atomic>
#include <chrono>
#include <limits>
#include <map>
#include <memory>
#include <mutex>
#include <utility>
#include <vector>

#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/search_tree.hpp"
#include "empc/qp/lp_solver.hpp"
#include "explicit/box_index.hpp"
#include "mpqp/work_pool.hpp"

namespace empc::explicit_::detail {

/// The side of a part with respect to a plane a'x <= b: bit 1 "true" (a'x <= b), bit 2 "false".
enum Side : int { side_true = 1, side_false = 2, side_both = 3 };

struct Plane {
  Vector a;  // unit norm, first non-zero entry positive
  double b = 0;
  Vector abs_a;  // |a|, entrywise
};

struct RegionData {
  std::vector<int> plane;         // per row: plane id
  std::vector<signed char> sign;  // per row: +1 the row is a'x <= b, -1 it is a'x >= b
  std::vector<char> boundary;     // per row: on the boundary of the feasible set (1; 2 a candidate
                                  // before find_feasible_rows settles it)
  std::vector<char> law_change;   // per row: 0 same law across, 1 a change next to a saturated region,
                                  // 2 a change between unsaturated laws (or an unknown neighbour)
  int law = 0;
  int limit = -1;                 // the output limit its law equals (a saturated region), or -1
  std::vector<int> signed_plane;  // per row: 2 plane + (sign < 0), or a negative value for no plane
  Vector lo, hi;                  // bounding box
  Vector centre, radius;          // the box's centre and half widths (when it is finite)
  bool finite_box = false;
  std::vector<double> points;  // witnesses inside the region (p each), its Chebyshev centre first
  double ball_radius = 0;      // its Chebyshev radius (0: no witnesses)
};

/// A region's part in a node's cell.
struct Part {
  int region = 0;
  bool hard = false;           // a saturated part that the node's law does not reproduce
  std::vector<double> points;  // witnesses inside R n C (p each, within the tolerance)
  // Planes the part lies on one side of, settled by LP here or in an ancestor's cell (the part is a
  // subset of its ancestors' parts, so their one-sided answers hold for it): plane id and side.
  std::vector<std::pair<int, int>> settled;
  // The cell's planes that cut R's part (it lay on both sides when its ancestor was split by them),
  // with their signs as on path_: the part lies within the half-spaces of the path's other planes.
  std::vector<std::pair<int, int>> cuts;
  // Optimal vertices of earlier LPs over the part (at most Builder::kStarts, the latest last): their
  // rows of the part's LP table (p each) and points (p each). An LP starts at the one of least cost.
  std::vector<int> start_rows;
  std::vector<double> start_points;
  // R's rows and the rows of `cuts`, scaled for the LP solver (built on first use; a child that no
  // plane cut shares its parent's).
  qp::LpTable lp;
};

/// A part's side of a plane, settled exactly.
struct Classified {
  int side = 0;
  std::vector<double> extra_true, extra_false;  // new witnesses (p each) found by LP
  std::vector<int> basis_true, basis_false;     // the bases of the LPs' vertices extra_true, extra_false
};

/// A limit of a one-output law's output: u <= a'theta + b (upper) or u >= a'theta + b. The clamps
/// (a = 0) and the affine output limits (OutputLimit).
struct Limit {
  Vector a;
  double b = 0;
  bool upper = true;
};

/// A boundary check of a law leaf: the row sg a'x <= sg b of a plane.
struct CheckRow {
  int plane = 0;
  double sg = 1;
  Vector at;  // a point of the leaf's parts on (or within the tolerance of) the facet
};

/// Distinct laws on either side of a split, the larger side's parts as tie-break. The cost is the
/// number of laws the children hold together (each straddling law counted twice) plus `balance`
/// times the larger child's: with balance 0 the least duplication, the larger the more balanced.
struct Score {
  bool splits = false;  // both children get parts, and (unless allowed) not a stall
  long worst_laws = 0, worst_parts = 0;
  double cost = 0;
  bool stall = false;  // one side keeps every part and every law
  bool operator<(const Score& o) const {
    if (stall != o.stall) return !stall;  // progress first
    if (cost != o.cost) return cost < o.cost;
    if (worst_laws != o.worst_laws) return worst_laws < o.worst_laws;
    return worst_parts < o.worst_parts;
  }
};

/// The best split of a node: its plane (-1: none splits the node), score and the parts' sides.
struct Split {
  int plane = -1;
  Score score;
  std::vector<Classified> sides;
};

class Builder {
public:
  Builder(const ExplicitController& law, const TreeSettings& s);
  /// The tree of the law (build_search_tree), its report in `report` when given.
  SearchTree run(TreeReport* report);

private:
  static constexpr int kMaxStalls = 8;
  static constexpr std::size_t kStarts = 8;  // optimal vertices kept per part (Part::start_rows)
  static constexpr std::size_t kBoundChunk = 16;
  // A node below the root with at most 1/kTaskShare of the root's parts is built as a task of its
  // own (tree_tasks.cpp), whatever the number of threads.
  static constexpr std::size_t kTaskShare = 4;

  // ---- Subtrees as tasks (tree_tasks.cpp). While the tree is built, its nodes and checks hold the
  // builder's plane numbers (planes_); assemble_from() numbers the tree's hyperplanes by first use.
  /// A subtree left for later: the arguments of build() and the path to it.
  struct Task {
    std::vector<Part> parts;
    int depth = 0, stalls = 0;
    long max_checks = 0;
    std::vector<std::pair<int, int>> path;
  };
  /// A task's subtree: its tree (root `root`), the planes it made (numbered from `base` on) and its
  /// counts.
  struct Fragment {
    SearchTree tree;
    int root = 0;
    int base = 0;
    std::vector<Plane> planes;
    std::vector<int> number;  // per made plane: its number in planes_ once assembled (-1: not yet)
    std::vector<double> leaf_point;
    long lps = 0, pruned = 0, check_splits = 0;
    double done = 0.0;
    bool timed_out = false;
  };
  /// A leaf that stands for the task of build()'s arguments.
  int defer(std::vector<Part>& parts, int depth, int stalls, long max_checks);
  /// Builds the tasks (in parallel, the largest first) into fragments_.
  void run_tasks();
  /// This builder as a worker's: one thread, no tasks, no progress.
  void make_worker();
  Fragment run_task(Task& task);
  /// The finished tree: tree_ with its task leaves replaced by their subtrees, in depth-first order.
  SearchTree assemble_from(int top);
  int emit(const SearchTree& t, int code, Fragment* f, SearchTree& out);
  int global_plane(int pl, Fragment* f);

  // ---- The algorithm (tree_builder.cpp).
  std::vector<Part> root_parts() const;
  /// The node (index >= 0) or leaf (code -(leaf + 1)) for `parts` at `depth`. `stalls`: splits in a
  /// row on the path that kept every part and law on one side; `max_checks`: a law leaf may split its
  /// checks only if it has fewer than this (below a split of checks).
  int build(std::vector<Part>& parts, int depth, int stalls = 0, long max_checks = std::numeric_limits<long>::max());
  /// build() less the bookkeeping of the finished share and of the time limit.
  int build_node(std::vector<Part>& parts, int depth, int stalls, long max_checks);
  double elapsed() const;
  /// Whether TreeSettings::time_limit has passed (then it stays so for the rest of the build).
  bool out_of_time();
  /// A law leaf of law region `rep`, or, when its path and checks exceed TreeSettings::max_path_tests,
  /// a split of its checks between two children.
  int law_leaf_or_check_split(std::vector<Part>& parts, int rep, int depth, long max_checks);
  /// Laws of the parts that count (soft parts do not).
  long count_laws(const std::vector<Part>& parts);
  Split best_split(std::vector<Part>& parts);
  /// Planes of rows across which the law changes (round 1: of every interior row), by the number of
  /// such rows in the node.
  std::vector<int> candidate_planes(const std::vector<Part>& parts, int round);
  /// The best estimated candidates (at most TreeSettings::shortlist), best first.
  std::vector<std::pair<Score, int>> shortlist(const std::vector<Part>& parts, const std::vector<int>& cands);
  /// The parts' sides of plane `pl` by LP, the parts shared among the pool's threads; cut short
  /// (timed_out_ set) when the time limit passes. With `cutoff`, given up (empty) as soon as the
  /// plane's score cannot be below it, judged before the first LP and after every kBoundChunk parts.
  std::vector<Classified> exact_sides(std::vector<Part>& parts, int pl, const Score* cutoff = nullptr);
  /// The sides of a part known for sure before any LP (known_side, and the witnesses strictly on
  /// either side): its exact side holds them and may add the other.
  int sure_side(const Part& part, int pl) const;
  /// Parts and distinct (counted) laws on either side of a split, the sides given by `side_of`.
  struct SideCounts {
    long laws_true = 0, laws_false = 0, parts_true = 0, parts_false = 0;
  };
  template <class SideOf>
  SideCounts count_sides(const std::vector<Part>& parts, SideOf&& side_of);
  /// The score of such counts. With the sides known for sure, a lower bound on the exact score (its
  /// cost, worst laws and worst parts only grow when a part gains a side).
  Score cost(const SideCounts& c, bool stall) const;
  template <class SideOf>
  Score score(const std::vector<Part>& parts, SideOf&& side_of);
  /// Splits the node by plane `pl` (the parts' sides in `sides`) and builds both children.
  int split(std::vector<Part>& parts, int pl, const std::vector<Classified>& sides, int depth, int child_stalls,
            long max_checks);
  /// Part `part`'s part on side `side` of `plane`, with its witnesses there.
  Part child_part(Part& part, int pl, const Classified& c, int side);
  /// The tree's index of plane `pl`, numbered on first use.
  int plane_id(int pl);
  void store_hyperplanes();
  void fill_report(TreeReport& report, long hoisted, long removed) const;
  void report_progress();

  // ---- Preparation: planes, laws, boxes, witnesses, boundary rows (tree_prepare.cpp).
  void prepare();
  void add_rows(int r, std::map<std::vector<long long>, int>& plane_index);
  void assign_law(int r, std::map<std::vector<long long>, std::vector<int>>& law_index, std::vector<int>& law_rep);
  /// Region r's box and witnesses; thread-safe for distinct regions, counting its LPs in `lps`.
  void add_witnesses(int r, long& lps);
  void find_saturated();
  void find_boundary_rows();
  void find_feasible_rows();
  bool reaches_beyond(int r, const Vector& a, double level, long& lps) const;
  void mark_law_changes();
  bool on_mirror(const Vector& a, double b) const;
  bool covered(const Vector& x, int except) const;

  // ---- The side of a part (tree_sides.cpp).
  void ensure_matrix(Part& part) const;
  /// Region r's rows and those of the planes `cuts` (with their signs), scaled for the LP solver.
  qp::LpTable region_table(int r, const std::vector<std::pair<int, int>>& cuts = {}) const;
  /// min c'x over the part (R n C), started at the least costly of its stored vertices (else at its
  /// first witness); the optimal vertex found is stored. Thread-safe for distinct parts: the result is
  /// the calling thread's and holds until its next call.
  const qp::LpResult& solve_part(Part& part, const Vector& c, const qp::LpSettings& ls = {}) const;
  /// The same for a part that other threads may solve at once: its table built before (ensure_matrix),
  /// its vertices left as they are.
  const qp::LpResult& solve_shared_part(const Part& part, const Vector& c, const qp::LpSettings& ls) const;
  /// Stores an optimal vertex of the part (rows p, point p values), the oldest dropped beyond kStarts.
  void add_start(Part& part, const int* rows, const double* point) const;
  /// Row k of (A, b): the half-space sg a'x <= sg b + slack of plane pl.
  void put_row(Matrix& A, Vector& b, Index k, int pl, double sg, double slack) const;
  int known_side(const Part& part, int pl) const;
  void witness_range(const Part& part, const Plane& plane, double& lo, double& hi) const;
  int estimated_side(const Part& part, int pl) const;
  /// Thread-safe for distinct parts (the LP solver keeps its workspace per thread); counts its LPs in `lps`.
  Classified exact_side(Part& part, int pl, long& lps) const;

  // ---- Leaves (tree_leaf_checks.cpp).
  /// A saturated part that the node's law may reproduce (left to the clamp).
  bool soft(const Part& part) const { return !part.hard && regions_[static_cast<std::size_t>(part.region)].limit >= 0; }
  /// Thread-safe for distinct parts; counts its LPs in `lps`.
  bool dominates(int lr, Part& part, long& lps) const;
  int leaf_law_for(std::vector<Part>& parts);
  /// A leaf of tree_, with `point` (p values: a point of its cell, or none) in leaf_point_.
  int push_leaf(std::vector<int> regions, int law_region, std::vector<int> checks, const double* point = nullptr);
  int region_leaf(const std::vector<Part>& parts);
  std::vector<CheckRow> leaf_checks(std::vector<Part>& parts);
  std::pair<Matrix, Vector> feasible_cell(const std::vector<std::pair<int, double>>& rows) const;
  int law_leaf(int rep, const std::vector<CheckRow>& rows, const std::vector<Part>& parts);
  void prune_checks(const std::vector<Part>& parts, std::vector<CheckRow>& checks);
  int check_split_plane(const std::vector<CheckRow>& checks);

  const ExplicitController& law_;
  TreeSettings s_;
  Index p_;
  bool boundary_mode_ = false;
  std::vector<RegionData> regions_;
  std::vector<Plane> planes_;
  // Relaxed by this, the boundary rows' half-spaces and the cell's rows bound the union of a leaf's parts.
  static constexpr double kFeasibleSlack = 1e-9;
  // A region beyond a candidate boundary row's plane by more than this (times 1 + |b|) makes it an
  // interior row (find_feasible_rows): well above the rows' rounding and the LP's tolerance.
  static constexpr double kBoundaryStop = 1e-8;
  std::vector<Limit> limits_;
  std::shared_ptr<const BoxIndex> boxes_;  // the regions' boxes (covered())
  // Per saturated region: the laws (by id) tried against its limit on all of the region by
  // dominates(), 1 dominates there, 0 not. Shared by the builder's copies (the tasks' workers).
  struct DominanceCache {
    std::mutex mutex;
    std::vector<std::vector<std::pair<int, signed char>>> known;
  };
  std::shared_ptr<DominanceCache> dominance_;
  long n_laws_ = 0;
  std::vector<int> used_, used_order_, weight_;
  std::vector<char> on_path_;
  std::vector<std::pair<int, int>> path_;  // (plane, +1: a'x <= b holds, -1: a'x >= b)
  std::vector<long> law_stamp_true_, law_stamp_false_;
  long n_planes_ = 0, n_change_planes_ = 0, saturated_ = 0;
  long stamp_ = 0, n_laws_node_ = 0;
  bool allow_stall_ = false;
  std::chrono::steady_clock::time_point start_;
  double next_report_ = 1.0;
  long pending_ = 0;
  double done_ = 0.0;       // the leaves' share of the tree: the sum of 2^-depth
  bool timed_out_ = false;  // TreeSettings::time_limit (or max_nodes) passed: the nodes left are region leaves
  // Internal nodes made so far by this builder and its workers' copies (TreeSettings::max_nodes).
  std::shared_ptr<std::atomic<long>> made_ = std::make_shared<std::atomic<long>>(0);
  long pruned_ = 0, check_splits_ = 0;
  long lps_ = 0;
  long lattice_leaves_ = 0, lattice_removed_ = 0;
  long boxed_leaves_ = 0;  // region leaves given box subtrees after the time limit
  SearchTree tree_;
  std::shared_ptr<mpqp::WorkPool> pool_;  // shared by copies only until make_worker()
  int workers_ = 1;
  bool defer_ = true;
  std::size_t root_parts_ = 0;
  std::vector<Task> tasks_;
  std::vector<int> leaf_task_;      // per leaf of tree_: the task it stands for, or -1
  std::vector<double> leaf_point_;  // per leaf of tree_: p values, a witness of its parts (NaN: none)
  std::vector<Fragment> fragments_;
  const std::vector<double>* top_points_ = nullptr;  // leaf_point_ of the top, while assembling
};

}  // namespace empc::explicit_::detail
