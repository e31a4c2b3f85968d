// `nullspace run` and `nullspace compare` end to end: the metrics contract of docs/commands.md and the
// expected outcomes of the global-versus-local scenes (docs/examples.md).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string scene(const std::string& name) {
  return std::string("'") + test::source_path("world/scenes/" + name + ".yaml") + "'";
}

nlohmann::json run(const std::string& scene_name, const std::string& args, int expected_status) {
  const std::string dir = testing::TempDir() + "/run-" + scene_name + "-" + std::to_string(std::hash<std::string>{}(args));
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("run " + scene(scene_name) + " " + args + " -o '" + dir + "'");
  EXPECT_EQ(r.status, expected_status) << r.out << r.err;
  std::ifstream in(dir + "/metrics.json");
  EXPECT_TRUE(in.good()) << "no metrics.json in " << dir << "\n" << r.err;
  for (const char* f : {"timeseries.csv", "clearance.svg", "tracking_error.svg", "joints.svg", "top_view.svg",
                        "side_view.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  }
  return in.good() ? nlohmann::json::parse(in) : nlohmann::json::object();
}

void expect_every_contract_key(const nlohmann::json& m) {
  for (const char* key : {"scene", "strategy", "controller", "avoidance", "success", "collided", "contact_steps",
                          "min_clearance_m", "final_position_error_m", "final_orientation_error_rad", "duration_s",
                          "plan_time_s", "path_length_ee_m", "tracking_error_rms_m", "joint_limit_violations",
                          "max_joint_velocity_ratio", "protective_stop", "control_step_us", "wall_time_s",
                          "limited_steps", "saturated_steps", "invalid_input_steps", "max_torque_ratio"}) {
    EXPECT_TRUE(m.contains(key)) << key;
  }
  for (const char* key : {"mean", "p99", "max"}) EXPECT_TRUE(m["control_step_us"].contains(key)) << key;
}

/// `nullspace run` on bad input: status 2, one `error:` line, nothing written.
void expect_refused(const std::string& scene_arg, const std::string& args, const std::string& message) {
  const std::string dir = testing::TempDir() + "/run-bad";
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("run " + scene_arg + " " + args + " -o '" + dir + "'");
  EXPECT_EQ(r.status, 2) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_NE(r.err.find(message), std::string::npos) << args << ": " << r.err;
  EXPECT_TRUE(r.out.empty()) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir)) << "nothing may be written on bad input";
}

TEST(RunCommand, MetricsHaveEveryContractKey) {
  const auto m = run("surprise", "--strategy local", 0);
  expect_every_contract_key(m);
  EXPECT_EQ(m["controller"], "kinematic");
  EXPECT_EQ(m["avoidance"], "exact");  // the kinematic default
  EXPECT_TRUE(m["max_torque_ratio"].is_null());  // velocity mode
  EXPECT_TRUE(m["plan_time_s"].is_null());  // local: no plan
  EXPECT_EQ(m["strategy"], "local");
}

TEST(RunCommand, SurpriseGlobalCollidesHybridAvoids) {
  const auto global = run("surprise", "--strategy global", 3);
  EXPECT_TRUE(global["collided"].get<bool>());
  EXPECT_FALSE(global["success"].get<bool>());
  EXPECT_GT(global["contact_steps"].get<int>(), 0);
  EXPECT_TRUE(global["plan_time_s"].is_number());

  const auto hybrid = run("surprise", "--strategy hybrid --avoidance exact", 0);
  EXPECT_TRUE(hybrid["success"].get<bool>());
  EXPECT_FALSE(hybrid["collided"].get<bool>());
  EXPECT_GT(hybrid["min_clearance_m"].get<double>(), 0.01);  // the safety distance
  EXPECT_LE(hybrid["final_position_error_m"].get<double>(), 0.01);
}

TEST(RunCommand, TrapLocalStopsWithoutColliding) {
  const auto local = run("trap", "--strategy local --avoidance exact", 3);
  EXPECT_FALSE(local["collided"].get<bool>());
  EXPECT_FALSE(local["success"].get<bool>());
  EXPECT_GT(local["final_position_error_m"].get<double>(), 0.1);
}

