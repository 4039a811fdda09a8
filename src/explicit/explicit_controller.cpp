#include "empc/explicit/explicit_controller.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "empc/core/error.hpp"

namespace empc::explicit_ {

ExplicitController::ExplicitController(const mpqp::ExplicitSolution& solution, Index n_output)
    : p_(solution.p), q_(n_output), complete_(mpqp::complete(solution.status)) {
  require(n_output >= 1 && n_output <= solution.n, "ExplicitController: n_output must be between 1 and n");
  start_.push_back(0);
  for (const auto& r : solution.regions) {
    require(r.E.cols() == p_ && r.K.rows() == solution.n && r.K.cols() == p_, "ExplicitController: region sizes");
    for (Index i = 0; i < r.E.rows(); ++i) {
      for (Index j = 0; j < p_; ++j) E_.push_back(r.E(i, j));
      e_.push_back(r.e(i));
      const auto iu = static_cast<std::size_t>(i);
      neigh_.push_back(iu < r.neighbours.size() ? r.neighbours[iu] : -1);
    }
    start_.push_back(static_cast<Index>(e_.size()));
    for (Index i = 0; i < q_; ++i) {
      for (Index j = 0; j < p_; ++j) law_.push_back(r.K(i, j));
      law_.push_back(r.k(i));
    }
  }
  const auto regions = static_cast<int>(solution.regions.size());
  for (int& n : neigh_)
    if (n >= regions) n = -1;
}

ExplicitController::ExplicitController(const std::vector<PwaRegion>& regions, Index p, Index q) : p_(p), q_(q) {
  require(p >= 1 && q >= 1, "ExplicitController: p and q must be positive");
  start_.push_back(0);
  const auto n_regions = static_cast<int>(regions.size());
  for (const auto& r : regions) {
    require(r.E.cols() == p_ && r.e.size() == r.E.rows() && r.K.rows() == q_ && r.K.cols() == p_ && r.k.size() == q_,
            "ExplicitController: region sizes");
    require(r.neighbours.empty() || static_cast<Index>(r.neighbours.size()) == r.E.rows(),
            "ExplicitController: neighbours must have one entry per row");
    for (Index i = 0; i < r.E.rows(); ++i) {
      for (Index j = 0; j < p_; ++j) E_.push_back(r.E(i, j));
      e_.push_back(r.e(i));
      const int n = r.neighbours.empty() ? -1 : r.neighbours[static_cast<std::size_t>(i)];
      neigh_.push_back(n >= 0 && n < n_regions ? n : -1);
    }
    start_.push_back(static_cast<Index>(e_.size()));
    for (Index i = 0; i < q_; ++i) {
      for (Index j = 0; j < p_; ++j) law_.push_back(r.K(i, j));
      law_.push_back(r.k(i));
    }
  }
}

PwaRegion ExplicitController::region(int r) const {
  require(r >= 0 && r < n_regions(), "ExplicitController::region: index out of range");
  const auto ru = static_cast<std::size_t>(r);
  const Index rows = region_rows(r);
  PwaRegion out;
  out.E.resize(rows, p_);
  out.e.resize(rows);
  out.neighbours.resize(static_cast<std::size_t>(rows));
  for (Index i = 0; i < rows; ++i) {
    const auto gi = static_cast<std::size_t>(start_[ru] + i);
    for (Index j = 0; j < p_; ++j) out.E(i, j) = E_[gi * static_cast<std::size_t>(p_) + static_cast<std::size_t>(j)];
    out.e(i) = e_[gi];
    out.neighbours[static_cast<std::size_t>(i)] = neigh_[gi];
  }
  out.K.resize(q_, p_);
  out.k.resize(q_);
  const double* law = law_.data() + ru * static_cast<std::size_t>(q_ * (p_ + 1));
  for (Index i = 0; i < q_; ++i) {
    for (Index j = 0; j < p_; ++j) out.K(i, j) = law[i * (p_ + 1) + j];
    out.k(i) = law[i * (p_ + 1) + p_];
  }
  return out;
}

bool ExplicitController::same_law(int a, int b) const {
  const std::size_t w = static_cast<std::size_t>(q_ * (p_ + 1));
  const double* la = law_.data() + static_cast<std::size_t>(a) * w;
  const double* lb = law_.data() + static_cast<std::size_t>(b) * w;
  for (std::size_t i = 0; i < w; ++i)
    if (std::abs(la[i] - lb[i]) > 1e-10 * (1.0 + std::max(std::abs(la[i]), std::abs(lb[i])))) return false;
  return true;
}

double ExplicitController::mirror_sign(const double* theta) const {
  if (mirror_.size() == 0) return 1.0;
  double s = 0;
  for (Index j = 0; j < p_; ++j) s += mirror_(j) * theta[j];
  return s > 0 ? -1.0 : 1.0;  // NaN: not mirrored (and then in no region)
}

void ExplicitController::set_mirror(const Vector& normal) {
  if (normal.size() == 0) {
    mirror_.resize(0);
    return;
  }
  check_size(normal, p_, "set_mirror: normal");
  require(p_ <= kMaxMirroredParameters, fmt::format("set_mirror: at most {} parameters", kMaxMirroredParameters));
  require(normal.allFinite() && std::abs(normal.norm() - 1.0) <= 1e-12, "set_mirror: the normal must have unit length");
  require_odd_clamps(clamp_, out_min_, out_max_, limits_);
  mirror_ = normal;
}

// The clamps of a point-symmetric controller are applied at the mirrored parameter, so they must be
// odd themselves: out_min = -out_max, and each affine limit u <= a'theta + b comes with its mirror
// image u >= a'theta - b (and the other way round).
std::string ExplicitController::odd_clamps_fault(bool clamp, const Vector& lo, const Vector& hi,
                                                 const std::vector<OutputLimit>& limits) {
  if (clamp)
    for (Index i = 0; i < lo.size(); ++i)
      if (lo(i) != -hi(i)) return fmt::format("output {} has bounds [{}, {}], not symmetric about 0", i, lo(i), hi(i));
  for (std::size_t k = 0; k < limits.size(); ++k) {
    bool paired = false;
    for (const OutputLimit& o : limits)
      paired = paired || (o.output == limits[k].output && o.upper != limits[k].upper && o.b == -limits[k].b &&
                          o.a == limits[k].a);
    if (!paired) return fmt::format("output limit {} has no mirror image (same a, -b, other side)", k);
  }
  return {};
}

void ExplicitController::require_odd_clamps(bool clamp, const Vector& lo, const Vector& hi,
                                            const std::vector<OutputLimit>& limits) {
  const std::string fault = odd_clamps_fault(clamp, lo, hi, limits);
  require(fault.empty(), "point symmetry: the clamps must be odd: " + fault);
}

double ExplicitController::excess_stored(int r, const double* theta) const {
  const auto ru = static_cast<std::size_t>(r);
  double worst = 0;  // the largest excess a'theta - b over the rows, from 0
  for (Index i = start_[ru]; i < start_[ru + 1]; ++i) {
    const double* row = E_.data() + i * p_;
    double s = -e_[static_cast<std::size_t>(i)];
    for (Index j = 0; j < p_; ++j) s += row[j] * theta[j];
    if (!(s <= tol_)) return -1.0;  // NaN: not inside
    worst = std::max(worst, s);
  }
  // An infinite parameter can satisfy every row of an unbounded region; it lies in no region.
  for (Index j = 0; j < p_; ++j)
    if (!(theta[j] - theta[j] == 0)) return -1.0;
  return worst;
}

int ExplicitController::locate_sequential_raw(const double* theta) const {
  const Index regions = n_regions();
  int tolerated = -1;  // the region theta is least far past, of those that hold it within the tolerance
  double least = 0;
  for (Index r = 0; r < regions; ++r) {
    const double x = excess_stored(static_cast<int>(r), theta);
    if (x == 0) return static_cast<int>(r);
    if (x > 0 && (tolerated < 0 || x < least)) tolerated = static_cast<int>(r), least = x;
  }
  return tolerated;
}

void ExplicitController::apply_law_raw(int r, const double* theta, double* out) const {
  const double* law = law_.data() + static_cast<std::size_t>(r) * static_cast<std::size_t>(q_ * (p_ + 1));
  for (Index i = 0; i < q_; ++i) {
    const double* row = law + i * (p_ + 1);
    double s = row[p_];
    for (Index j = 0; j < p_; ++j) s += row[j] * theta[j];
    if (clamp_) s = std::clamp(s, out_min_(i), out_max_(i));
    out[i] = s;
  }
  for (const OutputLimit& lim : limits_) {
    double v = lim.b;
    for (Index j = 0; j < p_; ++j) v += lim.a(j) * theta[j];
    double& s = out[lim.output];
    if (lim.upper ? s > v : s < v) s = v;
  }
}

// The parameter in the stored half: theta itself, or -theta (written into buf, flip set) when the
// controller is point symmetric and mirror'theta > 0. The raw functions below then run unchanged.
const double* ExplicitController::to_half(const double* theta, double* buf, bool& flip) const {
  flip = mirror_sign(theta) < 0;
  if (!flip) return theta;
  for (Index j = 0; j < p_; ++j) buf[j] = -theta[j];
  return buf;
}

void ExplicitController::negate_if(bool flip, double* out) const {
  if (flip)
    for (Index i = 0; i < q_; ++i) out[i] = -out[i];
}

bool ExplicitController::contains(int r, const double* theta) const {
  return containment(r, theta) != Containment::outside;
}

Containment ExplicitController::containment(int r, const double* theta) const {
  return containment_of_excess(excess(r, theta));
}

double ExplicitController::excess(int r, const double* theta) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  return excess_stored(r, to_half(theta, buf, flip));
}

