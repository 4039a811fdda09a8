#include "empc/mpqp/mpqp_solver.hpp"

#include <gtest/gtest.h>

#include <iostream>
#include <random>
#include <set>

#include "empc/core/error.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/qp/lp_solver.hpp"
#include "empc/qp/qp_solver.hpp"
#include "support/random_mpqp.hpp"

namespace empc::mpqp {
namespace {

// All regions' half-spaces stacked, so that counting the regions that hold a point is one product.
struct Stacked {
  Matrix E;
  Vector e;
  std::vector<Index> start;
  explicit Stacked(const ExplicitSolution& s) {
    Index rows = 0;
    for (const auto& r : s.regions) rows += r.E.rows();
    E.resize(rows, s.p);
    e.resize(rows);
    Index at = 0;
    for (const auto& r : s.regions) {
      start.push_back(at);
      E.middleRows(at, r.E.rows()) = r.E;
      e.segment(at, r.E.rows()) = r.e;
      at += r.E.rows();
    }
    start.push_back(at);
  }
  // Regions whose largest violation is below `tol`.
  std::vector<int> holding(const Vector& theta, double tol, Vector& work) const {
    work.noalias() = E * theta - e;
    std::vector<int> out;
    for (std::size_t r = 0; r + 1 < start.size(); ++r)
      if (work.segment(start[r], start[r + 1] - start[r]).maxCoeff() <= tol) out.push_back(static_cast<int>(r));
    return out;
  }
};

struct Check {
  long feasible = 0, infeasible = 0, boundary = 0;
};

// Samples `samples` parameters from [lo, hi] and checks the partition against the online QP.
void check_impl(const mpc::ParametricQp& qp, const ExplicitSolution& sol, const Vector& lo, const Vector& hi,
                int samples, unsigned seed, Check& out) {
  const Stacked st(sol);
  qp::DualActiveSetSolver solver(qp.H, qp.A);
  qp::QpResult res;
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  Vector theta(qp.p()), work;
  for (int s = 0; s < samples; ++s) {
    for (Index j = 0; j < qp.p(); ++j) theta(j) = lo(j) + (hi(j) - lo(j)) * unif(gen);
    // Points outside the region of interest are not covered by the partition.
    bool in_roi = ((theta - qp.theta_lb).array() >= 0).all() && ((qp.theta_ub - theta).array() >= 0).all();
    if (qp.theta_A.rows() > 0) in_roi = in_roi && ((qp.theta_A * theta - qp.theta_b).array() <= 0).all();
    if (!in_roi) continue;
    solver.solve(qp.f + qp.F * theta, qp.b + qp.B * theta, res);
    const auto inside = st.holding(theta, 1e-9, work);
    if (res.status == qp::QpStatus::optimal) {
      ++out.feasible;
      ASSERT_FALSE(inside.empty()) << "hole at sample " << s << ": theta = " << theta.transpose();
      if (inside.size() > 1) {
        // Only on boundaries: shrink the regions a little and the point must be in at most one.
        const auto strict = st.holding(theta, -1e-7, work);
        ASSERT_LE(strict.size(), 1u) << "overlap at theta = " << theta.transpose();
        ++out.boundary;
      }
      for (int r : inside) {
        const auto& reg = sol.regions[static_cast<std::size_t>(r)];
        const Vector z = reg.K * theta + reg.k;
        ASSERT_LE((z - res.z).cwiseAbs().maxCoeff(), 1e-7 * std::max(1.0, res.z.cwiseAbs().maxCoeff()))
            << "law differs from the online QP in region " << r << " at theta = " << theta.transpose();
      }
    } else {
      ASSERT_EQ(res.status, qp::QpStatus::infeasible);
      ++out.infeasible;
      const auto strict = st.holding(theta, -1e-7, work);
      ASSERT_TRUE(strict.empty()) << "infeasible parameter inside region " << strict.front();
    }
  }
}

// Seeds 1..12 of the random set: sizes, margins and degeneracy vary with the seed.
testing::RandomMpqpOptions mixed_options(unsigned seed) {
  testing::RandomMpqpOptions o;
  o.n = 2 + static_cast<int>(seed % 4);
  o.m = 6 + static_cast<int>(seed % 5) * 3;
  o.p = 1 + static_cast<int>(seed % 3);
  o.margin = seed % 2 ? 0.05 : 0.5;
  o.degenerate = seed % 3 == 0;
  return o;
}

Check check_against_online_qp(const mpc::ParametricQp& qp, const ExplicitSolution& sol, const Vector& lo,
                              const Vector& hi, int samples, unsigned seed) {
  Check out;
  check_impl(qp, sol, lo, hi, samples, seed, out);
  return out;
}

TEST(Mpqp, OneDimensionalKnownSolution) {
  // min 1/2 z^2 - theta z  s.t. z <= 1, -z <= 1: z = clamp(theta, -1, 1), three regions.
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(1, 1);
  qp.f = Vector::Zero(1);
  qp.F = -Matrix::Identity(1, 1);
  qp.A = (Matrix(2, 1) << 1, -1).finished();
  qp.b = Vector::Ones(2);
  qp.B = Matrix::Zero(2, 1);
  qp.theta_lb = Vector::Constant(1, -3);
  qp.theta_ub = Vector::Constant(1, 3);
  qp.theta_A.resize(0, 1);
  qp.theta_b.resize(0);
  const auto sol = solve_mpqp(qp);
  ASSERT_EQ(sol.status, MpqpStatus::solved);
  ASSERT_EQ(sol.regions.size(), 3u);
  for (double t : {-2.5, -1.0 + 1e-3, 0.3, 0.999, 2.0}) {
    const int r = find_region(sol, Vector::Constant(1, t));
    ASSERT_GE(r, 0);
    const auto& reg = sol.regions[static_cast<std::size_t>(r)];
    EXPECT_NEAR((reg.K * Vector::Constant(1, t) + reg.k)(0), std::clamp(t, -1.0, 1.0), 1e-12);
  }
  // Every region's description is minimal: two facets at most in 1-D.
  for (const auto& reg : sol.regions) EXPECT_LE(reg.E.rows(), 2);
}

TEST(Mpqp, InfeasibleParameterRegionIsAStatus) {
  mpc::ParametricQp qp;
  qp.H = Matrix::Identity(1, 1);
  qp.f = Vector::Zero(1);
  qp.F = Matrix::Zero(1, 1);
  qp.A = (Matrix(2, 1) << 1, -1).finished();
  qp.b = (Vector(2) << -1, -1).finished();  // z <= -1 and z >= 1
  qp.B = Matrix::Zero(2, 1);
  qp.theta_lb = Vector::Constant(1, -1);
  qp.theta_ub = Vector::Constant(1, 1);
  qp.theta_A.resize(0, 1);
  qp.theta_b.resize(0);
  const auto sol = solve_mpqp(qp);
  EXPECT_EQ(sol.status, MpqpStatus::no_feasible_parameter);
  EXPECT_TRUE(sol.regions.empty());
}

TEST(Mpqp, RegionLimitIsAStatus) {
  const auto qp = testing::random_mpqp(7, {.n = 4, .m = 16, .p = 3});
  MpqpSettings s;
  s.region_limit = 3;
  const auto sol = solve_mpqp(qp, s);
  EXPECT_EQ(sol.status, MpqpStatus::region_limit);
  EXPECT_EQ(sol.regions.size(), 3u);
}

TEST(Mpqp, MemoryLimitIsAStatus) {
  // FJ-4 holds 1175 regions of about 1.5 KB each in this count; 400 KB stops it part way, with the
  // regions found up to then (a prefix of the full exploration's, before the final sort).
  const auto qp = mpc::condense(mpc::flexible_joint_benchmark(4)).qp;
  const auto full = solve_mpqp(qp);
  MpqpSettings s;
  s.memory_limit = 400 << 10;
  const auto sol = solve_mpqp(qp, s);
  EXPECT_EQ(sol.status, MpqpStatus::memory_limit);
  EXPECT_FALSE(complete(sol.status));
  EXPECT_GT(sol.regions.size(), 50u);
  EXPECT_LT(sol.regions.size(), full.regions.size());
  std::set<std::vector<int>> sets;
  for (const auto& r : full.regions) sets.insert(r.active_set);
  for (const auto& r : sol.regions) EXPECT_TRUE(sets.count(r.active_set)) << "a region the full solve does not have";
  // The default (half the usable memory) does not stop a small problem.
  EXPECT_EQ(full.status, MpqpStatus::solved);
  s.memory_limit = -1;
  EXPECT_THROW(solve_mpqp(qp, s), Error);
}

TEST(Mpqp, RandomProblemsMatchOnlineQp) {
  long feasible = 0, infeasible = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const auto qp = testing::random_mpqp(seed, mixed_options(seed));
    const auto sol = solve_mpqp(qp);
    ASSERT_EQ(sol.status, MpqpStatus::solved) << "seed " << seed;
    const auto c = check_against_online_qp(qp, sol, qp.theta_lb, qp.theta_ub, 10000, seed);
    feasible += c.feasible;
    infeasible += c.infeasible;
  }
  EXPECT_GT(feasible, 10000);
  EXPECT_GT(infeasible, 1000);
}

TEST(Mpqp, DegenerateProblemsMatchOnlineQp) {
  long total = 0;
  for (unsigned seed = 100; seed < 110; ++seed) {
    testing::RandomMpqpOptions o{.n = 3, .m = 14, .p = 2, .degenerate = true, .box = 1.5, .margin = 0.2};
    const auto qp = testing::random_mpqp(seed, o);
    const auto sol = solve_mpqp(qp);
    ASSERT_EQ(sol.status, MpqpStatus::solved) << "seed " << seed;
    const auto c = check_against_online_qp(qp, sol, qp.theta_lb, qp.theta_ub, 10000, seed);
    total += c.feasible + c.infeasible;
  }
  EXPECT_GE(total, 100000);
}

TEST(Mpqp, DeterministicAndScaleInvariant) {
  const auto qp = testing::random_mpqp(42, {.n = 4, .m = 18, .p = 3, .margin = 0.1});
  const auto a = solve_mpqp(qp);
  const auto b = solve_mpqp(qp);
  ASSERT_EQ(a.regions.size(), b.regions.size());
  for (std::size_t i = 0; i < a.regions.size(); ++i) EXPECT_EQ(a.regions[i].active_set, b.regions[i].active_set);
  // theta' = S theta: the same partition, scaled.
  auto scaled = qp;
  const Vector s = (Vector(3) << 1000.0, 0.01, 7.0).finished();
  scaled.F = qp.F * s.cwiseInverse().asDiagonal();
  scaled.B = qp.B * s.cwiseInverse().asDiagonal();
  scaled.theta_lb = qp.theta_lb.cwiseProduct(s);
  scaled.theta_ub = qp.theta_ub.cwiseProduct(s);
  const auto c = solve_mpqp(scaled);
  ASSERT_EQ(a.regions.size(), c.regions.size());
  for (std::size_t i = 0; i < a.regions.size(); ++i) EXPECT_EQ(a.regions[i].active_set, c.regions[i].active_set);
}

TEST(Mpqp, NeighboursAreMutual) {
  const auto qp = testing::random_mpqp(5, {.n = 3, .m = 12, .p = 2});
  const auto sol = solve_mpqp(qp);
  int known = 0;
  for (std::size_t r = 0; r < sol.regions.size(); ++r)
    for (int nb : sol.regions[r].neighbours) {
      if (nb < 0) continue;
      ++known;
      const auto& other = sol.regions[static_cast<std::size_t>(nb)].neighbours;
      EXPECT_NE(std::find(other.begin(), other.end(), static_cast<int>(r)), other.end());
    }
  EXPECT_GT(known, 0);
}

TEST(Mpqp, RejectsFlatRegionOfInterest) {
  auto qp = testing::random_mpqp(3, {.n = 2, .m = 6, .p = 2});
  qp.theta_lb(1) = qp.theta_ub(1) = 0.5;
  EXPECT_THROW(solve_mpqp(qp), Error);
}

class FlexibleJoint : public ::testing::TestWithParam<int> {};

TEST_P(FlexibleJoint, MatchesOnlineQpWithoutHoles) {
  const int N = GetParam();
  const auto cm = mpc::condense(mpc::flexible_joint_benchmark(N));
  const auto sol = solve_mpqp(cm.qp);
  ASSERT_EQ(sol.status, MpqpStatus::solved);
  ASSERT_GT(sol.regions.size(), 1u);
  // Sample beyond the implicit velocity bounds so that infeasible parameters are met too.
  Vector lo = cm.qp.theta_lb, hi = cm.qp.theta_ub;
  lo(2) = -80, hi(2) = 80, lo(3) = -70, hi(3) = 70;
  const int samples = N <= 3 ? 20000 : 15000;
  const auto c = check_against_online_qp(cm.qp, sol, lo, hi, samples, 1000u + static_cast<unsigned>(N));
  EXPECT_GT(c.feasible, samples / 20);
  EXPECT_GT(c.infeasible, samples / 20);
  // Feasible parameters deep inside: near the origin.
  const Vector small = Vector::Constant(cm.qp.p(), 1.0).cwiseMin(hi);
  const auto d = check_against_online_qp(cm.qp, sol, -small, small, samples, 2000u + static_cast<unsigned>(N));
  EXPECT_GT(d.feasible, samples / 2);
}

INSTANTIATE_TEST_SUITE_P(Horizons, FlexibleJoint, ::testing::Values(1, 2, 3, 4, 5));

}  // namespace
}  // namespace empc::mpqp

