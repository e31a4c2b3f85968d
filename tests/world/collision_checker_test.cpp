// Robot–world proximity and state validity: every answer of the checker (with its pruning,
// caches and early exits) against a plain loop over every robot shape and obstacle; octomap
// mode never calls a colliding state free; no allocation on the hot path.
#include "nullspace/world/collision_checker.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>

#include "allocation_counter.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/scene.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;
constexpr double kInf = std::numeric_limits<double>::infinity();

std::vector<std::string> robots() {
  return {test::source_path("models/urdf/planar4r.urdf"), test::source_path("models/urdf/lwr4.urdf"),
          test::source_path("models/urdf/panda.urdf"),    test::source_path("models/urdf/dual_arm.urdf"),
          test::real_robot_path("iiwa14.urdf"),           test::real_robot_path("panda_arm.urdf"),
          test::mbm_path("panda_spherized.urdf")};
}

using test::uniform;

/// A cluttered world of every primitive type around the robot's reach.
SceneWorld random_world(std::mt19937& rng, int count, double reach) {
  SceneWorld w;
  w.bounds_min = Eigen::Vector3d(-reach, -reach, -reach);
  w.bounds_max = Eigen::Vector3d(reach, reach, reach);
  w.resolution = 0.02;
  for (int i = 0; i < count; ++i) {
    Obstacle o;
    o.name = "o" + std::to_string(i);
    o.shape = static_cast<ObstacleShape>(i % 4);
    o.X_WO = Transform::from_xyz_rpy(
        Eigen::Vector3d(uniform(rng, -0.8, 0.8), uniform(rng, -0.8, 0.8), uniform(rng, -0.2, 1.2)) * reach /
            1.3,
        Eigen::Vector3d(uniform(rng, -3, 3), uniform(rng, -3, 3), uniform(rng, -3, 3)));
    o.size = Eigen::Vector3d(uniform(rng, 0.02, 0.3), uniform(rng, 0.02, 0.3), uniform(rng, 0.02, 0.3));
    o.radius = uniform(rng, 0.02, 0.1);
    o.length = uniform(rng, 0.05, 0.3);
    w.obstacles.push_back(o);
  }
  return w;
}

ConvexShape robot_shape(const RobotModel& model, const RobotData& data, int s) {
  const CollisionShape& cs = model.collision_shapes()[s];
  const Transform X = data.X_WB[cs.body] * cs.X_BS;
  switch (cs.type) {
    case CollisionShape::Type::Sphere:
      return ConvexShape::sphere(X.p, cs.radius);
    case CollisionShape::Type::Capsule:
      return ConvexShape::capsule(X, cs.radius, 0.5 * cs.length);
    case CollisionShape::Type::Box:
      return ConvexShape::box(X, cs.half_extents);
    case CollisionShape::Type::Hull:
      return ConvexShape::convex_hull(X, cs.hull.get());
  }
  return {};
}

class CheckerTest : public ::testing::TestWithParam<std::string> {};

