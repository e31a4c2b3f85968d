// Every bad-scene case of docs/scenes.md ("What a bad scene gets") through the binary: `nullspace check` (and
// `map`) print exactly one line "error: FILE:LINE:COL: ..." naming the offending node, write nothing to
// standard output, and exit with status 2.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

// A valid scene; every case below changes one thing.
const char* kBase = R"(robot:
  urdf: @PANDA@
  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]
goal:
  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]
world:
  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}
  obstacles:
    - {name: board, shape: box, size: [0.4, 0.8, 0.02], pose: {xyz: [-0.8, 0.8, 0.2]}}
)";

struct Case {
  const char* name;
  const char* from;     // text of kBase to replace ("" = replace everything)
  const char* to;       // replacement
  const char* token;    // a unique piece of the resulting text where the error is reported
  const char* message;  // expected part of the message
};

// clang-format off
const Case kCases[] = {
  {"yaml_syntax", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8", nullptr, "YAML syntax error"},
  {"empty_file", "", "", nullptr, "the scene is empty"},
  {"not_a_map", "", "- just\n- a list\n", "- just", "expected a map with keys name, robot, goal, world"},
  {"missing_robot", "robot:\n  urdf: @PANDA@\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n", "", "goal:", "missing required key 'robot'"},
  {"missing_goal", "goal:\n  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]\n", "", "robot:", "missing required key 'goal'"},
  {"missing_world", "world:\n  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n  obstacles:\n    - {name: board, shape: box, size: [0.4, 0.8, 0.02], pose: {xyz: [-0.8, 0.8, 0.2]}}\n", "", "robot:", "missing required key 'world'"},
  {"unknown_top_key", "robot:\n", "nmae: typo\nrobot:\n", "nmae", "unknown key 'nmae' (expected one of: name, robot, goal, world"},
  {"missing_urdf", "  urdf: @PANDA@\n", "", "start:", "robot: missing required key 'urdf'"},
  {"missing_start", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n", "", "urdf:", "robot: missing required key 'start'"},
  {"unknown_robot_key", "  start:", "  strat: [0]\n  start:", "strat", "robot: unknown key 'strat' (expected one of: urdf, base, tip, tool, start, srdf, packages, meshes, missing_meshes, sphere_budget, convex_parts)"},
  {"urdf_missing", "  urdf: @PANDA@", "  urdf: nowhere/robot.urdf", "nowhere/robot.urdf", "robot.urdf: cannot read 'nowhere/robot.urdf'"},
  {"urdf_bad", "  urdf: @PANDA@", "  urdf: bad.urdf", "bad.urdf", "robot.urdf: "},
  {"unknown_tip", "  start:", "  tip: hand_link\n  start:", "hand_link", "robot.tip: no link named 'hand_link'"},
  {"tip_required", "robot:\n  urdf: @PANDA@\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]", "robot:\n  urdf: @DUAL@\n  start: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0]", "urdf: @DUAL@", "'tip' is required"},
  {"start_wrong_size", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]", "  start: [0, 0.1]", "[0, 0.1]", "robot.start: 2 values, expected 7"},
  {"start_not_a_number", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]", "  start: [0, -0.3, abc, -2.2, 0, 2.0, 0.8]", "abc", "robot.start[2] (joint 'panda_joint3'): expected a number, got 'abc'"},
  {"start_scalar", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]", "  start: 5", "5\n", "robot.start: expected a sequence of 7 numbers"},
  {"start_outside_limits", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]", "  start: [0, -0.3, 0, 0.5, 0, 2.0, 0.8]", "0.5, 0, 2.0", "robot.start[3] (joint 'panda_joint4') = 0.5 is outside the limits ["},
  {"start_infinite", "  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]", "  start: [0, -0.3, 0, -2.2, .inf, 2.0, 0.8]", ".inf", "robot.start[4] (joint 'panda_joint5'): expected a finite number"},
  {"goal_outside_limits", "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]", "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 9.5]", "9.5", "goal.joints[6] (joint 'panda_joint7') = 9.5 is outside the limits ["},
  {"goal_joints_wrong_size", "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]", "  joints: [0.5, -0.5, 0, -2.0]", "[0.5, -0.5, 0, -2.0]", "goal.joints: 4 values, expected 7"},
  {"goal_both", "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]", "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]\n  pose: {xyz: [0.5, 0, 0.5]}", "joints: [0.5", "goal: has both 'joints' and 'pose'"},
  {"goal_neither", "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]", "  axes: [x, y, z]", "axes:", "goal: has neither 'joints' nor 'pose'"},
  {"unknown_goal_key", "  joints:", "  tolerence: {position: 0.01}\n  joints:", "tolerence", "goal: unknown key 'tolerence' (expected one of: joints, pose, axes, tolerance)"},
  {"unknown_axis", "  joints:", "  axes: [x, y, q]\n  joints:", "q]", "goal.axes[2]: unknown axis 'q'"},
  {"repeated_axis", "  joints:", "  axes: [x, y, x]\n  joints:", "x]", "axis 'x' given twice"},
  {"negative_tolerance", "  joints:", "  tolerance: {position: -0.1}\n  joints:", "-0.1", "goal.tolerance.position: must be positive"},
  {"goal_pose_xyz_two", "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]", "  pose: {xyz: [0.5, 0.2], rpy: [3.14, 0, 0]}", "[0.5, 0.2]", "goal.pose.xyz: 2 values, expected 3"},
  {"base_xyz_two", "  start:", "  base: {xyz: [1, 2]}\n  start:", "[1, 2]", "robot.base.xyz: 2 values, expected 3"},
  {"obstacle_xyz_two", "[-0.8, 0.8, 0.2]", "[-0.8, 0.8]", "[-0.8, 0.8]", "obstacle 'board': pose.xyz: 2 values, expected 3"},
  {"unknown_obstacle_key", "    - {name: board", "    - {name: ball, shape: sphere, radious: 0.1}\n    - {name: board", "radious", "obstacle 'ball': unknown key 'radious' (expected one of: name, shape, radius, pose, known, motion)"},
  {"key_of_other_shape", "    - {name: board", "    - {name: ball, shape: sphere, radius: 0.1, size: [1, 1, 1]}\n    - {name: board", "size: [1, 1, 1]", "obstacle 'ball': unknown key 'size'"},
  {"negative_radius", "    - {name: board", "    - {name: ball, shape: sphere, radius: -0.1}\n    - {name: board", "-0.1", "obstacle 'ball': radius: must be positive, got -0.1"},
  {"nan_radius", "    - {name: board", "    - {name: post, shape: cylinder, radius: .nan, length: 1}\n    - {name: board", ".nan", "obstacle 'post': radius: expected a finite number"},
  {"negative_length", "    - {name: board", "    - {name: rail, shape: capsule, radius: 0.1, length: -0.75}\n    - {name: board", "-0.75", "obstacle 'rail': length: must not be negative"},
  {"infinite_size", "size: [0.4, 0.8, 0.02]", "size: [.inf, 0.8, 0.02]", ".inf", "obstacle 'board': size[0]: expected a finite number"},
  {"zero_size", "size: [0.4, 0.8, 0.02]", "size: [0.4, 0, 0.02]", "0, 0.02", "obstacle 'board': size[1] must be positive"},
  {"size_two_numbers", "size: [0.4, 0.8, 0.02]", "size: [0.4, 0.8]", "[0.4, 0.8]", "obstacle 'board': size: 2 values, expected 3"},
  {"radius_not_a_number", "    - {name: board", "    - {name: ball, shape: sphere, radius: big}\n    - {name: board", "big", "obstacle 'ball': radius: expected a number, got 'big'"},
  {"known_not_bool", "    - {name: board", "    - {name: ball, shape: sphere, radius: 0.1, known: maybe}\n    - {name: board", "maybe", "obstacle 'ball': known: expected true or false"},
  {"duplicate_name", "    - {name: board", "    - {name: board, shape: sphere, radius: 0.1, pose: {xyz: [-0.8, -0.8, 0.2]}}\n    - {name: board", "board, shape: box", "obstacle 'board': duplicate obstacle name"},
  {"name_not_utf8", "    - {name: board", "    - {name: b\xff" "ard", "\xff", "byte 0xff is not UTF-8 text (expected a UTF-8 YAML file)"},
  {"missing_name", "    - {name: board", "    - {shape: sphere, radius: 0.1}\n    - {name: board", "{shape: sphere", "world.obstacles[0]: missing required key 'name'"},
  {"missing_shape", "    - {name: board", "    - {name: ball, radius: 0.1}\n    - {name: board", "{name: ball", "obstacle 'ball': missing required key 'shape'"},
  {"unknown_shape", "    - {name: board", "    - {name: ball, shape: cube, size: [1, 1, 1]}\n    - {name: board", "cube", "obstacle 'ball': unknown shape 'cube'"},
  {"missing_size", "    - {name: board", "    - {name: crate, shape: box}\n    - {name: board", "{name: crate", "obstacle 'crate': missing required key 'size'"},
  {"missing_octomap_file", "    - {name: board", "    - {name: room, shape: octomap, file: maps/room.bt}\n    - {name: board", "maps/room.bt", "obstacle 'room': cannot read 'maps/room.bt'"},
  {"bad_octomap_file", "    - {name: board", "    - {name: room, shape: octomap, file: garbage.bt}\n    - {name: board", "garbage.bt", "obstacle 'room': "},
  {"missing_point_file", "    - {name: board", "    - {name: pile, shape: points, file: clouds/pile.xyz}\n    - {name: board", "clouds/pile.xyz", "obstacle 'pile': cannot read 'clouds/pile.xyz'"},
  {"bad_point_file", "    - {name: board", "    - {name: pile, shape: points, file: bad.xyz}\n    - {name: board", "bad.xyz", "bad.xyz:2:7: 'oops' is not a finite number"},
  {"obstacles_not_a_list", "  obstacles:\n    - {name: board, shape: box, size: [0.4, 0.8, 0.02], pose: {xyz: [-0.8, 0.8, 0.2]}}", "  obstacles: {board: 1}", "{board: 1}", "world.obstacles: expected a sequence"},
  {"inverted_bounds", "{min: [-1, -1, -0.05], max: [1, 1, 1.5]}", "{min: [1, -1, -0.05], max: [-1, 1, 1.5]}", "{min: [1", "world.bounds: empty or inverted along x"},
  {"empty_bounds", "{min: [-1, -1, -0.05], max: [1, 1, 1.5]}", "{min: [-1, -1, 0.5], max: [1, 1, 0.5]}", "{min: [-1", "world.bounds: empty or inverted along z"},
  {"missing_bounds_max", "{min: [-1, -1, -0.05], max: [1, 1, 1.5]}", "{min: [-1, -1, -0.05]}", "{min: [-1", "world.bounds: missing required key 'max'"},
  {"missing_bounds", "  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n", "", "obstacles:", "world: missing required key 'bounds'"},
  {"negative_resolution", "  obstacles:\n", "  resolution: -0.02\n  obstacles:\n", "-0.02", "world.resolution: must be positive"},
  {"resolution_beyond_bounds", "  obstacles:\n", "  resolution: 1.75\n  obstacles:\n", "1.75", "world.resolution: 1.75 m is larger than the world bounds along z (1.55 m"},
  {"default_resolution_beyond_bounds", "{min: [-1, -1, -0.05], max: [1, 1, 1.5]}", "{min: [-1, -1, 0.5], max: [1, 1, 0.51]}", "{min: [-1", "world.bounds: the default world.resolution of 0.02 m is larger than the world bounds along z"},
  {"non_increasing_motion", "    - {name: board", "    - name: ball\n      shape: sphere\n      radius: 0.05\n      motion:\n        - {t: 2.5, xyz: [-0.8, -0.8, 1]}\n        - {t: 2.0, xyz: [-0.8, 0, 1]}\n    - {name: board", "2.0, xyz", "obstacle 'ball': motion[1]: time 2 does not increase"},
  {"empty_motion", "    - {name: board", "    - {name: ball, shape: sphere, radius: 0.05, motion: []}\n    - {name: board", "[]}", "obstacle 'ball': motion: expected a non-empty sequence"},
  {"unknown_collision_mode", "robot:\n", "collision: fast\nrobot:\n", "fast", "collision: unknown mode 'fast' (expected exact or octomap)"},
  {"unknown_collision_key", "robot:\n", "collision: {mode: exact, margn: 0.01}\nrobot:\n", "margn", "collision: unknown key 'margn'"},
  {"start_in_collision", "  obstacles:\n", "  obstacles:\n    - {name: wall, shape: box, size: [0.1, 1, 1], pose: {xyz: [0, 0, 0.5]}}\n", "[0, -0.3, 0, -2.2", "robot.start: link '"},
  {"start_in_collision_names_obstacle", "  obstacles:\n", "  obstacles:\n    - {name: wall, shape: box, size: [0.1, 1, 1], pose: {xyz: [0, 0, 0.5]}}\n", "[0, -0.3, 0, -2.2", "is in collision with obstacle 'wall'"},
  {"goal_in_collision", "  obstacles:\n", "  obstacles:\n    - {name: slab, shape: box, size: [0.3, 0.3, 0.3], pose: {xyz: [0.45, 0.25, 0.7]}}\n", "[0.5, -0.5, 0, -2.0", "is in collision with obstacle 'slab'"},
  {"start_in_collision_with_points", "  obstacles:\n", "  obstacles:\n    - {name: cloud, shape: points, file: cloud.xyz, pose: {xyz: [0, 0, 0.25]}}\n", "[0, -0.3, 0, -2.2", "is in collision with obstacle 'cloud'"},
};
// clang-format on

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.name;
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size())) {
    s.replace(at, from.size(), to);
  }
  return s;
}