int ExplicitController::locate_sequential(const double* theta) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  return locate_sequential_raw(to_half(theta, buf, flip));
}

void ExplicitController::apply_law(int r, const double* theta, double* out) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  apply_law_raw(r, to_half(theta, buf, flip), out);
  negate_if(flip, out);
}

EvalStatus ExplicitController::evaluate(const double* theta, double* out) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  const double* x = to_half(theta, buf, flip);
  const int r = locate_sequential_raw(x);
  if (r < 0) return EvalStatus::outside;
  apply_law_raw(r, x, out);
  negate_if(flip, out);
  return EvalStatus::found;
}

EvalStatus ExplicitController::evaluate(const Vector& theta, Vector& out) const {
  require(theta.size() == p_, "ExplicitController::evaluate: theta has the wrong size");
  if (out.size() != q_) out.resize(q_);
  return evaluate(theta.data(), out.data());
}

// ---- Search tree

void ExplicitController::set_search_tree(SearchTree tree) {
  if (const std::string fault = tree.fault(p_, n_regions(), q_); !fault.empty())
    throw Error("set_search_tree: " + fault);
  const Index h = tree.hyperplanes.rows();
  const Index nodes = tree.n_nodes();
  const Index leaves = tree.n_leaves();

  tree_planes_.clear();
  for (Index i = 0; i < h; ++i) {
    for (Index j = 0; j < p_; ++j) tree_planes_.push_back(tree.hyperplanes(i, j));
    tree_planes_.push_back(tree.offsets(i));
  }
  tree_nodes_.clear();
  for (Index i = 0; i < nodes; ++i) {
    const auto iu = static_cast<std::size_t>(i);
    tree_nodes_.push_back(tree.node_hyperplane[iu]);
    tree_nodes_.push_back(tree.node_true[iu]);
    tree_nodes_.push_back(tree.node_false[iu]);
  }
  leaf_start_.assign(1, 0);
  leaf_list_.clear();
  for (const auto& leaf : tree.leaf_regions) {
    leaf_list_.insert(leaf_list_.end(), leaf.begin(), leaf.end());
    leaf_start_.push_back(static_cast<int>(leaf_list_.size()));
  }
  leaf_law_.assign(static_cast<std::size_t>(leaves), -1);
  check_start_.assign(1, 0);
  check_list_.clear();
  lattice_start_.assign(1, 0);
  lattice_list_.clear();
  term_start_.assign(1, 0);
  term_begin_.clear();
  term_entry_.clear();
  for (Index l = 0; l < leaves; ++l) {
    const auto lu = static_cast<std::size_t>(l);
    if (tree.is_law_leaf(l)) {
      leaf_law_[lu] = tree.leaf_law[lu];
      if (lu < tree.leaf_checks.size())
        check_list_.insert(check_list_.end(), tree.leaf_checks[lu].begin(), tree.leaf_checks[lu].end());
      if (lu < tree.leaf_lattice.size() && !tree.leaf_lattice[lu].empty()) {
        lattice_list_.insert(lattice_list_.end(), tree.leaf_lattice[lu].begin(), tree.leaf_lattice[lu].end());
        for (unsigned m : tree.leaf_lattice_terms[lu]) {
          term_begin_.push_back(static_cast<int>(term_entry_.size()));
          for (int i = 0; m != 0; ++i, m >>= 1)
            if (m & 1u) term_entry_.push_back(i);
        }
      }
    }
    check_start_.push_back(static_cast<int>(check_list_.size()));
    lattice_start_.push_back(static_cast<int>(lattice_list_.size()));
    term_start_.push_back(static_cast<int>(term_begin_.size()));
  }
  term_begin_.push_back(static_cast<int>(term_entry_.size()));  // the end of the last term
  tree_ = std::move(tree);
  has_tree_ = true;
}

