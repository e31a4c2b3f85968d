// The batch validity path (world/sphere_batch.hpp) against the scalar checker it stands in for:
// on random configurations of spherized robots among every kind of primitive (a hand-made
// robot with a general revolute axis, a prismatic and a continuous joint, a turned root; the
// MotionBenchMaker Panda on its problems), the verdict of every threshold equals what the
// scalar clearance says, alone and in groups that do not fill the lanes; it refuses what it
// cannot check; it does not allocate.
#include "nullspace/world/sphere_batch.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "allocation_counter.hpp"
#include "nullspace/world/scene.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

using Verdict = SphereBatchChecker::Verdict;

// Three moving bodies, spheres on each, a fixed child link merged into the last one.
constexpr const char* kRobot = R"(<robot name="spheres">
  <link name="base"><collision><origin xyz="0 0 0.05"/><geometry><sphere radius="0.08"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0.3 -0.2 0.5"/><axis xyz="0.267 0.535 0.802"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1"/></joint>
  <link name="l1">
    <collision><origin xyz="0 0 0.15"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0.05 0 0.3"/><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.35" rpy="0 1.2 0"/><axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.3" effort="10" velocity="1"/></joint>
  <link name="l2">
    <collision><origin xyz="0.1 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.2 0.02 0"/><geometry><sphere radius="0.04"/></geometry></collision></link>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.25 0 0" rpy="1.5707963268 0 0"/><axis xyz="0 1 0"/>
    <limit effort="10" velocity="1"/></joint>
  <link name="l3"><collision><origin xyz="0 0 0.12"/><geometry><sphere radius="0.04"/></geometry></collision></link>
  <joint name="f" type="fixed"><parent link="l3"/><child link="tool"/><origin xyz="0 0.05 0.25" rpy="0 0 0.7"/></joint>
  <link name="tool">
    <collision><origin xyz="0 0 0"/><geometry><sphere radius="0.03"/></geometry></collision>
    <collision><origin xyz="0 0 -0.5"/><geometry><sphere radius="0.03"/></geometry></collision></link>
</robot>)";

Obstacle obstacle(const std::string& name, ObstacleShape shape, const Eigen::Vector3d& xyz,
                  const Eigen::Vector3d& rpy) {
  Obstacle o;
  o.name = name;
  o.shape = shape;
  o.X_WO = Transform::from_xyz_rpy(xyz, rpy);
  return o;
}

// The hand-made robot among one primitive of each kind, placed where its bodies sweep.
struct HandScene {
  RobotModel model;
  SceneWorld world;
  HandScene() {
    ModelOptions mo;
    mo.X_WR = Transform::from_xyz_rpy({0.05, -0.02, 0.0}, {0.0, 0.0, 0.4});
    model = RobotModel::from_urdf_string(kRobot, "spheres.urdf", mo);
    world.bounds_min = Eigen::Vector3d::Constant(-1.5);
    world.bounds_max = Eigen::Vector3d::Constant(1.5);
    Obstacle box = obstacle("box", ObstacleShape::Box, {0.35, 0.2, 0.45}, {0.3, 0.2, 0.9});
    box.size = {0.2, 0.12, 0.3};
    Obstacle ball = obstacle("ball", ObstacleShape::Sphere, {-0.3, 0.25, 0.5}, {0, 0, 0});
    ball.radius = 0.12;
    Obstacle can = obstacle("can", ObstacleShape::Cylinder, {0.1, -0.4, 0.6}, {0.8, 0.1, 0.0});
    can.radius = 0.07;
    can.length = 0.3;
    Obstacle pill = obstacle("pill", ObstacleShape::Capsule, {-0.2, -0.3, 0.3}, {0.0, 1.1, 0.4});
    pill.radius = 0.05;
    pill.length = 0.25;
    world.obstacles = {box, ball, can, pill};
  }
};

// Within the joint limits, or (beyond) in a range half as wide again on each side: the checkers
// do not look at limits, and the batch's reach culling must not assume them.
Eigen::VectorXd random_configuration(const RobotModel& model, std::mt19937& rng, bool beyond = false) {
  Eigen::VectorXd q(model.dof());
  for (int j = 0; j < model.dof(); ++j) {
    const bool bounded = model.joints()[j].bounded();
    double lo = bounded ? model.lower_limits()[j] : -4.0, hi = bounded ? model.upper_limits()[j] : 4.0;
    if (beyond) {
      const double w = 0.5 * (hi - lo);
      lo -= w;
      hi += w;
    }
    q[j] = std::uniform_real_distribution<double>(lo, hi)(rng);
  }
  return q;
}

// What the scalar checker's clearance says of thresholds lo ≤ hi.
Verdict expected(double c, double lo, double hi) {
  return c < lo ? Verdict::Below : (c < hi ? Verdict::Near : Verdict::Clear);
}
Verdict worst(Verdict a, Verdict b) {
  return static_cast<int>(a) > static_cast<int>(b) ? a : b;
}