void expect_clean_success(const nlohmann::json& m) {
  EXPECT_TRUE(m["success"].get<bool>()) << m.dump();
  EXPECT_FALSE(m["collided"].get<bool>());
  EXPECT_FALSE(m["protective_stop"].get<bool>());
  EXPECT_GT(m["min_clearance_m"].get<double>(), 0.01);  // the safety distance
  EXPECT_LE(m["final_position_error_m"].get<double>(), 0.01);
}

TEST(RunCommand, TrapHybridGoesOverTheU) {
  // Local stops (above); the plan goes over the U and hybrid follows it, the known U walls
  // being left to the plan while the robot keeps the plan's clearance.
  expect_clean_success(run("trap", "--strategy hybrid --avoidance exact", 0));
}

TEST(RunCommand, CrossingGlobalIsHitHybridKeepsItsDistance) {
  const auto global = run("crossing", "--strategy global", 3);
  EXPECT_TRUE(global["collided"].get<bool>());
  // The ball moves: avoidance has to outrun its approach, which the pairs' obstacle velocity gives.
  expect_clean_success(run("crossing", "--strategy hybrid --avoidance exact", 0));
  expect_clean_success(run("crossing", "--strategy local --avoidance exact", 0));
}

TEST(RunCommand, ShelfGlobalAndHybridSucceed) {
  expect_clean_success(run("shelf", "--strategy global", 0));
  expect_clean_success(run("shelf", "--strategy hybrid --avoidance exact", 0));
}

TEST(RunCommand, SameSeedSameMetrics) {
  auto a = run("surprise", "--strategy hybrid --seed 7", 0);
  auto b = run("surprise", "--strategy hybrid --seed 7", 0);
  for (const char* key : {"min_clearance_m", "final_position_error_m", "duration_s", "path_length_ee_m"}) {
    EXPECT_EQ(a[key], b[key]) << key;
  }
}

TEST(RunCommand, BadInputIsOneLineAndExit2) {
  for (const std::string args :
       {"--strategy sideways", "--avoidance magic", "--controller fuzzy", "--strategy global --planner astar"}) {
    const std::string dir = testing::TempDir() + "/run-bad";
    std::filesystem::remove_all(dir);
    const auto r = test::run_nullspace("run " + scene("surprise") + " " + args + " -o '" + dir + "'");
    EXPECT_EQ(r.status, 2) << args;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(dir)) << "nothing may be written on bad input";
  }
  const auto r = test::run_nullspace("run /nonexistent/scene.yaml");
  EXPECT_EQ(r.status, 2);
}

// ---------------------------------------------------------------------------------------------
// The dynamic-level controller (torque mode) in `run` and `compare`.

/// A copy of a shipped scene (its URDF made absolute) with `control` appended; returns its quoted path.
std::string scene_with_control(const std::string& name, const std::string& file, const std::string& control) {
  std::ifstream in(test::source_path("world/scenes/" + name + ".yaml"));
  std::stringstream text;
  text << in.rdbuf();
  std::string s = text.str();
  const std::string rel = "../../models/urdf/";
  s.replace(s.find(rel), rel.size(), test::source_path("models/urdf/"));
  const std::string path = testing::TempDir() + "/" + file;
  std::ofstream(path) << s << control;
  return "'" + path + "'";
}

/// The last row of a run's timeseries.csv, by column name.
std::map<std::string, double> last_row(const std::string& csv) {
  std::ifstream in(csv);
  std::string header, line, last;
  std::getline(in, header);
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  std::map<std::string, double> row;
  std::stringstream h(header), v(last);
  std::string name, value;
  while (std::getline(h, name, ',') && std::getline(v, value, ',')) row[name] = std::stod(value);
  return row;
}

