nullspace_add_test(world_simulation_test
  SOURCES simulation_test.cpp
  LIBS nullspace::world)

nullspace_add_test(world_scene_test
  SOURCES scene_test.cpp
  LIBS nullspace::world)

nullspace_add_test(world_geometry_test
  SOURCES shape_distance_test.cpp mesh_geometry_test.cpp
  LIBS nullspace::world)

nullspace_add_test(world_collision_test
  SOURCES voxel_map_test.cpp distance_field_test.cpp collision_checker_test.cpp
  LIBS nullspace::world nullspace_allocation_counter)

nullspace_add_test(world_sphere_batch_test
  SOURCES sphere_batch_test.cpp
  LIBS nullspace::world nullspace_allocation_counter)

nullspace_add_test(world_mbm_test
  SOURCES mbm_test.cpp
  LIBS nullspace::world)
nullspace_add_test(world_mbm_long_test
  SOURCES mbm_test.cpp
  LIBS nullspace::world
  LABELS long
  DEFINES NULLSPACE_MBM_LONG)

nullspace_add_test(world_sensing_test
  SOURCES sensing_test.cpp
  LIBS nullspace::world nullspace_allocation_counter)

nullspace_add_test(world_depth_sensor_test
  SOURCES depth_sensor_test.cpp
  LIBS nullspace::world PkgConfig::BULLET)

# The collision space's memory bound (its own process: it measures the peak resident memory).
nullspace_add_test(world_grid_memory_test
  SOURCES grid_memory_test.cpp
  LIBS nullspace::world)

nullspace_add_test(world_self_collision_test
  SOURCES self_collision_matrix_test.cpp
  LIBS nullspace::world)
