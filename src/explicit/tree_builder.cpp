// The search tree's builder as an algorithm (tree_builder.hpp): prepare the regions, build the tree
// from the root down (a node ends as a leaf or is split by the best plane, and both children are built
// the same way), then the passes over the finished tree: lattice leaves and hoisted checks.
#include "explicit/tree_builder.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>

#include "empc/explicit/box_tree.hpp"
#include "empc/qp/lp_solver.hpp"
#include "explicit/tree_hoist.hpp"
#include "explicit/tree_lattice.hpp"

namespace empc::explicit_::detail {

Builder::Builder(const ExplicitController& law, const TreeSettings& s) : law_(law), s_(s), p_(law.n_parameter()) {
  boundary_mode_ = s.leaf_check == LeafCheck::boundary || (s.leaf_check == LeafCheck::automatic && law.complete());
}

SearchTree Builder::run(TreeReport* report) {
  start_ = std::chrono::steady_clock::now();
  workers_ = mpqp::thread_count(s_.threads);
  pool_ = std::make_shared<mpqp::WorkPool>(workers_);
  prepare();
  tree_.p = p_;
  // Per plane: its index in the tree, on the current path, its weight as a candidate; per law: stamps.
  used_.assign(planes_.size(), -1);
  on_path_.assign(planes_.size(), 0);
  law_stamp_true_.assign(static_cast<std::size_t>(n_laws_), 0);
  law_stamp_false_.assign(static_cast<std::size_t>(n_laws_), 0);
  weight_.assign(planes_.size(), 0);
  std::vector<Part> parts = root_parts();
  root_parts_ = parts.size();
  tree_ = {};
  tree_.p = p_;
  const int top = build(parts, 0);
  run_tasks();
  tree_ = assemble_from(top);
  store_hyperplanes();
  // Cut short by the time limit: the region leaves of the nodes left get box subtrees (box_tree.hpp).
  if (timed_out_) {
    BoxTreeSettings bs;
    bs.threads = s_.threads;
    boxed_leaves_ = index_region_leaves(tree_, law_, bs, &lps_);
  }
  // The passes over the finished tree: lattice leaves (law leaves only), then the checks shared below a
  // node hoisted above it (also those of the lattice leaves, which unite the checks of their leaves).
  if (boundary_mode_ && !timed_out_) {
    std::vector<int> law_of_region(regions_.size());
    for (std::size_t r = 0; r < regions_.size(); ++r) law_of_region[r] = regions_[r].law;
    const LatticeCounts lattice = make_lattice_leaves(tree_, law_, law_of_region, limits_, s_.max_lattice_laws,
                                                      s_.lattice_path_tests, pool_.get(), &leaf_point_);
    lattice_leaves_ = lattice.leaves;
    lattice_removed_ = lattice.nodes_removed;
    lps_ += lattice.lps;
  }
  HoistCounts hoisted;
  if (s_.hoist_checks && !tree_.leaf_checks.empty()) hoisted = hoist_checks(tree_, law_.tolerance());
  if (report) fill_report(*report, hoisted.tests, hoisted.checks_removed);
  return std::move(tree_);
}

std::vector<Part> Builder::root_parts() const {
  std::vector<Part> parts;
  for (int r = 0; r < law_.n_regions(); ++r) {
    const auto& rd = regions_[static_cast<std::size_t>(r)];
    if (rd.points.empty()) continue;  // no interior (cannot hold a parameter robustly)
    Part part;
    part.region = r;
    part.points = rd.points;
    parts.push_back(std::move(part));
  }
  return parts;
}

int Builder::build(std::vector<Part>& parts, int depth, int stalls, long max_checks) {
  if (defer_ && depth > 0 && !parts.empty() && parts.size() * kTaskShare <= root_parts_)
    return defer(parts, depth, stalls, max_checks);
  report_progress();
  const int node = out_of_time() ? region_leaf(parts) : build_node(parts, depth, stalls, max_checks);
  if (node < 0) done_ += std::ldexp(1.0, -depth);
  return node;
}

bool Builder::out_of_time() {
  if (!timed_out_ && ((s_.time_limit > 0 && elapsed() > s_.time_limit) ||
                      (s_.max_nodes > 0 && made_->load(std::memory_order_relaxed) > s_.max_nodes)))
    timed_out_ = true;
  return timed_out_;
}

double Builder::elapsed() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

int Builder::build_node(std::vector<Part>& parts, int depth, int stalls, long max_checks) {
  if (parts.empty()) return region_leaf(parts);
  long laws = count_laws(parts);
  if (laws <= 1) {
    if (!boundary_mode_) return region_leaf(parts);
    const int rep = leaf_law_for(parts);
    if (rep >= 0) return law_leaf_or_check_split(parts, rep, depth, max_checks);
    laws = count_laws(parts);  // with the parts found hard
  }
  n_laws_node_ = laws;
  if (depth >= s_.max_depth) return region_leaf(parts);
  const Split best = best_split(parts);
  if (timed_out_) return region_leaf(parts);  // the split's choice was cut short
  // A node small enough whose best split makes no progress ends as a region leaf, except with law
  // leaves: there the split is made anyway (kMaxStalls times in a row at most), since the side that
  // keeps everything has a smaller cell and the plane cannot come again on the path, and the
  // other side often needs one law only (a region surrounded by another law's regions is
  // isolated facet by facet, far cheaper than checking every region's rows in a leaf).
  if (best.plane < 0) return region_leaf(parts);
  if (best.score.stall && (!boundary_mode_ || stalls >= kMaxStalls)) return region_leaf(parts);
  return split(parts, best.plane, best.sides, depth, best.score.stall ? stalls + 1 : 0,
               std::numeric_limits<long>::max());
}

int Builder::law_leaf_or_check_split(std::vector<Part>& parts, int rep, int depth, long max_checks) {
  std::vector<CheckRow> checks = leaf_checks(parts);
  const auto n = static_cast<long>(checks.size());
  // A path whose tests and checks exceed the budget: split the checks between two children.
  if (s_.max_path_tests > 0 && depth + n > s_.max_path_tests && depth < s_.max_path_tests && n >= 3 && n < max_checks &&
      depth < s_.max_depth) {
    const int pl = check_split_plane(checks);
    if (pl >= 0) {
      const std::vector<Classified> sides = exact_sides(parts, pl);
      if (timed_out_) return region_leaf(parts);
      return split(parts, pl, sides, depth, 0, n);
    }
  }
  return law_leaf(rep, checks, parts);
}

long Builder::count_laws(const std::vector<Part>& parts) {
  ++stamp_;
  long n = 0;
  for (const auto& part : parts) {
    if (soft(part)) continue;
    const auto law = static_cast<std::size_t>(regions_[static_cast<std::size_t>(part.region)].law);
    if (law_stamp_true_[law] != stamp_) law_stamp_true_[law] = stamp_, ++n;
  }
  return n;
}

// ---- The choice of the split: candidates, estimated scores, the shortlist settled exactly.

template <class SideOf>
Builder::SideCounts Builder::count_sides(const std::vector<Part>& parts, SideOf&& side_of) {
  ++stamp_;
  SideCounts c;
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const int side = side_of(k);
    const auto law = static_cast<std::size_t>(regions_[static_cast<std::size_t>(parts[k].region)].law);
    const bool counted = !soft(parts[k]);
    if (side & side_true) {
      ++c.parts_true;
      if (counted && law_stamp_true_[law] != stamp_) law_stamp_true_[law] = stamp_, ++c.laws_true;
    }
    if (side & side_false) {
      ++c.parts_false;
      if (counted && law_stamp_false_[law] != stamp_) law_stamp_false_[law] = stamp_, ++c.laws_false;
    }
  }
  return c;
}

