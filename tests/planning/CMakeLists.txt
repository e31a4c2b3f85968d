find_package(fcl REQUIRED)

nullspace_add_test(planning_test
  SOURCES motion_bound_test.cpp time_parameterization_test.cpp
  LIBS nullspace::planning)

# Planner tests: the planner on a test checker, paths re-checked by FCL. They hold the longest
# unit test (the certifier's dense cross-check: 142 s under the sanitizers in CI), so they start first.
nullspace_add_test(planning_planner_test
  SOURCES planner_test.cpp motion_certifier_test.cpp flat_nearest_test.cpp
  LIBS nullspace::planning nullspace::world fcl fmt::fmt
  COST 100)
# smooth_corners is compared with OMPL's own B-spline smoothing.
find_package(ompl REQUIRED)
if(TARGET planning_planner_test)
  target_include_directories(planning_planner_test SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(planning_planner_test PRIVATE ${OMPL_LIBRARIES})
endif()

# MotionBenchMaker: a subset in the default suite, all 300 problems under the "long" label.
nullspace_add_test(planning_mbm_test
  SOURCES mbm_test.cpp
  LIBS nullspace::planning nullspace::world fcl
  DEFINES MBM_SUBSET=3)
nullspace_add_test(planning_mbm_all_test
  SOURCES mbm_test.cpp
  LIBS nullspace::planning nullspace::world fcl
  LABELS long)

# Every planner also on the bug trap, with long budgets (label "long").
nullspace_add_test(planning_every_planner_long_test
  SOURCES planner_test.cpp
  LIBS nullspace::planning nullspace::world fcl fmt::fmt
  LABELS long
  DEFINES NULLSPACE_EVERY_PLANNER_LONG)

# The seeded problem generator (planning/problem_generator.hpp) on the planar 4R, the LWR and the Panda.
nullspace_add_test(planning_problem_generator_test
  SOURCES problem_generator_test.cpp
  LIBS nullspace::planning nullspace::world)
