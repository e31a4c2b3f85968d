// The command line's exit-status contract (docs/commands.md): 0 ok; 2 bad input, with exactly
// one line on standard error starting with `error:` and nothing written (no output files, no
// summary first); 3 no plan or a failed run. Every command, through the binary.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;

std::string quoted(const std::string& s) {
  return "'" + s + "'";
}

/// A Panda scene (absolute URDF path) with the given goal and world lines.
std::string panda_scene(const std::string& goal, const std::string& extra = "",
                        const std::string& world = "  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n") {
  return "robot:\n  urdf: " + test::source_path("models/urdf/panda.urdf") +
         "\n  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]\n"
         "goal:\n" +
         goal + "world:\n" + world +
         "  obstacles:\n"
         "    - {name: board, shape: box, size: [0.4, 0.8, 0.02], pose: {xyz: [-0.8, 0.8, 0.2]}}\n" +
         extra;
}
const char* kJointGoal = "  joints: [0.5, -0.5, 0, -2.0, 0, 1.6, 0.785]\n";

/// Status 2, one line starting with "error: " that contains every fragment, nothing on standard
/// output. Returns the line.
std::string expect_bad_input(const test::CommandResult& r, const std::vector<std::string>& fragments,
                             const std::string& what) {
  EXPECT_EQ(r.status, 2) << what << "\n" << r.out << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << what << ": " << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << what << ": one line expected:\n" << r.err;
  EXPECT_EQ(r.out, "") << what;
  for (const auto& f : fragments)
    EXPECT_NE(r.err.find(f), std::string::npos) << what << ": '" << f << "' not in " << r.err;
  return r.err;
}

// (1) A grid beyond the memory bound is refused before anything is allocated, naming the
// resolution's position, the cell count, the estimated bytes and a resolution that would fit
// (before the bound, 0.0025 m crashed the distance transform after 22 s).
TEST(Contract, OversizedVoxelGridIsRefusedQuickly) {
  test::TempDir dir;
  const std::string world =
      "  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n"
      "  resolution: 0.0025\n";
  const std::string scene =
      quoted(dir.write("s.yaml", panda_scene(kJointGoal, "collision: octomap\n", world)));
  const double cells = (2.0 / 0.0025 + 1) * (2.0 / 0.0025 + 1) * (1.55 / 0.0025 + 1);  // about, per axis
  for (const std::string& args : {"check " + scene + " --collision octomap",
                                  "plan " + scene + " --collision octomap -o " + quoted(dir.file("p.json")),
                                  "map " + scene + " -o " + quoted(dir.file("m.bt")),
                                  "run " + scene + " -o " + quoted(dir.file("out")) + " --strategy local"}) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = test::run_nullspace(args);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::string line = expect_bad_input(
        r, {"s.yaml:8:15: world.resolution: 0.0025 m", " voxels, an estimated ", "at least"}, args);
    EXPECT_LT(seconds, 10.0) << args;
    const std::size_t v = line.find(" voxels");
    ASSERT_NE(v, std::string::npos);
    const double reported = std::stod(line.substr(line.rfind(' ', v - 1) + 1));
    EXPECT_NEAR(reported / cells, 1.0, 0.01) << line;
    const std::size_t at = line.find("at least ");
    ASSERT_NE(at, std::string::npos);
    const double suggested = std::stod(line.substr(at + 9));
    EXPECT_GT(suggested, 0.0025) << line;
    EXPECT_LT(suggested, 0.01) << line;
  }
  EXPECT_FALSE(fs::exists(dir.file("out")));
  EXPECT_FALSE(fs::exists(dir.file("m.bt")));
  EXPECT_FALSE(fs::exists(dir.file("p.json")));
}

// (1) Running out of memory is bad input, not a crash: a grid within the bound under a smaller
// address-space limit (before, DynamicEDT3D's destructor crashed after its failed allocation).
TEST(Contract, OutOfMemoryIsOneErrorLine) {
  test::TempDir dir;
  const std::string world =
      "  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n"
      "  resolution: 0.0075\n";  // 15 million cells: about 560 MB with the distance field
  const std::string scene = quoted(dir.write("s.yaml", panda_scene(kJointGoal, "", world)));
  const auto r = test::run_shell("ulimit -v 200000 && '" + std::string(NULLSPACE_BINARY) + "' check " +
                                 scene + " --collision octomap");
  expect_bad_input(r, {"error: out of memory"}, "check under ulimit -v");
}

