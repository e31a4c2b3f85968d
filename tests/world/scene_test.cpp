// Scene loading: every core key has the meaning docs/scenes.md gives it, defaults are the
// documented ones, and files are found relative to the scene.
#include "nullspace/world/scene.hpp"

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;

using test::TempDir;

std::string panda() {
  return test::source_path("models/urdf/panda.urdf");
}

TEST(Scene, MotionBenchMakerProblemLoadsAsPublished) {
  const Scene s = load_scene(test::mbm_path("table_pick/mbm-table_pick_panda-0041.yaml"));
  EXPECT_EQ(s.name, "mbm-table_pick_panda-0041");
  EXPECT_EQ(s.model.dof(), 7);
  EXPECT_EQ(s.robot.tip, "panda_grasptarget");
  EXPECT_EQ(s.model.frames()[s.robot.tip_frame].name, "panda_grasptarget");
  EXPECT_EQ(fs::path(s.robot.urdf).filename(), "panda_spherized.urdf");
  EXPECT_TRUE(fs::exists(s.robot.urdf));
  ASSERT_EQ(s.goal.kind, GoalKind::Joints);
  EXPECT_NEAR(s.goal.joints[0], 0.5934507732, 1e-12);
  ASSERT_EQ(s.world.obstacles.size(), 12u);
  const Obstacle& can = s.world.obstacles[0];
  EXPECT_EQ(can.name, "Can1");
  EXPECT_EQ(can.shape, ObstacleShape::Cylinder);
  EXPECT_DOUBLE_EQ(can.radius, 0.03);
  EXPECT_DOUBLE_EQ(can.length, 0.12);
  EXPECT_TRUE(can.known);
  EXPECT_FALSE(can.moving());
  // rpy [0, 0, yaw] is a rotation about z.
  const double yaw = 0.03474105948;
  EXPECT_NEAR(can.X_WO.R(0, 0), std::cos(yaw), 1e-12);
  EXPECT_NEAR(can.X_WO.R(1, 0), std::sin(yaw), 1e-12);
  EXPECT_NEAR(can.X_WO.p.x(), 0.9209437423, 1e-12);
  const Obstacle& top = s.world.obstacles[s.world.find("table_top")];
  EXPECT_EQ(top.shape, ObstacleShape::Box);
  EXPECT_DOUBLE_EQ(top.size.x(), 1.2);
  EXPECT_DOUBLE_EQ(top.size.z(), 0.04);
  EXPECT_DOUBLE_EQ(s.world.resolution, 0.02);
  EXPECT_DOUBLE_EQ(s.world.bounds_min.z(), -0.9);
  EXPECT_EQ(s.world.find("nothing"), -1);
}

TEST(Scene, EveryMotionBenchMakerProblemLoads) {
  const auto files = test::mbm_problems();
  EXPECT_EQ(files.size(), 300u) << test::missing_data(test::mbm_path(""));
  for (const auto& f : files) EXPECT_NO_THROW(load_scene(f)) << f;
}

