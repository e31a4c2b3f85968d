# Google Benchmark binaries: built with the tests, never registered with ctest (speed targets
# live here, not in timed tests). Run them with scripts/bench-models.
find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)  # Debian's config: variables only, no imported target

add_executable(models_benchmark models_benchmark.cpp)
target_compile_definitions(models_benchmark PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(models_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(models_benchmark SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(models_benchmark PRIVATE
  nullspace::models benchmark::benchmark ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model nullspace_warnings)

add_executable(simulation_benchmark simulation_benchmark.cpp)
target_compile_definitions(simulation_benchmark PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(simulation_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(simulation_benchmark PRIVATE nullspace::world nullspace::reactive benchmark::benchmark
                                                   nullspace_warnings)

add_executable(dynamic_benchmark dynamic_benchmark.cpp)
target_compile_definitions(dynamic_benchmark PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(dynamic_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(dynamic_benchmark PRIVATE nullspace::reactive benchmark::benchmark nullspace_warnings)

find_package(fcl REQUIRED)
add_executable(world_benchmark world_benchmark.cpp)
target_compile_definitions(world_benchmark PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(world_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(world_benchmark PRIVATE nullspace::world fcl benchmark::benchmark nullspace_warnings)

add_executable(reactive_benchmark reactive_benchmark.cpp)
target_compile_definitions(reactive_benchmark PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(reactive_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_include_directories(reactive_benchmark SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(reactive_benchmark PRIVATE
  nullspace::reactive benchmark::benchmark ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model nullspace_warnings)

# Planning on the MotionBenchMaker problems and the shipped scenes, with an FCL baseline in the
# same run (see docs/benchmarks.md, "Planning").
find_package(fcl REQUIRED)
add_executable(planning_benchmark planning_benchmark.cpp)
target_compile_definitions(planning_benchmark PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(planning_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(planning_benchmark PRIVATE nullspace::planning nullspace::world fcl benchmark::benchmark
                                                 nullspace_warnings)

# Whole episodes as the study runs them (docs/benchmarks.md, "Episodes").
add_executable(episode_benchmark episode_benchmark.cpp)
target_compile_definitions(episode_benchmark PRIVATE NULLSPACE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(episode_benchmark PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(episode_benchmark PRIVATE nullspace::episode benchmark::benchmark nullspace_warnings)