Score Builder::cost(const SideCounts& c, bool stall) const {
  const long worst = std::max(c.laws_true, c.laws_false);
  return {true, worst, std::max(c.parts_true, c.parts_false),
          static_cast<double>(c.laws_true + c.laws_false) + s_.balance * static_cast<double>(worst), stall};
}

template <class SideOf>
Score Builder::score(const std::vector<Part>& parts, SideOf&& side_of) {
  const SideCounts c = count_sides(parts, side_of);
  // No split, or no progress: one side keeps every part and every law (the same node again).
  const auto n = static_cast<long>(parts.size());
  const bool stall = std::max(c.parts_true, c.parts_false) >= n && std::max(c.laws_true, c.laws_false) >= n_laws_node_;
  // Both children keeping every part is no progress on either side (and, taken repeatedly, would
  // double the subtree each time): never a split.
  if (c.parts_true == 0 || c.parts_false == 0 || (stall && !allow_stall_) || std::min(c.parts_true, c.parts_false) >= n)
    return {};
  return cost(c, stall);
}

int Builder::sure_side(const Part& part, int pl) const {
  if (const int k = known_side(part, pl)) return k;
  double lo = 0, hi = 0;
  witness_range(part, planes_[static_cast<std::size_t>(pl)], lo, hi);
  return (lo < -s_.tolerance ? side_true : 0) | (hi > s_.tolerance ? side_false : 0);
}

