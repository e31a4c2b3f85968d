// The lecture's examples end to end (docs/examples.md, "The lecture's examples"): each shipped
// world/scenes/lecture_*.yaml scene run by `nullspace run`, its expected outcome asserted from
// metrics.json.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string scene_file(const std::string& name) {
  return test::source_path("world/scenes/" + name + ".yaml");
}

/// A copy of a shipped scene with its URDF path made absolute and every `from` replaced by
/// `to`; returns its path.
std::string variant(const std::string& name, const std::string& file,
                    const std::vector<std::pair<std::string, std::string>>& replacements) {
  std::ifstream in(scene_file(name));
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string rel = "../../models/urdf/";
  s.replace(s.find(rel), rel.size(), test::source_path("models/urdf/"));
  for (const auto& [from, to] : replacements) {
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
  }
  const std::string path = testing::TempDir() + "/" + file;
  std::ofstream(path) << s;
  return path;
}

std::string run_dir(const std::string& scene_path, const std::string& args) {
  return testing::TempDir() + "/lecture-" + std::to_string(std::hash<std::string>{}(scene_path + "|" + args));
}

/// `nullspace run SCENE ARGS -o DIR`; checks the exit status (unless negative), returns metrics.json.
nlohmann::json run(const std::string& scene_path, const std::string& args, int expected_status) {
  const std::string dir = run_dir(scene_path, args);
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("run '" + scene_path + "' " + args + " -o '" + dir + "'");
  if (expected_status >= 0) {
    EXPECT_EQ(r.status, expected_status) << args << "\n" << r.out << r.err;
  }
  std::ifstream in(dir + "/metrics.json");
  EXPECT_TRUE(in.good()) << "no metrics.json in " << dir << "\n" << r.err;
  return in.good() ? nlohmann::json::parse(in) : nlohmann::json::object();
}

/// The joints of the last row of that run's timeseries.csv (columns q_<joint>, in joint order
/// after the time).
Eigen::VectorXd final_joints(const std::string& scene_path, const std::string& args, int dof) {
  std::ifstream in(run_dir(scene_path, args) + "/timeseries.csv");
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  std::stringstream v(last);
  std::string field;
  std::getline(v, field, ',');  // t
  Eigen::VectorXd q(dof);
  for (int i = 0; i < dof && std::getline(v, field, ','); ++i) q[i] = std::stod(field);
  return q;
}

double num(const nlohmann::json& m, const char* key) {
  EXPECT_TRUE(m.contains(key) && m[key].is_number()) << key << " in " << m.dump();
  return m.contains(key) && m[key].is_number() ? m[key].get<double>() : 0.0;
}

double com_shift_xy(const nlohmann::json& m) {
  const auto& a = m["start_com_m"];
  const auto& b = m["final_com_m"];
  return std::hypot(b[0].get<double>() - a[0].get<double>(), b[1].get<double>() - a[1].get<double>());
}

const nlohmann::json& task(const nlohmann::json& m, const std::string& kind) {
  static const nlohmann::json none = nlohmann::json::object();
  if (!m.contains("tasks")) return none;
  for (const auto& t : m["tasks"]) {
    if (t["kind"] == kind) return t;
  }
  return none;
}

// Planar 4R point to point, manipulability in the null space: the goal is reached at both
// levels, and the final manipulability is higher with the objective than without it.
TEST(Lecture, Planar4rManipulabilityKinematicAndDynamic) {
  const std::string with = scene_file("lecture_planar4r_manipulability");
  const std::string without = variant("lecture_planar4r_manipulability", "planar4r-no-objective.yaml",
                                      {{"manipulability_weight: 1", "manipulability_weight: 0"}});
  for (const std::string controller : {"kinematic", "dynamic"}) {
    SCOPED_TRACE(controller);
    const auto a = run(with, "--controller " + controller, 0);
    const auto b = run(without, "--controller " + controller, 0);
    for (const auto* m : {&a, &b}) {
      EXPECT_TRUE((*m)["success"].get<bool>());
      EXPECT_LE(num(*m, "final_position_error_m"), 0.005);
    }
    const double w_with = num(a, "final_manipulability"), w_without = num(b, "final_manipulability");
    EXPECT_GT(w_with, num(a, "start_manipulability") * 1.3)
        << "the objective raises it well above the start's";
    EXPECT_GT(w_with, w_without + 0.2);
  }
}

