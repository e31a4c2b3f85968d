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
target_link_libraries(nullspace_models
  PUBLIC Eigen3::Eigen nullspace_options
  PRIVATE $<BUILD_INTERFACE:nullspace_warnings> urdfdom::urdfdom_model PkgConfig::TINYXML PkgConfig::CONSOLE_BRIDGE
          PkgConfig::ASSIMP fmt::fmt)
