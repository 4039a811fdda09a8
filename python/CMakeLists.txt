# The Python module `empc`: the compiled extension `empc._empc` (pybind11) plus the pure-Python
# package parts (python/empc/*.py), assembled in <build>/python/empc/ so that
#   PYTHONPATH=<build>/python python3 -c "import empc"
# works straight from the build tree.
set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter the module is built for")
find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

set(EMPC_PYTHON_PACKAGE_DIR ${CMAKE_CURRENT_BINARY_DIR}/empc)

file(GLOB empc_python_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(empc_python MODULE NO_EXTRAS ${empc_python_sources})
set_target_properties(empc_python PROPERTIES
  OUTPUT_NAME _empc
  LIBRARY_OUTPUT_DIRECTORY ${EMPC_PYTHON_PACKAGE_DIR})
target_include_directories(empc_python PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(empc_python PRIVATE empc_flags)
# The objects of every stage of the library (built with -fPIC).
empc_link_stage(empc_python design)

# Copy the pure-Python files next to the extension at build time.
file(GLOB empc_python_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/empc/*.py)
set(empc_python_copies)
foreach(src IN LISTS empc_python_files)
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${EMPC_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${EMPC_PYTHON_PACKAGE_DIR}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${EMPC_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${src}
    COMMENT "Copying python/empc/${name}")
  list(APPEND empc_python_copies ${EMPC_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(empc_python_files DEPENDS ${empc_python_copies})
add_dependencies(empc_python empc_python_files)

if(EMPC_BUILD_TESTS)
  add_test(NAME python_tests
    COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_tests PROPERTIES
    ENVIRONMENT "PYTHONPATH=${CMAKE_CURRENT_BINARY_DIR};MPLBACKEND=Agg;EMPC_SOURCE_DIR=${PROJECT_SOURCE_DIR};EMPC_CLI=$<TARGET_FILE:empc_cli>"
    LABELS python TIMEOUT 300)
endif()
