// `nullspace map SCENE -o FILE` through the binary: it writes the collision space's voxels of the
// known obstacles, exactly the ones the library builds (.bt and .ot alike), and a written map
// loads back as a scene obstacle with the same voxels; bad output paths are refused.
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <fstream>
#include <memory>
#include <set>
#include <string>

#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"
#include "voxel_keys.hpp"
#include "voxel_scenes.hpp"

namespace nullspace {
namespace {

using test::occupied_keys;

TEST(MapCommand, WritesTheVoxelsOfTheCollisionSpace) {
  test::TempDir dir;
  // Every known shape, a point cloud, and an unknown obstacle that the map must leave out.
  const std::string scene_file = test::write_every_voxel_source_scene(dir);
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
      dir.write("again.yaml", test::panda_voxel_scene("    - {name: map, shape: octomap, file: cli.bt}\n"));
  EXPECT_EQ(occupied_keys(*CollisionSpace::build(load_scene(again), opt).map()), expected);
}

TEST(MapCommand, WritesTheKnownObstaclesOfAShippedScene) {
  test::TempDir dir;
  const std::string scene = test::source_path("world/scenes/panda_table.yaml");
  const auto r = test::run_nullspace("map '" + scene + "' -o '" + dir.file("m.bt") + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("occupied voxels"), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "")
      << "a successful map prints nothing on standard error (OctoMap's own \" done.\" included)";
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