namespace empc::mpqp {
namespace {

// Implicitly bounded parameters (the flexible joint's velocities) are scaled by their extent over
// the feasible set, so rescaling them does not change the partition either.
TEST(Mpqp, ScaleInvariantWithImplicitBounds) {
  const auto cm = mpc::condense(mpc::flexible_joint_benchmark(3));
  const auto a = solve_mpqp(cm.qp);
  auto scaled = cm.qp;
  Vector s = Vector::Ones(cm.qp.p());
  s(2) = 100.0, s(3) = 0.01, s(0) = 3.0;
  scaled.F = cm.qp.F * s.cwiseInverse().asDiagonal();
  scaled.B = cm.qp.B * s.cwiseInverse().asDiagonal();
  scaled.theta_lb = cm.qp.theta_lb.cwiseProduct(s);
  scaled.theta_ub = cm.qp.theta_ub.cwiseProduct(s);
  const auto b = solve_mpqp(scaled);
  ASSERT_EQ(a.regions.size(), b.regions.size());
  for (std::size_t i = 0; i < a.regions.size(); ++i) EXPECT_EQ(a.regions[i].active_set, b.regions[i].active_set);
}

}  // namespace
}  // namespace empc::mpqp

namespace empc::mpqp {
namespace {

// Exploring only across facets must find exactly the regions that exploring every active set that
// differs by one constraint finds, degenerate problems included.
TEST(Mpqp, FacetAdjacencyFindsTheExhaustivePartition) {
  std::vector<mpc::ParametricQp> problems;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    problems.push_back(testing::random_mpqp(seed, mixed_options(seed)));
  }
  for (unsigned seed = 100; seed < 110; ++seed)
    problems.push_back(
        testing::random_mpqp(seed, {.n = 3, .m = 14, .p = 2, .degenerate = true, .box = 1.5, .margin = 0.2}));
  for (unsigned seed = 200; seed < 206; ++seed)
    problems.push_back(testing::random_mpqp(seed, {.n = 5, .m = 20, .p = 4, .degenerate = true, .margin = 0.1}));
  problems.push_back(mpc::condense(mpc::flexible_joint_benchmark(3)).qp);
  long degenerate = 0, lower_dimensional = 0;
  for (std::size_t k = 0; k < problems.size(); ++k) {
    MpqpSettings facets, all;
    all.adjacency = Adjacency::exhaustive;
    const auto a = solve_mpqp(problems[k], facets);
    const auto b = solve_mpqp(problems[k], all);
    ASSERT_EQ(a.status, MpqpStatus::solved) << "problem " << k;
    ASSERT_EQ(b.status, MpqpStatus::solved) << "problem " << k;
    ASSERT_EQ(a.regions.size(), b.regions.size()) << "problem " << k;
    for (std::size_t r = 0; r < a.regions.size(); ++r)
      EXPECT_EQ(a.regions[r].active_set, b.regions[r].active_set) << "problem " << k << ", region " << r;
    EXPECT_LE(a.diagnostics.active_sets_tried, b.diagnostics.active_sets_tried) << "problem " << k;
    degenerate += b.diagnostics.licq_violations;
    lower_dimensional += b.diagnostics.lower_dimensional;
  }
  EXPECT_GT(degenerate, 100);  // the set does exercise LICQ failures
  EXPECT_GT(lower_dimensional, 5);
}

}  // namespace
}  // namespace empc::mpqp