TEST_P(CheckerTest, AgreesWithAPlainLoopOverEveryPair) {
  const RobotModel model = test::load_robot(GetParam());
  std::mt19937 rng(17);
  const SceneWorld world = random_world(rng, 16, 1.3);
  const CollisionSpace space(world, CollisionSpace::Options{});
  CollisionChecker checker(model, space);
  RobotData data(model);
  std::vector<ProximityPair> pairs;
  int collisions = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    forward_kinematics(model, data, q);
    // The plain loop.
    double world_min = kInf;
    std::vector<std::vector<double>> per_body_obstacle(model.num_bodies(),
                                                       std::vector<double>(world.obstacles.size(), kInf));
    for (int s = 0; s < static_cast<int>(model.collision_shapes().size()); ++s) {
      const ConvexShape a = robot_shape(model, data, s);
      for (const PrimitiveObstacle& p : space.primitives()) {
        const double d = shape_distance(a, p.shape).distance;
        world_min = std::min(world_min, d);
        double& slot = per_body_obstacle[model.collision_shapes()[s].body][p.obstacle];
        slot = std::min(slot, d);
      }
    }
    double self_min = kInf;
    for (const auto& [ba, bb] : checker.self_pairs()) {
      for (int i = 0; i < static_cast<int>(model.collision_shapes().size()); ++i) {
        if (model.collision_shapes()[i].body != ba) continue;
        for (int j = 0; j < static_cast<int>(model.collision_shapes().size()); ++j) {
          if (model.collision_shapes()[j].body != bb) continue;
          self_min = std::min(
              self_min, shape_distance(robot_shape(model, data, i), robot_shape(model, data, j)).distance);
        }
      }
    }
    const StateCheck c = checker.check(q);
    EXPECT_NEAR(c.world_clearance, world_min, 1e-9);
    EXPECT_NEAR(c.self_clearance, self_min, 1e-9);
    EXPECT_NEAR(c.clearance, std::min(world_min, self_min), 1e-9);
    const bool valid = std::min(world_min, self_min) >= -1e-9;
    EXPECT_EQ(c.valid(), valid);
    EXPECT_EQ(checker.is_valid(q), valid);
    collisions += valid ? 0 : 1;
    if (c.status == Validity::WorldCollision) {
      EXPECT_GE(c.obstacle, 0);
      EXPECT_NE(checker.describe(c).find(world.obstacles[c.obstacle].name), std::string::npos);
    }
    // clearance(q, cap): exact below the cap, at least the cap above it.
    for (double cap : {kInf, 0.05, 0.0, -0.01}) {
      const double v = checker.clearance(q, cap);
      const double truth = std::min(world_min, self_min);
      if (truth < cap) {
        EXPECT_NEAR(v, truth, 1e-9) << "cap " << cap;
      } else {
        EXPECT_GE(v, cap) << "cap " << cap;
      }
    }
    // Proximity: per body and obstacle, the plain loop's minimum.
    ProximityOptions po;
    po.per_obstacle = true;
    po.self = false;
    checker.proximity(data, po, pairs);
    int expected = 0;
    for (int b = 0; b < model.num_bodies(); ++b) {
      for (std::size_t o = 0; o < world.obstacles.size(); ++o)
        expected += per_body_obstacle[b][o] < kInf ? 1 : 0;
    }
    EXPECT_EQ(static_cast<int>(pairs.size()), expected);
    for (const ProximityPair& p : pairs) {
      ASSERT_GE(p.obstacle, 0);
      EXPECT_NEAR(p.distance, per_body_obstacle[p.body][p.obstacle], 1e-9);
      EXPECT_EQ(model.collision_shapes()[p.shape].body, p.body);
      EXPECT_NEAR(p.normal.norm(), 1.0, 1e-9);
      EXPECT_LT((p.p_robot - p.p_obstacle - p.distance * p.normal).norm(), 1e-8);
      EXPECT_EQ(p.other_body, -1);
    }
    // One per body, with a distance cap, and self pairs.
    po.per_obstacle = false;
    po.self = true;
    po.max_distance = 0.1;
    checker.proximity(po, pairs);
    for (const ProximityPair& p : pairs) {
      EXPECT_LE(p.distance, 0.1);
      if (p.obstacle < 0) {
        EXPECT_GE(p.other_body, 0);
        EXPECT_GE(p.distance, self_min - 1e-9);
      } else {
        double best = kInf;
        for (std::size_t o = 0; o < world.obstacles.size(); ++o)
          best = std::min(best, per_body_obstacle[p.body][o]);
        EXPECT_NEAR(p.distance, best, 1e-9);
      }
    }
  }
  std::printf("%s: %d of 60 random states in collision\n", model.name().c_str(), collisions);
}

TEST_P(CheckerTest, SelfPairsSkipNeighboursAndReferenceContacts) {
  const RobotModel model = test::load_robot(GetParam());
  SceneWorld empty;
  empty.bounds_min = Eigen::Vector3d::Constant(-1);
  empty.bounds_max = Eigen::Vector3d::Constant(1);
  const CollisionSpace space(empty, CollisionSpace::Options{});
  CollisionChecker checker(model, space);
  for (const auto& [a, b] : checker.self_pairs()) {
    EXPECT_LT(a, b);
    EXPECT_NE(model.bodies()[b].parent, a);
  }
  // At the reference configuration (0 or mid-range) the robot is valid by construction.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    const Joint& j = model.joints()[i];
    if (j.lower > 0.0 || j.upper < 0.0) q[i] = 0.5 * (j.lower + j.upper);
  }
  EXPECT_TRUE(checker.is_valid(q)) << checker.describe(checker.check(q));
  // Outside a joint limit: invalid, naming the joint.
  if (model.dof() > 0 && std::isfinite(model.upper_limits()[0])) {
    Eigen::VectorXd bad = q;
    bad[0] = model.upper_limits()[0] + 0.1;
    EXPECT_FALSE(checker.is_valid(bad));
    const StateCheck c = checker.check(bad);
    EXPECT_EQ(c.status, Validity::OutsideJointLimits);
    EXPECT_EQ(c.joint, 0);
  }
  // The user's ignore list removes a pair.
  if (!checker.self_pairs().empty()) {
    const auto [a, b] = checker.self_pairs().front();
    CollisionCheckerOptions opt;
    opt.ignore.emplace_back(model.bodies()[a].name, model.bodies()[b].name);
    CollisionChecker fewer(model, space, opt);
    EXPECT_EQ(fewer.self_pairs().size() + 1, checker.self_pairs().size());
  }
}

