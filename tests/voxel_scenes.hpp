// Scenes for the voxel-map tests (tests/world/voxel_map_test.cpp, tests/apps/map_test.cpp): the
// shipped Panda among given obstacles, at a 2 cm resolution.
#pragma once

#include <string>

#include "temp_dir.hpp"
#include "test_util.hpp"

namespace nullspace::test {

/// A Panda scene whose world.obstacles are the given YAML list items.
inline std::string panda_voxel_scene(const std::string& obstacles) {
  return "robot:\n  urdf: " + source_path("models/urdf/panda.urdf") +
         "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
         "world:\n  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n  resolution: 0.02\n  obstacles:\n" +
         obstacles;
}

/// Writes a scene with every known primitive shape, a point cloud (pile.xyz) and an unknown
/// sphere that a map of the known obstacles must leave out; returns the scene's path.
inline std::string write_every_voxel_source_scene(const TempDir& dir) {
  dir.write("pile.xyz", "0 0 0\n0.013 0.002 0.05\n-0.03 0.04 0.01\n");
  return dir.write(
      "s.yaml",
      panda_voxel_scene(
          "    - {name: table, shape: box, size: [0.6, 0.8, 0.04], pose: {xyz: [0.6, 0, 0.1], rpy: [0, 0, "
          "0.3]}}\n"
          "    - {name: can, shape: cylinder, radius: 0.04, length: 0.12, pose: {xyz: [0.5, 0.2, 0.19], rpy: "
          "[0.2, 0, 0]}}\n"
          "    - {name: ball, shape: sphere, radius: 0.05, pose: {xyz: [0.4, -0.3, 0.5]}}\n"
          "    - {name: rail, shape: capsule, radius: 0.03, length: 0.4, pose: {xyz: [0.3, 0.3, 0.8], rpy: "
          "[0, "
          "1.2, 0.4]}}\n"
          "    - {name: hidden, shape: sphere, radius: 0.05, known: false, pose: {xyz: [-0.4, -0.3, 0.5]}}\n"
          "    - {name: pile, shape: points, file: pile.xyz, pose: {xyz: [0.7, -0.2, 0.2]}}\n"));
}

}  // namespace nullspace::test
