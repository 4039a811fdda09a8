// The row products against Eigen's, and the vertices of a simplex against one linear solve per
// vertex.
#include "mpqp/row_kernels.hpp"

#include <gtest/gtest.h>

#include <random>

namespace empc::mpqp {
namespace {

TEST(RowKernels, RowProductsAreTheMatrixVectorProduct) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> gauss;
  for (Index p = 1; p <= 11; ++p) {
    const Index n = 7 + p;
    Matrix g(n, p);
    Vector d(p);
    for (Index i = 0; i < n; ++i)
      for (Index c = 0; c < p; ++c) g(i, c) = gauss(rng);
    for (Index c = 0; c < p; ++c) d(c) = gauss(rng);
    const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> rows = g;
    Vector out(n);
    row_products(rows.data(), n, p, d.data(), out.data());
    EXPECT_LE((out - g * d).norm(), 1e-13 * (1.0 + (g * d).norm())) << "p = " << p;
  }
}

TEST(RowKernels, SimplexVerticesSolveTheirRows) {
  std::mt19937_64 rng(8);
  std::normal_distribution<double> gauss;
  std::vector<double> buffer;
  int simplices = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Index p = 1 + trial % 6;
    // p + 1 rows around the origin: a simplex when their normals are positively spanning, which
    // the last row (minus the sum of the others) makes sure of.
    Matrix g(p + 1, p);
    Vector h(p + 1);
    for (Index q = 0; q < p; ++q)
      for (Index c = 0; c < p; ++c) g(q, c) = gauss(rng);
    g.row(p) = -g.topRows(p).colwise().sum();
    for (Index q = 0; q <= p; ++q) {
      g.row(q).normalize();
      h(q) = 0.5 + std::abs(gauss(rng));
    }
    const std::vector<Index> T = [&] {
      std::vector<Index> t;
      for (Index q = 0; q <= p; ++q) t.push_back(q);
      return t;
    }();
    Matrix V(p, p + 1);
    ASSERT_TRUE(simplex_vertices(g, h, T, buffer, V)) << "trial " << trial;
    ++simplices;
    for (Index m = 0; m <= p; ++m) {
      // Vertex m: every row but m held with equality.
      Matrix A(p, p);
      Vector b(p);
      for (Index q = 0, r = 0; q <= p; ++q)
        if (q != m) {
          A.row(r) = g.row(q);
          b(r++) = h(q);
        }
      const Vector v = A.fullPivLu().solve(b);
      EXPECT_LE((V.col(m) - v).norm(), 1e-9 * (1.0 + v.norm())) << "trial " << trial << " vertex " << m;
      EXPECT_LT(g.row(m).dot(V.col(m)), h(m));
    }
  }
  EXPECT_EQ(simplices, 200);
}

TEST(RowKernels, RowsThatBoundNoSimplexAreRefused) {
  // The normals of a half-plane's worth of rows: the set is unbounded.
  Matrix g(3, 2);
  g << 1, 0, 0, 1, 1, 1;
  g.row(2).normalize();
  const Vector h = Vector::Ones(3);
  std::vector<double> buffer;
  Matrix V(2, 3);
  EXPECT_FALSE(simplex_vertices(g, h, {0, 1, 2}, buffer, V));
  // Parallel rows: singular.
  g << 1, 0, 1, 0, 0, 1;
  EXPECT_FALSE(simplex_vertices(g, h, {0, 1, 2}, buffer, V));
}

}  // namespace
}  // namespace empc::mpqp