// The LWR ring on a circular hoop whose tangent turns by 99°: with the task frame travelling
// along the arc (control.task_frame: path) the five controlled components reach the goal in the
// hoop's frame and the null space has the free rotation about the tangent. With the same five
// components taken in the world's axes the run also "succeeds", by its own measure, but the
// ring ends turned about the hoop's radial axis, a component that matters (it would jam the ring):
// measured here from the final joints, in the hoop's frame at the goal built independently.
// With all six controlled nothing is free.
TEST(Lecture, LwrHoopTaskFrameTravelsWithTheTangent) {
  const std::string path_scene = scene_file("lecture_lwr_hoop");
  const auto m = run(path_scene, "", 0);
  EXPECT_TRUE(m["success"].get<bool>());
  EXPECT_FALSE(m["collided"].get<bool>());
  EXPECT_LE(num(m, "final_position_error_m"), 0.005);
  EXPECT_LE(num(m, "final_orientation_error_rad"), 0.02);
  ASSERT_TRUE(m["free_axes_change"].is_object()) << m.dump();
  EXPECT_EQ(m["free_axes_change"]["axes"], "ry");

  const std::string world_scene = variant("lecture_lwr_hoop", "hoop-world-frame.yaml",
                                          {{"\n  task_frame: path\n", "\n  task_frame: world\n"}});
  const auto w = run(world_scene, "", 0);
  EXPECT_TRUE(w["success"].get<bool>()) << "judged in its own (world) axes";

  // The hoop's frame at the goal: x radial from the hoop's axis (centre (0.758, 0), vertical),
  // y the tangent the ring travels along (clockwise seen from above), z up.
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  const Eigen::Vector3d goal(0.5578, 0.2359, 0.3535), centre(0.758, 0.0, 0.3535);
  const Eigen::Vector3d x = (goal - centre).normalized();
  const Eigen::Vector3d y = -Eigen::Vector3d::UnitZ().cross(x);
  Eigen::Matrix3d R_WT;
  R_WT << x, y, x.cross(y);
  const Eigen::Matrix3d R_goal =
      Transform::from_xyz_rpy(Eigen::Vector3d::Zero(), Eigen::Vector3d(3.14159265, 0.0, 1.00742)).R;
  auto controlled_rotation_error = [&](const std::string& scene_path) {
    RobotData data(model);
    forward_kinematics(model, data, final_joints(scene_path, "", model.dof()));
    const Eigen::Vector3d e =
        R_WT.transpose() * rotation_error(R_goal, frame_pose(model, data, model.default_tip_frame()).R);
    return std::hypot(e.x(), e.z());  // rx and rz of the hoop's frame
  };
  const double along = controlled_rotation_error(path_scene), world = controlled_rotation_error(world_scene);
  std::printf(
      "hoop: rx, rz error in the hoop's frame at the goal: %.2e rad (path frame), %.2e rad (world frame)\n",
      along, world);
  EXPECT_LT(along, 1e-3);
  EXPECT_GT(world, 0.03) << "the world's axes stop matching the hoop";

  const auto all = run(variant("lecture_lwr_hoop", "hoop-six-axes.yaml",
                               {{"axes: [x, y, z, rx, rz]", "axes: [x, y, z, rx, ry, rz]"}}),
                       "", 0);
  EXPECT_TRUE(all["free_axes_change"].is_null());
  EXPECT_LE(num(all, "final_orientation_error_rad"), 0.02);  // ry held too
}

// Obstacle versus tracking priority: tracking first keeps the line (smallest tracking error)
// and passes closest; obstacle first leaves the line for the most clearance; blended between
// in clearance (with α = 1 it is the uncompensated successive scheme: its tracking error is
// above tracking first's, not below obstacle first's; docs/examples.md).
TEST(Lecture, PriorityTrackingFirstObstacleFirstBlended) {
  const std::string s = scene_file("lecture_priority");
  const auto lower = run(s, "--priority lower", 0);
  const auto higher = run(s, "--priority higher", 0);
  const auto blended = run(s, "--priority blended", 0);
  for (const auto* m : {&lower, &higher, &blended}) {
    EXPECT_FALSE((*m)["collided"].get<bool>());
    EXPECT_FALSE((*m)["protective_stop"].get<bool>());
  }
  const double e_low = num(lower, "tracking_error_rms_m"), e_high = num(higher, "tracking_error_rms_m"),
               e_blend = num(blended, "tracking_error_rms_m");
  const double c_low = num(lower, "min_clearance_m"), c_high = num(higher, "min_clearance_m"),
               c_blend = num(blended, "min_clearance_m");
  EXPECT_LT(e_low, e_blend);
  EXPECT_LT(e_low, e_high);
  EXPECT_LT(c_low, c_blend);
  EXPECT_LT(c_blend, c_high);
  EXPECT_LT(e_low, 0.01);  // tracking first: the tip stays on its line
  EXPECT_GT(c_low, 0.01);  // ... above the safety distance
}

