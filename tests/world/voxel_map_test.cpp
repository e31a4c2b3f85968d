// The voxel map: OctoMap-aligned keys, rasterization that occupies every voxel a primitive
// touches and none farther than a voxel diagonal outside it, voxel sources transformed by
// their pose, and a .bt round trip that keeps every voxel (`nullspace map` writes the same voxels:
// tests/apps/map_test.cpp).
#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <tuple>

#include "nullspace/models/error.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/voxel_files.hpp"
#include "nullspace/world/voxel_grid.hpp"
#include "shape_util.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"
#include "voxel_keys.hpp"
#include "voxel_scenes.hpp"

namespace nullspace {
namespace {

using T = ConvexShape::Type;
using Key = test::VoxelKey;

using test::random_primitive;
using test::uniform;

using test::occupied_keys;

TEST(VoxelGrid, KeysAreOctoMapKeys) {
  std::mt19937 rng(2);
  for (double res : {0.02, 0.01, 0.05, 0.037}) {
    octomap::OcTree tree(res);
    for (int i = 0; i < 2000; ++i) {
      const double x = uniform(rng, -3, 3);
      EXPECT_EQ(VoxelGrid::coord_to_key(x, res), tree.coordToKey(x));
      const int key = VoxelGrid::coord_to_key(x, res);
      EXPECT_DOUBLE_EQ(VoxelGrid::key_to_coord(key, res),
                       tree.keyToCoord(static_cast<octomap::key_type>(key)));
    }
    // Exact multiples of the resolution land in the same voxel as OctoMap's.
    for (int k = -50; k <= 50; ++k)
      EXPECT_EQ(VoxelGrid::coord_to_key(k * res, res), tree.coordToKey(k * res));
  }
}

TEST(VoxelGrid, RasterizationCoversEveryTouchedVoxelAndNoFartherOne) {
  std::mt19937 rng(4);
  const double res = 0.02;
  const double h = 0.5 * res;
  for (T type : {T::Sphere, T::Capsule, T::Box, T::Cylinder}) {
    for (int trial = 0; trial < 12; ++trial) {
      VoxelGrid grid(Eigen::Vector3d::Constant(-0.5), Eigen::Vector3d::Constant(0.5), res);
      const ConvexShape s = random_primitive(type, rng);
      grid.add_shape(s, 0);
      ASSERT_GT(grid.count(), 0);
      long inside_centres = 0;
      for (long i = 0; i < grid.num_cells(); ++i) {
        const Eigen::Vector3d c = grid.centre(grid.cell(i));
        const double sd = point_shape_distance(s, c);
        if (sd > 2.0 * res) continue;
        if (sd < 0.0) {
          ++inside_centres;
          EXPECT_TRUE(grid.occupied(i)) << "a voxel whose centre is inside is free";
        }
        if (grid.occupied(i)) {
          // Touching means the cube reaches the shape: its centre is within half a diagonal.
          EXPECT_LE(sd, std::sqrt(3.0) * h + 1e-12)
              << "an occupied voxel lies farther than a voxel diagonal outside";
        } else {
          // Brute force: no sampled point of a free cube is strictly inside the shape.
          for (int a = 0; a < 5; ++a)
            for (int b = 0; b < 5; ++b)
              for (int d = 0; d < 5; ++d) {
                const Eigen::Vector3d p = c + h * 0.98 * Eigen::Vector3d(a - 2, b - 2, d - 2) / 2.0;
                EXPECT_GE(point_shape_distance(s, p), -1e-9) << "a free voxel has a point inside the shape";
              }
        }
      }
      EXPECT_GE(grid.count(), inside_centres);
    }
  }
}

TEST(VoxelGrid, PointsLandInTheirVoxel) {
  VoxelGrid grid(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1), 0.05);
  std::mt19937 rng(9);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector3d p(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1));
    ASSERT_TRUE(grid.add_point(p, 3));
    Eigen::Vector3i c;
    ASSERT_TRUE(grid.cell_of(p, c));
    EXPECT_TRUE(grid.occupied(c));
    EXPECT_EQ(grid.owner(grid.index(c)), 3);
    EXPECT_LE((grid.centre(c) - p).cwiseAbs().maxCoeff(), 0.025 + 1e-12);
  }
  EXPECT_FALSE(grid.add_point(Eigen::Vector3d(2, 0, 0), 0));
}

using test::TempDir;

using test::panda_voxel_scene;

