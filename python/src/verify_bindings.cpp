// Python bindings of the independent checks of an explicit solution: verify (explicit/verify.hpp)
// and the exhaustive enumeration of the optimal active sets (mpqp/enumerate.hpp). Reports are dicts.
#include <string>
#include <vector>

#include "bindings.hpp"
#include "empc/explicit/certify.hpp"
#include "empc/explicit/verify.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/enumerate.hpp"

namespace empc::python {

namespace {

py::dict counts(const explicit_::VerifyCounts& c) {
  py::dict d;
  d["checked"] = c.checked;
  d["feasible"] = c.feasible;
  d["infeasible"] = c.infeasible;
  d["near_boundary"] = c.near_boundary;
  d["holes"] = c.holes;
  d["extra"] = c.extra;
  d["wrong"] = c.wrong;
  d["answered_near_boundary"] = c.answered_near_boundary;
  d["answered_within_tolerance"] = c.answered_within_tolerance;
  d["judged_near_boundary"] = c.judged_near_boundary;
  return d;
}

py::dict certify(const explicit_::SolutionFile& file, const model::DiscreteLti& model, const py::object& qp,
                 long samples, unsigned seed) {
  explicit_::CertifySettings s;
  s.samples = samples;
  s.seed = seed;
  mpc::ParametricQp q;
  if (!qp.is_none()) {
    q = py::hasattr(qp, "qp") ? qp.attr("qp").cast<mpc::ParametricQp>() : qp.cast<mpc::ParametricQp>();
    s.qp = &q;
  }
  explicit_::CertifyReport r;
  {
    py::gil_scoped_release release;
    r = explicit_::certify(file, model, s);
  }
  py::dict d;
  d["certified"] = r.certified;
  d["feasible_set_invariant"] = r.feasible_set_invariant;
  d["regions"] = r.regions;
  d["boundary_rows"] = r.boundary_rows;
  d["leaving_regions"] = r.leaving;
  d["leaving_region_of_interest_only"] = r.leaving_roi_only;
  d["leaving_share"] = r.leaving_share;
  d["leaving_parameter_share"] = r.leaving_parameter_share;
  d["samples_in_domain"] = r.samples_in_domain;
  py::list listed;
  for (const auto& l : r.listed) {
    py::dict e;
    e["region"] = l.region;
    e["excess"] = l.excess;
    e["region_of_interest"] = l.region_of_interest;
    e["witness"] = l.witness;
    e["successor"] = l.successor;
    listed.append(e);
  }
  d["listed"] = listed;
  d["seconds"] = r.seconds;
  return d;
}

py::dict verify(const mpc::ParametricQp& qp, const mpqp::ExplicitSolution& sol, long samples, unsigned seed,
                bool centres, const std::vector<Vector>& points, int threads, double tolerance, double boundary,
                long facets) {
  explicit_::VerifySettings s;
  s.samples = samples;
  s.facets = facets;
  s.seed = seed;
  s.centres = centres;
  s.points = points;
  s.threads = threads;
  s.tolerance = tolerance;
  s.boundary = boundary;
  explicit_::VerifyReport r;
  {
    py::gil_scoped_release release;
    r = explicit_::verify_solution(qp, sol, s);
  }
  py::dict d;
  d["passed"] = r.passed();
  d["vacuous"] = r.vacuous;
  d["samples"] = counts(r.samples);
  d["centres"] = counts(r.centres);
  d["points"] = counts(r.points);
  d["facets"] = counts(r.facets);
  d["max_error"] = r.max_error;
  d["reference_disagreements"] = r.reference_disagreements;
  d["reference_failures"] = r.reference_failures;
  d["max_reference_gap"] = r.max_reference_gap;
  d["sample_lb"] = r.sample_lb;
  d["sample_ub"] = r.sample_ub;
  d["seconds"] = r.seconds;
  py::list fails;
  for (const auto& f : r.failures) {
    py::dict e;
    e["kind"] = f.kind;
    e["where"] = f.where;
    e["index"] = f.index;
    e["theta"] = f.theta;
    e["margin"] = f.margin;
    e["error"] = f.error;
    e["region"] = f.region;
    fails.append(e);
  }
  d["failures"] = fails;
  return d;
}

py::dict enumerate(const mpc::ParametricQp& qp, double time_limit) {
  mpqp::EnumerationSettings s;
  s.time_limit = time_limit;
  mpqp::Enumeration e;
  {
    py::gil_scoped_release release;
    e = mpqp::enumerate_regions(qp, s);
  }
  py::dict d;
  d["complete"] = e.complete;
  py::list regions;
  for (const auto& r : e.regions) {
    py::dict x;
    x["active_set"] = r.active_set;
    x["center"] = r.center;
    x["radius"] = r.radius;
    regions.append(x);
  }
  d["regions"] = regions;
  d["sets_examined"] = e.sets_examined;
  d["lps_solved"] = e.lps_solved;
  d["seconds"] = e.seconds;
  return d;
}

}  // namespace

void bind_verify(py::module_& m) {
  const char* doc =
      "Checks a solution against its QP at random parameters of the region of interest (and, with "
      "centres=True, at every region's Chebyshev centre, and at the given points), and on both sides of the "
      "facets met by `facets` rays from region centres, by independent online solves: holes (feasible, no region), extra (infeasible, a region answers), wrong laws. Returns a dict; "
      "'passed' is False on any failure, and when nothing was checked ('vacuous': the solution has regions "
      "but no parameter was strictly feasible).";
  m.def("certify", &certify, py::arg("solution"), py::arg("model"), py::arg("problem") = py::none(),
        py::arg("samples") = 20000, py::arg("seed") = 1,
        "Recursive feasibility of an MPC law (a SolutionFile) on its nominal model (a DiscreteLti): dict with "
        "certified, feasible_set_invariant, leaving_regions, leaving_share, listed (witnesses) ... . `problem` "
        "(the ParametricQp or CondensedMpc) checks the domain's boundary rows against the QP (as empc certify).");
  m.def("verify", &verify, py::arg("problem"), py::arg("solution"), py::arg("samples") = 10000, py::arg("seed") = 1,
        py::arg("centres") = false, py::arg("points") = std::vector<Vector>{}, py::arg("threads") = 0,
        py::arg("tolerance") = 1e-7, py::arg("boundary") = 1e-7, py::arg("facets") = 1000, doc);
  m.def(
      "verify",
      [](const mpc::CondensedMpc& cm, const mpqp::ExplicitSolution& sol, long samples, unsigned seed, bool centres,
         const std::vector<Vector>& points, int threads, double tolerance, double boundary, long facets) {
        return verify(cm.qp, sol, samples, seed, centres, points, threads, tolerance, boundary, facets);
      },
      py::arg("problem"), py::arg("solution"), py::arg("samples") = 10000, py::arg("seed") = 1,
      py::arg("centres") = false, py::arg("points") = std::vector<Vector>{}, py::arg("threads") = 0,
      py::arg("tolerance") = 1e-7, py::arg("boundary") = 1e-7, py::arg("facets") = 1000, doc);
  m.def("enumerate_regions", &enumerate, py::arg("problem"), py::arg("time_limit") = 60.0,
        "Exhaustive enumeration of the optimal active sets with full-dimensional regions (a reference for "
        "solve_mpqp; exponential: it stops at time_limit and says so in 'complete').");
  m.def(
      "enumerate_regions", [](const mpc::CondensedMpc& cm, double time_limit) { return enumerate(cm.qp, time_limit); },
      py::arg("problem"), py::arg("time_limit") = 60.0);
}

}  // namespace empc::python
