add_library(nullspace_models
  convex_decomposition.cpp
  convex_hull.cpp
  dynamics.cpp
  kinematics.cpp
  robot_data.cpp
  robot_model.cpp
  sincos.cpp
  spatial.cpp
  srdf.cpp
  urdf_loader.cpp
)
nullspace_module(models PATTERN urdf EXCLUDE)
if(NULLSPACE_TSAN)
  # The resolver of sincos.cpp's target_clones runs while the dynamic loader relocates, before
  # ThreadSanitizer's runtime is up: instrumented, it crashes at start. Pure arithmetic on its
  # arguments, no shared state: nothing for ThreadSanitizer to see there.
  set_source_files_properties(sincos.cpp PROPERTIES COMPILE_OPTIONS -fno-sanitize=thread)
endif()
target_link_libraries(nullspace_models
  PUBLIC Eigen3::Eigen nullspace_options
  PRIVATE $<BUILD_INTERFACE:nullspace_warnings> urdfdom::urdfdom_model PkgConfig::TINYXML PkgConfig::CONSOLE_BRIDGE
          PkgConfig::ASSIMP fmt::fmt)