namespace empc::mpqp {
namespace {

// Every stored row is a facet: an LP over the region without that row exceeds it (the reference is
// the dense simplex, independent of the rays and least-distance tests the solver uses).
void expect_minimal(const ExplicitSolution& sol, const std::string& what) {
  long rows = 0, redundant = 0;
  for (const auto& reg : sol.regions) {
    const Index q = reg.E.rows();
    for (Index i = 0; i < q; ++i) {
      Vector b = reg.e;
      b(i) += 1.0;
      const auto lp = qp::solve_lp(-reg.E.row(i).transpose(), reg.E, b);
      ++rows;
      if (lp.status == qp::LpStatus::optimal && -lp.objective <= reg.e(i) + 1e-9) ++redundant;
    }
  }
  EXPECT_EQ(redundant, 0) << what << ": " << redundant << " of " << rows << " rows are redundant";
  EXPECT_GT(rows, 0) << what;
}

// Every stored region is a piece of the solution: its Chebyshev centre lies in the region of
// interest and in the region itself, the online QP there is feasible, and the region's law is its
// solution. Sampling the box finds a missing region; this finds a spurious one, however small or
// far outside the sampled box it is.
// The optimiser of the QP at theta for the active set the online solver ended with, from the KKT
// system [H A_A'; A_A 0] [z; lambda] = [-(F theta + f); b_A + B_A theta] in long double by LU with
// full pivoting: a reference whose error does not grow with cond(A_A)^2 as the double solvers' may.
Vector kkt_solution(const mpc::ParametricQp& qp, const Vector& theta, const std::vector<int>& active) {
  using LMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
  using LVector = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
  const Index n = qp.n(), k = static_cast<Index>(active.size());
  LMatrix kkt = LMatrix::Zero(n + k, n + k);
  LVector rhs(n + k);
  kkt.topLeftCorner(n, n) = qp.H.cast<long double>();
  for (Index i = 0; i < n; ++i) {
    long double v = qp.f(i);
    for (Index j = 0; j < qp.p(); ++j) v += static_cast<long double>(qp.F(i, j)) * theta(j);
    rhs(i) = -v;
  }
  for (Index a = 0; a < k; ++a) {
    const Index i = active[static_cast<std::size_t>(a)];
    for (Index j = 0; j < n; ++j) kkt(n + a, j) = kkt(j, n + a) = qp.A(i, j);
    long double v = qp.b(i);
    for (Index j = 0; j < qp.p(); ++j) v += static_cast<long double>(qp.B(i, j)) * theta(j);
    rhs(n + a) = v;
  }
  const LVector x = kkt.fullPivLu().solve(rhs);
  return x.head(n).cast<double>();
}

TEST(Mpqp, EveryRegionsCentreIsSolvedByItsLaw) {
  std::vector<mpc::ParametricQp> problems;
  for (unsigned seed = 1; seed <= 12; ++seed) problems.push_back(testing::random_mpqp(seed, mixed_options(seed)));
  for (unsigned seed = 300; seed < 304; ++seed)
    problems.push_back(testing::random_mpqp(seed, {.n = 8, .m = 40, .p = 3, .degenerate = true, .margin = 0.1}));
  for (unsigned seed = 200; seed < 203; ++seed)
    problems.push_back(testing::random_mpqp(seed, {.n = 5, .m = 20, .p = 4, .degenerate = true, .margin = 0.1}));
  long regions = 0;
  double worst = 0;
  for (std::size_t k = 0; k < problems.size(); ++k) {
    const auto& qp = problems[k];
    const auto sol = solve_mpqp(qp);
    ASSERT_EQ(sol.status, MpqpStatus::solved) << "problem " << k;
    qp::DualActiveSetSolver solver(qp.H, qp.A);
    qp::QpResult res;
    for (std::size_t r = 0; r < sol.regions.size(); ++r) {
      const auto& reg = sol.regions[r];
      const Vector& c = reg.center;
      ASSERT_TRUE(((c - qp.theta_lb).array() >= -1e-9).all() && ((qp.theta_ub - c).array() >= -1e-9).all())
          << "problem " << k << ", region " << r << ": centre outside the region of interest: " << c.transpose();
      if (qp.theta_A.rows() > 0) {
        ASSERT_LE((qp.theta_A * c - qp.theta_b).maxCoeff(), 1e-9) << "problem " << k;
      }
      ASSERT_LE((reg.E * c - reg.e).maxCoeff(), 0.0) << "problem " << k << ", region " << r;
      solver.solve(qp.f + qp.F * c, qp.b + qp.B * c, res);
      ASSERT_EQ(res.status, qp::QpStatus::optimal) << "problem " << k << ", region " << r << ": infeasible centre";
      // Against the QP's optimiser recomputed exactly on its active set: the online solver's own z
      // (multipliers first, then z) is off by 1.4e-7 on one region of the degenerate n = 8 family
      // (8 active rows, cond(A_A) 7e4), as the law was before it was computed from an orthogonal
      // factor (Explorer::primal_law). A spurious region is far off.
      const Vector z = reg.K * c + reg.k;
      const Vector exact = kkt_solution(qp, c, res.active_set);
      ASSERT_LE((exact - res.z).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, exact.cwiseAbs().maxCoeff()))
          << "problem " << k << ", region " << r << ": the QP's active set does not give its optimiser";
      const double dz = (z - exact).cwiseAbs().maxCoeff() / std::max(1.0, exact.cwiseAbs().maxCoeff());
      ASSERT_LE(dz, 1e-9) << "problem " << k << ", region " << r;
      worst = std::max(worst, dz);
      ++regions;
    }
  }
  EXPECT_GT(regions, 500);
  std::cout << "[ centres ] " << regions << " regions, largest relative |z - z_KKT| " << worst << "\n";
}

TEST(Mpqp, RegionsAreMinimal) {
  for (unsigned seed = 100; seed < 106; ++seed) {
    const auto qp =
        testing::random_mpqp(seed, {.n = 3, .m = 14, .p = 2, .degenerate = true, .box = 1.5, .margin = 0.2});
    expect_minimal(solve_mpqp(qp), "degenerate seed " + std::to_string(seed));
  }
  for (unsigned seed = 200; seed < 203; ++seed) {
    const auto qp = testing::random_mpqp(seed, {.n = 5, .m = 20, .p = 4, .degenerate = true, .margin = 0.1});
    expect_minimal(solve_mpqp(qp), "seed " + std::to_string(seed));
  }
  expect_minimal(solve_mpqp(mpc::condense(mpc::flexible_joint_benchmark(4)).qp), "FJ-4");
}

// Every region lies in the region of interest: the largest value of each bounded parameter over the
// region (an LP over its stored rows) is within its bounds. FJ-8 has long thin regions whose row of the
// region of interest the facet search once dropped (its least-distance test called a thin wedge empty),
// and which then reached 0.05 past theta_1 <= 0.87 (the bound here is 1e-8, relative: slivers of radius
// 7e-9 reach 4e-9 past it). Slow (a few seconds): the sanitizer job leaves it out.
TEST(Mpqp, Fj8RegionsLieInTheRegionOfInterest) {
  const auto qp = mpc::condense(mpc::flexible_joint_benchmark(8)).qp;
  const ExplicitSolution sol = solve_mpqp(qp);
  ASSERT_EQ(sol.status, MpqpStatus::solved);
  ASSERT_GT(sol.regions.size(), 10000u);
  long bounds = 0;
  for (std::size_t r = 0; r < sol.regions.size(); ++r) {
    const CriticalRegion& reg = sol.regions[r];
    for (Index j = 0; j < sol.p; ++j)
      for (const double sg : {-1.0, 1.0}) {
        const double bound = sg > 0 ? qp.theta_ub(j) : -qp.theta_lb(j);
        if (!std::isfinite(bound)) continue;
        Vector c = Vector::Zero(sol.p);
        c(j) = -sg;
        const qp::LpResult lp = qp::solve_lp(c, reg.E, reg.e, reg.center);
        ASSERT_EQ(lp.status, qp::LpStatus::optimal) << "region " << r;
        ASSERT_LE(-lp.objective, bound + 1e-8 * (1 + std::abs(bound))) << "region " << r << ", parameter " << j;
        ++bounds;
      }
  }
  EXPECT_GT(bounds, 40000);
}

}  // namespace
}  // namespace empc::mpqp

