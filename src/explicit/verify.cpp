#include "empc/explicit/verify.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <random>
#include <thread>

#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/mpqp/feasible_extent.hpp"
#include "empc/qp/lp_solver.hpp"
#include "empc/qp/primal_active_set.hpp"
#include "empc/qp/qp_solver.hpp"
#include "explicit/box_index.hpp"

namespace empc::explicit_ {

long VerifyReport::failures_total() const {
  long n = 0;
  for (const VerifyCounts* c : {&samples, &centres, &points, &facets}) n += c->holes + c->extra + c->wrong;
  return n;
}

namespace {

constexpr std::size_t kExamplesPerKind = 5;

// The box the samples are drawn from: the region of interest where it is finite, else the extent of
// the feasible parameters (two LPs over (z, theta)), widened by a tenth on each side so that
// infeasible parameters are drawn too.
void sampling_box(const mpc::ParametricQp& qp, Vector& lo, Vector& hi) {
  const Index p = qp.p();
  Vector a, b;
  mpqp::feasible_extent(qp, a, b, true);
  lo = qp.theta_lb;
  hi = qp.theta_ub;
  for (Index j = 0; j < p; ++j) {
    if (std::isfinite(lo(j)) && std::isfinite(hi(j))) continue;
    if (!std::isfinite(a(j)) || !std::isfinite(b(j)))
      throw Error(
          fmt::format("verify: parameter {} ({}) has no finite bound and the feasible set does not bound "
                      "it: give it one in the region of interest",
                      j, j < static_cast<Index>(qp.parameter_names.size()) ? qp.parameter_names[j] : "theta"));
    const double pad = 0.1 * std::max(b(j) - a(j), 1e-6);
    if (!std::isfinite(lo(j))) lo(j) = a(j) - pad;
    if (!std::isfinite(hi(j))) hi(j) = b(j) + pad;
  }
}

bool in_region_of_interest(const mpc::ParametricQp& qp, const Vector& th) {
  for (Index j = 0; j < th.size(); ++j)
    if (!(th(j) >= qp.theta_lb(j) && th(j) <= qp.theta_ub(j))) return false;
  return qp.theta_A.rows() == 0 || ((qp.theta_A * th - qp.theta_b).array() <= 0).all();
}

// The facet probes' parameters (where 3), drawn from a stream of their own: the samples stay as they
// are whether or not probes are asked for.
void add_facet_probes(const mpc::ParametricQp& qp, const mpqp::ExplicitSolution& sol, const VerifySettings& s,
                      std::vector<Vector>& thetas, std::vector<int>& where) {
  if (s.facets <= 0 || sol.regions.empty()) return;
  const Index p = qp.p();
  std::mt19937_64 gen(static_cast<std::uint64_t>(s.seed) + 0x9E3779B97F4A7C15ULL);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_int_distribution<std::size_t> pick(0, sol.regions.size() - 1);
  Vector d(p);
  for (long f = 0; f < s.facets; ++f) {
    const mpqp::CriticalRegion& r = sol.regions[pick(gen)];
    for (Index j = 0; j < p; ++j) d(j) = normal(gen);
    if (!(d.norm() > 0) || r.E.rows() == 0) continue;
    d.normalize();
    // The first row the ray centre + t d meets.
    const Vector Ed = r.E * d;
    const Vector slack = r.e - r.E * r.center;
    Index row = -1;
    double t = std::numeric_limits<double>::infinity();
    for (Index i = 0; i < Ed.size(); ++i)
      if (Ed(i) > 1e-12 && slack(i) / Ed(i) < t) {
        t = slack(i) / Ed(i);
        row = i;
      }
    if (row < 0 || !std::isfinite(t)) continue;
    const Vector q = r.center + t * d;
    for (double off : kFacetOffsets) {
      Vector th = q + off * r.E.row(row).transpose();
      if (!th.allFinite() || !in_region_of_interest(qp, th)) continue;
      thetas.push_back(std::move(th));
      where.push_back(3);
    }
  }
}

// One parameter's verdict, merged into the report in order.
struct Verdict {
  int cls = 0;  // -1 feasible, 0 near the boundary, 1 infeasible
  double margin = 0.0;
  int region = -1;
  bool judged = false;     // a reference solution was found (feasible points)
  bool tolerated = false;  // (not feasible) the region holds theta within the tolerance only
  double error = 0.0;
  bool disagree = false, ref_failed = false;
  double gap = 0.0;
};

class Checker {
public:
  Checker(const mpc::ParametricQp& qp, const mpqp::ExplicitSolution& sol, const VerifySettings& s)
      : qp_(qp), s_(s), regions_(sol.regions), law_(sol, sol.n), index_(sol, law_) {
    const Index m = qp.m(), n = qp.n();
    // The margin LP's rows: [a_i / |a_i|, -1] (z, t) <= (b + B theta)_i / |a_i|, and t >= -1. Two rows
    // that are one equality written as two inequalities (opposite once scaled to unit norm, B and b
    // included) hold as they are, without t: their feasible set has no interior, and the margin is the
    // other rows' within it. A row without a z part is a condition on theta alone, judged apart.
    rownorm_ = Vector::Ones(m);
    J_ = Matrix::Zero(m + 1, n + 1);
    for (Index i = 0; i < m; ++i) {
      const double s0 = qp.A.row(i).norm();
      if (s0 > 0) rownorm_(i) = s0;
      J_.row(i).head(n) = qp.A.row(i) / rownorm_(i);
      J_(i, n) = s0 > 0 ? -1.0 : 0.0;
    }
    J_(m, n) = -1.0;
    auto unit = [&](Index i) {
      Vector r(qp.p() + 1);
      r << qp.B.row(i).transpose(), qp.b(i);
      return Vector(r / rownorm_(i));
    };
    for (Index i = 0; i < m; ++i)
      for (Index j = i + 1; j < m && J_(i, n) != 0; ++j) {
        if (J_(j, n) == 0 || (J_.row(i).head(n) + J_.row(j).head(n)).norm() > 1e-9) continue;
        const Vector ri = unit(i), rj = unit(j);
        if ((ri + rj).norm() <= 1e-9 * (1.0 + ri.norm())) {
          J_(i, n) = 0.0;
          J_(j, n) = 0.0;
        }
      }
    for (Index i = 0; i < m; ++i)
      if (qp.A.row(i).norm() == 0) theta_rows_.push_back(i);
  }

