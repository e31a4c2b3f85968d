nullspace_add_test(apps_inspect_test
  SOURCES inspect_test.cpp
  LIBS nullspace::models nlohmann_json::nlohmann_json
  LABELS e2e)
if(TARGET apps_inspect_test)
  add_dependencies(apps_inspect_test nullspace)
endif()

nullspace_add_test(apps_svg_plot_test
  SOURCES svg_plot_test.cpp
  LIBS nullspace_app_support PkgConfig::TINYXML)

nullspace_add_test(apps_check_test
  SOURCES check_errors_test.cpp
  LIBS nullspace::models
  LABELS e2e)
if(TARGET apps_check_test)
  add_dependencies(apps_check_test nullspace)
endif()

nullspace_add_test(apps_run_test
  SOURCES run_test.cpp
  LIBS nlohmann_json::nlohmann_json Eigen3::Eigen nullspace::models
  LABELS e2e)
if(TARGET apps_run_test)
  add_dependencies(apps_run_test nullspace)
endif()

nullspace_add_test(apps_plan_test
  SOURCES plan_test.cpp
  LIBS nullspace::models nlohmann_json::nlohmann_json
  LABELS e2e)
if(TARGET apps_plan_test)
  add_dependencies(apps_plan_test nullspace)
endif()

# `nullspace map` against the library's collision space.
nullspace_add_test(apps_map_test
  SOURCES map_test.cpp
  LIBS nullspace::world
  LABELS e2e)
if(TARGET apps_map_test)
  add_dependencies(apps_map_test nullspace)
endif()

nullspace_add_test(apps_lecture_test
  SOURCES lecture_test.cpp
  LIBS nlohmann_json::nlohmann_json nullspace::models
  LABELS e2e)
if(TARGET apps_lecture_test)
  add_dependencies(apps_lecture_test nullspace)
endif()
