# libFuzzer targets for the readers of empc. A standalone project (it needs clang and builds its
# own instrumented copy of the library sources it uses), so the main build is not affected:
#   CC=clang CXX=clang++ cmake -S fuzz -B build-fuzz -G Ninja && cmake --build build-fuzz
# scripts/fuzz.sh does this and runs every target. See docs/robustness.md.
cmake_minimum_required(VERSION 3.25)
project(empc_fuzz LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "the fuzz targets need clang (libFuzzer): configure with CXX=clang++")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

get_filename_component(EMPC_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/.. ABSOLUTE)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)

set(EMPC_FUZZ_SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

# The library sources the readers need: every file of the stages core .. explicit, the reference
# parser and the failure policy's names of sim, and the readers of io (setup.cpp would pull in all
# of sim).
set(lib_sources)
foreach(stage core model qp mpc mpqp explicit)
  file(GLOB s CONFIGURE_DEPENDS ${EMPC_ROOT}/src/${stage}/*.cpp)
  list(APPEND lib_sources ${s})
endforeach()
list(APPEND lib_sources ${EMPC_ROOT}/src/sim/reference.cpp ${EMPC_ROOT}/src/sim/failure_policy.cpp
     ${EMPC_ROOT}/src/io/spec.cpp ${EMPC_ROOT}/src/io/toml_table.cpp
     ${EMPC_ROOT}/src/io/mpqp_json.cpp)

add_library(empc_fuzz_lib STATIC ${lib_sources})
target_include_directories(empc_fuzz_lib PUBLIC ${EMPC_ROOT}/include PRIVATE ${EMPC_ROOT}/src)
target_link_libraries(empc_fuzz_lib PUBLIC Eigen3::Eigen tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt)
target_compile_options(empc_fuzz_lib PUBLIC ${EMPC_FUZZ_SANITIZE} -fsanitize=fuzzer-no-link)
target_link_options(empc_fuzz_lib PUBLIC ${EMPC_FUZZ_SANITIZE})

foreach(target spec mpqp_json solution solution_binary evaluate)
  add_executable(fuzz_${target} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE empc_fuzz_lib)
  target_include_directories(fuzz_${target} PRIVATE ${EMPC_ROOT}/src)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