TEST_P(CheckerTest, OctomapModeNeverCallsACollidingStateFree) {
  const RobotModel model = test::load_robot(GetParam());
  std::mt19937 rng(29);
  const SceneWorld world = random_world(rng, 14, 1.3);
  CollisionCheckerOptions opt;
  opt.self_collision = false;
  const CollisionSpace exact_space(world, CollisionSpace::Options{});
  CollisionSpace::Options oo;
  oo.mode = CollisionMode::Octomap;
  oo.max_distance = 0.6;
  const CollisionSpace octo_space(world, oo);
  ASSERT_NE(octo_space.field(), nullptr);
  CollisionChecker exact(model, exact_space, opt);
  CollisionChecker octo(model, octo_space, opt);
  int exact_collisions = 0, octo_collisions = 0;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    const StateCheck e = exact.check(q);
    const StateCheck o = octo.check(q);
    // Never optimistic: a free state's octomap clearance is at most its exact clearance (inside
    // an obstacle the field saturates, and both call the state a collision).
    if (e.world_clearance >= 0.0) {
      EXPECT_LE(o.world_clearance, e.world_clearance + 1e-9) << "octomap clearance above the exact one";
    }
    if (!e.valid()) {
      ++exact_collisions;
      EXPECT_FALSE(o.valid()) << "octomap mode calls a colliding state free: " << exact.describe(e);
      EXPECT_FALSE(octo.is_valid(q));
    }
    octo_collisions += o.valid() ? 0 : 1;
  }
  std::printf("%s: exact %d, octomap %d collisions of %d random states\n", model.name().c_str(),
              exact_collisions, octo_collisions, trials);
  EXPECT_GT(exact_collisions, 0);
}

INSTANTIATE_TEST_SUITE_P(Robots, CheckerTest, ::testing::ValuesIn(robots()),
                         [](const auto& p) { return test::robot_test_name(p); });

// Spheres (the MotionBenchMaker Panda) and mesh hulls with their covers (the real Panda).
class CheckerHotPath : public ::testing::TestWithParam<std::string> {};

