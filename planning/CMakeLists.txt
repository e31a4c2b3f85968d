# planning/: the offline global planner on OMPL. Public headers carry no OMPL type; the OMPL
# adapter (ompl_adapter.hpp) is internal. Debian's omplConfig.cmake defines variables only.
find_package(ompl REQUIRED)

add_library(nullspace_planning
  motion_bound.cpp
  collision_space_checker.cpp
  flat_nearest_neighbors.cpp
  ik.cpp
  motion_certifier.cpp
  ompl_adapter.cpp
  planner.cpp
  planning_world.cpp
  problem_generator.cpp
  simulated_clearance.cpp
  time_parameterization.cpp
)
nullspace_module(planning PATTERN ompl_adapter.hpp EXCLUDE PATTERN flat_nearest_neighbors.hpp EXCLUDE)
target_include_directories(nullspace_planning SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(nullspace_planning
  PUBLIC nullspace::models nullspace::world nullspace_options
  PRIVATE $<BUILD_INTERFACE:nullspace_warnings> ${OMPL_LIBRARIES} fmt::fmt)