Split Builder::best_split(std::vector<Part>& parts) {
  Split best;
  allow_stall_ = boundary_mode_ || static_cast<long>(parts.size()) <= s_.max_leaf_regions;
  for (int round = 0; round < 2 && (best.plane < 0 || best.score.stall); ++round) {
    const std::vector<int> cands = candidate_planes(parts, round);
    // Settled in the shortlist's order, each plane only while its bound can beat the best so far
    // (exact_sides): the same choice as settling them all, since a later plane replaces the best only
    // when strictly better.
    for (const auto& entry : shortlist(parts, cands)) {
      const int pl = entry.second;
      const bool cut = best.plane >= 0 && !best.score.stall;
      std::vector<Classified> cls = exact_sides(parts, pl, cut ? &best.score : nullptr);
      if (timed_out_) return best;
      if (cls.empty()) continue;  // given up: cannot beat the best
      const Score sc = score(parts, [&](std::size_t k) { return cls[k].side; });
      if (sc.splits && (best.plane < 0 || sc < best.score)) {
        std::swap(best.sides, cls);
        best.score = sc;
        best.plane = pl;
      }
      // Every LP's point is a witness of its part, whichever plane is chosen.
      for (std::size_t k = 0; k < cls.size(); ++k) {
        auto& pts = parts[k].points;
        pts.insert(pts.end(), cls[k].extra_true.begin(), cls[k].extra_true.end());
        pts.insert(pts.end(), cls[k].extra_false.begin(), cls[k].extra_false.end());
      }
    }
  }
  return best;
}

std::vector<int> Builder::candidate_planes(const std::vector<Part>& parts, int round) {
  std::vector<int> cands;
  for (const auto& part : parts) {
    const auto& rd = regions_[static_cast<std::size_t>(part.region)];
    for (std::size_t i = 0; i < rd.plane.size(); ++i) {
      const int pl = rd.plane[i];
      if (pl < 0 || on_path_[static_cast<std::size_t>(pl)] || rd.boundary[i]) continue;
      if (round == 0 && !(rd.law_change[i] == 2 || (rd.law_change[i] == 1 && part.hard))) continue;
      if (weight_[static_cast<std::size_t>(pl)]++ == 0) cands.push_back(pl);
    }
  }
  std::sort(cands.begin(), cands.end(), [&](int a, int b) {
    const int wa = weight_[static_cast<std::size_t>(a)], wb = weight_[static_cast<std::size_t>(b)];
    return wa != wb ? wa > wb : a < b;
  });
  for (int pl : cands) weight_[static_cast<std::size_t>(pl)] = 0;
  return cands;
}

std::vector<std::pair<Score, int>> Builder::shortlist(const std::vector<Part>& parts, const std::vector<int>& cands) {
  // The first max_candidates candidates that split the node, by weight; stalled splits (boundary
  // mode) do not use up the budget, up to four times as many estimates.
  std::vector<std::pair<Score, int>> scored;
  int splitting = 0, estimated = 0;
  for (int pl : cands) {
    if (splitting >= s_.max_candidates || estimated >= 4 * s_.max_candidates) break;
    const Score sc = score(parts, [&](std::size_t k) { return estimated_side(parts[k], pl); });
    if (!sc.splits) continue;
    ++estimated;
    if (!sc.stall) ++splitting;
    scored.push_back({sc, pl});
    std::sort(scored.begin(), scored.end());
    if (scored.size() > static_cast<std::size_t>(s_.shortlist)) scored.pop_back();
  }
  return scored;
}

