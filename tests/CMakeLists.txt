find_package(GTest REQUIRED)
include(GoogleTest)

# One test executable per stage: tests/<stage>/*.cpp, linked with that stage and those to its left.
foreach(stage IN LISTS EMPC_STAGES)
  file(GLOB stage_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*_test.cpp)
  if(stage_tests)
    add_executable(empc_${stage}_tests ${stage_tests})
    empc_link_stage(empc_${stage}_tests ${stage})
    target_include_directories(empc_${stage}_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(empc_${stage}_tests PRIVATE GTest::gtest GTest::gtest_main empc_flags)
    target_compile_definitions(empc_${stage}_tests PRIVATE
      EMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EMPC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
    gtest_discover_tests(empc_${stage}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${stage})
  endif()
endforeach()

# Tests of the command-line tool: they run the built `empc` binary.
file(GLOB cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*_test.cpp)
if(cli_tests)
  add_executable(empc_cli_tests ${cli_tests})
  empc_link_stage(empc_cli_tests io)
  target_include_directories(empc_cli_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(empc_cli_tests PRIVATE GTest::gtest GTest::gtest_main empc_flags)
  target_compile_definitions(empc_cli_tests PRIVATE EMPC_CLI="$<TARGET_FILE:empc_cli>" EMPC_PROJECT_VERSION="${PROJECT_VERSION}"
    EMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EMPC_SHARED_DIR="${PROJECT_SOURCE_DIR}/../shared")
  add_dependencies(empc_cli_tests empc_cli)
  gtest_discover_tests(empc_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cli)
endif()

# The installed package works for a consumer project (find_package(empc), empc::empc). Not in the
# sanitizer build: its instrumented library needs the sanitizer runtime, which a plain consumer does
# not link; the packaging is the same in every build.
if(NOT EMPC_SANITIZE)
  add_test(NAME install_consumer
    COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBUILD_DIR=${PROJECT_BINARY_DIR}
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer -P ${CMAKE_CURRENT_SOURCE_DIR}/install/run.cmake)
  set_tests_properties(install_consumer PROPERTIES LABELS install TIMEOUT 600)
endif()