TEST(Scene, DefaultsAreTheDocumentedOnes) {
  TempDir dir;
  const std::string path =
      dir.write("my-scene.yaml", "robot:\n  urdf: " + panda() +
                                     "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n"
                                     "goal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
                                     "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n"
                                     "  obstacles:\n    - {name: b, shape: sphere, radius: 0.1}\n");
  const Scene s = load_scene(path);
  EXPECT_EQ(s.name, "my-scene");
  EXPECT_TRUE(s.description.empty());
  EXPECT_EQ(s.path, path);
  EXPECT_EQ(s.goal.kind, GoalKind::Pose);
  EXPECT_EQ(s.goal.axes, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  EXPECT_DOUBLE_EQ(s.goal.position_tolerance, 0.005);
  EXPECT_DOUBLE_EQ(s.goal.orientation_tolerance, 0.02);
  EXPECT_TRUE(s.goal.X_WG.R.isIdentity(0.0));
  EXPECT_DOUBLE_EQ(s.world.resolution, 0.02);
  EXPECT_EQ(s.robot.tip_frame, s.model.default_tip_frame());
  EXPECT_TRUE(s.robot.X_WR.R.isIdentity(0.0));
  EXPECT_TRUE(s.robot.X_TO.p.isZero(0.0));
  ASSERT_EQ(s.world.obstacles.size(), 1u);
  EXPECT_TRUE(s.world.obstacles[0].known);
  EXPECT_TRUE(s.world.obstacles[0].X_WO.p.isZero(0.0));
  EXPECT_EQ(s.collision.mode, CollisionMode::Exact);
  EXPECT_DOUBLE_EQ(s.collision.margin, 0.0);
  EXPECT_TRUE(s.collision.self_collision);
}

TEST(Scene, BaseToolAndJointGoalDefineTheOperationalPoint) {
  TempDir dir;
  const std::string path =
      dir.write("s.yaml", "name: placed\nrobot:\n  urdf: " + panda() +
                              "\n  base: {xyz: [0.1, -0.2, 0.3], rpy: [0, 0, 1.5707963267948966]}\n"
                              "  tip: panda_link8\n  tool: {xyz: [0, 0, 0.1], rpy: [0.1, 0.2, 0.3]}\n"
                              "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n"
                              "goal:\n  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]\n  axes: [z, x, rz]\n"
                              "  tolerance: {position: 0.01, orientation: 0.1}\n"
                              "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n");
  const Scene s = load_scene(path);
  EXPECT_EQ(s.name, "placed");
  EXPECT_EQ(s.robot.tip, "panda_link8");
  EXPECT_EQ(s.goal.axes, (std::vector<int>{0, 2, 5}));
  EXPECT_DOUBLE_EQ(s.goal.position_tolerance, 0.01);
  EXPECT_DOUBLE_EQ(s.goal.orientation_tolerance, 0.1);
  EXPECT_TRUE(s.world.obstacles.empty());

  // Second route: the robot loaded without a base, then the base and the tool applied by hand.
  const RobotModel bare = RobotModel::from_urdf_file(panda());
  RobotData data(bare);
  forward_kinematics(bare, data, s.goal.joints);
  const Transform X_WB = Transform::from_xyz_rpy({0.1, -0.2, 0.3}, {0, 0, 1.5707963267948966});
  const Transform X_TO = Transform::from_xyz_rpy({0, 0, 0.1}, {0.1, 0.2, 0.3});
  const Transform expected = X_WB * frame_pose(bare, data, bare.frame_index("panda_link8")) * X_TO;
  EXPECT_LT((s.goal.X_WG.p - expected.p).norm(), 1e-12);
  EXPECT_LT((s.goal.X_WG.R - expected.R).norm(), 1e-12);
  EXPECT_LT((s.model.root_pose().p - X_WB.p).norm(), 1e-15);
}

TEST(Scene, MotionIsPiecewiseLinearAndHeld) {
  TempDir dir;
  const std::string path = dir.write(
      "m.yaml", "robot:\n  urdf: " + panda() +
                    "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
                    "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n  obstacles:\n"
                    "    - name: ball\n      shape: sphere\n      radius: 0.06\n      known: false\n"
                    "      pose: {rpy: [0, 0, 0.5]}\n      motion:\n"
                    "        - {t: 1.0, xyz: [0.5, -0.6, 0.4]}\n        - {t: 3.0, xyz: [0.5, 0.6, 0.4]}\n"
                    "        - {t: 4.0, xyz: [0.5, 0.6, 0.8]}\n");
  const Scene s = load_scene(path);
  const Obstacle& o = s.world.obstacles[0];
  EXPECT_FALSE(o.known);
  ASSERT_TRUE(o.moving());
  EXPECT_LT((o.pose_at(0.0).p - Eigen::Vector3d(0.5, -0.6, 0.4)).norm(), 1e-15);
  EXPECT_LT((o.pose_at(2.0).p - Eigen::Vector3d(0.5, 0.0, 0.4)).norm(), 1e-15);
  EXPECT_LT((o.pose_at(3.5).p - Eigen::Vector3d(0.5, 0.6, 0.6)).norm(), 1e-15);
  EXPECT_LT((o.pose_at(10.0).p - Eigen::Vector3d(0.5, 0.6, 0.8)).norm(), 1e-15);
  EXPECT_LT((o.pose_at(2.0).R - o.X_WO.R).norm(), 1e-15);
  EXPECT_NEAR(o.pose_at(2.0).R(1, 0), std::sin(0.5), 1e-15);
  // Velocity: the segment's slope, zero while held; agrees with a difference of pose_at.
  EXPECT_EQ(o.velocity_at(0.5), Eigen::Vector3d::Zero());
  EXPECT_LT((o.velocity_at(1.0) - Eigen::Vector3d(0, 0.6, 0)).norm(), 1e-15);
  EXPECT_LT((o.velocity_at(3.5) - Eigen::Vector3d(0, 0, 0.4)).norm(), 1e-15);
  EXPECT_EQ(o.velocity_at(4.0), Eigen::Vector3d::Zero());
  for (double t : {1.3, 2.7, 3.2, 3.9}) {
    const double h = 1e-4;
    const Eigen::Vector3d fd = (o.pose_at(t + h).p - o.pose_at(t - h).p) / (2 * h);
    EXPECT_LT((o.velocity_at(t) - fd).norm(), 1e-9) << t;
  }
}

TEST(Scene, FilesAreRelativeToTheSceneAndLoaded) {
  TempDir dir;
  dir.write("clouds/pile.xyz", "# a comment\n0.1 0.2 0.3\n\n-1,2,3.5\r\n");
  {
    octomap::OcTree tree(0.05);
    tree.updateNode(octomap::point3d(0.1f, 0.1f, 0.1f), true);
    tree.updateNode(octomap::point3d(0.3f, 0.1f, 0.1f), true);
    fs::create_directories(dir.path() + "/maps");
    ASSERT_TRUE(tree.writeBinary(dir.path() + "/maps/room.bt"));
  }
  const std::string rel_urdf = fs::relative(panda(), dir.path() + "/scenes").string();
  const std::string path =
      dir.write("scenes/s.yaml",
                "robot:\n  urdf: " + rel_urdf +
                    "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
                    "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n  obstacles:\n"
                    "    - {name: room, shape: octomap, file: ../maps/room.bt, pose: {xyz: [1, 0, 0]}}\n"
                    "    - {name: pile, shape: points, file: ../clouds/pile.xyz}\n");
  const Scene s = load_scene(path);
  EXPECT_EQ(s.model.dof(), 7);
  const Obstacle& room = s.world.obstacles[0];
  ASSERT_TRUE(room.octree);
  EXPECT_DOUBLE_EQ(room.octree->getResolution(), 0.05);
  int occupied = 0;
  for (auto it = room.octree->begin_leafs(); it != room.octree->end_leafs(); ++it) {
    occupied += room.octree->isNodeOccupied(*it) ? 1 : 0;
  }
  EXPECT_EQ(occupied, 2);
  EXPECT_FALSE(room.primitive());
  const Obstacle& pile = s.world.obstacles[1];
  ASSERT_TRUE(pile.points);
  ASSERT_EQ(pile.points->size(), 2u);
  EXPECT_EQ((*pile.points)[1], Eigen::Vector3d(-1, 2, 3.5));
}

TEST(Scene, CollisionSection) {
  TempDir dir;
  const std::string head = "robot:\n  urdf: " + panda() +
                           "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
                           "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n";
  const Scene a = load_scene(dir.write("a.yaml", head + "collision: octomap\n"));
  EXPECT_EQ(a.collision.mode, CollisionMode::Octomap);
  const Scene b =
      load_scene(dir.write("b.yaml", head + "collision: {mode: exact, margin: 0.01, self_collision: false, "
                                            "ignore: [[panda_link5, panda_link7]]}\n"));
  EXPECT_EQ(b.collision.mode, CollisionMode::Exact);
  EXPECT_DOUBLE_EQ(b.collision.margin, 0.01);
  EXPECT_FALSE(b.collision.self_collision);
  ASSERT_EQ(b.collision.ignore.size(), 1u);
  EXPECT_EQ(b.collision.ignore[0].second, "panda_link7");
  EXPECT_TRUE(b.sections.count("collision"));
  try {
    load_scene(dir.write("c.yaml", head + "collision: {ignore: [[panda_link5, wrist]]}\n"));
    FAIL() << "an unknown link in collision.ignore was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("c.yaml:8:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no link named 'wrist'"), std::string::npos) << e.what();
  }
}

TEST(Scene, AnSrdfsDisabledPairsJoinTheIgnoreList) {
  TempDir dir;
  dir.write("panda.srdf",
            "<?xml version=\"1.0\"?>\n<robot name=\"panda\">\n"
            "  <disable_collisions link1=\"panda_link5\" link2=\"panda_link7\" reason=\"Never\"/>\n"
            "  <disable_collisions link1=\"panda_link7\" link2=\"panda_hand\" reason=\"Adjacent\"/>\n"
            "</robot>\n");
  const std::string tail =
      "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
      "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n";
  const Scene s =
      load_scene(dir.write("s.yaml", "robot:\n  urdf: " + panda() + "\n  srdf: panda.srdf" + tail +
                                         "collision: {ignore: [[panda_link1, panda_link3]]}\n"));
  // The SRDF's pair with a link this URDF has, then the scene's own.
  ASSERT_EQ(s.collision.ignore.size(), 2u);
  EXPECT_EQ(s.collision.ignore[0], std::make_pair(std::string("panda_link5"), std::string("panda_link7")));
  EXPECT_EQ(s.collision.ignore[1].first, "panda_link1");
  dir.write("bad.srdf", "<robot name=\"p\">\n  <disable_collisions link1=\"panda_link5\"/>\n</robot>\n");
  try {
    load_scene(dir.write("b.yaml", "robot:\n  urdf: " + panda() + "\n  srdf: bad.srdf" + tail));
    FAIL() << "an SRDF pair without link2 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("b.yaml:3:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bad.srdf:2:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("link2"), std::string::npos) << e.what();
  }
}