std::vector<Classified> Builder::exact_sides(std::vector<Part>& parts, int pl, const Score* cutoff) {
  std::vector<Classified> cls(parts.size());
  std::vector<long> lps(static_cast<std::size_t>(workers_), 0);
  std::atomic<bool> stop{false};
  // With a cutoff, the parts go in chunks. Before each, the bound of the sides settled so far and of
  // the rest's sides known for sure: once it cannot beat the cutoff, the plane is given up.
  std::vector<int> sure;
  if (cutoff)
    for (const auto& part : parts) sure.push_back(sure_side(part, pl));
  const std::size_t chunk = cutoff ? kBoundChunk : parts.size();
  for (std::size_t begin = 0; begin < parts.size(); begin += chunk) {
    if (cutoff) {
      const auto side = [&](std::size_t k) { return k < begin ? cls[k].side : sure[k]; };
      if (!(cost(count_sides(parts, side), false) < *cutoff)) {
        cls.clear();
        break;
      }
    }
    const std::size_t end = std::min(parts.size(), begin + chunk);
    // One item per part (a part's LP matrix is built once, by one thread).
    pool_->run(end - begin, [&](int worker, std::size_t i) {
      const std::size_t k = begin + i;
      if (stop.load(std::memory_order_relaxed)) return;
      // Worker 0 is this thread: it alone looks at the clock; cut short, the caller checks timed_out_.
      if (worker == 0 && k % 16 == 15 && out_of_time()) {
        stop.store(true, std::memory_order_relaxed);
        return;
      }
      cls[k] = exact_side(parts[k], pl, lps[static_cast<std::size_t>(worker)]);
    });
    if (stop.load()) break;
  }
  for (long n : lps) lps_ += n;
  return cls;
}

// ---- The split: both children's parts, the node, and both subtrees.

int Builder::split(std::vector<Part>& parts, int pl, const std::vector<Classified>& sides, int depth, int child_stalls,
                   long max_checks) {
  std::vector<Part> in_true, in_false;
  for (std::size_t k = 0; k < parts.size(); ++k)
    for (int side : {side_true, side_false})
      if (sides[k].side & side)
        (side == side_true ? in_true : in_false).push_back(child_part(parts[k], pl, sides[k], side));
  // Free the parent's tables before descending (children that a plane cut build their own).
  for (auto& part : parts) part.lp = {};
  const int node = static_cast<int>(tree_.node_hyperplane.size());
  made_->fetch_add(1, std::memory_order_relaxed);
  tree_.node_hyperplane.push_back(pl);  // numbered by assemble_from()
  tree_.node_true.push_back(0);
  tree_.node_false.push_back(0);
  on_path_[static_cast<std::size_t>(pl)] = 1;
  path_.push_back({pl, 1});
  ++pending_;  // the false child waits
  const int t = build(in_true, depth + 1, child_stalls, max_checks);
  --pending_;
  in_true.clear();
  in_true.shrink_to_fit();
  path_.back().second = -1;
  const int f = build(in_false, depth + 1, child_stalls, max_checks);
  path_.pop_back();
  on_path_[static_cast<std::size_t>(pl)] = 0;
  tree_.node_true[static_cast<std::size_t>(node)] = t;
  tree_.node_false[static_cast<std::size_t>(node)] = f;
  return node;
}

Part Builder::child_part(Part& part, int pl, const Classified& c, int side) {
  const Plane& plane = planes_[static_cast<std::size_t>(pl)];
  Part child;
  child.region = part.region;
  child.settled = part.settled;
  child.cuts = part.cuts;
  const auto on_side = [&](const double* x) {
    double v = -plane.b;
    for (Index j = 0; j < p_; ++j) v += plane.a(j) * x[j];
    return side == side_true ? v <= s_.tolerance : v >= -s_.tolerance;
  };
  if (c.side == side_both) {
    child.cuts.emplace_back(pl, side == side_true ? 1 : -1);
    // The next LPs' starts: the parent's vertices on this side, and the vertex of the LP that found
    // the part reaching this side.
    const auto p = static_cast<std::size_t>(p_);
    for (std::size_t k = 0; k < part.start_rows.size(); k += p)
      if (on_side(part.start_points.data() + k))
        add_start(child, part.start_rows.data() + k, part.start_points.data() + k);
    const auto& lp_rows = side == side_true ? c.basis_true : c.basis_false;
    if (lp_rows.size() == p)
      add_start(child, lp_rows.data(), (side == side_true ? c.extra_true : c.extra_false).data());
  } else {
    child.lp = part.lp;  // the same polytope
    child.start_rows = part.start_rows;
    child.start_points = part.start_points;
  }
  const double* x = part.points.data();
  for (std::size_t i = 0; i < part.points.size(); i += static_cast<std::size_t>(p_), x += p_)
    if (on_side(x)) child.points.insert(child.points.end(), x, x + p_);
  const auto& extra = side == side_true ? c.extra_true : c.extra_false;
  child.points.insert(child.points.end(), extra.begin(), extra.end());
  if (child.points.empty()) {
    // No witness on this side yet (the part was put there conservatively): find one.
    const qp::LpResult& lp = solve_part(part, side == side_true ? plane.a : Vector(-plane.a));
    ++lps_;
    if (lp.status == qp::LpStatus::optimal)
      child.points.assign(lp.x.data(), lp.x.data() + p_);
    else
      child.points = part.points;
  }
  return child;
}