TEST(RunCommandDynamic, LocalOnSurpriseAvoidsTheBoxWithEveryKey) {
  for (const std::string method : {"", "impedance"}) {
    SCOPED_TRACE(method);
    const auto m =
        run("surprise", "--strategy local --controller dynamic" + (method.empty() ? "" : " --avoidance " + method), 0);
    expect_every_contract_key(m);
    EXPECT_EQ(m["controller"], "dynamic");
    EXPECT_EQ(m["avoidance"], method.empty() ? "virtual-force" : method);  // virtual-force: the dynamic default
    EXPECT_TRUE(m["success"].get<bool>());
    EXPECT_FALSE(m["collided"].get<bool>());
    EXPECT_FALSE(m["protective_stop"].get<bool>());
    EXPECT_EQ(m["end_reason"], "goal reached");
    EXPECT_GT(m["min_clearance_m"].get<double>(), 0.01);  // the safety distance
    EXPECT_LE(m["final_position_error_m"].get<double>(), 0.01);
    EXPECT_TRUE(m["plan_time_s"].is_null());
    // Torque mode: the commanded torques stay within the URDF limits (scaled, never clipped).
    ASSERT_TRUE(m["max_torque_ratio"].is_number());
    EXPECT_GT(m["max_torque_ratio"].get<double>(), 0.0);
    EXPECT_LE(m["max_torque_ratio"].get<double>(), 1.0 + 1e-9);
    EXPECT_EQ(m["saturated_steps"].get<int>(), 0);
    EXPECT_EQ(m["invalid_input_steps"].get<int>(), 0);
    EXPECT_GT(m["control_step_us"]["mean"].get<double>(), 0.0);
  }
}

TEST(RunCommandDynamic, GlobalTracksThePlan) {
  // trap: the U is known, so the plan goes around it and tracking the plan succeeds.
  const std::string dir = testing::TempDir() + "/run-trap-global-dynamic";
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("run " + scene("trap") + " --strategy global --controller dynamic -o '" + dir + "'");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  std::ifstream in(dir + "/metrics.json");
  const auto m = nlohmann::json::parse(in);
  EXPECT_EQ(m["avoidance"], "none");
  EXPECT_TRUE(m["plan_time_s"].is_number());
  EXPECT_FALSE(m["collided"].get<bool>());
  EXPECT_LT(m["tracking_error_rms_m"].get<double>(), 0.02);  // the plan's task-space path
  // The plan's joints guide the null space: the arm ends in the plan's final configuration, not
  // merely with the operational point at the goal.
  std::ifstream pin(dir + "/path.json");
  const auto path = nlohmann::json::parse(pin);
  const auto& q_plan = path["points"].back()["q"];
  const auto row = last_row(dir + "/timeseries.csv");
  for (std::size_t i = 0; i < path["joint_names"].size(); ++i) {
    const std::string name = "q_" + path["joint_names"][i].get<std::string>();
    ASSERT_TRUE(row.count(name)) << name;
    EXPECT_NEAR(row.at(name), q_plan[i].get<double>(), 0.05) << name;
  }
  // Blind to the unknown box on surprise, like the kinematic global strategy.
  const auto blind = run("surprise", "--strategy global --controller dynamic", 3);
  EXPECT_TRUE(blind["collided"].get<bool>());
}

TEST(RunCommandDynamic, HybridOnCrossingKeepsAwayFromTheBall) {
  const auto m = run("crossing", "--strategy hybrid --controller dynamic --avoidance virtual-force", 0);
  EXPECT_TRUE(m["success"].get<bool>());
  EXPECT_FALSE(m["collided"].get<bool>());
  EXPECT_GT(m["min_clearance_m"].get<double>(), 0.01);
}

TEST(RunCommandDynamic, ModelErrorStillReachesTheGoal) {
  // 10 % heavier controller model, integral action against the steady error it leaves.
  const std::string path = scene_with_control("surprise", "surprise-ki.yaml", "control:\n  dynamic: {ki_position: 300}\n");
  const std::string dir = testing::TempDir() + "/run-model-error";
  std::filesystem::remove_all(dir);
  const auto r =
      test::run_nullspace("run " + path + " --strategy local --controller dynamic --model-error 1.1 -o '" + dir + "'");
  ASSERT_EQ(r.status, 0) << r.out << r.err;
  std::ifstream in(dir + "/metrics.json");
  const auto m = nlohmann::json::parse(in);
  EXPECT_FALSE(m["collided"].get<bool>());
  EXPECT_LE(m["final_position_error_m"].get<double>(), 0.01);
}

TEST(RunCommandDynamic, SameSeedSameMetrics) {
  auto a = run("surprise", "--strategy hybrid --controller dynamic --seed 7", 0);
  auto b = run("surprise", "--strategy hybrid --controller dynamic --seed 7", 0);
  for (const char* key : {"min_clearance_m", "final_position_error_m", "duration_s", "path_length_ee_m",
                          "tracking_error_rms_m", "max_torque_ratio", "limited_steps", "steps"}) {
    EXPECT_EQ(a[key], b[key]) << key;
  }
}