TEST(Scene, MeshKeysAreReadAndChecked) {
  TempDir dir;
  const std::string tail =
      "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\ngoal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
      "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n";
  const std::string real = test::real_robot_path("panda_arm.urdf");
  const Scene hulls =
      load_scene(dir.write("h.yaml", "robot:\n  urdf: " + real + "\n  sphere_budget: 3" + tail));
  for (const CollisionShape& c : hulls.model.collision_shapes()) {
    ASSERT_EQ(c.type, CollisionShape::Type::Hull);
    EXPECT_LE(c.hull->spheres.size(), 3u);
  }
  const Scene thin =
      load_scene(dir.write("t.yaml", "robot:\n  urdf: " + real + "\n  meshes: skeleton" + tail));
  for (const CollisionShape& c : thin.model.collision_shapes()) EXPECT_TRUE(c.generated);
  for (const std::string bad : {"meshes: hulls", "missing_meshes: ignore", "sphere_budget: 0",
                                "sphere_budget: 2.5", "packages: {x: no_such_folder}"}) {
    try {
      load_scene(dir.write("bad.yaml", "robot:\n  urdf: " + real + "\n  " + bad + tail));
      ADD_FAILURE() << bad << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("bad.yaml:3:"), std::string::npos) << bad << ": " << e.what();
      EXPECT_NE(std::string(e.what()).find("robot."), std::string::npos) << bad << ": " << e.what();
    }
  }
}

