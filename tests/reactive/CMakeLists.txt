nullspace_add_test(reactive_test
  SOURCES svd_test.cpp conformance_test.cpp measures_test.cpp tasks_test.cpp planar4r_closed_loop_test.cpp
           kinematic_controller_test.cpp velocity_limits_test.cpp continuity_test.cpp
           multi_task_controller_test.cpp
  LIBS nullspace::reactive)

# The dynamic-level controller, in the Bullet simulation (torque mode).
nullspace_add_test(reactive_dynamic_test
  SOURCES dynamic_controller_test.cpp dynamic_simulation_test.cpp
  LIBS nullspace::reactive nullspace::world nullspace_allocation_counter)

# No allocation in a control tick: reactive/ and models/ compiled into the test with
# EIGEN_RUNTIME_NO_MALLOC and a live eigen_assert (no_malloc_support.hpp), plus a counting
# global operator new (tests/allocation_counter.hpp). Not in the sanitizer tree: it would compile
# reactive/ and models/ a second time (12 % of that tree's compile time) to run code that
# reactive_test and reactive_dynamic_test already run there.
get_target_property(_reactive_sources nullspace_reactive SOURCES)
get_target_property(_reactive_dir nullspace_reactive SOURCE_DIR)
list(TRANSFORM _reactive_sources PREPEND "${_reactive_dir}/")
get_target_property(_models_sources nullspace_models SOURCES)
get_target_property(_models_dir nullspace_models SOURCE_DIR)
list(TRANSFORM _models_sources PREPEND "${_models_dir}/")
nullspace_add_test(reactive_no_malloc_test
  SOURCES no_malloc_test.cpp ${_reactive_sources} ${_models_sources}
  LIBS Eigen3::Eigen nullspace_options urdfdom::urdfdom_model PkgConfig::TINYXML PkgConfig::CONSOLE_BRIDGE fmt::fmt
       PkgConfig::ASSIMP nullspace_allocation_counter
  NOT_SANITIZED)
if(TARGET reactive_no_malloc_test)
  target_include_directories(reactive_no_malloc_test PRIVATE ${NULLSPACE_INCLUDE_ROOT})
  target_compile_definitions(reactive_no_malloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC)
  target_compile_options(reactive_no_malloc_test PRIVATE -include ${CMAKE_CURRENT_SOURCE_DIR}/no_malloc_support.hpp)
endif()