  Verdict check(const Vector& theta, qp::DualActiveSetSolver& dual, qp::QpResult& dres) const {
    Verdict v;
    const Index n = qp_.n(), m = qp_.m();
    const Vector rhs = qp_.b + qp_.B * theta;
    Vector h(m + 1);
    h.head(m) = rhs.cwiseQuotient(rownorm_);
    h(m) = 1.0;
    for (Index i : theta_rows_) h(i) = 1.0;  // judged below
    Vector c = Vector::Zero(n + 1);
    c(n) = 1.0;
    const qp::LpResult lp = qp::solve_lp(c, J_, h);
    v.margin = lp.status == qp::LpStatus::optimal ? lp.objective : std::numeric_limits<double>::infinity();
    // A condition 0 <= b_i + B_i theta on theta alone: its distance in theta (or, with B_i = 0, b_i's sign).
    for (Index i : theta_rows_) {
      const double g = qp_.B.row(i).norm();
      if (g == 0 && qp_.b(i) >= 0) continue;
      v.margin = std::max(v.margin, g > 0 ? -rhs(i) / g : std::numeric_limits<double>::infinity());
    }
    v.cls = v.margin < -s_.boundary ? -1 : v.margin > s_.boundary ? 1 : 0;
    if (v.cls == 1) {
      v.region = index_.locate(theta);
      v.tolerated = v.region >= 0 && law_.containment(v.region, theta.data()) == Containment::tolerated;
      return v;
    }
    // Feasible, or within the boundary band: the law is judged where a reference is found (in the band,
    // only an optimum whose KKT conditions hold, e.g. where the feasible set of z has no interior).
    const Vector f = qp_.f + qp_.F * theta;
    dual.solve(f, rhs, dres);
    // (started at the margin LP's point: strictly feasible)
    const qp::PrimalActiveSetResult pri = qp::solve_qp_primal(qp_.H, f, qp_.A, rhs, Vector(lp.x.head(n)));
    const bool dual_ok = dres.status == qp::QpStatus::optimal;
    const bool pri_ok = pri.status == qp::QpStatus::optimal;
    Vector ref;
    if (dual_ok && pri_ok) {
      v.gap = (dres.z - pri.z).lpNorm<Eigen::Infinity>() / std::max(1.0, pri.z.lpNorm<Eigen::Infinity>());
      v.disagree = v.gap > s_.tolerance;
    } else if (dual_ok || pri_ok) {
      v.disagree = true;
    } else {
      v.ref_failed = true;
    }
    // The reference: of the active sets the solvers ended with and the answering region's, the one whose
    // optimum (its KKT system solved in long double) satisfies the optimality conditions best, when it
    // satisfies them within 1e-9 (the solvers' own answers carry the rounding of their factorisations,
    // 1e-6 on ill-conditioned sets, and near a facet of an ill-conditioned problem a set's optimum can
    // violate a row by 1e-9 and lie 1e-7 from the true one); else the feasible answer of lower cost
    // (the QP is strictly convex: |z - z*|^2 <= 2 (cost(z) - cost(z*)) / lambda_min(H)). A region's
    // set that satisfies them is the optimum's, however the region's law was computed.
    v.region = index_.locate(theta);  // the region that `empc eval` answers with (the sequential search's)
    KktPoint best;
    auto consider = [&](const std::vector<int>& W) {
      KktPoint c = kkt_point(W, f, rhs);
      if (c.residual < best.residual) best = std::move(c);
    };
    if (dual_ok) consider(dres.active_set);
    if (pri_ok) consider(pri.active_set);
    if (v.region >= 0) consider(regions_[static_cast<std::size_t>(v.region)].active_set);
    if (best.residual <= 1.0) ref = best.z;
    if (v.cls == 0 && ref.size() == 0) return v;
    if (ref.size() == 0 && (dual_ok || pri_ok))
      ref = !pri_ok || (dual_ok && better(dres.z, pri.z, f, rhs)) ? dres.z : pri.z;
    if (v.region >= 0 && ref.size() == n) {
      Vector z(n);
      law_.apply_law(v.region, theta.data(), z.data());
      v.error = (z - ref).lpNorm<Eigen::Infinity>() / std::max(1.0, ref.lpNorm<Eigen::Infinity>());
      if (!std::isfinite(v.error)) v.error = std::numeric_limits<double>::infinity();
      v.judged = true;
    }
    return v;
  }

private:
  struct KktPoint {
    Vector z;
    double residual = std::numeric_limits<double>::infinity();
  };