// The tree walk with the number of parameters a compile-time constant (P > 0: unrolled dot
// products, the same sums in the same order) or read at run time (P = 0).
template <int P>
int ExplicitController::locate_tree_fixed(const double* theta) const {
  const Index p = P > 0 ? P : p_;
  const auto w = static_cast<std::size_t>(p + 1);
  int leaf = tree_.single_leaf;
  if (!tree_nodes_.empty()) {
    int node = 0;
    for (;;) {
      const int* nd = tree_nodes_.data() + 3 * static_cast<std::size_t>(node);
      const double* plane = tree_planes_.data() + static_cast<std::size_t>(nd[0]) * w;
      double s = 0;
      for (Index j = 0; j < p; ++j) s += plane[j] * theta[j];
      const int child = s <= plane[p] ? nd[1] : nd[2];
      if (child < 0) {
        leaf = -(child + 1);
        break;
      }
      node = child;
    }
  }
  const auto lu = static_cast<std::size_t>(leaf);
  if (leaf_law_[lu] >= 0) {
    for (int i = check_start_[lu]; i < check_start_[lu + 1]; ++i) {
      const int code = check_list_[static_cast<std::size_t>(i)];
      const double* plane = tree_planes_.data() + static_cast<std::size_t>(code >> 1) * w;
      double s = 0;
      for (Index j = 0; j < p; ++j) s += plane[j] * theta[j];
      const bool holds = (code & 1) ? s >= plane[p] - tol_ : s <= plane[p] + tol_;
      if (!holds) return -1;  // NaN: not inside
    }
    // A NaN or infinite parameter fails every node test the same way and may reach a leaf without
    // checks: it lies in no region.
    for (Index j = 0; j < p; ++j)
      if (!(theta[j] - theta[j] == 0)) return -1;
    if (lattice_start_[lu + 1] == lattice_start_[lu]) return leaf_law_[lu];
    // A lattice leaf (one output): max over its terms of min over their laws; the region of the law
    // that gives it.
    double value[SearchTree::kMaxLatticeLaws];
    const int l0 = lattice_start_[lu], k = lattice_start_[lu + 1] - l0;
    for (int i = 0; i < k; ++i) {
      const double* L = law_.data() + static_cast<std::size_t>(lattice_list_[static_cast<std::size_t>(l0 + i)]) * w;
      double s = L[p];
      for (Index j = 0; j < p; ++j) s += L[j] * theta[j];
      value[i] = s;
    }
    int best = 0;
    double best_value = -INFINITY;
    for (int x = term_start_[lu]; x < term_start_[lu + 1]; ++x) {
      int e = term_begin_[static_cast<std::size_t>(x)];
      const int end = term_begin_[static_cast<std::size_t>(x) + 1];
      int arg = term_entry_[static_cast<std::size_t>(e)];
      double low = value[arg];
      for (++e; e < end; ++e) {
        const int i = term_entry_[static_cast<std::size_t>(e)];
        const bool take = value[i] < low;
        low = take ? value[i] : low;
        arg = take ? i : arg;
      }
      const bool take = low > best_value;
      best_value = take ? low : best_value;
      best = take ? arg : best;
    }
    return lattice_list_[static_cast<std::size_t>(l0 + best)];
  }
  int tolerated = -1;  // as in the sequential search: a region that holds theta within its rows first
  double least = 0;
  for (int i = leaf_start_[lu]; i < leaf_start_[lu + 1]; ++i) {
    const int r = leaf_list_[static_cast<std::size_t>(i)];
    const double x = excess_stored(r, theta);
    if (x == 0) return r;
    if (x > 0 && (tolerated < 0 || x < least)) tolerated = r, least = x;
  }
  return tolerated;
}