TEST(VoxelMap, OctomapSourcesFollowTheirPose) {
  TempDir dir;
  // A few voxels of 0.02 m, written at the origin.
  octomap::OcTree tree(0.02);
  const std::vector<Eigen::Vector3d> pts = {{0.01, 0.01, 0.01}, {0.05, 0.01, 0.01}, {0.01, 0.09, 0.03}};
  for (const auto& p : pts) tree.updateNode(octomap::point3d(p.x(), p.y(), p.z()), true);
  ASSERT_TRUE(tree.writeBinary(dir.file("few.bt")));
  // Shifted by whole voxels and turned a quarter about z: the same cells, moved and turned.
  std::ofstream(dir.file("s.yaml")) << panda_voxel_scene(
      "    - {name: few, shape: octomap, file: few.bt, pose: {xyz: [0.4, 0.2, 0.6], rpy: [0, 0, "
      "1.5707963267948966]}}\n");
  const Scene scene = load_scene(dir.file("s.yaml"));
  CollisionSpace::Options opt;
  opt.build_map = true;
  const CollisionSpace space = CollisionSpace::build(scene, opt);
  const std::set<Key> got = occupied_keys(*space.map());
  std::set<Key> want;
  const Transform X = scene.world.obstacles[0].X_WO;
  for (const auto& p : pts) {
    const Eigen::Vector3d w =
        X * Eigen::Vector3d(0.02 * std::floor(p.x() / 0.02) + 0.01, 0.02 * std::floor(p.y() / 0.02) + 0.01,
                            0.02 * std::floor(p.z() / 0.02) + 0.01);
    want.emplace(VoxelGrid::coord_to_key(w.x(), 0.02), VoxelGrid::coord_to_key(w.y(), 0.02),
                 VoxelGrid::coord_to_key(w.z(), 0.02));
  }
  EXPECT_EQ(got, want);
  // Exact mode: the voxel source is in the distance field, no primitive.
  const CollisionSpace exact = CollisionSpace::build(scene);
  ASSERT_NE(exact.field(), nullptr);
  EXPECT_EQ(exact.field()->occupied_count(), 3);
  EXPECT_TRUE(exact.primitives().empty());
}

// Found by fuzzing (tests/fuzz/regressions/voxel_file/): OctoMap reads a tree's nodes without
// checking its stream, so past the end of a cut file it built the full-depth tree the last byte
// announced (gigabytes). A file cut anywhere in its data is one error, and fast.
TEST(VoxelMap, AnOctomapFileCutShortIsOneErrorNotAFullDepthTree) {
  TempDir dir;
  octomap::OcTree tree(0.05);
  for (int i = 0; i < 50; ++i) tree.updateNode(octomap::point3d(0.05f * i, 0.02f * i, 0.1f), true);
  ASSERT_TRUE(tree.writeBinary(dir.file("full.bt")));
  ASSERT_TRUE(tree.write(dir.file("full.ot")));
  for (const char* name : {"full.bt", "full.ot"}) {
    std::ifstream in(dir.file(name), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EQ(read_octomap_file(dir.file(name))->size(), tree.size()) << name;  // whole: read as written
    const std::size_t data = bytes.find("data\n") + 5;
    ASSERT_LT(data, bytes.size()) << name;
    for (const std::size_t cut : {data + 1, data + (bytes.size() - data) / 2, bytes.size() - 1}) {
      const std::string file = dir.file(std::string("cut-") + std::to_string(cut) + "-" + name);
      std::ofstream(file, std::ios::binary) << bytes.substr(0, cut);
      try {
        read_octomap_file(file);
        ADD_FAILURE() << name << " cut at " << cut << " of " << bytes.size() << " was read";
      } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("not a readable OctoMap"), std::string::npos) << e.what();
      }
    }
  }
}

TEST(VoxelMap, BinaryRoundTripKeepsEveryVoxel) {
  TempDir dir;
  const Scene scene = load_scene(test::write_every_voxel_source_scene(dir));
  CollisionSpace::Options opt;
  opt.build_map = true;
  const CollisionSpace space = CollisionSpace::build(scene, opt);
  const std::set<Key> expected = occupied_keys(*space.map());
  ASSERT_GT(expected.size(), 1000u);

  // Library: write, read back.
  const auto tree = space.make_octree();
  ASSERT_TRUE(tree->writeBinary(dir.file("lib.bt")));
  octomap::OcTree back(0.1);
  ASSERT_TRUE(back.readBinary(dir.file("lib.bt")));
  EXPECT_DOUBLE_EQ(back.getResolution(), 0.02);
  EXPECT_EQ(occupied_keys(back), expected);

  // And the written map, used as the only obstacle of a scene, maps to the same voxels again.
  std::ofstream(dir.file("again.yaml"))
      << panda_voxel_scene("    - {name: map, shape: octomap, file: lib.bt}\n");
  const Scene again = load_scene(dir.file("again.yaml"));
  const CollisionSpace again_space = CollisionSpace::build(again, opt);
  EXPECT_EQ(occupied_keys(*again_space.map()), expected);
}

}  // namespace
}  // namespace nullspace
