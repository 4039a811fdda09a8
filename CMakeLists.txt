cmake_minimum_required(VERSION 3.25)
project(empc VERSION 0.1.0 DESCRIPTION "Explicit model predictive control" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(EMPC_WERROR "Treat warnings as errors" OFF)
option(EMPC_BUILD_TESTS "Build the tests" ON)
option(EMPC_BUILD_BENCH "Build the benchmarks" ON)
option(EMPC_BUILD_PYTHON "Build the Python module (needs pybind11)" ON)
option(EMPC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)

# Compiler flags shared by every target of the project.
add_library(empc_flags INTERFACE)
target_compile_options(empc_flags INTERFACE -Wall -Wextra -Wpedantic $<$<BOOL:${EMPC_WERROR}>:-Werror>)
if(EMPC_SANITIZE)
  target_compile_options(empc_flags INTERFACE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_link_options(empc_flags INTERFACE -fsanitize=address,undefined)
endif()

# The library is laid out by pipeline stage. Each stage is an object library so that a stage's
# tests build against that stage and the stages to its left only; the exported library `empc`
# holds the objects of every stage.
set(EMPC_STAGES core model qp mpc mpqp explicit codegen sim io design)
set(empc_deps_core)
set(empc_deps_model core)
set(empc_deps_qp core)
set(empc_deps_mpc core model qp)
set(empc_deps_mpqp core model qp mpc)
set(empc_deps_explicit core model qp mpc mpqp)
set(empc_deps_codegen core model qp mpc mpqp explicit)
set(empc_deps_sim core model qp mpc mpqp explicit)
set(empc_deps_io core model qp mpc mpqp explicit codegen sim)
set(empc_deps_design core model qp mpc mpqp explicit codegen sim io)

# The version, for the code: <build>/include/empc/core/version.hpp (installed with the headers).
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/include/empc/core/version.hpp @ONLY)

add_library(empc)
add_library(empc::empc ALIAS empc)
set_target_properties(empc PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})
target_include_directories(empc PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(empc PUBLIC Eigen3::Eigen PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt
  $<BUILD_INTERFACE:empc_flags>)
target_compile_features(empc PUBLIC cxx_std_20)

foreach(stage IN LISTS EMPC_STAGES)
  file(GLOB_RECURSE stage_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${stage}/*.cpp)
  if(NOT stage_sources)
    continue()
  endif()
  add_library(empc_${stage} OBJECT ${stage_sources})
  target_include_directories(empc_${stage} PUBLIC ${PROJECT_SOURCE_DIR}/include ${PROJECT_BINARY_DIR}/include
                             PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(empc_${stage} PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt empc_flags)
  target_sources(empc PRIVATE $<TARGET_OBJECTS:empc_${stage}>)
endforeach()

# empc_embed_text(target input name header): the bytes of `input` as `inline constexpr std::string_view
# name` in <build>/generated/<header>, made at build time by cmake/embed_text.cmake, for `target`.
function(empc_embed_text target input name header)
  set(out ${PROJECT_BINARY_DIR}/generated/${header})
  add_custom_command(OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${out} -DNAME=${name} -P ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    DEPENDS ${input} ${PROJECT_SOURCE_DIR}/cmake/embed_text.cmake
    COMMENT "Embedding ${input}")
  target_sources(${target} PRIVATE ${out})
  target_include_directories(${target} PRIVATE ${PROJECT_BINARY_DIR}/generated)
endfunction()
# The codegen stage writes its fixed C evaluation (src/codegen/c/evaluator.c, real C compiled by the
# tests) into every generated source.
empc_embed_text(empc_codegen ${PROJECT_SOURCE_DIR}/src/codegen/c/evaluator.c kEvaluatorC codegen/evaluator_c.hpp)
# ... and its online MPC's solver (src/codegen/c/online_solver.c) into the source of an online MPC.
empc_embed_text(empc_codegen ${PROJECT_SOURCE_DIR}/src/codegen/c/online_solver.c kOnlineSolverC codegen/online_solver_c.hpp)
# The design stage writes its figure script (python/empc/design_figures.py) next to its results.
empc_embed_text(empc_design ${PROJECT_SOURCE_DIR}/python/empc/design_figures.py kDesignFiguresPy design_figures_py.hpp)

# empc_link_stage(target stage): links `target` with the objects of `stage` and of every stage to
# its left.
function(empc_link_stage target stage)
  foreach(s IN LISTS empc_deps_${stage} stage)
    if(TARGET empc_${s})
      target_sources(${target} PRIVATE $<TARGET_OBJECTS:empc_${s}>)
      target_link_libraries(${target} PRIVATE empc_${s})
    endif()
  endforeach()
endfunction()

add_subdirectory(apps/empc)

if(EMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(EMPC_BUILD_PYTHON AND EXISTS ${PROJECT_SOURCE_DIR}/python/CMakeLists.txt)
  add_subdirectory(python)
endif()
if(EMPC_BUILD_BENCH)
  find_package(benchmark QUIET)
  if(benchmark_FOUND)
    add_subdirectory(bench)
  endif()
endif()

# Install and package configuration: find_package(empc) gives empc::empc.
install(TARGETS empc EXPORT empcTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/empc DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${PROJECT_BINARY_DIR}/include/empc/core/version.hpp DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/empc/core)
install(EXPORT empcTargets NAMESPACE empc:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/empc)
configure_package_config_file(cmake/empcConfig.cmake.in ${PROJECT_BINARY_DIR}/empcConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/empc)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/empcConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/empcConfig.cmake ${PROJECT_BINARY_DIR}/empcConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/empc)