class CheckErrorsTest : public ::testing::TestWithParam<Case> {
 protected:
  static void SetUpTestSuite() {
    char tmpl[] = "/tmp/nullspace_check_errorsXXXXXX";
    dir_ = mkdtemp(tmpl);
    std::ofstream(dir_ + "/bad.urdf")
        << "<robot name=\"bad\">\n  <link name=\"a\"/>\n  <joint name=\"j\" type=\"hinge\">\n"
           "  </joint>\n</robot>\n";
    std::ofstream(dir_ + "/garbage.bt") << "this is not an octree\n";
    std::ofstream(dir_ + "/bad.xyz") << "0 0 0\n0 0.1 oops\n";
    std::ofstream(dir_ + "/cloud.xyz") << "0 0 0\n0.02 0 0\n0 0.02 0\n";
  }
  static void TearDownTestSuite() { std::system(("rm -rf '" + dir_ + "'").c_str()); }
  static std::string dir_;
};
std::string CheckErrorsTest::dir_;

TEST_P(CheckErrorsTest, OneLineWithPositionAndExitTwo) {
  const Case& c = GetParam();
  std::string text = std::string(c.from).empty() ? std::string(c.to) : std::string(kBase);
  if (!std::string(c.from).empty()) {
    ASSERT_NE(text.find(c.from), std::string::npos) << "case does not apply to the base scene";
    text = replace_all(text, c.from, c.to);
  }
  text = replace_all(text, "@PANDA@", test::source_path("models/urdf/panda.urdf"));
  text = replace_all(text, "@DUAL@", test::source_path("models/urdf/dual_arm.urdf"));
  const std::string path = dir_ + "/" + c.name + ".yaml";
  std::ofstream(path) << text;

  std::string where = path + ":";
  if (c.token != nullptr) {
    std::string token = replace_all(c.token, "@DUAL@", test::source_path("models/urdf/dual_arm.urdf"));
    const std::size_t at = text.find(token);
    ASSERT_NE(at, std::string::npos) << "token '" << token << "' not in the scene";
    ASSERT_EQ(text.find(token, at + 1), std::string::npos) << "token '" << token << "' is not unique";
    const std::size_t line_start = text.rfind('\n', at == 0 ? 0 : at - 1);
    const int line =
        1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
    const int col =
        static_cast<int>(at - (line_start == std::string::npos || at == 0 ? 0 : line_start + 1)) + 1;
    where += std::to_string(line) + ":" + std::to_string(col) + ": ";
  }
  for (const char* command : {"check", "map"}) {
    SCOPED_TRACE(command);
    const std::string out_map = dir_ + "/" + c.name + ".bt";
    const std::string args = std::string(command) + " '" + path + "'" +
                             (std::string(command) == "map" ? " -o '" + out_map + "'" : std::string());
    const auto r = test::run_nullspace(args);
    EXPECT_EQ(r.status, 2) << r.out << r.err;
    EXPECT_EQ(r.out, "");
    ASSERT_FALSE(r.err.empty());
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_EQ(r.err.rfind("error: " + where, 0), 0u)
        << "expected a line starting with 'error: " << where << "', got " << r.err;
    if (c.token == nullptr) {
      // Still a position: FILE:LINE:COL.
      const std::string rest = r.err.substr(std::string("error: ").size() + path.size());
      EXPECT_TRUE(rest.size() > 4 && rest[0] == ':' && std::isdigit(static_cast<unsigned char>(rest[1])))
          << r.err;
    }
    EXPECT_NE(r.err.find(c.message), std::string::npos) << "expected '" << c.message << "' in " << r.err;
    EXPECT_FALSE(std::ifstream(out_map).good()) << "map wrote a file for an invalid scene";
  }
}