TEST(Scene, DescriptionIsOptionalTextAndChecked) {
  const std::string rest = "robot:\n  urdf: " + panda() +
                           "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n"
                           "goal:\n  pose: {xyz: [0.5, 0, 0.4]}\n"
                           "world:\n  bounds: {min: [-1, -1, 0], max: [1, 1, 1]}\n";
  const Scene s =
      load_scene_from_string("description: An unknown box, where the plan passes.\n" + rest, "d.yaml");
  EXPECT_EQ(s.description, "An unknown box, where the plan passes.");
  try {
    load_scene_from_string("description: {text: no}\n" + rest, "d.yaml");
    FAIL() << "a map was accepted as the description";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("d.yaml:1:14: description: expected a string", 0), 0u) << e.what();
  }
}

TEST(Scene, ErrorsCarryThePositionOfTheNode) {
  // The binary's tests cover every case; here the library's exception alone.
  try {
    load_scene_from_string(
        "robot:\n  urdf: " + panda() +
            "\n  start: [0, 0]\ngoal: {pose: {}}\nworld: {bounds: {min: [0, 0, 0], max: [1, 1, 1]}}\n",
        "inline.yaml");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind("inline.yaml:3:10: robot.start: 2 values, expected 7", 0), 0u)
        << e.what();
  }
}

}  // namespace
}  // namespace nullspace