// Stability and tracking on the dual-arm tree robot: with the COM task first, the tip reaches
// its goal and the COM stays at its target; without it, the lean moves the COM.
TEST(Lecture, DualArmComHeldWhileTheTipTracks) {
  const auto m = run(scene_file("lecture_dual_arm_com"), "", 0);
  EXPECT_TRUE(m["success"].get<bool>());
  EXPECT_LE(num(m, "final_position_error_m"), 0.01);
  const auto& com = task(m, "com");
  ASSERT_TRUE(com.contains("max_error_m")) << m.dump();
  EXPECT_LT(com["max_error_m"].get<double>(), 0.01);
  EXPECT_TRUE(com["reached"].get<bool>());
  EXPECT_LT(com_shift_xy(m), 0.01);

  const auto free =
      run(variant("lecture_dual_arm_com", "dual-arm-no-com.yaml",
                  {{"  tracking_priority: 1\n", ""},
                   {"  tasks:\n    - {kind: com, axes: [x, y], priority: 0, gain: 5, tolerance: 0.01}", ""}}),
          "", 0);
  EXPECT_FALSE(free.contains("tasks"));
  EXPECT_GT(com_shift_xy(free), 2.0 * com_shift_xy(m) + 0.01);
}

// Stability against tracking when they conflict (a goal farther than the hand reaches with the
// COM held): stability first holds the COM and leaves the hand short; tracking first gets the
// hand closer and gives the COM away; the extended-priority DLS lies in between on both.
TEST(Lecture, DualArmComPriorityDecidesTheConflict) {
  const std::string far = "pose: {xyz: [1.1, 0.25, 1.1]}";
  const std::string limit = "  max_speed: 0.2\n  time_limit: 10\n";
  auto scene = [&](const std::string& file, const std::string& com_priority, const std::string& scheme) {
    return variant("lecture_dual_arm_com", file,
                   {{"pose: {xyz: [0.9, 0.25, 1.1]}", far},
                    {"  max_speed: 0.2\n", limit + (scheme.empty() ? "" : "  scheme: " + scheme + "\n")},
                    {"priority: 0, gain: 5", "priority: " + com_priority + ", gain: 5"}});
  };
  const auto stability = run(scene("com-first.yaml", "0", ""), "", 3);
  const auto tracking = run(scene("tracking-first.yaml", "2", ""), "", 3);
  const auto epdls = run(scene("com-epdls.yaml", "0", "extended-priority-dls"), "", 3);
  auto com_error = [](const nlohmann::json& m) { return task(m, "com").value("final_error_m", -1.0); };
  EXPECT_LT(com_error(stability), 1e-3);
  EXPECT_LT(com_error(stability), com_error(epdls));
  EXPECT_LT(com_error(epdls), com_error(tracking));
  EXPECT_GT(com_error(tracking), 0.01);
  const double e_s = num(stability, "final_position_error_m"), e_t = num(tracking, "final_position_error_m"),
               e_e = num(epdls, "final_position_error_m");
  EXPECT_LT(e_t, e_e);
  EXPECT_LT(e_e, e_s);
}

// Multi-arm: the two targets cannot both be reached; neither is, the errors stay bounded and
// the COM task (highest priority) holds.
// Stability and obstacle avoidance: a ball comes at the right forearm (without avoidance the
// arm stops protectively 10 mm from it). Stability first (COM task 0, avoidance 1): the COM does
// not move while the arm gets out of the way within what the COM task leaves. Obstacle first
// (avoidance 0, COM 1): the arm yields the same way and the COM gives, by millimetres. Both keep
// clear of the ball, and the hand, last, returns to its place once the ball has gone.
TEST(Lecture, DualArmStabilityAndObstaclePriorities) {
  const std::string s = scene_file("lecture_dual_arm_com_obstacle");
  const auto none = run(s, "--avoidance none", 3);
  EXPECT_TRUE(none["protective_stop"].get<bool>()) << "the ball must threaten the arm";
  const auto stability = run(s, "", 0);
  const auto obstacle = run(variant("lecture_dual_arm_com_obstacle", "dual-arm-obstacle-first.yaml",
                                    {{"priority: 0, gain: 5", "priority: 1, gain: 5"},
                                     {"avoidance_priority: 1", "avoidance_priority: 0"}}),
                            "", 0);
  for (const auto* m : {&stability, &obstacle}) {
    EXPECT_TRUE((*m)["success"].get<bool>()) << m->dump();
    EXPECT_FALSE((*m)["collided"].get<bool>());
    EXPECT_FALSE((*m)["protective_stop"].get<bool>());
    EXPECT_GT(num(*m, "min_clearance_m"), 0.04);
  }
  EXPECT_EQ(stability["priority"]["avoidance"], 1);
  EXPECT_EQ(obstacle["priority"]["avoidance"], 0);
  const double held = task(stability, "com")["max_error_m"].get<double>();
  const double gave = task(obstacle, "com")["max_error_m"].get<double>();
  std::printf("stability and obstacle: COM max error %.2e m (stability first), %.2e m (obstacle first)\n",
              held, gave);
  EXPECT_LT(held, 1e-4) << "stability first: the COM holds";
  EXPECT_GT(gave, 1e-3) << "obstacle first: the COM gives way";
}

