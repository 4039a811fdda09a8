#pragma once
// The exploration of the mpQP solver: active sets examined level by level from an initial one,
// each one's candidate region evaluated in normalised coordinates, the regions found stored with
// the constraints across their facets, then put in a deterministic order and linked to their
// neighbours (docs/mpqp.md). Explorer's members are defined in explorer.cpp (the exploration) and
// candidate.cpp (one active set: its law, its region, its verdict).
#include <chrono>
#include <cstdint>
#include <vector>

#include "empc/mpqp/mpqp_solver.hpp"
#include "mpqp/ldp.hpp"
#include "mpqp/minimal_rows.hpp"
#include "mpqp/normalise.hpp"

namespace empc::mpqp {

// Origin of a row of a candidate region's H-description.
enum class RowKind : int { parameter = 0, dual = 1, primal = 2 };

// The candidate region of an active set in normalised coordinates.
struct Candidate {
  // weakly_active: a multiplier is zero on the whole region (the set without it holds the same
  // region); equivalent: a constraint outside the set is active on the whole region and dependent on
  // the set's, and another basis of them is the lexicographically optimal one (see evaluate()).
  enum class Verdict {
    rejected,
    licq,
    lower_dimensional,
    weakly_active,
    equivalent,
    region
  } verdict = Verdict::rejected;
  Matrix g;  // rows x p
  Vector h;
  std::vector<RowKind> kind;
  std::vector<int> index;  // constraint index (dual/primal rows) or parameter row
  Matrix lam_t;            // k x p, lambda(t) = lam_t t + lam_c (normalised rows)
  Vector lam_c;
  Vector center;
  double radius = 0;
  // Constraints whose row in the region is constant and zero: a multiplier zero on the whole region,
  // or an inactive constraint active on the whole region. Their flips are always explored.
  std::vector<int> constant_touching;
};

// The per-thread part of the exploration: workspaces and counters.
struct Worker {
  LeastDistance ldp;
  MinimalRows facets;
  Candidate cand;
  std::vector<int> as;
  Matrix gaa, gram_q, lam_t, gbuf, v_buf, y_buf, my_buf;  // buffers of evaluate()
  Vector lam_c, hbuf;
  Eigen::RowVectorXd grow;
  std::vector<char> in_set;
  MpqpReport diag;
};

// What examining one active set produced: its verdict, its region when it has one, and the
// constraints whose flip gives the sets it spawns.
struct Outcome {
  Candidate::Verdict verdict = Candidate::Verdict::rejected;
  bool has_region = false;
  CriticalRegion region;
  std::vector<RowKind> kinds;  // per row of region.E
  std::vector<int> idx;
  std::vector<int> flips;
};

class Explorer {
public:
  Explorer(const mpc::ParametricQp& qp, const MpqpSettings& s);

  ExplicitSolution run();

private:
  struct Search;  // the state of the exploration across levels (explorer.cpp)

  // The exploration (explorer.cpp).
  void describe_problem();
  std::vector<int> initial_active_set(bool& feasible);
  double start_radius_ = 0;  // the Chebyshev radius of the feasible (z, t) set, in t units
  bool explore_level(Search& search);
  bool merge(Search& search, std::size_t base, std::size_t count, std::vector<Outcome>& outcomes);
  void add_diagnostics(const std::vector<Worker>& workers);
  void order_regions(Search& search);
  void link_neighbours(Search& search);
  void process(Worker& w, const std::uint64_t* key, Outcome& out) const;
  double elapsed() const;

  // One active set (candidate.cpp).
  void evaluate(Worker& w) const;
  double theta_radius(const Candidate& cand) const;
  bool factor_working_rows(Worker& w) const;
  void solve_working_set(Worker& w) const;
  Index region_rows(Worker& w, bool& weak) const;
  bool lexicographically_optimal(Worker& w) const;
  void minimal_rows(Worker& w) const {
    w.facets.find(w.cand.g, w.cand.h, w.cand.center, w.cand.radius, N_.t_lo, N_.t_hi, s_.remove_redundant, w.diag);
  }
  void store_region(Worker& w, Outcome& out) const;
  void make_region(Worker& w, Outcome& out) const;
  void primal_law(const Matrix& Aa, const std::vector<int>& as, Matrix& K, Vector& k) const;

  const mpc::ParametricQp& qp_;
  const MpqpSettings& s_;
  Normalised N_;
  Eigen::LLT<Matrix> llt_;
  Matrix g_;  // L^-1 [F f] (H = L L'): the linear term in y = L' z, for primal_law
  bool by_facets_;
  bool uniform_scale_;   // every parameter scaled by the same factor (balls in t are balls in theta)
  double thin_radius_;   // region_tolerance / max r: a ball of this radius in t holds none above it in theta
  double thick_radius_;  // region_tolerance / min r: a ball above this radius in t holds one above it in theta
  ExplicitSolution sol_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace empc::mpqp
