nullspace_add_test(models_test
  SOURCES urdf_loader_test.cpp kinematics_test.cpp dynamics_test.cpp sincos_test.cpp convex_hull_test.cpp convex_decomposition_test.cpp
  LIBS nullspace::models)

# Cross-check against Orocos KDL. Debian's orocos_kdl config defines only variables
# (orocos_kdl_INCLUDE_DIRS, orocos_kdl_LIBRARIES = orocos-kdl), no imported target.
find_package(orocos_kdl REQUIRED)
nullspace_add_test(models_kdl_test
  SOURCES kdl_crosscheck_test.cpp
  LIBS nullspace::models ${orocos_kdl_LIBRARIES} urdfdom::urdfdom_model)
target_include_directories(models_kdl_test SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