  // The optimum of the QP for active set W from [H A_W'; A_W 0] [z; lambda] = [-f; rhs_W] in long
  // double (LU with full pivoting), and how far it is from satisfying the optimality conditions: the
  // largest of its most negative multiplier over 1e-9 (1 + |f|) and its largest row violation over
  // 1e-9 (1 + |z|), so that at most 1 means within 1e-9 (infinite when the system is singular).
  KktPoint kkt_point(const std::vector<int>& W, const Vector& f, const Vector& rhs) const {
    using LMatrix = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
    using LVector = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
    const Index n = qp_.n(), k = static_cast<Index>(W.size());
    LMatrix K = LMatrix::Zero(n + k, n + k);
    LVector r(n + k);
    K.topLeftCorner(n, n) = qp_.H.cast<long double>();
    r.head(n) = -f.cast<long double>();
    for (Index a = 0; a < k; ++a) {
      const int i = W[static_cast<std::size_t>(a)];
      K.block(n + a, 0, 1, n) = qp_.A.row(i).cast<long double>();
      K.block(0, n + a, n, 1) = qp_.A.row(i).transpose().cast<long double>();
      r(n + a) = rhs(i);
    }
    KktPoint out;
    const Eigen::FullPivLU<LMatrix> lu(K);
    if (!lu.isInvertible()) return out;
    const LVector x = lu.solve(r);
    out.z = x.head(n).cast<double>();
    if (!out.z.allFinite()) return out;
    const double fscale = 1e-9 * (1.0 + f.lpNorm<Eigen::Infinity>());
    const double zscale = 1e-9 * (1.0 + out.z.lpNorm<Eigen::Infinity>());
    double worst = 0.0;
    for (Index a = 0; a < k; ++a)
      worst = std::max(worst, -static_cast<double>(x(n + a)) * rownorm_(W[static_cast<std::size_t>(a)]) / fscale);
    const LVector zl = x.head(n);
    for (Index i = 0; i < qp_.m(); ++i) {
      const long double s = qp_.A.row(i).cast<long double>().dot(zl) - static_cast<long double>(rhs(i));
      worst = std::max(worst, static_cast<double>(s) / rownorm_(i) / zscale);
    }
    out.residual = std::isfinite(worst) ? worst : std::numeric_limits<double>::infinity();
    return out;
  }