int ExplicitController::locate_tree(const double* theta) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  return locate_tree_raw(to_half(theta, buf, flip));
}

int ExplicitController::locate_tree_raw(const double* theta) const {
  if (!has_tree_) return locate_sequential_raw(theta);
  switch (p_) {
    case 1: return locate_tree_fixed<1>(theta);
    case 2: return locate_tree_fixed<2>(theta);
    case 3: return locate_tree_fixed<3>(theta);
    case 4: return locate_tree_fixed<4>(theta);
    case 5: return locate_tree_fixed<5>(theta);
    case 6: return locate_tree_fixed<6>(theta);
    case 7: return locate_tree_fixed<7>(theta);
    case 8: return locate_tree_fixed<8>(theta);
    default: return locate_tree_fixed<0>(theta);
  }
}

EvalStatus ExplicitController::evaluate_tree(const double* theta, double* out) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  const double* x = to_half(theta, buf, flip);
  const int r = locate_tree_raw(x);
  if (r < 0) return EvalStatus::outside;
  apply_law_raw(r, x, out);
  negate_if(flip, out);
  return EvalStatus::found;
}

// ---- Neighbour walk

void ExplicitController::set_max_walk_steps(int steps) {
  require(steps >= 0, "set_max_walk_steps: steps must be >= 0");
  max_walk_steps_ = steps;
}

