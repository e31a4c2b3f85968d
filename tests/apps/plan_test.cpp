// `nullspace plan`: PATH.json's contract keys, re-read against the scene; the same seed gives
// the same file in two processes; exit statuses 2 (refused goal, bad option) and 3 (no plan,
// within the budget).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "nullspace/models/kinematics.hpp"
#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string mbm(const std::string& rel) {
  return test::mbm_path(rel);
}

std::string temp_path(const std::string& name) {
  return std::string("/tmp/nullspace_plan_test_") + std::to_string(::getpid()) + "_" + name;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(PlanCommand, WritesPathJsonFromStartToGoal) {
  const std::string out = temp_path("path.json");
  const auto r = test::run_nullspace("plan '" + mbm("table_pick/mbm-table_pick_panda-0001.yaml") + "' -o '" +
                                     out + "' --seed 3");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("rrtconnect"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("clearance"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("length"), std::string::npos) << r.out;
  const nlohmann::json j = read_json(out);
  for (const char* key : {"joint_names", "points", "planner", "plan_time_s", "seed", "min_clearance_m"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_EQ(j["planner"], "rrtconnect");
  EXPECT_EQ(j["seed"], 3);
  EXPECT_GT(j["min_clearance_m"].get<double>(), 0.0);
  EXPECT_GT(j["plan_time_s"].get<double>(), 0.0);
  const RobotModel model = RobotModel::from_urdf_file(mbm("panda_spherized.urdf"));
  ASSERT_EQ(j["joint_names"].size(), static_cast<std::size_t>(model.dof()));
  for (int i = 0; i < model.dof(); ++i) EXPECT_EQ(j["joint_names"][i], model.joints()[i].name);
  const auto& points = j["points"];
  ASSERT_GE(points.size(), 2u);
  const std::vector<double> start{0, -0.785, 0, -2.356, 0, 1.571, 0.785};
  const std::vector<double> goal{-1.451140183, -0.9510103288, 2.419034489, -1.139058263,
                                 -2.647403722, 2.824576369,   0.8869533208};
  double t_prev = -1.0;
  for (const auto& p : points) {
    ASSERT_EQ(p["q"].size(), 7u);
    ASSERT_EQ(p["qd"].size(), 7u);
    EXPECT_GT(p["t"].get<double>(), t_prev);
    t_prev = p["t"].get<double>();
    for (int i = 0; i < 7; ++i) {
      EXPECT_GE(p["q"][i].get<double>(), model.lower_limits()[i] - 1e-9);
      EXPECT_LE(p["q"][i].get<double>(), model.upper_limits()[i] + 1e-9);
      EXPECT_LE(std::abs(p["qd"][i].get<double>()), model.velocity_limits()[i] * (1 + 1e-9));
    }
  }
  for (int i = 0; i < 7; ++i) {
    EXPECT_NEAR(points.front()["q"][i].get<double>(), start[i], 1e-12);
    EXPECT_NEAR(points.back()["q"][i].get<double>(), goal[i], 1e-9);
    EXPECT_EQ(points.front()["qd"][i].get<double>(), 0.0);
  }
  std::remove(out.c_str());
}

TEST(PlanCommand, SameSeedSamePathInTwoProcesses) {
  // A planar arm around a post (for rrt, which draws from OMPL's process-wide seed sequence),
  // and a MotionBenchMaker box for rrtconnect.
  const std::string post = temp_path("post.yaml");
  {
    std::ofstream f(post);
    f << "robot:\n  urdf: " << test::source_path("models/urdf/planar4r.urdf")
      << "\n  start: [0.5, 0.3, 0.2, 0.1]\n"
      << "goal:\n  joints: [2.6, -0.3, -0.2, -0.1]\n"
      << "world:\n  bounds: {min: [-2.5, -1, -0.5], max: [2.5, 1, 2.5]}\n  obstacles:\n"
      << "    - {name: post, shape: box, size: [0.3, 0.4, 0.3], pose: {xyz: [0, 0, 1.5]}}\n";
  }
  for (const auto& [scene, planner] :
       {std::pair<std::string, std::string>{mbm("box/mbm-box_panda-0002.yaml"), "rrtconnect"},
        {post, "rrt"}}) {
    const std::string a = temp_path("a.json"), b = temp_path("b.json");
    const auto ra =
        test::run_nullspace("plan '" + scene + "' --planner " + planner + " --seed 5 -o '" + a + "'");
    const auto rb =
        test::run_nullspace("plan '" + scene + "' --planner " + planner + " --seed 5 -o '" + b + "'");
    ASSERT_EQ(ra.status, 0) << planner << ": " << ra.out << ra.err;
    ASSERT_EQ(rb.status, 0) << planner << ": " << rb.out << rb.err;
    const nlohmann::json ja = read_json(a), jb = read_json(b);
    EXPECT_EQ(ja["points"], jb["points"]) << planner;
    EXPECT_EQ(ja["waypoints"], jb["waypoints"]) << planner;
    EXPECT_EQ(ja["min_clearance_m"], jb["min_clearance_m"]) << planner;
    // Another seed, another path.
    const auto rc =
        test::run_nullspace("plan '" + scene + "' --planner " + planner + " --seed 6 -o '" + b + "'");
    ASSERT_EQ(rc.status, 0) << planner << ": " << rc.out << rc.err;
    EXPECT_NE(ja["waypoints"], read_json(b)["waypoints"]) << planner;
    std::remove(a.c_str());
    std::remove(b.c_str());
  }
  std::remove(post.c_str());
}

TEST(PlanCommand, GoalInCollisionIsRefusedNamingLinkAndObstacle) {
  const std::string out = temp_path("refused.json");
  const auto r =
      test::run_nullspace("plan '" + mbm("table_pick/mbm-table_pick_panda-0041.yaml") + "' -o '" + out + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("panda_hand"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("Object3"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("mbm-table_pick_panda-0041.yaml:"), std::string::npos) << r.err;
  std::ifstream in(out);
  EXPECT_FALSE(in.good()) << "nothing is written for a refused scene";
}

TEST(PlanCommand, NoPlanIsStatusThreeWithinTheBudget) {
  // A planar arm whose goal lies in a sector closed by two walls that link 1 cannot cross.
  const std::string scene = temp_path("enclosed.yaml");
  {
    std::ofstream f(scene);
    f << "robot:\n  urdf: " << test::source_path("models/urdf/planar4r.urdf")
      << "\n  start: [2.0, 0.3, 0.3, 0.3]\n"
      << "goal:\n  joints: [1.0, 0, 0, 0]\n"
      << "world:\n  bounds: {min: [-2.5, -1, -0.5], max: [2.5, 1, 2.5]}\n  obstacles:\n"
      << "    - {name: wall_a, shape: box, size: [1.9, 0.4, 0.02], pose: {xyz: [1.028, 0, 0.704], rpy: [0, "
         "-0.6, 0]}}\n"
      << "    - {name: wall_b, shape: box, size: [1.9, 0.4, 0.02], pose: {xyz: [0.212, 0, 1.232], rpy: [0, "
         "-1.4, 0]}}\n";
  }
  const std::string out = temp_path("none.json");
  const auto t0 = std::chrono::steady_clock::now();
  const auto r = test::run_nullspace("plan '" + scene + "' --time 0.5 -o '" + out + "'");
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(r.status, 3) << r.out << r.err;
  EXPECT_NE(r.out.find("no plan found"), std::string::npos) << r.out;
  EXPECT_LT(elapsed, 0.5 + 1.5);  // the budget, plus starting the process and building the collision space
  std::ifstream in(out);
  EXPECT_FALSE(in.good());
  std::remove(scene.c_str());
}

TEST(PlanCommand, PoseGoalThroughInverseKinematics) {
  const std::string scene = temp_path("pose.yaml");
  {
    std::ofstream f(scene);
    f << "robot:\n  urdf: " << test::source_path("models/urdf/panda.urdf")
      << "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n"
      << "goal:\n  pose: {xyz: [0.5, -0.3, 0.35], rpy: [3.14159, 0, 0]}\n"
      << "world:\n  bounds: {min: [-1, -1, -0.1], max: [1, 1, 1.5]}\n  obstacles:\n"
      << "    - {name: table, shape: box, size: [0.6, 1.2, 0.05], pose: {xyz: [0.6, 0, 0.1]}}\n";
  }
  const std::string out = temp_path("pose.json");
  const auto r = test::run_nullspace("plan '" + scene + "' -o '" + out + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = read_json(out);
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
  RobotData data(model);
  Eigen::VectorXd q(7);
  for (int i = 0; i < 7; ++i) q[i] = j["points"].back()["q"][i].get<double>();
  forward_kinematics(model, data, q);
  const Transform X = frame_pose(model, data, model.default_tip_frame());
  EXPECT_LT((X.p - Eigen::Vector3d(0.5, -0.3, 0.35)).norm(), 0.005);
  std::remove(out.c_str());
  std::remove(scene.c_str());
}

TEST(PlanCommand, BadOptionsAreStatusTwo) {
  const std::string scene = mbm("table_pick/mbm-table_pick_panda-0001.yaml");
  auto r = test::run_nullspace("plan '" + scene + "' --planner astar");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  r = test::run_nullspace("plan '" + scene + "' --time -1");
  EXPECT_EQ(r.status, 2);
  r = test::run_nullspace("plan /nonexistent/scene.yaml");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
}

// The scene's plan: section sets the planner and its budget; the flags override it; a bad key
// is one error line with its position.
TEST(PlanCommand, PlanSectionSetsThePlannerAndFlagsOverrideIt) {
  const std::string base = test::source_path("world/scenes/surprise.yaml");
  std::ifstream in(base);
  std::stringstream text;
  text << in.rdbuf();
  std::string yaml = text.str();
  const std::string urdf_rel = "../../models/urdf/panda.urdf";
  yaml.replace(yaml.find(urdf_rel), urdf_rel.size(), test::source_path("models/urdf/panda.urdf"));
  const std::string scene = temp_path("plan_section.yaml");
  std::ofstream(scene) << yaml << "plan: {planner: prm, time: 0.5, seed: 4}\n";
  auto r = test::run_nullspace("plan '" + scene + "' -o '" + temp_path("ps.json") + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("found by prm"), std::string::npos) << r.out;
  EXPECT_EQ(read_json(temp_path("ps.json"))["seed"], 4);
  r = test::run_nullspace("plan '" + scene + "' --planner rrtconnect --seed 5 -o '" + temp_path("ps.json") +
                          "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("found by rrtconnect"), std::string::npos) << r.out;
  EXPECT_EQ(read_json(temp_path("ps.json"))["seed"], 5);
  std::ofstream(scene) << yaml << "plan: {planer: prm}\n";
  r = test::run_nullspace("plan '" + scene + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_EQ(r.err.rfind("error: " + scene + ":", 0), 0u) << r.err;
  EXPECT_NE(r.err.find("planer"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  std::ofstream(scene) << yaml << "plan: {planner: astar}\n";
  r = test::run_nullspace("plan '" + scene + "'");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.err.find("unknown planner 'astar'"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace nullspace
