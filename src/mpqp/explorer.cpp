// The exploration: from the active set optimal at a point deep inside the feasible set, every
// set reached by flipping one constraint across a region's facets (or, without facets, by adding or
// dropping one) is examined, level by level, in parallel; the outcomes are merged in a fixed order,
// so the result does not depend on the number of threads. The regions found are then sorted by
// active set and linked to their neighbours.
#include "mpqp/explorer.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <limits>

#include "core/huge_pages.hpp"
#include "empc/core/system_memory.hpp"
#include "empc/qp/lp_solver.hpp"
#include "empc/qp/qp_solver.hpp"
#include "mpqp/active_set_pool.hpp"
#include "mpqp/work_pool.hpp"

namespace empc::mpqp {

namespace {

// The bytes a stored region holds, counted from its sizes: its arrays, its neighbours (linked at the
// end) and its rows' origins (kept until then), the objects, and each array's allocation overhead.
std::int64_t held_bytes(const CriticalRegion& r) {
  constexpr std::int64_t kAllocation = 32;  // the allocator's header and rounding
  const std::int64_t doubles =
      r.E.size() + r.e.size() + r.K.size() + r.k.size() + r.K_dual.size() + r.k_dual.size() + r.center.size();
  const auto ints = static_cast<std::int64_t>(r.active_set.size()) + 3 * r.E.rows();
  // (the vector of regions may hold up to twice its size)
  const auto objects = static_cast<std::int64_t>(2 * sizeof(CriticalRegion) + 4 * sizeof(std::vector<int>));
  return 8 * doubles + 4 * ints + objects + 11 * kAllocation;
}

}  // namespace

// The active sets met (as masks, each with its id), the frontier being examined and the next one,
// the workers, and for every region found (in the order found) the origin of each row of its
// description and the id of its active set.
struct Explorer::Search {
  Search(Index m, int thread_count)
      : seen(m),
        words(seen.words()),
        key(words, 0),
        threads(thread_count),
        workers(static_cast<std::size_t>(threads)),
        pool(threads) {}
  ActiveSetPool seen;
  const std::size_t words;
  std::vector<std::uint64_t> key;  // a mask being built
  std::vector<int> frontier, next;
  std::vector<std::vector<RowKind>> facet_kinds;
  std::vector<std::vector<int>> facet_idx;
  std::vector<int> region_set;  // id of each region's active set in `seen`
  const int threads;
  std::vector<Worker> workers;
  std::vector<Outcome> outcomes[2];       // two chunks: one examined while the other is merged
  std::vector<std::uint64_t> level_keys;  // the masks of the level being examined
  std::atomic<bool> out_of_time{false};
  std::int64_t region_bytes = 0;  // the stored regions' (held_bytes)
  std::int64_t memory_limit = 0;
  double next_report = 1.0;
  WorkPool pool;
};

Explorer::Explorer(const mpc::ParametricQp& qp, const MpqpSettings& s)
    : qp_(qp),
      s_(s),
      N_(normalise(qp)),
      llt_(qp.H),
      by_facets_(s.adjacency == Adjacency::facets && s.remove_redundant),
      uniform_scale_(N_.p > 0 && (N_.r.array() == N_.r(0)).all()),
      thin_radius_(N_.p > 0 ? s.region_tolerance / N_.r.maxCoeff() : s.region_tolerance),
      thick_radius_(N_.p > 0 ? s.region_tolerance / N_.r.minCoeff() : s.region_tolerance) {
  g_.resize(qp.n(), qp.p() + 1);
  g_.leftCols(qp.p()) = qp.F;
  g_.col(qp.p()) = qp.f;
  llt_.matrixL().solveInPlace(g_);
}

double Explorer::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

ExplicitSolution Explorer::run() {
  start_ = std::chrono::steady_clock::now();
  describe_problem();
  sol_.status = MpqpStatus::solved;

  bool feasible = !N_.empty_parameter_set;
  std::vector<int> as0;
  if (feasible) as0 = initial_active_set(feasible);
  if (!feasible) {
    sol_.status = MpqpStatus::no_feasible_parameter;
    sol_.diagnostics.seconds = elapsed();
    return std::move(sol_);
  }

  Search search(N_.m, thread_count(s_.threads));
  search.memory_limit = s_.memory_limit > 0 ? s_.memory_limit : usable_memory_bytes() / 2;
  if (search.memory_limit <= 0) search.memory_limit = std::numeric_limits<std::int64_t>::max();
  for (int i : as0) search.key[static_cast<std::size_t>(i) >> 6] |= std::uint64_t{1} << (i & 63);
  // Level by level: every set of the frontier is examined (in parallel), then the outcomes are
  // merged in frontier order, so the result does not depend on the number of threads.
  search.frontier.push_back(search.seen.insert(search.key.data()).first);
  while (!search.frontier.empty()) {
    const double t = elapsed();
    if (s_.time_limit > 0 && t > s_.time_limit) {
      sol_.status = MpqpStatus::time_limit;
      break;
    }
    if (s_.progress && t >= search.next_report) {
      s_.progress(static_cast<long>(sol_.regions.size()), static_cast<long>(search.frontier.size()), t);
      search.next_report = t + 1.0;
    }
    if (!explore_level(search)) break;
    search.frontier.swap(search.next);
  }
  add_diagnostics(search.workers);
  order_regions(search);
  link_neighbours(search);
  sol_.diagnostics.regions = static_cast<long>(sol_.regions.size());
  if (sol_.diagnostics.non_finite_laws > 0) sol_.status = MpqpStatus::numerical_error;
  // Feasible parameters with room around them, and not one region: the exploration failed (its start
  // was not found), which must not read as a solved, empty partition.
  if (sol_.regions.empty() && sol_.status == MpqpStatus::solved && start_radius_ > 1e-6)
    sol_.status = MpqpStatus::numerical_error;
  sol_.diagnostics.seconds = elapsed();
  return std::move(sol_);
}

// The problem's sizes, names and parameter set in the solution.
void Explorer::describe_problem() {
  sol_.n = N_.n;
  sol_.m = N_.m;
  sol_.p = N_.p;
  sol_.parameter_names = qp_.parameter_names;
  if (sol_.parameter_names.empty())
    for (Index j = 0; j < N_.p; ++j) sol_.parameter_names.push_back(fmt::format("theta{}", j + 1));
  sol_.theta_lb = qp_.theta_lb;
  sol_.theta_ub = qp_.theta_ub;
  sol_.theta_A = qp_.theta_A;
  sol_.theta_b = qp_.theta_b;
}

std::vector<int> Explorer::initial_active_set(bool& feasible) {
  // A point (t, z) with  A z - B diag(r) t <= b + B c  and t in the parameter set, as deep inside as
  // the Chebyshev ball of the joint polytope allows; then the QP at that parameter.
  const Index n = N_.n, p = N_.p, m = N_.m, q = N_.theta_rows.rows();
  Matrix J = Matrix::Zero(m + q, n + p);
  Vector h(m + q);
  J.topLeftCorner(m, n) = qp_.A;
  J.topRightCorner(m, p) = -qp_.B * N_.r.asDiagonal();
  h.head(m) = qp_.b + qp_.B * N_.c;
  J.bottomRightCorner(q, p) = N_.theta_rows;
  h.tail(q) = N_.theta_rhs;
  const qp::ChebyshevBall ball = qp::chebyshev_ball(J, h, 1e3);
  ++sol_.diagnostics.lps_solved;
  feasible = ball.status == qp::LpStatus::optimal && ball.radius >= -s_.feasibility_tolerance;
  if (!feasible) return {};
  start_radius_ = ball.radius;
  const Vector theta = N_.c + N_.r.cwiseProduct(ball.center.tail(p));
  qp::DualActiveSetSolver solver(qp_.H, qp_.A);
  qp::QpResult res;
  solver.solve(qp_.f + qp_.F * theta, qp_.b + qp_.B * theta, res);
  if (res.status != qp::QpStatus::optimal) return {};
  std::vector<int> as;
  // (a duplicate in the solver's working set stands for the copy the exploration keeps)
  for (int i : res.active_set)
    if (N_.nu(i) != 0) as.push_back(N_.representative[static_cast<std::size_t>(i)]);
  std::sort(as.begin(), as.end());
  as.erase(std::unique(as.begin(), as.end()), as.end());
  return as;
}

// Examines the frontier and merges the outcomes into the next level; false when the solve stops
// (time or region limit).
//
// The level in chunks: outcomes are merged chunk by chunk, in frontier order, so the memory held
// by outcomes stays bounded however wide the level is, and the result is the same. The chunks
// are pipelined: while the pool's threads examine chunk c + 1, this thread merges chunk c (the
// merge is serial), then helps with the rest of chunk c + 1. The level's masks are copied first,
// since the merge adds to `seen` while the workers read them.
bool Explorer::explore_level(Search& search) {
  const std::vector<int>& frontier = search.frontier;
  const std::size_t words = search.words;
  search.next.clear();
  search.level_keys.resize(frontier.size() * words);
  for (std::size_t j = 0; j < frontier.size(); ++j)
    std::copy_n(search.seen.get(frontier[j]), words,
                search.level_keys.begin() + static_cast<std::ptrdiff_t>(j * words));
  constexpr std::size_t kChunk = 4096;
  const std::size_t chunks = (frontier.size() + kChunk - 1) / kChunk;
  auto chunk_count = [&](std::size_t c) { return std::min(kChunk, frontier.size() - c * kChunk); };
  std::size_t job_base = 0;
  std::vector<Outcome>* job_out = nullptr;
  const std::function<void(int, std::size_t)> job = [&](int worker, std::size_t j) {
    if (search.out_of_time.load(std::memory_order_relaxed)) return;
    if (s_.time_limit > 0 && (j & 15) == 0 && elapsed() > s_.time_limit) {
      search.out_of_time.store(true);
      return;
    }
    process(search.workers[static_cast<std::size_t>(worker)], &search.level_keys[(job_base + j) * words],
            (*job_out)[j]);
  };
  auto launch = [&](std::size_t c) {
    std::vector<Outcome>& out = search.outcomes[c & 1];
    if (out.size() < chunk_count(c)) out.resize(chunk_count(c));
    job_base = c * kChunk;
    job_out = &out;
    search.pool.start(chunk_count(c), job);
  };
  launch(0);
  search.pool.finish();
  for (std::size_t c = 0; c < chunks; ++c) {
    if (search.out_of_time.load()) {  // chunk c was not examined completely
      sol_.status = MpqpStatus::time_limit;
      return false;
    }
    const bool ahead = c + 1 < chunks;
    if (ahead) launch(c + 1);
    const std::size_t base = c * kChunk, count = chunk_count(c);
    const bool go_on = merge(search, base, count, search.outcomes[c & 1]);
    if (ahead) search.pool.finish();  // (also when stopping: the threads must be done before leaving)
    if (!go_on) return false;
    if (s_.progress && elapsed() >= search.next_report) {
      s_.progress(static_cast<long>(sol_.regions.size()),
                  static_cast<long>(frontier.size() - base - count + search.next.size()), elapsed());
      search.next_report = elapsed() + 1.0;
    }
  }
  return true;
}

// Merges the outcomes of frontier positions base .. base + count - 1: their regions are stored,
// the sets they spawn that are new join the next level. False at the region or memory limit.
bool Explorer::merge(Search& search, std::size_t base, std::size_t count, std::vector<Outcome>& outcomes) {
  const std::size_t words = search.words;
  std::vector<std::uint64_t>& key = search.key;
  // What the exploration holds besides the regions: the active sets met (mask and index slots), the
  // frontier's ids and masks, the next level's ids.
  auto held = [&] {
    const auto w = static_cast<std::int64_t>(words);
    return search.region_bytes + static_cast<std::int64_t>(search.seen.size()) * (8 * w + 16) +
           static_cast<std::int64_t>(search.frontier.size()) * (8 * w + 4) +
           static_cast<std::int64_t>(search.next.size()) * 4;
  };
  for (std::size_t j = 0; j < count; ++j) {
    if (held() > search.memory_limit) {
      sol_.status = MpqpStatus::memory_limit;
      return false;
    }
    Outcome& o = outcomes[j];
    if (o.has_region) {
      if (s_.region_limit > 0 && static_cast<long>(sol_.regions.size()) >= s_.region_limit) {
        sol_.status = MpqpStatus::region_limit;
        return false;
      }
      search.region_bytes += held_bytes(o.region);
      sol_.regions.push_back(std::move(o.region));
      search.region_set.push_back(search.frontier[base + j]);
      search.facet_kinds.push_back(std::move(o.kinds));
      search.facet_idx.push_back(std::move(o.idx));
      o.region = CriticalRegion{};
    }
    std::copy_n(&search.level_keys[(base + j) * words], words, key.begin());
    for (int i : o.flips) {
      key[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
      if (const auto [id, added] = search.seen.insert(key.data()); added) search.next.push_back(id);
      key[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
    }
  }
  return true;
}

// Examines the active set of mask `key`: verdict, region, and the sets it spawns (as flips).
void Explorer::process(Worker& w, const std::uint64_t* key, Outcome& out) const {
  const Index m = N_.m;
  auto has = [&](int i) { return (key[static_cast<std::size_t>(i) >> 6] >> (i & 63)) & 1U; };
  w.as.clear();
  for (int i = 0; i < static_cast<int>(m); ++i)
    if (has(i)) w.as.push_back(i);
  out.has_region = false;
  out.flips.clear();
  evaluate(w);
  using V = Candidate::Verdict;
  const Candidate& cand = w.cand;
  out.verdict = cand.verdict;
  if (cand.verdict == V::rejected) return;
  if (cand.verdict == V::licq) ++w.diag.licq_violations;
  // Adding a constraint antiparallel to an active one is never needed: the two have a common point
  // only where both are active, and their multipliers then only grow together (docs/mpqp.md).
  auto opposite_to_active = [&](int i) {
    for (int j : N_.opposite[static_cast<std::size_t>(i)])
      if (has(j)) return true;
    return false;
  };
  auto flip = [&](int i, bool primal) {
    if (!primal || !opposite_to_active(i)) out.flips.push_back(i);
  };
  const bool full_dimensional =
      cand.verdict == V::region || cand.verdict == V::weakly_active || cand.verdict == V::equivalent;
  if (full_dimensional && by_facets_) {
    // Every constraint whose row touches the region: dropping the multiplier rows, adding the
    // primal rows. Rows proved to stay clear of the region are the only ones left out.
    minimal_rows(w);
    if (cand.verdict == V::region) store_region(w, out);
    for (int q : w.facets.adjacent()) {
      const RowKind kind = cand.kind[static_cast<std::size_t>(q)];
      if (kind != RowKind::parameter) flip(cand.index[static_cast<std::size_t>(q)], kind == RowKind::primal);
    }
    for (int i : cand.constant_touching) flip(i, !has(i));
    return;
  }
  if (cand.verdict == V::region) {
    minimal_rows(w);
    store_region(w, out);
  }
  // Subsets: drop one constraint.
  for (int i : w.as) out.flips.push_back(i);
  if (cand.verdict == V::licq) return;
  // Supersets: add one constraint.
  for (int i : N_.candidates)
    if (!has(i)) flip(i, true);
}

void Explorer::add_diagnostics(const std::vector<Worker>& workers) {
  for (const Worker& w : workers) {
    auto& d = sol_.diagnostics;
    d.active_sets_tried += w.diag.active_sets_tried;
    d.active_sets_accepted += w.diag.active_sets_accepted;
    d.lower_dimensional += w.diag.lower_dimensional;
    d.licq_violations += w.diag.licq_violations;
    d.weakly_active += w.diag.weakly_active;
    d.equivalent_bases += w.diag.equivalent_bases;
    d.non_finite_laws += w.diag.non_finite_laws;
    d.lps_solved += w.diag.lps_solved;
    d.ldps_solved += w.diag.ldps_solved;
  }
}

// Deterministic order: by active set (lexicographic on the sorted indices). The sets are copied
// into one array of fixed-width rows first, padded with -1 (a prefix sorts first), so that the
// sort does not chase every region's own vector.
void Explorer::order_regions(Search& search) {
  const std::size_t n_found = sol_.regions.size();
  std::size_t width = 1;
  for (const CriticalRegion& reg : sol_.regions) width = std::max(width, reg.active_set.size() + 1);
  std::vector<int> flat(n_found * width, -1);
  for (std::size_t r = 0; r < n_found; ++r)
    std::copy(sol_.regions[r].active_set.begin(), sol_.regions[r].active_set.end(),
              flat.begin() + static_cast<std::ptrdiff_t>(r * width));
  std::vector<std::size_t> order(n_found);
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const int* x = &flat[a * width];
    const int* y = &flat[b * width];
    for (std::size_t c = 0; c < width; ++c)
      if (x[c] != y[c]) return x[c] < y[c];
    return false;
  });
  std::vector<CriticalRegion> regions;
  std::vector<std::vector<RowKind>> kinds;
  std::vector<std::vector<int>> idx;
  std::vector<int> sorted_set;  // region r's active-set id in `seen`
  regions.reserve(n_found);
  kinds.reserve(n_found);
  idx.reserve(n_found);
  sorted_set.reserve(n_found);
  for (std::size_t i : order) {
    regions.push_back(std::move(sol_.regions[i]));
    kinds.push_back(std::move(search.facet_kinds[i]));
    idx.push_back(std::move(search.facet_idx[i]));
    sorted_set.push_back(search.region_set[i]);
  }
  sol_.regions = std::move(regions);
  search.facet_kinds = std::move(kinds);
  search.facet_idx = std::move(idx);
  search.region_set = std::move(sorted_set);
}

// Neighbours across the facets that the exploration knows: a dual row of constraint j leads to
// AS \ {j}, a primal row of i to AS + {i} (flip the bit either way). Regions are independent: in
// parallel, each worker with its own mask.
void Explorer::link_neighbours(Search& search) {
  const std::size_t words = search.words;
  const std::vector<int>& region_set = search.region_set;
  std::vector<int, detail::HugePageAllocator<int>> region_of(search.seen.size(), -1);  // active-set id -> region
  for (std::size_t r = 0; r < region_set.size(); ++r)
    region_of[static_cast<std::size_t>(region_set[r])] = static_cast<int>(r);
  const std::size_t n_regions = sol_.regions.size();
  std::vector<std::vector<std::uint64_t>> worker_keys(static_cast<std::size_t>(search.threads),
                                                      std::vector<std::uint64_t>(words));
  constexpr std::size_t kBlock = 1024;
  search.pool.run((n_regions + kBlock - 1) / kBlock, [&](int worker, std::size_t block) {
    std::vector<std::uint64_t>& mask = worker_keys[static_cast<std::size_t>(worker)];
    for (std::size_t r = block * kBlock; r < std::min(n_regions, (block + 1) * kBlock); ++r) {
      auto& reg = sol_.regions[r];
      reg.neighbours.assign(static_cast<std::size_t>(reg.E.rows()), -1);
      const std::uint64_t* base = search.seen.get(region_set[r]);
      std::copy(base, base + words, mask.begin());
      for (std::size_t q = 0; q < reg.neighbours.size(); ++q) {
        if (search.facet_kinds[r][q] == RowKind::parameter) continue;
        const int i = search.facet_idx[r][q];
        mask[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
        if (const int id = search.seen.find(mask.data()); id >= 0)
          reg.neighbours[q] = region_of[static_cast<std::size_t>(id)];
        mask[static_cast<std::size_t>(i) >> 6] ^= std::uint64_t{1} << (i & 63);
      }
    }
  });
}

}  // namespace empc::mpqp
