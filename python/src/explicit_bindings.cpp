// Python bindings of the mpqp and explicit stages: the mpQP solver, its regions, the explicit law
// for online evaluation and the solution file.
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "empc/core/error.hpp"
#include "empc/explicit/explicit_controller.hpp"
#include "empc/explicit/merge.hpp"
#include "empc/explicit/solution_view.hpp"
#include "empc/explicit/solution_file.hpp"
#include "empc/explicit/symmetry.hpp"
#include "empc/mpc/mpc_problem.hpp"
#include "empc/mpqp/mpqp_solver.hpp"

namespace empc::python {

namespace {

Matrix as_points(const Matrix& thetas, Index p, const char* what) {
  if (thetas.cols() != p)
    throw Error(std::string(what) + ": expected an array of shape (N, " + std::to_string(p) + "), got (" +
                std::to_string(thetas.rows()) + ", " + std::to_string(thetas.cols()) + ")");
  return thetas;
}

}  // namespace

void bind_mpqp(py::module_& m) {
  using namespace empc::mpqp;
  py::class_<MpqpSettings>(m, "MpqpSettings", "Settings of solve_mpqp (time_limit in s, 0: none).")
      .def(py::init([](double time_limit, long region_limit, bool compute_duals, bool remove_redundant,
                       double region_tolerance, double feasibility_tolerance, double licq_tolerance,
                       std::function<void(long, long, double)> progress, int threads, std::int64_t memory_limit) {
             MpqpSettings s;
             s.memory_limit = memory_limit;
             s.threads = threads;
             s.time_limit = time_limit;
             s.region_limit = region_limit;
             s.compute_duals = compute_duals;
             s.remove_redundant = remove_redundant;
             s.region_tolerance = region_tolerance;
             s.feasibility_tolerance = feasibility_tolerance;
             s.licq_tolerance = licq_tolerance;
             s.progress = std::move(progress);
             return s;
           }),
           py::arg("time_limit") = 0.0, py::arg("region_limit") = 0L, py::arg("compute_duals") = false,
           py::arg("remove_redundant") = true, py::arg("region_tolerance") = 5e-10,
           py::arg("feasibility_tolerance") = 1e-9, py::arg("licq_tolerance") = 1e-10,
           py::arg("progress") = std::function<void(long, long, double)>{}, py::arg("threads") = 0,
           py::arg("memory_limit") = std::int64_t{0})
      .def_readwrite("threads", &MpqpSettings::threads, "worker threads, 0: one per hardware thread")
      .def_readwrite("time_limit", &MpqpSettings::time_limit)
      .def_readwrite("region_limit", &MpqpSettings::region_limit)
      .def_readwrite("memory_limit", &MpqpSettings::memory_limit,
                     "bytes the exploration may hold, 0: half the memory usable by the process")
      .def_readwrite("compute_duals", &MpqpSettings::compute_duals)
      .def_readwrite("remove_redundant", &MpqpSettings::remove_redundant)
      .def_readwrite("region_tolerance", &MpqpSettings::region_tolerance)
      .def_readwrite("feasibility_tolerance", &MpqpSettings::feasibility_tolerance)
      .def_readwrite("licq_tolerance", &MpqpSettings::licq_tolerance)
      .def_readwrite("progress", &MpqpSettings::progress, "callable(regions, pending, seconds), about once a second");

  py::class_<CriticalRegion>(m, "CriticalRegion", "{theta : E theta <= e} with the law z = K theta + k.")
      .def_readonly("E", &CriticalRegion::E)
      .def_readonly("e", &CriticalRegion::e)
      .def_readonly("active_set", &CriticalRegion::active_set)
      .def_readonly("K", &CriticalRegion::K)
      .def_readonly("k", &CriticalRegion::k)
      .def_readonly("K_dual", &CriticalRegion::K_dual)
      .def_readonly("k_dual", &CriticalRegion::k_dual)
      .def_readonly("center", &CriticalRegion::center)
      .def_readonly("radius", &CriticalRegion::radius)
      .def_readonly("neighbours", &CriticalRegion::neighbours)
      .def(
          "contains",
          [](const CriticalRegion& r, const Vector& theta, double tol) {
            check_size(theta, r.E.cols(), "theta");
            return ((r.E * theta - r.e).array() <= tol).all();
          },
          py::arg("theta"), py::arg("tol") = 1e-9)
      .def(
          "law",
          [](const CriticalRegion& r, const Vector& theta) {
            check_size(theta, r.K.cols(), "theta");
            return Vector(r.K * theta + r.k);
          },
          py::arg("theta"), "z = K theta + k")
      .def("__repr__", [](const CriticalRegion& r) {
        return "<empc.CriticalRegion rows=" + std::to_string(r.E.rows()) +
               " active=" + std::to_string(r.active_set.size()) + " radius=" + std::to_string(r.radius) + ">";
      });
  py::bind_vector<std::vector<CriticalRegion>>(m, "RegionList");

  py::class_<MpqpReport> report(m, "MpqpReport");
  for (const auto& c : kReportCounters) report.def_readonly(c.name, c.member);
  report.def_readonly("seconds", &MpqpReport::seconds)
      .def("as_dict", [](const MpqpReport& d) {
        py::dict out;
        for (const auto& c : kReportCounters) out[c.name] = d.*c.member;
        out["seconds"] = d.seconds;
        return out;
      });

  py::class_<ExplicitSolution>(m, "ExplicitSolution", "The critical regions of an mpQP; status is a string.")
      .def(py::init<>())
      .def_property_readonly("status", [](const ExplicitSolution& s) { return std::string(to_string(s.status)); })
      .def_property_readonly("complete", [](const ExplicitSolution& s) { return complete(s.status); })
      .def_readonly("n", &ExplicitSolution::n)
      .def_readonly("p", &ExplicitSolution::p)
      .def_readonly("m", &ExplicitSolution::m)
      .def_readonly("parameter_names", &ExplicitSolution::parameter_names)
      .def_readonly("theta_lb", &ExplicitSolution::theta_lb)
      .def_readonly("theta_ub", &ExplicitSolution::theta_ub)
      .def_readonly("theta_A", &ExplicitSolution::theta_A)
      .def_readonly("theta_b", &ExplicitSolution::theta_b)
      .def_readonly("regions", &ExplicitSolution::regions)  // a RegionList view, no copy
      .def_readonly("diagnostics", &ExplicitSolution::diagnostics)
      .def("__len__", [](const ExplicitSolution& s) { return s.regions.size(); })
      .def(
          "find_region",
          [](const ExplicitSolution& s, const Vector& theta, double tol) { return find_region(s, theta, tol); },
          py::arg("theta"), py::arg("tol") = 1e-9, "Index of the (first) region holding theta, or -1.")
      .def("__repr__", [](const ExplicitSolution& s) {
        return "<empc.ExplicitSolution status=" + std::string(to_string(s.status)) +
               " regions=" + std::to_string(s.regions.size()) + " p=" + std::to_string(s.p) + ">";
      });

  m.def(
      "solve_mpqp",
      [](const mpc::ParametricQp& qp, const MpqpSettings& settings) {
        py::gil_scoped_release release;  // the progress callback takes the GIL back itself
        return solve_mpqp(qp, settings);
      },
      py::arg("qp"), py::arg("settings") = MpqpSettings{}, "Explicit solution of a parametric QP.");
  m.def(
      "solve_mpqp",
      [](const mpc::CondensedMpc& cm, const MpqpSettings& settings) {
        py::gil_scoped_release release;
        return solve_mpqp(cm.qp, settings);
      },
      py::arg("problem"), py::arg("settings") = MpqpSettings{}, "Explicit solution of a condensed MPC problem.");
  m.def(
      "find_region",
      [](const ExplicitSolution& s, const Vector& theta, double tol) { return find_region(s, theta, tol); },
      py::arg("solution"), py::arg("theta"), py::arg("tol") = 1e-9);
}

void bind_explicit(py::module_& m) {
  using namespace empc::explicit_;
  py::class_<ExplicitController>(m, "ExplicitController",
                                 "The explicit law in flat arrays, located by sequential search.")
      .def(py::init<const mpqp::ExplicitSolution&, Index>(), py::arg("solution"), py::arg("n_output"),
           "The law's output is z[:n_output] of each region (n_output = nu: the first move u0).")
      .def_property_readonly("n_parameter", &ExplicitController::n_parameter)
      .def_property_readonly("n_output", &ExplicitController::n_output)
      .def_property_readonly("n_regions", &ExplicitController::n_regions)
      .def_property_readonly("tolerance", &ExplicitController::tolerance)
      .def(
          "locate",
          [](const ExplicitController& c, const Vector& theta) {
            check_size(theta, c.n_parameter(), "theta");
            return c.locate_sequential(theta.data());
          },
          py::arg("theta"), "Index of the region holding theta, or -1.")
      .def(
          "contains",
          [](const ExplicitController& c, int r, const Vector& theta) {
            check_size(theta, c.n_parameter(), "theta");
            require(r >= 0 && r < c.n_regions(), "region index out of range");
            return c.contains(r, theta.data());
          },
          py::arg("region"), py::arg("theta"))
      .def(
          "apply_law",
          [](const ExplicitController& c, int r, const Vector& theta) {
            check_size(theta, c.n_parameter(), "theta");
            require(r >= 0 && r < c.n_regions(), "region index out of range");
            Vector out(c.n_output());
            c.apply_law(r, theta.data(), out.data());
            return out;
          },
          py::arg("region"), py::arg("theta"))
      .def(
          "evaluate",
          [](const ExplicitController& c, const Vector& theta) -> py::tuple {
            check_size(theta, c.n_parameter(), "theta");
            Vector out(c.n_output());
            if (c.evaluate(theta.data(), out.data()) == EvalStatus::outside)
              return py::make_tuple("outside", py::none());
            return py::make_tuple("found", out);
          },
          py::arg("theta"), "(\"found\", u) or (\"outside\", None) when theta lies in no region.")
      .def(
          "evaluate_many",
          [](const ExplicitController& c, const Matrix& thetas, const std::string& method) {
            const Matrix pts = as_points(thetas, c.n_parameter(), "thetas");
            require(method == "sequential" || method == "tree",
                    "evaluate_many: method must be \"sequential\" or \"tree\", got \"" + method + "\"");
            const bool tree = method == "tree";
            Eigen::VectorXi region(pts.rows());
            Matrix out = Matrix::Constant(pts.rows(), c.n_output(), std::numeric_limits<double>::quiet_NaN());
            Vector theta(c.n_parameter()), u(c.n_output());
            {
              py::gil_scoped_release release;
              for (Index i = 0; i < pts.rows(); ++i) {
                theta = pts.row(i).transpose();
                const int r = tree ? c.locate_tree(theta.data()) : c.locate_sequential(theta.data());
                region(i) = r;
                if (r >= 0) {
                  c.apply_law(r, theta.data(), u.data());
                  out.row(i) = u.transpose();
                }
              }
            }
            return py::make_tuple(region, out);
          },
          py::arg("thetas"), py::arg("method") = "sequential",
          "For an (N, p) array: (regions (N,), outputs (N, n_output)); region -1 and NaN outputs outside. "
          "method: \"sequential\" or \"tree\" (the search tree; sequential when none is built).")
      .def(
          "build_tree",
          [](ExplicitController& c, int max_depth, double balance, const std::string& leaf_check,
             bool hoist_checks, bool prune_checks, int max_path_tests, int max_lattice_laws,
             int lattice_path_tests) {
            TreeSettings s;
            s.max_depth = max_depth;
            s.balance = balance;
            if (leaf_check == "automatic") {
              s.leaf_check = LeafCheck::automatic;
            } else if (leaf_check == "regions") {
              s.leaf_check = LeafCheck::regions;
            } else if (leaf_check == "boundary") {
              s.leaf_check = LeafCheck::boundary;
            } else {
              throw Error("build_tree: leaf_check must be \"automatic\", \"regions\" or \"boundary\", got \"" +
                          leaf_check + "\"");
            }
            s.hoist_checks = hoist_checks;
            s.prune_checks = prune_checks;
            s.max_path_tests = max_path_tests;
            s.max_lattice_laws = max_lattice_laws;
            s.lattice_path_tests = lattice_path_tests;
            TreeReport rep;
            {
              py::gil_scoped_release release;
              c.set_search_tree(build_search_tree(c, s, &rep));
            }
            py::dict d;
            d["nodes"] = rep.nodes;
            d["leaves"] = rep.leaves;
            d["law_leaves"] = rep.law_leaves;
            d["region_leaves"] = rep.region_leaves;
            d["outside_leaves"] = rep.outside_leaves;
            d["lattice_leaves"] = rep.lattice_leaves;
            d["lattice_nodes_removed"] = rep.lattice_nodes_removed;
            d["laws"] = rep.laws;
            d["saturated_regions"] = rep.saturated_regions;
            d["planes"] = rep.planes;
            d["law_change_planes"] = rep.law_change_planes;
            d["hoisted_tests"] = rep.hoisted_tests;
            d["checks_removed"] = rep.checks_removed;
            d["checks_pruned"] = rep.checks_pruned;
            d["check_splits"] = rep.check_splits;
            d["lps"] = rep.lps;
            d["depth"] = rep.depth;
            d["seconds"] = rep.seconds;
            return d;
          },
          py::kw_only(), py::arg("max_depth") = TreeSettings{}.max_depth, py::arg("balance") = TreeSettings{}.balance,
          py::arg("leaf_check") = "automatic", py::arg("hoist_checks") = TreeSettings{}.hoist_checks,
          py::arg("prune_checks") = TreeSettings{}.prune_checks,
          py::arg("max_path_tests") = TreeSettings{}.max_path_tests,
          py::arg("max_lattice_laws") = TreeSettings{}.max_lattice_laws,
          py::arg("lattice_path_tests") = TreeSettings{}.lattice_path_tests,
          "Builds and installs the binary search tree (law leaves with boundary checks for a complete solution; "
          "lattice leaves for one output) and returns its report (nodes, leaves, lattice_leaves, depth, lps, "
          "seconds, ...). The keywords are TreeSettings' (docs/explicit.md); bad values raise empc.Error.")
      .def_property_readonly("complete", &ExplicitController::complete,
                             "Whether the regions cover the whole feasible set (a solved mpQP).")
      .def_property_readonly("has_search_tree", &ExplicitController::has_search_tree)
      .def(
          "locate_tree",
          [](const ExplicitController& c, const Vector& theta) {
            check_size(theta, c.n_parameter(), "theta");
            return c.locate_tree(theta.data());
          },
          py::arg("theta"),
          "Region via the search tree and its leaf check (at a law leaf: a region with theta's law), or -1.")
      .def("set_output_bounds", &ExplicitController::set_output_bounds, py::arg("out_min"), py::arg("out_max"))
      .def(
          "set_output_limits",
          [](ExplicitController& c, const std::vector<std::tuple<Index, Vector, double, bool>>& limits) {
            std::vector<OutputLimit> out;
            for (const auto& [i, a, b, upper] : limits) out.push_back({i, a, b, upper});
            c.set_output_limits(std::move(out));
          },
          py::arg("limits"),
          "Affine output limits, a list of (output, a, b, upper): output <= a'theta + b when upper, else >=.")
      .def_property_readonly("n_output_limits", [](const ExplicitController& c) { return c.output_limits().size(); })
      .def_property_readonly("clamps_output", &ExplicitController::clamps_output)
      .def_property_readonly("n_rows", &ExplicitController::n_rows)
      .def(
          "cost",
          [](const ExplicitController& c, const std::string& method) {
            require(method == "sequential" || method == "tree" || method == "walk",
                    "cost: method must be sequential, tree or walk");
            const EvaluationCost k = method == "sequential" ? c.sequential_cost()
                                     : method == "tree"     ? c.tree_cost()
                                                            : c.walk_cost();
            py::dict d;
            d["depth"] = k.depth;
            d["max_halfspace_tests"] = k.max_halfspace_tests;
            d["max_multiply_adds"] = k.max_multiply_adds;
            d["law_multiply_adds"] = k.law_multiply_adds;
            return d;
          },
          py::arg("method") = "sequential", "Worst-case work of one evaluation.")
      .def(
          "footprint_bytes",
          [](const ExplicitController& c, bool as_float) {
            const Footprint f = c.footprint(), t = c.tree_footprint();
            return as_float ? f.bytes_float() + t.bytes_float() : f.bytes_double() + t.bytes_double();
          },
          py::arg("as_float") = false, "Bytes of the region (and tree) tables.")
      .def_property_readonly(
          "mirror", [](const ExplicitController& c) { return c.mirror(); },
          "Unit normal c of a point-symmetric half (regions in c'theta <= 0), empty otherwise.");

  m.def(
      "install_mpc_limits",
      [](ExplicitController& law, const mpc::MpcProblem& problem, const mpc::ParameterLayout& layout) {
        install_mpc_limits(problem, layout, law);
      },
      py::arg("law"), py::arg("problem"), py::arg("layout"),
      "Installs the MPC first move's input and move-rate bounds as exact clamps on law (layout: "
      "condense(problem).layout).");
  m.def(
      "is_point_symmetric",
      [](const ExplicitController& law) {
        std::string why;
        bool ok = false;
        {
          py::gil_scoped_release release;
          ok = is_point_symmetric(law, &why);
        }
        return py::make_tuple(ok, why);
      },
      py::arg("law"), "Whether the law is odd, u(-theta) = -u(theta), region by region: (bool, reason if not).");
  m.def(
      "symmetric_half",
      [](const ExplicitController& law) {
        SymmetryReport rep;
        ExplicitController half;
        {
          py::gil_scoped_release release;
          half = symmetric_half(law, {}, &rep);
        }
        py::dict d;
        d["regions_before"] = rep.regions_before;
        d["regions_after"] = rep.regions_after;
        d["cut_regions"] = rep.cut_regions;
        d["normal"] = rep.normal;
        d["lps"] = rep.lps;
        d["seconds"] = rep.seconds;
        return py::make_tuple(std::move(half), d);
      },
      py::arg("law"),
      "One half of a point-symmetric law, which mirrors theta online and answers like the whole law: "
      "(half, report). Raises empc.Error when the law is not point symmetric.");

  m.def(
      "merge_regions",
      [](const ExplicitController& law, const Vector& out_min, const Vector& out_max, double tolerance) {
        MergeSettings s;
        s.clip = out_min.size() > 0 || out_max.size() > 0;
        s.out_min = out_min;
        s.out_max = out_max;
        s.tolerance = tolerance;
        MergeReport rep;
        ExplicitController merged;
        {
          py::gil_scoped_release release;
          merged = merge_regions(law, s, &rep);
        }
        py::dict d;
        d["regions_before"] = rep.regions_before;
        d["regions_after"] = rep.regions_after;
        d["merges"] = rep.merges;
        d["clipped_merges"] = rep.clipped_merges;
        d["lps"] = rep.lps;
        d["seconds"] = rep.seconds;
        return py::make_tuple(std::move(merged), d);
      },
      py::arg("law"), py::arg("out_min") = Vector{}, py::arg("out_max") = Vector{}, py::arg("tolerance") = 1e-9,
      "Merges regions with equal laws (clipped to [out_min, out_max] when given): (merged law, report).");

  py::class_<SolutionFile>(m, "SolutionFile", "An explicit solution with what it was made from.")
      .def(py::init<>())
      .def_readwrite("solution", &SolutionFile::solution)
      .def_readwrite("kind", &SolutionFile::kind)
      .def_readwrite("source", &SolutionFile::source)
      .def_readwrite("name", &SolutionFile::name)
      .def_readwrite("n_output", &SolutionFile::n_output)
      .def_readwrite("output_names", &SolutionFile::output_names)
      .def_readwrite("layout", &SolutionFile::layout)
      .def_readwrite("u_min", &SolutionFile::u_min)
      .def_readwrite("u_max", &SolutionFile::u_max)
      .def_readwrite("du_min", &SolutionFile::du_min)
      .def_readwrite("du_max", &SolutionFile::du_max)
      .def_readwrite("dt", &SolutionFile::dt)
      .def(
          "controller",
          [](const SolutionFile& f, bool clamps) {
            ExplicitController law(f.solution, f.n_output);
            if (clamps) install_mpc_limits(f, law);
            return law;
          },
          py::arg("clamps") = false,
          "The ExplicitController of this solution (output z[:n_output]); with clamps=True the MPC "
          "first move's input and move-rate bounds are installed as exact clamps (smaller trees).");

  py::class_<SolutionView>(m, "SolutionView",
                           "A binary solution file evaluated in place: mapped, only the parts an evaluation needs "
                           "are read and checked (docs/formats.md, \"Mapped evaluation\").")
      .def(py::init<const std::string&>(), py::arg("path"))
      .def_property_readonly("metadata", &SolutionView::metadata, "The SolutionFile without its regions.")
      .def_property_readonly("n_regions", &SolutionView::n_regions)
      .def_property_readonly("n_parameter", &SolutionView::n_parameter)
      .def_property_readonly("n_output", &SolutionView::n_output)
      .def_property_readonly("bytes_checked", &SolutionView::bytes_checked)
      .def_property_readonly("file_bytes", &SolutionView::file_bytes)
      .def(
          "locate",
          [](const SolutionView& v, const Vector& theta) {
            check_size(theta, v.n_parameter(), "theta");
            return v.locate(theta.data());
          },
          py::arg("theta"), "A region holding theta, or -1.")
      .def(
          "evaluate",
          [](const SolutionView& v, const Vector& theta) -> py::tuple {
            check_size(theta, v.n_parameter(), "theta");
            Vector out(v.n_output());
            if (v.evaluate(theta.data(), out.data()) == EvalStatus::outside) return py::make_tuple("outside", py::none());
            return py::make_tuple("found", out);
          },
          py::arg("theta"), "(\"found\", u) or (\"outside\", None) when theta lies in no region.");

  m.def(
      "save_solution",
      [](const std::string& path, const SolutionFile& file, const std::optional<std::string>& format) {
        save_solution(path, file, format ? parse_solution_format(*format) : solution_format_for(path));
      },
      py::arg("path"), py::arg("file"), py::arg("format") = py::none(),
      "Writes a solution file atomically: format 'json' (text) or 'binary'; by default JSON for a name "
      "ending in .json, binary otherwise.");
  m.def("load_solution", &load_solution, py::arg("path"), "Reads and verifies a solution file (either format).");
  m.def(
      "serialize_solution",
      [](const SolutionFile& file, const std::string& format) -> py::object {
        const SolutionFormat f = parse_solution_format(format);
        const std::string bytes = serialize_solution(file, f);
        if (f == SolutionFormat::json) return py::str(bytes);
        return py::bytes(bytes);
      },
      py::arg("file"), py::arg("format") = "json", "The file's contents: str for 'json', bytes for 'binary'.");
  m.def(
      "parse_solution", [](const py::bytes& b, const std::string& path) { return parse_solution(std::string(b), path); },
      py::arg("data"), py::arg("path") = "<bytes>");
  m.def(
      "parse_solution", [](const std::string& text, const std::string& path) { return parse_solution(text, path); },
      py::arg("text"), py::arg("path") = "<string>");
  m.attr("SOLUTION_JSON_VERSION") = kSolutionJsonVersion;
  m.attr("SOLUTION_BINARY_VERSION") = kSolutionBinaryVersion;
}

}  // namespace empc::python
