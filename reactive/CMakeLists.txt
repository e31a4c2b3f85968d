# reactive/: online controllers at the kinematic level. Depends on models/ only; never includes
# OMPL, OctoMap or Bullet headers.
add_library(nullspace_reactive
  activation.cpp
  dynamic_controller.cpp
  generalized_inverse.cpp
  kinematic_controller.cpp
  measures.cpp
  multi_task_controller.cpp
  objective.cpp
  svd.cpp
  task_solver.cpp
  task_stack.cpp
  tasks.cpp
  velocity_limits.cpp
  velocity_strategy.cpp
  virtual_forces.cpp
)
nullspace_module(reactive)
target_link_libraries(nullspace_reactive
  PUBLIC nullspace::models nullspace_options
  PRIVATE $<BUILD_INTERFACE:nullspace_warnings>)
