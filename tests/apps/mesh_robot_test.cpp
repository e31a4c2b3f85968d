// The real Panda URDF with its collision meshes through the command line: `check`, `plan` and
// `run` see the hulls, and a ball the test places 10 mm from link 4's mesh is reported at 10 mm.
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/shape_distance.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

// Where a ball of radius r is exactly `gap` from the link's hull at q: outward along u from the
// hull's support point in direction u (u lies in the normal cone there).
Eigen::Vector3d ball_beside(const std::string& link, const Eigen::VectorXd& q, const Eigen::Vector3d& u,
                            double r, double gap) {
  const RobotModel model = RobotModel::from_urdf_file(test::real_robot_path("panda_arm.urdf"));
  RobotData data(model);
  forward_kinematics(model, data, q);
  const int frame = model.frame_index(link);
  for (const CollisionShape& s : model.collision_shapes()) {
    if (s.frame != frame) continue;
    const ConvexShape hull = ConvexShape::convex_hull(data.X_WB[s.body] * s.X_BS, s.hull.get());
    return hull.support(u) + (r + gap) * u;
  }
  ADD_FAILURE() << "no collision shape on " << link;
  return Eigen::Vector3d::Zero();
}

TEST(MeshRobot, CheckPlanAndRunSeeTheHullsOfTheRealPanda) {
  test::TempDir dir;
  Eigen::VectorXd q(7);
  q << 0, -0.3, 0, -2.2, 0, 2.0, 0.8;
  const Eigen::Vector3d c =
      ball_beside("panda_link4", q, Eigen::Vector3d(-1.0, 0.0, 0.6).normalized(), 0.03, 0.010);
  const std::string scene =
      dir.write("panda_mesh.yaml", fmt::format(R"(name: panda-mesh
robot:
  urdf: {}
  tip: panda_link8
  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]
goal:
  joints: [0, 0.2, 0, -1.8, 0, 2.0, 0.8]
world:
  bounds: {{min: [-1, -1, -0.05], max: [1, 1, 1.5]}}
  obstacles:
    - {{name: ball, shape: sphere, radius: 0.03, pose: {{xyz: [{}, {}, {}]}}}}
)",
                                               test::real_robot_path("panda_arm.urdf"), c.x(), c.y(), c.z()));
  const auto check = test::run_nullspace("check '" + scene + "'");
  ASSERT_EQ(check.status, 0) << check.err;
  EXPECT_NE(check.out.find("start: valid, clearance 10.0 mm (link 'panda_link4' to obstacle 'ball')"),
            std::string::npos)
      << check.out;
  EXPECT_NE(check.out.find("9 collision shapes"), std::string::npos) << check.out;  // the base: 2 parts

  const auto plan = test::run_nullspace("plan '" + scene + "' -o '" + dir.file("plan.json") + "'");
  ASSERT_EQ(plan.status, 0) << plan.err;

  const auto run = test::run_nullspace("run '" + scene + "' --strategy global -o '" + dir.file("run") + "'");
  ASSERT_TRUE(run.status == 0 || run.status == 3) << run.err;
  std::ifstream in(dir.file("run/metrics.json"));
  const auto m = nlohmann::json::parse(in);
  // The run starts 10 mm from the ball: its smallest clearance is at most that, and never contact.
  EXPECT_LE(m["min_clearance_m"].get<double>(), 0.010 + 1e-6);
  EXPECT_GT(m["min_clearance_m"].get<double>(), 0.0);
  EXPECT_EQ(m["contact_steps"].get<int>(), 0);
}

}  // namespace
}  // namespace nullspace