TEST(RunCommandDynamic, IncompatibleCombinationsAreOneLineAndExit2) {
  const std::string s = scene("surprise");
  expect_refused(s, "--controller kinematic --avoidance impedance", "not a method of the kinematic controller");
  expect_refused(s, "--avoidance virtual-force", "not a method of the kinematic controller");
  expect_refused(s, "--controller dynamic --avoidance exact", "not a method of the dynamic controller");
  expect_refused(s, "--controller dynamic --avoidance approximate", "not a method of the dynamic controller");
  expect_refused(s, "--strategy local --model-error 1.1", "--model-error");
  expect_refused(s, "--controller dynamic --model-error 0", "--model-error");
  // Bad control.dynamic keys and values: the key is named (with file, line and column).
  expect_refused(scene_with_control("surprise", "bad-dynamic-key.yaml",
                                    "control:\n  controller: dynamic\n  dynamic:\n    kv_postion: 20\n"),
                 "", "kv_postion");
  expect_refused(scene_with_control("surprise", "bad-dynamic-value.yaml",
                                    "control:\n  controller: dynamic\n  dynamic: {torque_scale: 2}\n"),
                 "", "torque_scale");
  expect_refused(scene_with_control("surprise", "bad-dynamic-avoidance.yaml",
                                    "control:\n  controller: dynamic\n  avoidance: redefined\n"),
                 "", "not a method of the dynamic controller");
}

TEST(CompareCommand, DynamicCombinationsRunTheirOwnMethods) {
  const std::string dir = testing::TempDir() + "/compare-dynamic";
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("compare " + scene("surprise") +
                                     " --strategies global,local --controller kinematic,dynamic --jobs 2 -o '" + dir +
                                     "'");
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(dir + "/compare.json");
  const auto all = nlohmann::json::parse(in);
  std::set<std::string> combos;
  for (const auto& m : all) {
    combos.insert(m["strategy"].get<std::string>() + "/" + m["controller"].get<std::string>() + "/" +
                  m["avoidance"].get<std::string>());
    EXPECT_FALSE(m.contains("error")) << m.dump();
  }
  const std::set<std::string> expected = {"global/kinematic/none",        "local/kinematic/exact",
                                          "local/kinematic/redefined",    "local/kinematic/approximate",
                                          "global/dynamic/none",          "local/dynamic/virtual-force",
                                          "local/dynamic/impedance"};
  EXPECT_EQ(combos, expected);
  EXPECT_EQ(all.size(), expected.size());
  EXPECT_NE(r.out.find("| dynamic | virtual-force |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| dynamic | impedance |"), std::string::npos) << r.out;

  // A method list that leaves a controller without a method is bad input.
  const std::string bad = testing::TempDir() + "/compare-bad";
  std::filesystem::remove_all(bad);
  const auto e = test::run_nullspace("compare " + scene("surprise") + " --controller dynamic --avoidance exact -o '" +
                                     bad + "'");
  EXPECT_EQ(e.status, 2);
  EXPECT_EQ(e.err.rfind("error: ", 0), 0u) << e.err;
  EXPECT_FALSE(std::filesystem::exists(bad));
}

TEST(CompareCommand, TableAndJsonForEveryCombination) {
  const std::string dir = testing::TempDir() + "/compare";
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("compare " + scene("surprise") +
                                     " --strategies global,hybrid --avoidance exact,redefined --jobs 2 -o '" + dir + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(dir + "/compare.json");
  const auto all = nlohmann::json::parse(in);
  ASSERT_EQ(all.size(), 3u);  // global (none), hybrid exact, hybrid redefined
  EXPECT_NE(r.err.find("compare: [3/3]"), std::string::npos) << r.err;
  std::ifstream report(dir + "/report.md");
  std::stringstream text;
  text << report.rdbuf();
  EXPECT_NE(text.str().find("| [hybrid]"), std::string::npos);
  EXPECT_NE(r.out.find("## surprise"), std::string::npos);
}

}  // namespace
}  // namespace nullspace