int Builder::plane_id(int pl) {
  if (used_[static_cast<std::size_t>(pl)] < 0) {
    used_[static_cast<std::size_t>(pl)] = static_cast<int>(used_order_.size());
    used_order_.push_back(pl);
  }
  return used_[static_cast<std::size_t>(pl)];
}

// ---- The finished tree: its hyperplanes and the report.

void Builder::store_hyperplanes() {
  Matrix H(static_cast<Index>(used_order_.size()), p_);
  Vector b(static_cast<Index>(used_order_.size()));
  for (std::size_t i = 0; i < used_order_.size(); ++i) {
    const auto& pl = planes_[static_cast<std::size_t>(used_order_[i])];
    H.row(static_cast<Index>(i)) = pl.a.transpose();
    b(static_cast<Index>(i)) = pl.b;
  }
  tree_.hyperplanes = std::move(H);
  tree_.offsets = std::move(b);
}

void Builder::fill_report(TreeReport& report, long hoisted, long removed) const {
  report.hoisted_tests = hoisted;
  report.checks_removed = removed;
  report.checks_pruned = pruned_;
  report.check_splits = check_splits_;
  report.lattice_leaves = lattice_leaves_;
  report.lattice_nodes_removed = lattice_removed_;
  report.boxed_leaves = boxed_leaves_;
  report.nodes = static_cast<long>(tree_.n_nodes());
  report.leaves = static_cast<long>(tree_.n_leaves());
  // Counted on the finished tree: the lattice leaves replace law leaves, hoisting adds one outside leaf.
  report.law_leaves = report.region_leaves = report.outside_leaves = 0;
  for (Index l = 0; l < tree_.n_leaves(); ++l) {
    const auto lu = static_cast<std::size_t>(l);
    if (tree_.is_law_leaf(l)) {
      if (lu >= tree_.leaf_lattice.size() || tree_.leaf_lattice[lu].empty()) ++report.law_leaves;
    } else if (tree_.leaf_regions[lu].empty()) {
      ++report.outside_leaves;
    } else {
      ++report.region_leaves;
    }
  }
  report.laws = n_laws_;
  report.saturated_regions = saturated_;
  report.planes = n_planes_;
  report.law_change_planes = n_change_planes_;
  report.lps = lps_;
  // The tree made, in full, more nodes than max_nodes: it was cut short for that (whatever the clock).
  report.node_limit = s_.max_nodes > 0 && made_->load() > s_.max_nodes;
  report.timed_out = timed_out_ && !report.node_limit;
  // Tests on the longest path, hoisted ones included: the deepest node (every path ends in a leaf).
  const std::vector<int> depth = tree_.node_depths();
  report.depth = depth.empty() ? 0 : *std::max_element(depth.begin(), depth.end());
  report.seconds = elapsed();
}

void Builder::report_progress() {
  if (!s_.progress || (tree_.node_hyperplane.size() + tree_.leaf_regions.size()) % 64 != 0) return;
  const double t = elapsed();
  if (t < next_report_) return;
  next_report_ = t + 1.0;
  s_.progress(static_cast<long>(tree_.n_nodes()), static_cast<long>(tree_.n_leaves()), pending_, t, done_);
}

}  // namespace empc::explicit_::detail
