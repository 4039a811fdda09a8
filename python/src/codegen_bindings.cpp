// Python bindings of the codegen stage (C99 code for embedded targets), when the tree has it.
#include "bindings.hpp"

#if __has_include("empc/codegen/codegen.hpp")
#include "empc/codegen/codegen.hpp"
#define EMPC_PYTHON_HAS_CODEGEN 1
#endif

namespace empc::python {

void bind_codegen(py::module_& m) {
#ifdef EMPC_PYTHON_HAS_CODEGEN
  using namespace empc::codegen;
  py::class_<CodegenReport>(m, "CodegenReport", "Sizes of the generated tables.")
      .def_readonly("n_parameter", &CodegenReport::n_parameter)
      .def_readonly("n_output", &CodegenReport::n_output)
      .def_readonly("n_regions", &CodegenReport::n_regions)
      .def_readonly("n_region_rows", &CodegenReport::n_region_rows)
      .def_readonly("n_hyperplanes", &CodegenReport::n_hyperplanes)
      .def_readonly("n_laws", &CodegenReport::n_laws)
      .def_readonly("n_nodes", &CodegenReport::n_nodes)
      .def_readonly("n_leaves", &CodegenReport::n_leaves)
      .def_readonly("n_leaf_entries", &CodegenReport::n_leaf_entries)
      .def_readonly("tree_depth", &CodegenReport::tree_depth)
      .def_readonly("max_leaf_regions", &CodegenReport::max_leaf_regions)
      .def_readonly("table_bytes", &CodegenReport::table_bytes)
      .def("as_dict", [](const CodegenReport& s) {
        py::dict d;
        d["n_parameter"] = s.n_parameter;
        d["n_output"] = s.n_output;
        d["n_regions"] = s.n_regions;
        d["n_region_rows"] = s.n_region_rows;
        d["n_hyperplanes"] = s.n_hyperplanes;
        d["n_laws"] = s.n_laws;
        d["n_nodes"] = s.n_nodes;
        d["n_leaves"] = s.n_leaves;
        d["n_leaf_entries"] = s.n_leaf_entries;
        d["tree_depth"] = s.tree_depth;
        d["max_leaf_regions"] = s.max_leaf_regions;
        d["table_bytes"] = s.table_bytes;
        return d;
      });
  py::class_<GeneratedCode>(m, "GeneratedCode", "The text of <prefix>.h, <prefix>.c, CMakeLists.txt and main.c.")
      .def_readonly("prefix", &GeneratedCode::prefix)
      .def_readonly("header", &GeneratedCode::header)
      .def_readonly("source", &GeneratedCode::source)
      .def_readonly("cmake", &GeneratedCode::cmake)
      .def_readonly("example_main", &GeneratedCode::example_main)
      .def_readonly("stats", &GeneratedCode::stats);

  m.def(
      "generate_c",
      [](const explicit_::ExplicitController& law, const std::string& prefix, const std::string& real,
         const std::string& index, double tolerance, const std::string& source,
         const std::vector<std::string>& parameter_names, const std::vector<std::string>& output_names) {
        CodegenSettings o;
        o.prefix = prefix;
        o.real = parse_real_type(real);
        o.index = parse_index_type(index);
        o.tolerance = tolerance;
        o.source = source;
        o.parameter_names = parameter_names;
        o.output_names = output_names;
        return generate_c(law, o);
      },
      py::arg("law"), py::arg("prefix") = "empc_controller", py::arg("real") = "double", py::arg("index") = "auto",
      py::arg("tolerance") = -1.0, py::arg("source") = "<python>",
      py::arg("parameter_names") = std::vector<std::string>{}, py::arg("output_names") = std::vector<std::string>{},
      "C99 controller for an ExplicitController (its search tree when built, else sequential search); "
      "real \"float\"/\"double\", index \"auto\" or \"int8\"..\"uint32\"; tolerance < 0: the default.");
  m.def("write_generated", &write_generated, py::arg("folder"), py::arg("code"),
        "Writes the four generated files into folder (created when missing); returns their paths.");
  m.def("c_literal", &c_literal, py::arg("x"), py::arg("as_float") = false);
#else
  (void)m;
#endif
}

}  // namespace empc::python