  // Whether a is a better solution than b: feasible (within rounding) and of lower cost.
  bool better(const Vector& a, const Vector& b, const Vector& f, const Vector& rhs) const {
    auto violation = [&](const Vector& z) {
      return ((qp_.A * z - rhs).array() / rownorm_.array()).maxCoeff() / (1.0 + z.lpNorm<Eigen::Infinity>());
    };
    auto cost = [&](const Vector& z) {
      using LVector = Eigen::Matrix<long double, Eigen::Dynamic, 1>;
      const LVector zl = z.cast<long double>();
      return 0.5L * zl.dot(qp_.H.cast<long double>() * zl) + f.cast<long double>().dot(zl);
    };
    const bool fa = violation(a) <= 1e-9, fb = violation(b) <= 1e-9;
    if (fa != fb) return fa;
    return cost(a) < cost(b);
  }

  const mpc::ParametricQp& qp_;
  const VerifySettings& s_;
  const std::vector<mpqp::CriticalRegion>& regions_;
  ExplicitController law_;
  BoxIndex index_;  // the sequential search's answers, located through boxes
  Matrix J_;
  Vector rownorm_;
  std::vector<Index> theta_rows_;  // rows without a z part
};

}  // namespace

VerifyReport verify_solution(const mpc::ParametricQp& problem, const mpqp::ExplicitSolution& solution,
                             const VerifySettings& settings) {
  const auto start = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); };
  problem.validate();
  require(
      solution.n == problem.n() && solution.m == problem.m() && solution.p == problem.p(),
      fmt::format("verify: the solution's sizes (n = {}, m = {}, p = {}) differ from the problem's (n = {}, m = {}, "
                  "p = {})",
                  solution.n, solution.m, solution.p, problem.n(), problem.m(), problem.p()));
  require(settings.samples >= 0, "verify: samples must be non-negative");
  require(settings.tolerance > 0 && settings.boundary >= 0,
          "verify: tolerance must be positive, boundary non-negative");
  for (const auto& pt : settings.points)
    require(pt.size() == problem.p() && pt.allFinite(), "verify: every point must have p finite entries");
  VerifyReport rep;
  sampling_box(problem, rep.sample_lb, rep.sample_ub);
  const Index p = problem.p();

  // Every parameter to check, in order: samples, then centres, then the caller's points.
  std::vector<Vector> thetas;
  std::vector<int> where;  // 0 sample, 1 centre, 2 point
  std::mt19937_64 gen(settings.seed);
  std::uniform_real_distribution<double> unif(0.0, 1.0);
  const bool has_A = problem.theta_A.rows() > 0;
  for (long s = 0; s < settings.samples; ++s) {
    Vector th(p);
    for (int attempt = 0;; ++attempt) {
      for (Index j = 0; j < p; ++j) th(j) = rep.sample_lb(j) + unif(gen) * (rep.sample_ub(j) - rep.sample_lb(j));
      if (!has_A || ((problem.theta_A * th - problem.theta_b).array() <= 0).all()) break;
      if (attempt > 100000) throw Error("verify: the region of interest's theta_A rows leave almost none of its box");
    }
    thetas.push_back(th);
    where.push_back(0);
  }
  if (settings.centres)
    for (const auto& r : solution.regions) {
      thetas.push_back(r.center);
      where.push_back(1);
    }
  for (const auto& pt : settings.points) {
    thetas.push_back(pt);
    where.push_back(2);
  }
  add_facet_probes(problem, solution, settings, thetas, where);

  // The rows at unit norm (the same problem): the tolerances of the margin and of the references then
  // mean the same for a row however it was scaled.
  const mpc::ParametricQp scaled = mpc::with_unit_rows(problem);
  const Checker checker(scaled, solution, settings);
  std::vector<Verdict> verdicts(thetas.size());
  const unsigned hw = std::max(1U, std::thread::hardware_concurrency());
  const int threads = settings.threads > 0 ? settings.threads : static_cast<int>(std::min(hw, 16U));
  std::atomic<std::size_t> next{0}, done{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    try {
      qp::DualActiveSetSolver dual(scaled.H, scaled.A);
      qp::QpResult res;
      for (std::size_t j; (j = next.fetch_add(1)) < thetas.size();) {
        verdicts[j] = checker.check(thetas[j], dual, res);
        done.fetch_add(1);
      }
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
      next.store(thetas.size());
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(work);
  if (settings.progress) {
    // The calling thread reports progress while the others work, then joins them.
    std::thread last(work);
    double next_report = 1.0;
    while (done.load() < thetas.size() && !error) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      if (elapsed() >= next_report) {
        settings.progress(static_cast<long>(done.load()), static_cast<long>(thetas.size()), elapsed());
        next_report = elapsed() + 1.0;
      }
    }
    last.join();
  } else {
    work();
  }
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);

  std::size_t examples[3][4] = {};  // [kind][where]
  long first_facet = -1;            // the index in `thetas` of the first facet probe's parameter
  for (std::size_t j = 0; j < thetas.size(); ++j) {
    const Verdict& v = verdicts[j];
    if (where[j] == 3 && first_facet < 0) first_facet = static_cast<long>(j);
    VerifyCounts& c = where[j] == 0   ? rep.samples
                      : where[j] == 1 ? rep.centres
                      : where[j] == 2 ? rep.points
                                      : rep.facets;
    ++c.checked;
    int kind = -1;
    if (v.cls == -1) {
      ++c.feasible;
      if (v.region < 0) {
        ++c.holes;
        kind = 0;
      } else if (v.judged) {
        rep.max_error = std::max(rep.max_error, v.error);
        if (!(v.error <= settings.tolerance)) {
          ++c.wrong;
          kind = 2;
        }
      }
      if (v.disagree) ++rep.reference_disagreements;
      if (v.ref_failed) ++rep.reference_failures;
      rep.max_reference_gap = std::max(rep.max_reference_gap, v.gap);
    } else if (v.cls == 1) {
      ++c.infeasible;
      if (v.region >= 0 && v.tolerated) {
        ++c.answered_within_tolerance;
      } else if (v.region >= 0) {
        ++c.extra;
        kind = 1;
      }
    } else {
      ++c.near_boundary;
      if (v.region >= 0) ++c.answered_near_boundary;
      if (v.judged) {
        ++c.judged_near_boundary;
        rep.max_error = std::max(rep.max_error, v.error);
        if (!(v.error <= settings.tolerance)) {
          ++c.wrong;
          kind = 2;
        }
      }
    }
    if (kind >= 0 && examples[kind][where[j]]++ < kExamplesPerKind) {
      static const char* kinds[] = {"hole", "extra", "wrong"};
      static const char* places[] = {"sample", "centre", "point", "facet"};
      VerifyFailure f;
      f.kind = kinds[kind];
      f.where = places[where[j]];
      f.index = where[j] == 0   ? static_cast<long>(j)
                : where[j] == 1 ? static_cast<long>(j) - settings.samples
                : where[j] == 2 ? static_cast<long>(j) - settings.samples -
                                      (settings.centres ? static_cast<long>(solution.regions.size()) : 0)
                                : static_cast<long>(j) - first_facet;
      f.theta = thetas[j];
      f.margin = v.margin;
      f.error = v.error;
      f.region = v.region;
      rep.failures.push_back(std::move(f));
    }
  }
  long judged = 0, near = 0;
  for (const VerifyCounts* c : {&rep.samples, &rep.centres, &rep.points, &rep.facets}) {
    judged += c->feasible + c->judged_near_boundary;
    near += c->near_boundary;
  }
  rep.vacuous = !solution.regions.empty() && judged == 0 && near > 0;
  rep.seconds = elapsed();
  return rep;
}

}  // namespace empc::explicit_