TEST_P(CheckerHotPath, DoesNotAllocate) {
  const RobotModel model = RobotModel::from_urdf_file(GetParam());
  std::mt19937 rng(3);
  SceneWorld world = random_world(rng, 12, 1.3);
  // A voxel source too, so the distance-field path runs.
  Obstacle cloud;
  cloud.name = "cloud";
  cloud.shape = ObstacleShape::Points;
  auto pts = std::make_shared<std::vector<Eigen::Vector3d>>();
  for (int i = 0; i < 200; ++i)
    pts->emplace_back(uniform(rng, 0.2, 0.6), uniform(rng, -0.3, 0.3), uniform(rng, 0.0, 0.6));
  cloud.points = pts;
  world.obstacles.push_back(cloud);
  for (CollisionMode mode : {CollisionMode::Exact, CollisionMode::Octomap}) {
    CollisionSpace::Options so;
    so.mode = mode;
    const CollisionSpace space(world, so);
    CollisionChecker checker(model, space);
    RobotData data(model);
    std::vector<ProximityPair> pairs;
    std::vector<Eigen::VectorXd> qs;
    for (int i = 0; i < 50; ++i) qs.push_back(test::random_configuration(model, rng));
    checker.proximity(data, ProximityOptions{}, pairs);  // first call sizes the output
    ProximityOptions per;
    per.per_obstacle = true;
    checker.proximity(data, per, pairs);
    const long before = test::allocation_count();
    double sink = 0.0;
    for (const auto& q : qs) {
      sink += checker.is_valid(q) ? 1.0 : 0.0;
      sink += checker.clearance(q, 0.05);
      sink += checker.check(q).clearance;
      forward_kinematics(model, data, q);
      checker.proximity(data, per, pairs);
      sink += static_cast<double>(pairs.size());
    }
    EXPECT_EQ(test::allocation_count() - before, 0)
        << "allocations on the hot path (" << to_string(mode) << ")";
    EXPECT_TRUE(std::isfinite(sink) || std::isinf(sink));
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, CheckerHotPath,
                         ::testing::Values(test::mbm_path("panda_spherized.urdf"),
                                           test::source_path("robots/real/panda_arm.urdf")),
                         [](const auto& p) { return test::robot_test_name(p); });

// The LWR's base rests 5 mm above the shelf scene's table. In octomap mode the map of the table
// reaches past its top; the root body, which cannot move, is measured against the primitives the
// map was made of, so the start is valid and the root's pair is the exact one. With a voxel
// source in the map the root goes through the map like every body (conservative).
TEST(Checker, OctomapModeMeasuresTheRootAgainstThePrimitivesTheMapIsMadeOf) {
  Scene scene = load_scene(test::source_path("world/scenes/lwr4_shelf.yaml"));
  CollisionSpace::Options exact_options, octo_options;
  octo_options.mode = CollisionMode::Octomap;
  const CollisionSpace exact_space = CollisionSpace::build(scene, exact_options);
  const CollisionSpace octo_space = CollisionSpace::build(scene, octo_options);
  ASSERT_FALSE(octo_space.rasterized_primitives().empty());
  CollisionChecker exact = CollisionChecker::for_scene(scene, exact_space);
  CollisionChecker octo = CollisionChecker::for_scene(scene, octo_space);
  const Eigen::VectorXd& q = scene.robot.start;
  const StateCheck e = exact.check(q);
  const StateCheck o = octo.check(q);
  ASSERT_TRUE(e.valid()) << exact.describe(e);
  EXPECT_EQ(e.body, 0) << "the base decides the exact clearance";
  EXPECT_NEAR(e.world_clearance, 0.005, 1e-9);
  EXPECT_TRUE(o.valid()) << octo.describe(o);
  EXPECT_TRUE(octo.is_valid(q));
  EXPECT_LE(o.world_clearance, e.world_clearance + 1e-9) << "never above the exact clearance";
  EXPECT_NEAR(o.world_clearance, e.world_clearance, 1e-9) << "the root's exact pair decides here too";
  // The proximity pairs (what a controller reads) follow the same rule: the base's pair is its
  // exact 5 mm to the table, as in exact mode, not the voxels' reach.
  for (CollisionChecker* checker : {&exact, &octo}) {
    checker->check(q);
    std::vector<ProximityPair> pairs;
    checker->proximity(ProximityOptions{}, pairs);
    const auto root =
        std::find_if(pairs.begin(), pairs.end(), [](const ProximityPair& p) { return p.body == 0; });
    ASSERT_NE(root, pairs.end());
    EXPECT_NEAR(root->distance, 0.005, 1e-9) << (checker == &octo ? "octomap" : "exact");
  }

  // A point cloud far from the robot: the map holds a voxel source, the root is read in it.
  Obstacle cloud;
  cloud.name = "cloud";
  cloud.shape = ObstacleShape::Points;
  cloud.known = true;
  cloud.points = std::make_shared<std::vector<Eigen::Vector3d>>(1, Eigen::Vector3d(-0.8, -0.8, 1.2));
  scene.world.obstacles.push_back(cloud);
  const CollisionSpace mixed_space = CollisionSpace::build(scene, octo_options);
  EXPECT_TRUE(mixed_space.rasterized_primitives().empty());
  CollisionChecker mixed = CollisionChecker::for_scene(scene, mixed_space);
  EXPECT_FALSE(mixed.is_valid(q)) << "the table's voxels reach the base";
}

TEST(Checker, CopiesAreIndependent) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  std::mt19937 rng(5);
  const SceneWorld world = random_world(rng, 8, 1.0);
  const CollisionSpace space(world, CollisionSpace::Options{});
  CollisionChecker a(model, space);
  const Eigen::VectorXd q1 = test::random_configuration(model, rng);
  const Eigen::VectorXd q2 = test::random_configuration(model, rng);
  const double c1 = a.clearance(q1);
  const double w1 = a.world_clearance();
  CollisionChecker b = a;
  EXPECT_DOUBLE_EQ(b.world_clearance(), w1);  // the copy starts at the same state
  b.clearance(q2);
  EXPECT_DOUBLE_EQ(a.world_clearance(), w1);  // moving the copy does not move the original
  EXPECT_DOUBLE_EQ(b.clearance(q1), c1);
  CollisionChecker c = std::move(b);
  EXPECT_DOUBLE_EQ(c.world_clearance(), w1);
}

}  // namespace
}  // namespace nullspace