int ExplicitController::neighbour(int r, Index row) const {
  require(r >= 0 && r < n_regions() && row >= 0 && row < region_rows(r), "neighbour: index out of range");
  return neigh_[static_cast<std::size_t>(start_[static_cast<std::size_t>(r)] + row)];
}

int ExplicitController::walk_fallback(const double* theta) const {
  return has_tree_ ? locate_tree_raw(theta) : locate_sequential_raw(theta);
}

int ExplicitController::locate_walk(const double* theta, int start, int* steps) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  return locate_walk_raw(to_half(theta, buf, flip), start, steps);
}

int ExplicitController::locate_walk_raw(const double* theta, int start, int* steps) const {
  if (steps) *steps = -1;
  if (start < 0 || start >= n_regions()) return walk_fallback(theta);
  int r = start, prev = -1;
  for (int step = 0; step <= max_walk_steps_; ++step) {
    const auto ru = static_cast<std::size_t>(r);
    double worst = 0;
    Index worst_row = -1;
    for (Index i = start_[ru]; i < start_[ru + 1]; ++i) {
      const double* row = E_.data() + i * p_;
      double s = -e_[static_cast<std::size_t>(i)];
      for (Index j = 0; j < p_; ++j) s += row[j] * theta[j];
      if (s > worst) {
        worst = s;
        worst_row = i;
      }
    }
    if (!(worst > tol_)) {
      // A NaN row value is no violation: a NaN (or infinite) parameter is in no region.
      for (Index j = 0; j < p_; ++j)
        if (!(theta[j] - theta[j] == 0)) return -1;
      if (worst_row < 0) {
        if (steps) *steps = step;
        return r;
      }
      // Just past a facet: the region across it when that one holds theta within its rows, else the
      // fallback, which prefers such a region as the walk does.
      const int across = neigh_[static_cast<std::size_t>(worst_row)];
      if (across < 0 || containment_stored(across, theta) != Containment::inside) break;
      if (steps) *steps = step + 1;
      return across;
    }
    const int next = neigh_[static_cast<std::size_t>(worst_row)];
    if (next < 0 || next == prev) break;  // boundary / unknown neighbour, or a two-cycle
    prev = r;
    r = next;
  }
  return walk_fallback(theta);
}

EvalStatus ExplicitController::evaluate_walk(const double* theta, double* out, int& region) const {
  double buf[kMaxMirroredParameters];
  bool flip = false;
  const double* x = to_half(theta, buf, flip);
  region = locate_walk_raw(x, region);
  if (region < 0) return EvalStatus::outside;
  apply_law_raw(region, x, out);
  negate_if(flip, out);
  return EvalStatus::found;
}

// ---- Clamping