// (2) A resolution larger than the world along an axis is refused at its position.
TEST(Contract, ResolutionBeyondTheBoundsIsRefused) {
  test::TempDir dir;
  const std::string world =
      "  bounds: {min: [-1, -1, -0.05], max: [1, 1, 1.5]}\n"
      "  resolution: 1.75\n";
  const std::string scene = quoted(dir.write("s.yaml", panda_scene(kJointGoal, "", world)));
  expect_bad_input(test::run_nullspace("check " + scene),
                   {"s.yaml:8:15: world.resolution: 1.75 m", "along z"}, "check");
}

// (3) Every numeric flag of every command: positive and finite where it must be, a whole number
// where it must be; one short line, exit 2, nothing written.
TEST(Contract, NumericFlagsAreValidated) {
  test::TempDir dir;
  const std::string scene = quoted(dir.write("s.yaml", panda_scene(kJointGoal)));
  const std::string out = quoted(dir.file("out"));
  struct Flag {
    std::string command, flag;
    std::vector<std::string> bad;
  };
  const std::vector<Flag> flags = {
      {"plan " + scene + " -o " + dir.file("p.json"), "--time", {"-1", "0", "nan", "inf", "abc"}},
      {"plan " + scene + " -o " + dir.file("p.json"), "--seed", {"-1", "1.5", "4294967296", "x"}},
      {"run " + scene + " -o " + out, "--time-limit", {"-1", "0", "nan", "inf"}},
      {"run " + scene + " -o " + out, "--plan-time", {"-1", "0", "nan"}},
      {"run " + scene + " --controller dynamic -o " + out, "--model-error", {"-1", "0", "inf", "nan"}},
      {"run " + scene + " -o " + out, "--seed", {"-3", "2.5"}},
      {"compare " + scene + " -o " + out, "--jobs", {"0", "-2", "1.5", "many"}},
      {"compare " + scene + " -o " + out, "--seed", {"-1", "x"}},
  };
  for (const Flag& f : flags) {
    for (const std::string& v : f.bad) {
      const std::string what = f.command + " " + f.flag + " " + v;
      const auto r = test::run_nullspace(f.command + " " + f.flag + " " + v);
      const std::string line = expect_bad_input(r, {"error: " + f.flag + ": ", "'" + v + "'"}, what);
      EXPECT_LT(line.size(), 200u) << what << ": " << line;  // no 300-digit bound
      EXPECT_FALSE(fs::exists(dir.file("out"))) << what;
      EXPECT_FALSE(fs::exists(dir.file("p.json"))) << what;
    }
  }
}

// (4) An output location that cannot be written is refused before any work: no summary, no
// simulation, exit 2 (a path under a regular file: tests run as root, so permissions would not do).
TEST(Contract, UnwritableOutputIsRefusedBeforeAnyWork) {
  test::TempDir dir;
  const std::string scene = quoted(dir.write("s.yaml", panda_scene(kJointGoal)));
  const std::string file = dir.write("regular", "not a folder\n");
  const std::string under = file + "/sub";
  const auto run = test::run_nullspace("run " + scene + " --strategy global -o " + quoted(under));
  expect_bad_input(run, {"-o " + under, "cannot write"}, "run");
  const auto plan = test::run_nullspace("plan " + scene + " -o " + quoted(under + "/p.json"));
  expect_bad_input(plan, {"-o " + under + "/p.json", "cannot write"}, "plan");
  const auto compare = test::run_nullspace("compare " + scene + " --strategies global -o " + quoted(under));
  expect_bad_input(compare, {"-o " + under, "cannot write"}, "compare");
  const auto map = test::run_nullspace("map " + scene + " -o " + quoted(under + "/m.bt"));
  expect_bad_input(map, {"-o " + under + "/m.bt", "cannot write"}, "map");
  // A folder given for plan's file.
  const auto plan_dir = test::run_nullspace("plan " + scene + " -o " + quoted(dir.path()));
  expect_bad_input(plan_dir, {"cannot write"}, "plan -o DIR");
  // The probes leave nothing behind.
  EXPECT_EQ(std::distance(fs::directory_iterator(dir.path()), fs::directory_iterator{}), 2);
}