TEST(Lecture, MultiArmBothTargetsOutOfReachStabilityKept) {
  const auto m = run(scene_file("lecture_multi_arm"), "", 3);
  EXPECT_FALSE(m["success"].get<bool>());
  EXPECT_EQ(m["end_reason"], "time limit");
  EXPECT_FALSE(m["protective_stop"].get<bool>());
  const double left = num(m, "final_position_error_m");
  const auto& right = task(m, "pose");
  ASSERT_TRUE(right.contains("final_position_error_m")) << m.dump();
  const double r = right["final_position_error_m"].get<double>();
  EXPECT_GT(left, 0.02);
  EXPECT_GT(r, 0.02);
  EXPECT_FALSE(right["reached"].get<bool>());
  EXPECT_LT(left, 0.3);
  EXPECT_LT(r, 0.3);
  const auto& com = task(m, "com");
  ASSERT_TRUE(com.contains("max_error_m")) << m.dump();
  EXPECT_LT(com["max_error_m"].get<double>(), 0.01);
  EXPECT_EQ(m["joint_limit_violations"].get<int>(), 0);
}

// LWR avoidance with virtual forces at the dynamic level: no collision, clearance above the
// safety distance, goal reached.
TEST(Lecture, LwrVirtualForcesAvoidTheBall) {
  const std::string s = scene_file("lecture_lwr_virtual_forces");
  const auto m = run(s, "", 0);
  EXPECT_EQ(m["controller"], "dynamic");
  EXPECT_EQ(m["avoidance"], "virtual-force");
  EXPECT_TRUE(m["success"].get<bool>());
  EXPECT_FALSE(m["collided"].get<bool>());
  EXPECT_GT(num(m, "min_clearance_m"), 0.01);  // the safety distance
  EXPECT_LE(num(m, "final_position_error_m"), 0.005);
  // Without avoidance the arm comes closer to the ball (or hits it).
  const auto blind = run(s, "--avoidance none", -1);
  EXPECT_LT(num(blind, "min_clearance_m"), num(m, "min_clearance_m"));
}

// Bad control.tasks entries are refused with file, line and column, nothing written.
TEST(Lecture, BadExtraTasksAreOneLineAndExit2) {
  struct Case {
    std::vector<std::pair<std::string, std::string>> edit;
    std::string args, message;
  };
  const std::string com = "    - {kind: com, axes: [x, y], priority: 0, tolerance: 0.01}";
  const std::vector<Case> cases = {
      {{{com, "    - {kind: comm, axes: [x, y]}"}}, "", "unknown task kind 'comm'"},
      {{{com, "    - {kind: com, axes: [x, w]}"}}, "", "unknown axis 'w'"},
      {{{com, "    - {kind: com, axes: [x, y], priority: 0.5}"}}, "", "priority"},
      {{{com, "    - {kind: com, axes: [x, y], gian: 3}"}}, "", "gian"},
      {{{"tip: right_tip", "tip: right_hnd"}}, "", "unknown link 'right_hnd'"},
      {{{"tip: right_tip", "tip: left_tip"}}, "", "the goal's own tip"},
      {{}, "--controller dynamic", "kinematic controller"},
      {{}, "--strategy global", "local or hybrid"},
      {{{"  tasks:", "  avoidance_priority: 1.5\n  tasks:"}}, "", "control.avoidance_priority"},
  };
  int k = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(c.message);
    const std::string path =
        variant("lecture_multi_arm", "bad-tasks-" + std::to_string(k++) + ".yaml", c.edit);
    const std::string dir = testing::TempDir() + "/lecture-bad";
    std::filesystem::remove_all(dir);
    const auto r = test::run_nullspace("run '" + path + "' " + c.args + " -o '" + dir + "'");
    EXPECT_EQ(r.status, 2) << r.err;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(".yaml:"), std::string::npos) << "file:line:col: " << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir));
  }
}

}  // namespace
}  // namespace nullspace
