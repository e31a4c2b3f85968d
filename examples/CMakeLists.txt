# Programs that use nullspace as an installed library, the way another project would:
#   cmake --install build --prefix /opt/nullspace
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=/opt/nullspace && cmake --build build-examples
# CI builds and runs them against a scratch installation (tests/install/check_install.sh).
cmake_minimum_required(VERSION 3.22)
project(nullspace_examples LANGUAGES CXX)

# Kinematics and the controllers' algebra only: no Bullet, OMPL or OctoMap is looked for.
find_package(nullspace 0.1 REQUIRED COMPONENTS models reactive)
add_executable(null_space_motion null_space_motion.cpp)
target_link_libraries(null_space_motion PRIVATE nullspace::models nullspace::reactive)

# A scene, its collision space and the planner.
find_package(nullspace 0.1 REQUIRED COMPONENTS planning)
add_executable(plan_scene plan_scene.cpp)
target_link_libraries(plan_scene PRIVATE nullspace::planning)
