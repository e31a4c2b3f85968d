# The command line's own helpers (parsing, reports, plots), shared with the tests; not installed.
add_library(nullspace_app_support STATIC
  cli_util.cpp
  path_json.cpp
  replay.cpp
  run_outputs.cpp
  scene_validation.cpp
  svg_plot.cpp
)
target_include_directories(nullspace_app_support PUBLIC ${PROJECT_SOURCE_DIR})  # "apps/..."
target_link_libraries(nullspace_app_support PUBLIC nullspace::nullspace nullspace::episode nullspace_viewer_bundle fmt::fmt nlohmann_json::nlohmann_json CLI11::CLI11
                      PRIVATE nullspace_warnings)

add_executable(nullspace
  main.cpp
  inspect_command.cpp
  check_command.cpp
  plan_command.cpp
  map_command.cpp
  run_command.cpp
  compare_command.cpp
  study_command.cpp
  view_command.cpp
)
target_link_libraries(nullspace PRIVATE nullspace_app_support nullspace_warnings CLI11::CLI11 nlohmann_json::nlohmann_json
                                        fmt::fmt)
# `nullspace --version` prints the version of CMake's project().
target_compile_definitions(nullspace PRIVATE NULLSPACE_VERSION="${PROJECT_VERSION}")
install(TARGETS nullspace RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(NULLSPACE_SANITIZE)
  # The sanitizer tree runs the unit tests only; the command line is exercised by the end-to-end
  # tests of the Release tree. Build it there on demand only (its command files were 19 % of that
  # tree's compile time).
  set_target_properties(nullspace nullspace_app_support nullspace_viewer_bundle PROPERTIES EXCLUDE_FROM_ALL ON)
endif()
