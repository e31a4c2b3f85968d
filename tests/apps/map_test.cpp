// `nullspace map SCENE -o FILE` through the binary: it writes the collision space's voxels of the
// known obstacles, exactly the ones the library builds (.bt and .ot alike), and a written map
// loads back as a scene obstacle with the same voxels; bad output paths are refused.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <fstream>
#include <memory>
#include <set>
#include <string>

#include "run_command.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"
#include "voxel_keys.hpp"
#include "world/collision_space.hpp"
#include "world/scene.hpp"

namespace nullspace {
namespace {

using test::occupied_keys;

std::string scene_text(const std::string& obstacles) {
  return "robot:\n  urdf: " + test::source_path("models/urdf/panda.urdf") +
         "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
         "world:\n  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n  resolution: 0.02\n  obstacles:\n" +
         obstacles;
}

TEST(MapCommand, WritesTheVoxelsOfTheCollisionSpace) {
  test::TempDir dir;
  dir.write("pile.xyz", "0 0 0\n0.013 0.002 0.05\n-0.03 0.04 0.01\n");
  // Every known shape, a point cloud, and an unknown obstacle that the map must leave out.
  const std::string scene_file = dir.write(
      "s.yaml",
      scene_text("    - {name: table, shape: box, size: [0.6, 0.8, 0.04], pose: {xyz: [0.6, 0, 0.1], "
                 "rpy: [0, 0, 0.3]}}\n"
                 "    - {name: can, shape: cylinder, radius: 0.04, length: 0.12, pose: {xyz: [0.5, 0.2, "
                 "0.19], rpy: [0.2, 0, 0]}}\n"
                 "    - {name: ball, shape: sphere, radius: 0.05, pose: {xyz: [0.4, -0.3, 0.5]}}\n"
                 "    - {name: rail, shape: capsule, radius: 0.03, length: 0.4, pose: {xyz: [0.3, 0.3, "
                 "0.8], rpy: [0, 1.2, 0.4]}}\n"
                 "    - {name: hidden, shape: sphere, radius: 0.05, known: false, pose: {xyz: [-0.4, "
                 "-0.3, 0.5]}}\n"
                 "    - {name: pile, shape: points, file: pile.xyz, pose: {xyz: [0.7, -0.2, 0.2]}}\n"));
  CollisionSpace::Options opt;
  opt.build_map = true;
  const CollisionSpace space = CollisionSpace::build(load_scene(scene_file), opt);
  const std::set<test::VoxelKey> expected = occupied_keys(*space.map());
  ASSERT_GT(expected.size(), 1000u);

  const auto r = test::run_nullspace("map '" + scene_file + "' -o '" + dir.file("cli.bt") + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  octomap::OcTree cli(0.1);
  ASSERT_TRUE(cli.readBinary(dir.file("cli.bt")));
  EXPECT_DOUBLE_EQ(cli.getResolution(), 0.02);
  EXPECT_EQ(occupied_keys(cli), expected);

  // .ot is the full format, same voxels.
  const auto r2 = test::run_nullspace("map '" + scene_file + "' -o '" + dir.file("cli.ot") + "'");
  ASSERT_EQ(r2.status, 0) << r2.err;
  std::unique_ptr<octomap::AbstractOcTree> full(octomap::AbstractOcTree::read(dir.file("cli.ot")));
  ASSERT_TRUE(full);
  const auto* full_tree = dynamic_cast<const octomap::OcTree*>(full.get());
  ASSERT_NE(full_tree, nullptr);
  EXPECT_EQ(occupied_keys(*full_tree), expected);

  // The written map, as the only obstacle of a scene, gives the same voxels again.
  const std::string again =
      dir.write("again.yaml", scene_text("    - {name: map, shape: octomap, file: cli.bt}\n"));
  EXPECT_EQ(occupied_keys(*CollisionSpace::build(load_scene(again), opt).map()), expected);
}

TEST(MapCommand, WritesTheKnownObstaclesOfAShippedScene) {
  test::TempDir dir;
  const std::string scene = test::source_path("world/scenes/panda_table.yaml");
  const auto r = test::run_nullspace("map '" + scene + "' -o '" + dir.file("m.bt") + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("occupied voxels"), std::string::npos) << r.out;
  std::ifstream in(dir.file("m.bt"), std::ios::binary);
  std::string first;
  std::getline(in, first);
  EXPECT_EQ(first, "# Octomap OcTree binary file");
}

TEST(MapCommand, RefusesAnOutputItCannotWrite) {
  test::TempDir dir;
  const std::string scene = test::source_path("world/scenes/panda_table.yaml");
  const auto no_dir = test::run_nullspace("map '" + scene + "' -o '" + dir.file("missing/dir/m.bt") + "'");
  EXPECT_EQ(no_dir.status, 2);
  EXPECT_NE(no_dir.err.find("cannot write"), std::string::npos) << no_dir.err;
  const auto bad_ext = test::run_nullspace("map '" + scene + "' -o '" + dir.file("m.png") + "'");
  EXPECT_EQ(bad_ext.status, 2);
  EXPECT_EQ(bad_ext.out, "");
  EXPECT_EQ(bad_ext.err.rfind("error: ", 0), 0u) << bad_ext.err;
}

}  // namespace
}  // namespace nullspace
