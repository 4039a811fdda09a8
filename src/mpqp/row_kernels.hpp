#pragma once
// Small kernels of the minimal description of a region (minimal_rows.cpp): products of rows stored
// one after the other with a vector, and the vertices of a simplex bounded by p + 1 rows.
#include <vector>

#include "empc/core/types.hpp"

namespace empc::mpqp {

// out_i = g_i d for the n rows of p entries stored one after the other; the sums in the order of
// the entries, with p known at compile time for small p.
template <int P>
inline void row_products_fixed(const double* g, Index n, const double* d, double* out) {
  for (Index i = 0; i < n; ++i, g += P) {
    double v = 0.0;
    for (int c = 0; c < P; ++c) v += g[c] * d[c];
    out[i] = v;
  }
}

inline void row_products(const double* g, Index n, Index p, const double* d, double* out) {
  switch (p) {
    case 1: return row_products_fixed<1>(g, n, d, out);
    case 2: return row_products_fixed<2>(g, n, d, out);
    case 3: return row_products_fixed<3>(g, n, d, out);
    case 4: return row_products_fixed<4>(g, n, d, out);
    case 5: return row_products_fixed<5>(g, n, d, out);
    case 6: return row_products_fixed<6>(g, n, d, out);
    case 7: return row_products_fixed<7>(g, n, d, out);
    case 8: return row_products_fixed<8>(g, n, d, out);
    default:
      for (Index i = 0; i < n; ++i, g += p) {
        double v = 0.0;
        for (Index c = 0; c < p; ++c) v += g[c] * d[c];
        out[i] = v;
      }
  }
}

// The vertices of the simplex {s : g_q s <= h_q, q in T} bounded by p + 1 rows T (vertex m: every
// row of T but the m-th held with equality), as the columns of V (p x (p + 1)); false when the rows do
// not bound a simplex (a vertex would not satisfy the row it leaves out) or a vertex is inaccurate.
// One elimination serves all vertices: with M the (p + 1) x (p + 1) matrix of rows [g_q 1] and
// y = M^{-1} h = (y_s, y_a), vertex m is y_s + t W_m, W = M^{-1}, with t = -y_a / W(p, m): the
// step along column m of W changes equation m only and brings the last entry to zero.
// `buffer` holds the (p + 1) x (2p + 3) table [M | h | I], reduced to [I | y | W].
bool simplex_vertices(const Matrix& g, const Vector& h, const std::vector<Index>& T, std::vector<double>& buffer,
                      Matrix& V);

}  // namespace empc::mpqp
