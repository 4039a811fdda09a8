file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(empc_cli ${app_sources})
set_target_properties(empc_cli PROPERTIES OUTPUT_NAME empc)
target_link_libraries(empc_cli PRIVATE empc CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus empc_flags)
target_include_directories(empc_cli PRIVATE ${PROJECT_SOURCE_DIR}/src)
install(TARGETS empc_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# `empc design` writes its figure script (design_figures.py) next to its results: embed it at build time.
set(design_figures_py ${CMAKE_CURRENT_SOURCE_DIR}/design_figures.py)
set(design_figures_hpp ${CMAKE_CURRENT_BINARY_DIR}/generated/design_figures_py.hpp)
add_custom_command(OUTPUT ${design_figures_hpp}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${design_figures_py} -DOUTPUT=${design_figures_hpp} -DNAME=kDesignFiguresPy
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  DEPENDS ${design_figures_py} ${CMAKE_CURRENT_SOURCE_DIR}/embed_text.cmake
  COMMENT "Embedding apps/empc/design_figures.py")
target_sources(empc_cli PRIVATE ${design_figures_hpp})
target_include_directories(empc_cli PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
