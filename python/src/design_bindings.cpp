// The design stage: empc.design() runs the paper's procedure on a spec and writes the folder.
#include "bindings.hpp"
#include "empc/design/design.hpp"

namespace empc::python {

void bind_design(py::module_& m) {
  using namespace empc::design;
  py::class_<FigureReport>(m, "FigureReport", "Whether and how figures.py drew the design's figures.")
      .def_readonly("drawn", &FigureReport::drawn)
      .def_readonly("failed", &FigureReport::failed)
      .def_readonly("python", &FigureReport::python)
      .def_readonly("note", &FigureReport::note)
      .def_readonly("seconds", &FigureReport::seconds);
  py::class_<DesignResult>(m, "DesignResult", "The folder a design run wrote, and its summary.")
      .def_property_readonly("folder", [](const DesignResult& r) { return r.folder.string(); })
      .def_readonly("summary_json", &DesignResult::summary_json)
      .def_property_readonly(
          "summary", [](const DesignResult& r) { return py::module_::import("json").attr("loads")(r.summary_json); },
          "summary.json as a dict")
      .def_readonly("files", &DesignResult::files)
      .def_readonly("figures", &DesignResult::figures)
      .def_readonly("seconds", &DesignResult::seconds)
      .def("summary_text", &DesignResult::summary_text, "The summary lines that `empc design` prints.")
      .def("__repr__", [](const DesignResult& r) {
        return "<empc.DesignResult folder=" + r.folder.string() + " files=" + std::to_string(r.files.size()) + ">";
      });
  m.def(
      "design",
      [](const std::string& spec, const std::string& output, const std::vector<int>& horizons,
         const std::string& constraint_reference, long timing_samples, bool figures,
         const std::vector<std::string>& sets, const std::string& python,
         const std::function<void(int, int, const std::string&)>& progress) {
        DesignSettings s;
        s.spec = spec;
        s.output = output;
        s.horizons = horizons;
        s.constraint_reference = constraint_reference;
        s.timing_samples = timing_samples;
        s.draw_figures = figures;
        s.sets = sets;
        s.python = python;
        s.step_progress = progress;
        if (progress) s.detail = [progress](const std::string& line) { progress(-1, 0, line); };
        py::gil_scoped_release release;  // the progress callback takes the GIL back itself
        return run_design(s);
      },
      py::arg("spec"), py::arg("output"), py::arg("horizons") = DesignSettings{}.horizons,
      py::arg("constraint_reference") = DesignSettings{}.constraint_reference,
      py::arg("timing_samples") = DesignSettings{}.timing_samples, py::arg("figures") = true,
      py::arg("sets") = std::vector<std::string>{}, py::arg("python") = "",
      py::arg("progress") = std::function<void(int, int, const std::string&)>{},
      "The paper's design procedure on a spec (empc design): writes summary.json, report.md, traces, solution\n"
      "files and figures into `output` and returns a DesignResult. `progress(step, steps, title)` is called\n"
      "before each step (step 0: the figures; step -1: a line of detail on a step's result).");
  m.def("design_figure_files", &figure_files, "The figure files a design run draws.");
}

}  // namespace empc::python