namespace empc::mpqp {
namespace {

// The exploration runs level by level with the outcomes merged in a fixed order: the same regions,
// bit for bit, and the same diagnostics whatever the number of threads, region limit included.
TEST(Mpqp, SameResultForEveryThreadCount) {
  const auto qp = mpc::condense(mpc::flexible_joint_benchmark(3)).qp;
  for (const long limit : {0L, 100L, -1L}) {
    MpqpSettings one;
    one.threads = 1;
    if (limit >= 0) one.region_limit = limit;
    if (limit < 0) one.memory_limit = 150 << 10;  // (stops in the middle of a level)
    const auto a = solve_mpqp(qp, one);
    for (const int threads : {2, 3, 8}) {
      MpqpSettings many = one;
      many.threads = threads;
      const auto b = solve_mpqp(qp, many);
      ASSERT_EQ(a.status, b.status);
      ASSERT_EQ(a.regions.size(), b.regions.size()) << threads << " threads";
      for (std::size_t r = 0; r < a.regions.size(); ++r) {
        EXPECT_EQ(a.regions[r].active_set, b.regions[r].active_set);
        EXPECT_EQ(a.regions[r].E, b.regions[r].E);
        EXPECT_EQ(a.regions[r].e, b.regions[r].e);
        EXPECT_EQ(a.regions[r].K, b.regions[r].K);
        EXPECT_EQ(a.regions[r].neighbours, b.regions[r].neighbours);
      }
      EXPECT_EQ(a.diagnostics.active_sets_tried, b.diagnostics.active_sets_tried);
      EXPECT_EQ(a.diagnostics.ldps_solved, b.diagnostics.ldps_solved);
      EXPECT_EQ(a.diagnostics.lps_solved, b.diagnostics.lps_solved);
    }
    EXPECT_EQ(a.status, limit > 0   ? MpqpStatus::region_limit
                        : limit < 0 ? MpqpStatus::memory_limit
                                    : MpqpStatus::solved);
  }
}

}  // namespace
}  // namespace empc::mpqp