INSTANTIATE_TEST_SUITE_P(SceneFormat, CheckErrorsTest, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& p) { return std::string(p.param.name); });

TEST(CheckErrors, BaseSceneIsValid) {
  char tmpl[] = "/tmp/nullspace_check_baseXXXXXX";
  const std::string dir = mkdtemp(tmpl);
  const std::string path = dir + "/base.yaml";
  std::ofstream(path) << replace_all(kBase, "@PANDA@", test::source_path("models/urdf/panda.urdf"));
  const auto r = test::run_nullspace("check '" + path + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("valid"), std::string::npos);
  std::system(("rm -rf '" + dir + "'").c_str());
}

TEST(CheckScenes, EveryShippedSceneIsValid) {
  int count = 0;
  for (const auto& e : std::filesystem::directory_iterator(test::source_path("world/scenes"))) {
    if (e.path().extension() != ".yaml") continue;
    ++count;
    const auto r = test::run_nullspace("check '" + e.path().string() + "'");
    EXPECT_EQ(r.status, 0) << e.path() << ": " << r.err;
    EXPECT_NE(r.out.find(": valid"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("start: valid, clearance"), std::string::npos) << r.out;
  }
  EXPECT_GE(count, 4);
}

TEST(CheckScenes, SummaryCountsObstaclesAndModes) {
  const std::string scene = test::source_path("world/scenes/panda_table.yaml");
  const auto r = test::run_nullspace("check '" + scene + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("7 DOF"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("obstacles: 4 (3 known, 1 unknown, 1 moving)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("collision: exact (2 known primitives exact, 1 voxel obstacles"), std::string::npos)
      << r.out;
  const auto o = test::run_nullspace("check --collision octomap '" + scene + "'");
  ASSERT_EQ(o.status, 0) << o.err;
  EXPECT_NE(o.out.find("collision: octomap (all 3 known obstacles as voxels"), std::string::npos) << o.out;
  const auto bad = test::run_nullspace("check --collision fast '" + scene + "'");
  EXPECT_EQ(bad.status, 2);
  EXPECT_EQ(bad.err.rfind("error: ", 0), 0u) << bad.err;
}

}  // namespace
}  // namespace nullspace
