// CMakeLists.txt of a generated law: the static library <prefix> (with the observer when it is beside)
// and, for a build of the folder on its own, the example program.
#include <fmt/format.h>

#include "codegen/codegen_writers.hpp"

namespace empc::codegen {

std::string writer_text::cmake_lists(std::string_view title, const std::string& prefix, bool observer) {
  const std::string with_observer =
      observer
          ? fmt::format(
                "# An offset-free law comes with the observer of its disturbance (empc codegen writes it beside).\n"
                "if(EXISTS ${{CMAKE_CURRENT_SOURCE_DIR}}/{0}_observer.c)\n"
                "  target_sources({0} PRIVATE {0}_observer.c)\n"
                "endif()\n",
                prefix)
          : std::string();
  return fmt::format(
      "# {0}\n"
      "cmake_minimum_required(VERSION 3.10)\n"
      "project({1} C)\n\n"
      "add_library({1} STATIC {1}.c)\n"
      "{2}"
      "target_include_directories({1} PUBLIC ${{CMAKE_CURRENT_SOURCE_DIR}})\n"
      "set_target_properties({1} PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)\n\n"
      "# The example program, for a hosted build of this folder on its own.\n"
      "if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)\n"
      "  add_executable({1}_example main.c)\n"
      "  target_link_libraries({1}_example PRIVATE {1})\n"
      "  set_target_properties({1}_example PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)\n"
      "endif()\n",
      title, prefix, with_observer);
}

std::string write_cmake(const CodegenTables& t, const CodegenSettings& settings) {
  const std::string banner = writer_text::banner(t, settings);
  return writer_text::cmake_lists(std::string_view(banner).substr(3, banner.size() - 7), settings.prefix, true);
}

}  // namespace empc::codegen