void ExplicitController::set_output_bounds(const Vector& out_min, const Vector& out_max) {
  if (out_min.size() == 0 && out_max.size() == 0) {
    clamp_ = false;
    out_min_.resize(0);
    out_max_.resize(0);
    return;
  }
  check_size(out_min, q_, "output bounds: out_min");
  check_size(out_max, q_, "output bounds: out_max");
  for (Index i = 0; i < q_; ++i) require(!(out_min(i) > out_max(i)), "output bounds: out_min must not exceed out_max");
  if (mirrored()) require_odd_clamps(true, out_min, out_max, {});
  out_min_ = out_min;
  out_max_ = out_max;
  clamp_ = true;
}

void ExplicitController::set_output_limits(std::vector<OutputLimit> limits) {
  for (const OutputLimit& lim : limits) {
    require(lim.output >= 0 && lim.output < q_, "output limits: output index out of range");
    check_size(lim.a, p_, "output limits: a");
    require(lim.a.allFinite() && std::isfinite(lim.b), "output limits: non-finite coefficients");
  }
  if (mirrored()) require_odd_clamps(false, out_min_, out_max_, limits);
  limits_ = std::move(limits);
}

// ---- Cost and size

EvaluationCost ExplicitController::sequential_cost() const {
  EvaluationCost c;
  c.law_multiply_adds = static_cast<long>((q_ + static_cast<Index>(limits_.size())) * p_);
  c.max_halfspace_tests = static_cast<long>(n_rows()) + (mirrored() ? 1 : 0);
  c.max_multiply_adds = c.max_halfspace_tests * static_cast<long>(p_) + c.law_multiply_adds;
  return c;
}

EvaluationCost ExplicitController::tree_cost() const {
  if (!has_tree_) return sequential_cost();
  EvaluationCost c;
  c.law_multiply_adds = static_cast<long>((q_ + static_cast<Index>(limits_.size())) * p_);
  const auto leaf_rows = [&](int leaf) {
    const auto lu = static_cast<std::size_t>(leaf);
    if (leaf_law_[lu] >= 0) {
      // A lattice leaf's extra laws and compares (SearchTree::lattice_extra_tests).
      return static_cast<long>(check_start_[lu + 1] - check_start_[lu]) + tree_.leaf_extra_tests(leaf);
    }
    long rows = 0;
    for (int r : tree_.leaf_regions[static_cast<std::size_t>(leaf)]) rows += static_cast<long>(region_rows(r));
    return rows;
  };
  if (tree_nodes_.empty()) {
    c.max_halfspace_tests = leaf_rows(tree_.single_leaf);
  } else {
    const std::vector<int> depth = tree_.node_depths();
    for (std::size_t i = 0; i < depth.size(); ++i) {
      for (int child : {tree_.node_true[i], tree_.node_false[i]}) {
        if (child >= 0) continue;
        c.depth = std::max(c.depth, depth[i]);
        c.max_halfspace_tests = std::max(c.max_halfspace_tests, depth[i] + leaf_rows(-(child + 1)));
      }
    }
  }
  if (mirrored()) ++c.max_halfspace_tests;
  c.max_multiply_adds = c.max_halfspace_tests * static_cast<long>(p_) + c.law_multiply_adds;
  return c;
}

EvaluationCost ExplicitController::walk_cost() const {
  EvaluationCost c = tree_cost();
  Index largest = 0;
  for (int r = 0; r < n_regions(); ++r) largest = std::max(largest, region_rows(r));
  // max_walk_steps + 1 regions, the one across a facet that theta is just past, then the fallback
  c.max_halfspace_tests += static_cast<long>(max_walk_steps_ + 2) * static_cast<long>(largest);
  c.max_multiply_adds = c.max_halfspace_tests * static_cast<long>(p_) + c.law_multiply_adds;
  return c;
}

Footprint ExplicitController::footprint() const {
  Footprint f;
  f.reals = static_cast<long>(E_.size() + e_.size() + law_.size() + static_cast<std::size_t>(mirror_.size()));
  f.indices = static_cast<long>(start_.size());
  return f;
}

Footprint ExplicitController::tree_footprint() const {
  Footprint f;
  if (!has_tree_) return f;
  f.reals = static_cast<long>(tree_planes_.size());
  f.indices = static_cast<long>(tree_nodes_.size() + leaf_start_.size() + leaf_list_.size() + leaf_law_.size() +
                                check_start_.size() + check_list_.size() + lattice_start_.size() +
                                lattice_list_.size() + term_start_.size() + term_begin_.size() + term_entry_.size());
  return f;
}

}  // namespace empc::explicit_
