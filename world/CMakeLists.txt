find_package(yaml-cpp REQUIRED)
find_package(octomap REQUIRED)
find_package(dynamicEDT3D REQUIRED)

add_library(nullspace_world
  bullet_robot.cpp
  collision_checker.cpp
  collision_space.cpp
  depth_sensor.cpp
  distance_field.cpp
  obstacle.cpp
  scene.cpp
  scene_states.cpp
  self_collision_matrix.cpp
  sensing.cpp
  shape_distance.cpp
  simulation.cpp
  sphere_batch.cpp
  voxel_files.cpp
  voxel_grid.cpp
  yaml_reader.cpp
)
nullspace_module(world PATTERN scenes EXCLUDE)
# The batch kernels' square roots become one instruction each without errno; their vectors of
# four doubles never cross a call (-Wpsabi warns of an ABI that is never used).
set_source_files_properties(sphere_batch.cpp PROPERTIES COMPILE_OPTIONS "-fno-math-errno;-Wno-psabi")
# Compiled on its own in a unity build (scripts/setup.sh): Simulation::Impl holds types of the
# file's anonymous namespace, which GCC takes for a header's mistake once the file is #included.
set_source_files_properties(simulation.cpp PROPERTIES SKIP_UNITY_BUILD_INCLUSION ON)
target_link_libraries(nullspace_world
  PUBLIC nullspace::models nullspace_options yaml-cpp octomap octomath
  PRIVATE $<BUILD_INTERFACE:nullspace_warnings> PkgConfig::BULLET dynamicedt3d fmt::fmt)