// (5) A path made for another scene (another start) or another robot is refused, naming the
// mismatch; the path from `plan` for this scene is accepted.
TEST(Contract, PathMustFitTheSceneAndRobot) {
  test::TempDir dir;
  const std::string scene = dir.write("s.yaml", panda_scene(kJointGoal));
  const auto planned = test::run_nullspace("plan " + quoted(scene) + " -o " + quoted(dir.file("p.json")));
  ASSERT_EQ(planned.status, 0) << planned.err;
  // The same robot and goal from another start (joint 2 at -0.1 rather than -0.3).
  std::string other_text = panda_scene(kJointGoal);
  const std::string start = "start: [0, -0.3,";
  other_text.replace(other_text.find(start), start.size(), "start: [0, -0.1,");
  const std::string other_scene = dir.write("other.yaml", other_text);
  const auto other = test::run_nullspace("run " + quoted(other_scene) + " --strategy global --path " +
                                         quoted(dir.file("p.json")) + " -o " + quoted(dir.file("o1")));
  expect_bad_input(other, {"points[0].q[1] (joint 'panda_joint2') = -0.3", "robot.start has -0.1"},
                   "other start");
  EXPECT_FALSE(fs::exists(dir.file("o1")));
  // Another robot: the planar arm's four joints.
  const std::string planar =
      dir.write("planar.yaml", "robot:\n  urdf: " + test::source_path("models/urdf/planar4r.urdf") +
                                   "\n  start: [0.5, 0.3, 0.2, 0.1]\ngoal:\n  joints: [0.6, 0.3, 0.2, 0.1]\n"
                                   "world:\n  bounds: {min: [-2.5, -1, -0.5], max: [2.5, 1, 2.5]}\n");
  const auto robot = test::run_nullspace("run " + quoted(planar) + " --strategy hybrid --path " +
                                         quoted(dir.file("p.json")) + " -o " + quoted(dir.file("o2")));
  expect_bad_input(robot, {"7 joint names", "4 actuated joints"}, "other robot");
  EXPECT_FALSE(fs::exists(dir.file("o2")));
  // --path with the local strategy: nothing would track it.
  const auto local = test::run_nullspace("run " + quoted(scene) + " --strategy local --path " +
                                         quoted(dir.file("p.json")) + " -o " + quoted(dir.file("o3")));
  expect_bad_input(local, {"--path", "local"}, "local");
  // A path that is not one: nothing written, not even the nested output folder.
  const std::string junk = dir.write("junk.json", R"({"joint_names": ["a"], "points": []})");
  const auto bad = test::run_nullspace("run " + quoted(scene) + " --strategy global --path " + quoted(junk) +
                                       " -o " + quoted(dir.file("o5/deeper")));
  expect_bad_input(bad, {junk}, "junk path");
  EXPECT_FALSE(fs::exists(dir.file("o5")));
  // This scene's own path is tracked.
  const auto own = test::run_nullspace("run " + quoted(scene) + " --strategy global --path " +
                                       quoted(dir.file("p.json")) + " -o " + quoted(dir.file("o4")));
  EXPECT_EQ(own.status, 0) << own.out << own.err;
  EXPECT_TRUE(fs::exists(dir.file("o4/metrics.json")));
}

// (7) Unknown commands, mistyped flags and no command at all.
TEST(Contract, UnknownCommandsAndFlags) {
  expect_bad_input(
      test::run_nullspace("foo"),
      {"error: unknown command 'foo' (expected one of: inspect, check, map, plan, run, compare, study, view)"}, "foo");
  const std::string scene = quoted(test::source_path("world/scenes/surprise.yaml"));
  expect_bad_input(test::run_nullspace("run " + scene + " --stratgey local"),
                   {"unknown option '--stratgey'", "did you mean --strategy?"}, "--stratgey");
  expect_bad_input(test::run_nullspace("plan " + scene + " --planer prm"),
                   {"unknown option '--planer'", "did you mean --planner?"}, "--planer");
  expect_bad_input(test::run_nullspace("check " + scene + " --zzzzzz"), {"unknown option '--zzzzzz'"},
                   "--zzzzzz");
  const auto none = test::run_nullspace("");
  EXPECT_EQ(none.status, 2);
  EXPECT_NE(none.out.find("Subcommands:"), std::string::npos) << none.out;  // the help
  EXPECT_EQ(none.err, "error: no command given (expected one of: inspect, check, map, plan, run, compare, study, view)\n");
}

