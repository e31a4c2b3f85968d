// The depth sensor's shortcuts change nothing: over traces of moving and static obstacles, a
// sensor that skips settled rays and no-op tree updates and updates its distance field
// incrementally ends every scan with the same OctoMap (every leaf's key and log-odds), the same
// occupied voxels and owners, and an equivalent field (DistanceField::equivalent) as a sensor
// that traverses every ray, and as a field built from scratch. The shortcuts do happen: once the scene is
// still, the scans cast no ray, traverse almost none and update no field; while obstacles move only the rays
// that cross their swept boxes are cast.
#include "nullspace/world/depth_sensor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <random>
#include <tuple>

namespace nullspace {
namespace {

constexpr int kRayGroup = 1, kObstacleGroup = 2;

// A Bullet collision world of obstacles that the test moves by hand.
struct World {
  btDefaultCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btCollisionWorld world{&dispatcher, &broadphase, &config};
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btCollisionObject>> objects;

  ~World() {
    for (auto& o : objects) world.removeCollisionObject(o.get());
  }
  void add(std::unique_ptr<btCollisionShape> shape, const Eigen::Vector3d& p) {
    auto o = std::make_unique<btCollisionObject>();
    o->setCollisionShape(shape.get());
    o->setUserIndex(static_cast<int>(objects.size()));
    objects.push_back(std::move(o));
    shapes.push_back(std::move(shape));
    move(static_cast<int>(objects.size()) - 1, p);
    world.addCollisionObject(objects.back().get(), kObstacleGroup, kRayGroup);
  }
  void move(int i, const Eigen::Vector3d& p) {
    btTransform X;
    X.setIdentity();
    X.setOrigin(btVector3(p.x(), p.y(), p.z()));
    objects[static_cast<std::size_t>(i)]->setWorldTransform(X);
    world.updateAabbs();
  }
};

SensingSettings settings(double voxel) {
  SensingSettings s;
  s.mode = SensingMode::Octomap;
  s.X_WS = Transform::from_xyz_rpy(Eigen::Vector3d(1.6, 0.0, 1.2), Eigen::Vector3d(0.0, 0.45, M_PI));
  s.fov_h_deg = 70.0;
  s.fov_v_deg = 55.0;
  s.width_px = 80;
  s.height_px = 60;
  s.range = 3.0;
  s.voxel = voxel;
  s.bounds_min = Eigen::Vector3d(-0.9, -0.9, 0.0);  // the obstacles' region, not more: a quick test
  s.bounds_max = Eigen::Vector3d(0.6, 0.9, 1.3);
  return s;
}

// key → log-odds of every leaf.
std::map<std::tuple<int, int, int>, float> leaves(const octomap::OcTree& tree) {
  std::map<std::tuple<int, int, int>, float> out;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    const octomap::OcTreeKey k = it.getKey();
    out[{k[0], k[1], k[2]}] = it->getLogOdds();
  }
  return out;
}

void run_trace(double voxel, int scans, unsigned seed) {
  World w;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  // A wall behind the arm's place, a ball and a box that move for the first half, a still ball.
  w.add(std::make_unique<btBoxShape>(btVector3(0.05, 0.8, 0.6)), {-0.8, 0.0, 0.6});
  w.add(std::make_unique<btSphereShape>(0.1), {0.3, -0.5, 0.6});
  w.add(std::make_unique<btBoxShape>(btVector3(0.08, 0.1, 0.06)), {0.0, 0.4, 0.2});
  w.add(std::make_unique<btSphereShape>(0.07), {-0.3, 0.2, 0.9});
  const SensingSettings s = settings(voxel);
  const double max_distance = 0.4;
  detail::DepthSensor fast(s, max_distance, 4, kRayGroup, kObstacleGroup);
  detail::DepthSensor full(s, max_distance, 4, kRayGroup, kObstacleGroup, /*skip_settled_rays=*/false);
  Eigen::Vector3d ball(0.3, -0.5, 0.6), brick(0.0, 0.4, 0.2);
  const Eigen::Vector3d ball_v(0.0, 0.03 + 0.01 * u(rng), 0.005 * u(rng)),
      brick_v(0.01 * u(rng), -0.02, 0.015);
  long still_traversed = 0, still_builds = 0;
  for (int k = 0; k < scans; ++k) {
    if (k < scans / 2) {  // moving, then still
      ball += ball_v;
      brick += brick_v;
      w.move(1, ball);
      w.move(2, brick);
    }
    const long builds_before = fast.field_builds();
    fast.scan(w.world);
    full.scan(w.world);
    ASSERT_EQ(leaves(fast.octree()), leaves(full.octree())) << "voxel " << voxel << ", scan " << k;
    ASSERT_EQ(fast.occupied().owners(), full.occupied().owners()) << "scan " << k;
    for (int o = 0; o < 4; ++o) ASSERT_EQ(fast.voxel_count(o), full.voxel_count(o));
    ASSERT_TRUE(fast.field()->equivalent(*full.field())) << "scan " << k;
    ASSERT_TRUE(fast.field()->equivalent(DistanceField(fast.occupied(), max_distance))) << "scan " << k;
    EXPECT_EQ(full.rays_traversed(), s.width_px * s.height_px);
    EXPECT_EQ(full.rays_cast(), s.width_px * s.height_px);
    if (k >= scans / 2) {
      EXPECT_EQ(fast.rays_cast(), 0) << "still, yet cast";
    }
    if (k > 0 && k < scans / 2) {
      EXPECT_LT(fast.rays_cast(), s.width_px * s.height_px) << "every ray cast";
    }
    if (k >= scans / 2 + 4) {  // still for four scans: everything has settled
      still_traversed += fast.rays_traversed();
      still_builds += fast.field_builds() - builds_before;
    }
  }
  EXPECT_GT(fast.occupied().count(), 200);
  EXPECT_EQ(still_builds, 0) << "a still scene updated the field";
  // Rays that graze a voxel another ray ends in are traversed every scan; no other.
  EXPECT_LT(still_traversed, (scans - scans / 2 - 4) * s.width_px * s.height_px / 10);
  std::printf("voxel %.2f m: %.1f rays traversed per still scan of %d\n", voxel,
              static_cast<double>(still_traversed) / (scans - scans / 2 - 4), s.width_px * s.height_px);
}

TEST(DepthSensor, ShortcutsGiveTheSameMapAsTraversingEveryRay) {
  run_trace(0.02, 16, 1);
  run_trace(0.04, 16, 2);
}

// clear() forgets everything, the shortcuts' state included: the next scans equal a new sensor's.
TEST(DepthSensor, ClearStartsOver) {
  World w;
  w.add(std::make_unique<btSphereShape>(0.1), {0.2, 0.0, 0.6});
  const SensingSettings s = settings(0.04);
  detail::DepthSensor a(s, 0.3, 1, kRayGroup, kObstacleGroup);
  for (int k = 0; k < 5; ++k) a.scan(w.world);
  w.move(0, {0.0, 0.3, 0.5});
  a.clear();
  detail::DepthSensor b(s, 0.3, 1, kRayGroup, kObstacleGroup);
  for (int k = 0; k < 3; ++k) {
    a.scan(w.world);
    b.scan(w.world);
    ASSERT_EQ(leaves(a.octree()), leaves(b.octree()));
    ASSERT_TRUE(a.field()->equivalent(*b.field()));
  }
}

}  // namespace
}  // namespace nullspace
