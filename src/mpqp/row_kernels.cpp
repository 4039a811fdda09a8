#include "mpqp/row_kernels.hpp"

#include <algorithm>
#include <cmath>

namespace empc::mpqp {

bool simplex_vertices(const Matrix& g, const Vector& h, const std::vector<Index>& T, std::vector<double>& buffer,
                      Matrix& V) {
  const Index p = g.cols(), q1 = p + 1, w = 2 * p + 3;
  buffer.assign(static_cast<std::size_t>(q1 * w), 0.0);  // row-major
  auto work = [&](Index r, Index c) -> double& { return buffer[static_cast<std::size_t>(r * w + c)]; };
  for (Index q = 0; q < q1; ++q) {
    const Index row = T[static_cast<std::size_t>(q)];
    for (Index c = 0; c < p; ++c) work(q, c) = g(row, c);
    work(q, p) = 1.0;
    work(q, q1) = h(row);
    work(q, q1 + 1 + q) = 1.0;
  }
  for (Index c = 0; c < q1; ++c) {
    Index piv = c;
    for (Index r = c + 1; r < q1; ++r)
      if (std::abs(work(r, c)) > std::abs(work(piv, c))) piv = r;
    if (!(std::abs(work(piv, c)) > 1e-12)) return false;
    if (piv != c) std::swap_ranges(&work(piv, 0), &work(piv, 0) + w, &work(c, 0));
    double* pc = &work(c, 0);
    const double inv = 1.0 / pc[c];
    for (Index k = c; k < w; ++k) pc[k] *= inv;
    for (Index r = 0; r < q1; ++r) {
      double* pr = &work(r, 0);
      const double f = pr[c];
      if (r == c || f == 0.0) continue;
      for (Index k = c; k < w; ++k) pr[k] -= f * pc[k];
    }
  }
  const double ya = work(p, q1);
  for (Index m = 0; m < q1; ++m) {
    const double wpm = work(p, q1 + 1 + m);
    // bounded: g_m v_m - h_m = t = -ya / W(p, m) < 0 (ya is about the radius, > 0)
    if (!(ya > 0 && wpm > 0)) return false;
    const double t = -ya / wpm;
    for (Index c = 0; c < p; ++c) V(c, m) = work(c, q1) + t * work(c, q1 + 1 + m);
  }
  // Accuracy: every vertex against the rows it holds with equality, and strictly inside the other.
  for (Index m = 0; m < q1; ++m) {
    const double vm = V.col(m).cwiseAbs().maxCoeff();
    if (!std::isfinite(vm)) return false;
    for (Index q = 0; q < q1; ++q) {
      const Index row = T[static_cast<std::size_t>(q)];
      double v = -h(row);
      for (Index c = 0; c < p; ++c) v += g(row, c) * V(c, m);
      if (q == m ? !(v < 0) : !(std::abs(v) <= 1e-12 * (1.0 + vm))) return false;
    }
  }
  return true;
}

}  // namespace empc::mpqp
