// The box index over given boxes: its queries find exactly the regions that a pass over every box
// finds, and it locates as the sequential search does.
#include "explicit/box_index.hpp"

#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/qp/lp_solver.hpp"
#include "support/random_mpqp.hpp"

namespace empc::explicit_ {
namespace {

TEST(BoxIndex, GivenBoxesAnswerAsAPassOverEveryBox) {
  testing::RandomMpqpOptions o;
  o.n = 4;
  o.m = 14;
  o.p = 3;
  const auto sol = mpqp::solve_mpqp(testing::random_mpqp(5, o));
  const ExplicitController law(sol, o.n);
  ASSERT_GT(law.n_regions(), 40);
  const auto p = static_cast<std::size_t>(law.n_parameter());
  std::vector<double> lo, hi;
  for (int r = 0; r < law.n_regions(); ++r) {
    const PwaRegion reg = law.region(r);
    for (Index j = 0; j < law.n_parameter(); ++j) {
      Vector c = Vector::Zero(law.n_parameter());
      c(j) = 1.0;
      const qp::LpResult a = qp::solve_lp(c, reg.E, reg.e), b = qp::solve_lp(Vector(-c), reg.E, reg.e);
      ASSERT_EQ(a.status, qp::LpStatus::optimal);
      ASSERT_EQ(b.status, qp::LpStatus::optimal);
      lo.push_back(a.x(j));
      hi.push_back(b.x(j));
    }
  }
  const BoxIndex index(law, lo, hi);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  int inside = 0, visited_less = 0;
  for (int k = 0; k < 2000; ++k) {
    Vector x(law.n_parameter());
    for (Index j = 0; j < x.size(); ++j) x(j) = u(rng);
    const int except = k % law.n_regions();
    // A pass over every box: the regions other than `except` whose box holds x and that contain it.
    bool expected = false;
    int boxes = 0;
    for (int r = 0; r < law.n_regions(); ++r) {
      bool in = true;
      for (std::size_t j = 0; j < p && in; ++j)
        in = x(static_cast<Index>(j)) >= lo[r * p + j] - 1e-7 && x(static_cast<Index>(j)) <= hi[r * p + j] + 1e-7;
      boxes += in;
      expected = expected || (in && r != except && law.contains_stored(r, x.data()));
    }
    int asked = 0;
    const bool found = index.any(x.data(), 1e-7, [&](int r) {
      ++asked;
      EXPECT_GE(r, 0);
      EXPECT_LT(r, law.n_regions());
      return r != except && law.contains_stored(r, x.data());
    });
    EXPECT_EQ(found, expected) << "sample " << k;
    EXPECT_LE(asked, boxes);  // only regions whose box holds x are asked
    visited_less += asked < law.n_regions() / 4;
    const int seq = law.locate_sequential(x.data());
    EXPECT_EQ(index.locate(x), seq) << "sample " << k;
    inside += seq >= 0;
  }
  EXPECT_GT(inside, 200);
  EXPECT_GT(visited_less, 1900);  // the hierarchy asks few regions
  EXPECT_THROW(BoxIndex(law, std::vector<double>(3), hi), Error);
}

}  // namespace
}  // namespace empc::explicit_