// Random states through both paths; every threshold pair's verdict must agree, except where a
// clearance lies within rounding of a threshold.
void compare(const RobotModel& model, CollisionChecker& scalar, int states, unsigned seed) {
  std::string why;
  auto batch = SphereBatchChecker::make(scalar, &why);
  ASSERT_TRUE(batch) << why;
  std::mt19937 rng(seed);
  const int n = model.dof();
  const double thresholds[][2] = {{0.0, 0.0}, {0.0, 0.02}, {0.005, 0.05}, {0.1, 0.1}, {0.0, 0.3}};
  int counts[3] = {0, 0, 0};
  std::vector<double> group;
  std::vector<double> clearances;
  for (int s = 0; s < states; s += 5) {
    // Five states: a first group of four and a second that the last lane's copies fill.
    group.clear();
    clearances.clear();
    const bool beyond = (s / 5) % 3 == 2;  // a third of the groups beyond the limits
    for (int k = 0; k < 5; ++k) {
      const Eigen::VectorXd q = random_configuration(model, rng, beyond);
      group.insert(group.end(), q.data(), q.data() + n);
      clearances.push_back(scalar.clearance(q));
    }
    for (const auto& t : thresholds) {
      const double lo = t[0], hi = t[1];
      bool borderline = false;
      Verdict all = Verdict::Clear;
      for (int k = 0; k < 5; ++k) {
        const double c = clearances[k];
        if (std::abs(c - lo) < 1e-9 || std::abs(c - hi) < 1e-9) {
          borderline = true;
          continue;
        }
        const Verdict e = expected(c, lo, hi);
        ++counts[static_cast<int>(e)];
        all = worst(all, e);
        ASSERT_EQ(batch->classify(group.data() + k * n, 1, lo, hi), e)
            << "state " << s + k << ", clearance " << c << ", thresholds " << lo << ", " << hi;
      }
      if (!borderline) {
        ASSERT_EQ(batch->classify(group.data(), 5, lo, hi), all) << "group at state " << s;
      }
    }
  }
  // Not a vacuous comparison: the states fall on every side of the thresholds.
  EXPECT_GT(counts[0], states / 10);
  EXPECT_GT(counts[1], states / 50);
  EXPECT_GT(counts[2], states / 10);
}

TEST(SphereBatch, VerdictsEqualTheScalarCheckerOnAHandMadeRobotAmongEveryPrimitive) {
  HandScene h;
  CollisionSpace space(h.world, CollisionSpace::Options{});
  CollisionChecker scalar(h.model, space);
  auto batch = SphereBatchChecker::make(scalar);
  ASSERT_TRUE(batch);
  EXPECT_EQ(batch->sphere_count(), 8);
  EXPECT_EQ(batch->primitive_count(), 4);
  EXPECT_GT(batch->self_pair_count(), 0) << "the test must exercise self pairs";
  compare(h.model, scalar, 6000, 11);
}

TEST(SphereBatch, VerdictsEqualTheScalarCheckerOnMotionBenchMakerProblems) {
  const std::vector<std::string> files = test::mbm_problems();
  ASSERT_EQ(files.size(), 300u) << test::missing_data(test::mbm_path(""));
  for (std::size_t i = 0; i < files.size(); i += 50) {
    SCOPED_TRACE(files[i]);
    const Scene scene = load_scene(files[i]);
    const CollisionSpace space = CollisionSpace::build(scene);
    CollisionChecker scalar = CollisionChecker::for_scene(scene, space);
    compare(scene.model, scalar, test::kSanitized ? 300 : 1500, static_cast<unsigned>(i));
  }
}

TEST(SphereBatch, RefusesRobotsNotMadeOfSpheresAndVoxelObstacles) {
  HandScene h;
  {
    const RobotModel capsules = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
    CollisionSpace space(h.world, CollisionSpace::Options{});
    CollisionChecker scalar(capsules, space);
    std::string why;
    EXPECT_FALSE(SphereBatchChecker::make(scalar, &why));
    EXPECT_NE(why.find("spheres"), std::string::npos) << why;
  }
  {
    SceneWorld world = h.world;
    Obstacle cloud = obstacle("cloud", ObstacleShape::Points, {0, 0, 0}, {0, 0, 0});
    cloud.points = std::make_shared<const std::vector<Eigen::Vector3d>>(
        std::vector<Eigen::Vector3d>{{0.5, 0.5, 0.5}, {0.52, 0.5, 0.5}});
    world.obstacles.push_back(cloud);
    CollisionSpace space(world, CollisionSpace::Options{});
    CollisionChecker scalar(h.model, space);
    std::string why;
    EXPECT_FALSE(SphereBatchChecker::make(scalar, &why));
    EXPECT_NE(why.find("voxel"), std::string::npos) << why;
  }
}

TEST(SphereBatch, ClassifyDoesNotAllocate) {
  HandScene h;
  CollisionSpace space(h.world, CollisionSpace::Options{});
  CollisionChecker scalar(h.model, space);
  auto batch = SphereBatchChecker::make(scalar);
  ASSERT_TRUE(batch);
  std::mt19937 rng(3);
  std::vector<double> Q;
  for (int k = 0; k < 64; ++k) {
    const Eigen::VectorXd q = random_configuration(h.model, rng);
    Q.insert(Q.end(), q.data(), q.data() + q.size());
  }
  const long before = test::allocation_count();
  int below = 0;
  for (int k = 0; k < 64; k += 8)
    below += batch->classify(Q.data() + k * h.model.dof(), 8, 0.0, 0.05) == Verdict::Below;
  EXPECT_EQ(test::allocation_count() - before, 0);
  (void)below;
}

}  // namespace
}  // namespace nullspace