// (7b) view: a folder that is not one, a port that cannot be listened on.
TEST(Contract, ViewRefusesWhatItCannotServe) {
  test::TempDir dir;
  expect_bad_input(test::run_nullspace("view " + quoted(dir.file("missing"))), {"missing: not a folder"}, "no folder");
  expect_bad_input(test::run_nullspace("view " + quoted(dir.path()) + " --port 70000"), {"--port"}, "port range");
}

// (8) A folder given as a scene.
TEST(Contract, FolderAsSceneIsNamed) {
  test::TempDir dir;
  for (const char* command : {"check", "plan", "run"}) {
    expect_bad_input(test::run_nullspace(std::string(command) + " " + quoted(dir.path())),
                     {dir.path() + ": is a directory, not a scene file"}, command);
  }
}

// (10) check, plan and run give one verdict: every optional section, and a pose goal's reach.
TEST(Contract, CheckPlanAndRunGiveTheSameVerdict) {
  test::TempDir dir;
  struct Bad {
    std::string name, scene;
    std::vector<std::string> fragments;
  };
  const std::vector<Bad> cases = {
      {"control_typo",
       panda_scene(kJointGoal, "control: {stratgy: local}\n"),
       {"s.yaml:10:11: control: unknown key 'stratgy'"}},
      {"control_value", panda_scene(kJointGoal, "control: {dt: -1}\n"), {"control.dt: must be positive"}},
      {"plan_typo", panda_scene(kJointGoal, "plan: {planer: prm}\n"), {"unknown key 'planer'"}},
      {"sensing_typo",
       panda_scene(kJointGoal, "sensing: {mode: lidar}\n"),
       {"sensing.mode: unknown value 'lidar'"}},
      {"pose_beyond_reach",
       panda_scene("  pose: {xyz: [2.5, 0, 0.5]}\n"),
       {"s.yaml:5:9: goal.pose: [2.5, 0, 0.5] is 2.", "m from the arm's joint 'panda_joint1'",
        "beyond its reach of"}},
  };
  for (const Bad& c : cases) {
    SCOPED_TRACE(c.name);
    const std::string scene = quoted(dir.write(c.name + "/s.yaml", c.scene));
    std::vector<std::string> lines;
    const std::vector<std::string> commands = {
        "check " + scene, "plan " + scene + " -o " + quoted(dir.file("p.json")),
        "run " + scene + " --strategy local -o " + quoted(dir.file("out")),
        "run " + scene + " --strategy global -o " + quoted(dir.file("out")),
        "run " + scene + " --strategy hybrid -o " + quoted(dir.file("out"))};
    for (const std::string& command : commands) {
      const auto t0 = std::chrono::steady_clock::now();
      lines.push_back(expect_bad_input(test::run_nullspace(command), c.fragments, command));
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      EXPECT_LT(seconds, 15.0) << command << ": refused before simulating";
      EXPECT_FALSE(fs::exists(dir.file("out"))) << command;
      EXPECT_FALSE(fs::exists(dir.file("p.json"))) << command;
    }
    for (const auto& l : lines) EXPECT_EQ(l, lines.front()) << "one verdict, one message";
  }
}

// (10) A reachable pose goal is valid for all three, and check reports its IK solutions.
TEST(Contract, ReachablePoseGoalIsValidEverywhere) {
  test::TempDir dir;
  const std::string scene =
      quoted(dir.write("s.yaml", panda_scene("  pose: {xyz: [0.5, -0.3, 0.5], rpy: [3.14159, 0, 0]}\n")));
  const auto check = test::run_nullspace("check " + scene);
  ASSERT_EQ(check.status, 0) << check.err;
  EXPECT_NE(check.out.find("reachable"), std::string::npos) << check.out;
  const auto plan = test::run_nullspace("plan " + scene + " -o " + quoted(dir.file("p.json")));
  EXPECT_EQ(plan.status, 0) << plan.err;
}

// (11) The version of CMake's project().
TEST(Contract, Version) {
  const auto r = test::run_nullspace("--version");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, std::string("nullspace ") + NULLSPACE_EXPECTED_VERSION + "\n");
  EXPECT_EQ(r.err, "");
}

}  // namespace
}  // namespace nullspace
