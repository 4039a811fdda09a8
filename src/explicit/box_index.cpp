#include "explicit/box_index.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <thread>

#include "empc/core/error.hpp"
#include "empc/qp/lp_solver.hpp"

namespace empc::explicit_ {
namespace {

constexpr int kLeaf = 8;

// The box of the region by 2p LPs (min and max of each coordinate, started at its Chebyshev
// centre), widened a little.
void lp_box(const Matrix& E, const Vector& e, const Vector& centre, double* lo, double* hi) {
  const Index p = E.cols();
  for (Index j = 0; j < p; ++j) {
    Vector c = Vector::Zero(p);
    c(j) = 1.0;
    const qp::LpResult a = qp::solve_lp(c, E, e, centre), b = qp::solve_lp(-c, E, e, centre);
    const double inf = std::numeric_limits<double>::infinity();
    lo[j] = a.status == qp::LpStatus::optimal ? a.x(j) : -inf;
    hi[j] = b.status == qp::LpStatus::optimal ? b.x(j) : inf;
    const double pad = 1e-9 * (1.0 + std::max(std::abs(lo[j]), std::abs(hi[j])));
    if (std::isfinite(lo[j])) lo[j] -= pad;
    if (std::isfinite(hi[j])) hi[j] += pad;
    if (a.status == qp::LpStatus::infeasible) lo[j] = inf, hi[j] = -inf;  // (an empty region: no box)
  }
}

}  // namespace

BoxIndex::BoxIndex(const mpqp::ExplicitSolution& solution, const ExplicitController& law) : law_(law), p_(solution.p) {
  const std::size_t R = solution.regions.size(), p = static_cast<std::size_t>(p_);
  lo_.resize(R * p);
  hi_.resize(R * p);
  // (regions are independent: in parallel, each thread a stride of them)
  const unsigned threads = std::max(1U, std::min(16U, std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (unsigned t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (std::size_t r = t; r < R; r += threads) {
        const auto& reg = solution.regions[r];
        lp_box(reg.E, reg.e, reg.center, &lo_[r * p], &hi_[r * p]);
      }
    });
  for (auto& th : pool) th.join();
  index();
}

BoxIndex::BoxIndex(const ExplicitController& law, std::vector<double> lo, std::vector<double> hi)
    : law_(law), p_(law.n_parameter()), lo_(std::move(lo)), hi_(std::move(hi)) {
  const auto size = static_cast<std::size_t>(law.n_regions()) * static_cast<std::size_t>(p_);
  if (lo_.size() != size || hi_.size() != size) throw Error("BoxIndex: expected n_regions * p bounds");
  index();
}

void BoxIndex::index() {
  const std::size_t R = p_ > 0 ? lo_.size() / static_cast<std::size_t>(p_) : 0;
  order_.resize(R);
  for (std::size_t r = 0; r < R; ++r) order_[r] = static_cast<int>(r);
  if (R > 0) build(0, static_cast<int>(R));
}

int BoxIndex::build(int first, int count) {
  const auto p = static_cast<std::size_t>(p_);
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Node node;
  node.lo.assign(p, std::numeric_limits<double>::infinity());
  node.hi.assign(p, -std::numeric_limits<double>::infinity());
  for (int k = first; k < first + count; ++k) {
    const auto r = static_cast<std::size_t>(order_[static_cast<std::size_t>(k)]);
    for (std::size_t j = 0; j < p; ++j) {
      node.lo[j] = std::min(node.lo[j], lo_[r * p + j]);
      node.hi[j] = std::max(node.hi[j], hi_[r * p + j]);
    }
  }
  node.first = first;
  node.count = count;
  if (count > kLeaf) {
    // split at the median of the boxes' centres along the axis where they spread most
    std::size_t axis = 0;
    double spread = -1.0;
    auto mid = [&](int r, std::size_t j) {
      const auto ru = static_cast<std::size_t>(r);
      const double a = lo_[ru * p + j], b = hi_[ru * p + j];
      return std::isfinite(a) && std::isfinite(b) ? 0.5 * (a + b) : std::isfinite(a) ? a : std::isfinite(b) ? b : 0.0;
    };
    for (std::size_t j = 0; j < p; ++j) {
      double a = std::numeric_limits<double>::infinity(), b = -a;
      for (int k = first; k < first + count; ++k) {
        const double v = mid(order_[static_cast<std::size_t>(k)], j);
        a = std::min(a, v), b = std::max(b, v);
      }
      if (b - a > spread) spread = b - a, axis = j;
    }
    auto begin = order_.begin() + first, end = begin + count, nth = begin + count / 2;
    std::nth_element(begin, nth, end, [&](int x, int y) {
      return mid(x, axis) < mid(y, axis) || (mid(x, axis) == mid(y, axis) && x < y);
    });
    const int left = build(first, count / 2);
    const int right = build(first + count / 2, count - count / 2);
    node.left = left;
    node.right = right;
  }
  nodes_[static_cast<std::size_t>(id)] = std::move(node);
  return id;
}

int BoxIndex::locate(const Vector& theta) const {
  // As the sequential search: the first region by index that holds theta within its rows, else the
  // one it is least far past (the first by index on a tie) of those that hold it within the tolerance.
  // Every region whose box holds theta is asked.
  int inside = -1, tolerated = -1;
  double least = 0;
  (void)any(theta.data(), law_.tolerance(), [&](int r) {
    if (inside >= 0 && r > inside) return false;
    const double x = law_.excess(r, theta.data());
    if (x == 0) inside = r;
    if (x > 0 && (tolerated < 0 || x < least || (x == least && r < tolerated))) tolerated = r, least = x;
    return false;
  });
  return inside >= 0 ? inside : tolerated;
}

}  // namespace empc::explicit_
