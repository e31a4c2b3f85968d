nullspace_add_test(apps_inspect_test
  SOURCES inspect_test.cpp
  LIBS nullspace::models nlohmann_json::nlohmann_json
  LABELS e2e
  CLI)

nullspace_add_test(apps_svg_plot_test
  SOURCES svg_plot_test.cpp
  LIBS nullspace_app_support PkgConfig::TINYXML)

# The command line's shared helpers: numeric-flag validators, option suggestions, output checks.
nullspace_add_test(apps_cli_util_test
  SOURCES cli_util_test.cpp
  LIBS nullspace_app_support)

nullspace_add_test(apps_check_test
  SOURCES check_errors_test.cpp
  LIBS nullspace::models
  LABELS e2e
  CLI)

nullspace_add_test(apps_run_test
  SOURCES run_test.cpp
  LIBS nlohmann_json::nlohmann_json Eigen3::Eigen nullspace::models nullspace::models
  LABELS e2e
  CLI)

nullspace_add_test(apps_determinism_test
  SOURCES determinism_test.cpp
  LIBS nlohmann_json::nlohmann_json Eigen3::Eigen nullspace::models
  LABELS e2e
  CLI)

nullspace_add_test(apps_mesh_robot_test
  SOURCES mesh_robot_test.cpp
  LIBS nlohmann_json::nlohmann_json nullspace::world fmt::fmt
  LABELS e2e
  CLI)

nullspace_add_test(apps_plan_test
  SOURCES plan_test.cpp
  LIBS nullspace::models nlohmann_json::nlohmann_json
  LABELS e2e
  CLI)

# `nullspace map` against the library's collision space.
nullspace_add_test(apps_map_test
  SOURCES map_test.cpp
  LIBS nullspace::world
  LABELS e2e
  CLI)

nullspace_add_test(apps_lecture_test
  SOURCES lecture_test.cpp
  LIBS nlohmann_json::nlohmann_json nullspace::models
  LABELS e2e
  CLI)

# Property runs over the generated problems (planning/problem_generator.hpp): a slice of one
# problem for each robot and the Panda's six moving-obstacle cells in the default suite (51 runs,
# about 13 s with two at a time); all 204 problems and the 18 moving-obstacle cells under the
# "long" label; every property asserted (tests/apps/property_test.cpp).
nullspace_add_test(apps_property_test
  SOURCES property_test.cpp
  LIBS nullspace::planning nullspace_app_support nlohmann_json::nlohmann_json
  LABELS e2e
  CLI)
nullspace_add_test(apps_property_long_test
  SOURCES property_test.cpp
  LIBS nullspace::planning nullspace_app_support nlohmann_json::nlohmann_json
  LABELS long
  CLI
  DEFINES NULLSPACE_PROPERTY_LONG)

# The exit-status contract of every command (docs/commands.md).
nullspace_add_test(apps_contract_test
  SOURCES contract_test.cpp
  LIBS nullspace::models
  LABELS e2e
  CLI
  DEFINES NULLSPACE_EXPECTED_VERSION="${PROJECT_VERSION}")

# nullspace study: outputs, determinism across --jobs and shards, resume, replay, bad input.
nullspace_add_test(apps_study_test
  SOURCES study_test.cpp
  LIBS nlohmann_json::nlohmann_json
  LABELS e2e
  CLI)
