// `nullspace run` and `nullspace compare` end to end: the metrics contract of docs/commands.md and the
// expected outcomes of the global-versus-local scenes (docs/examples.md).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include <fmt/format.h>
#include <Eigen/SVD>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_model.hpp"
#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string scene(const std::string& name) {
  return std::string("'") + test::source_path("world/scenes/" + name + ".yaml") + "'";
}

nlohmann::json run(const std::string& scene_name, const std::string& args, int expected_status) {
  const std::string dir =
      testing::TempDir() + "/run-" + scene_name + "-" + std::to_string(std::hash<std::string>{}(args));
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
  for (const char* key : {"scene",
                          "strategy",
                          "controller",
                          "avoidance",
                          "success",
                          "collided",
                          "contact_steps",
                          "min_clearance_m",
                          "final_position_error_m",
                          "final_orientation_error_rad",
                          "duration_s",
                          "plan_time_s",
                          "path_length_ee_m",
                          "tracking_error_rms_m",
                          "joint_limit_violations",
                          "max_joint_velocity_ratio",
                          "protective_stop",
                          "control_step_us",
                          "wall_time_s",
                          "limited_steps",
                          "saturated_steps",
                          "invalid_input_steps",
                          "max_torque_ratio",
                          "max_joint_acceleration_ratio",
                          "limits_exceeded",
                          "replans",
                          "end_reason",
                          "seed"}) {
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
  EXPECT_EQ(m["avoidance"], "exact");            // the kinematic default
  EXPECT_TRUE(m["max_torque_ratio"].is_null());  // velocity mode
  EXPECT_TRUE(m["plan_time_s"].is_null());       // local: no plan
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

void expect_clean_success(const nlohmann::json& m) {
  EXPECT_TRUE(m["success"].get<bool>()) << m.dump();
  EXPECT_FALSE(m["collided"].get<bool>());
  EXPECT_FALSE(m["protective_stop"].get<bool>());
  EXPECT_GT(m["min_clearance_m"].get<double>(), 0.01);  // the safety distance
  EXPECT_LE(m["final_position_error_m"].get<double>(), 0.01);
}

// The shipped mesh scene: the real Panda URDF with its collision meshes and its SRDF, the
// surprise task. The plan's elbow hull hits the unknown box; hybrid, kinematic and dynamic, keeps
// its hulls clear of it.
TEST(RunCommand, PandaMeshesGlobalCollidesHybridAvoidsWithTheHulls) {
  const auto global = run("panda_meshes", "--strategy global", 3);
  EXPECT_TRUE(global["collided"].get<bool>());
  EXPECT_EQ(global["end_detail"]["first_contact"]["obstacle"], "surprise_box") << global.dump();
  expect_clean_success(run("panda_meshes", "--strategy hybrid --avoidance exact", 0));
  expect_clean_success(run("panda_meshes", "--strategy hybrid --controller dynamic", 0));
}

TEST(RunCommand, TrapHybridGoesOverTheU) {
  // Local is held off the U short of the goal (RunCommandWhy below); the plan goes over the U and hybrid
  // follows it, the known U walls being left to the plan while the robot keeps the plan's clearance.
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
  // Every key but the wall-clock measures is the same, byte for byte.
  for (auto* m : {&a, &b}) {
    for (const char* wall_clock : {"wall_time_s", "control_step_us", "plan_time_s"}) m->erase(wall_clock);
  }
  EXPECT_EQ(a.dump(), b.dump());
}

// ---------------------------------------------------------------------------------------------
// A failure says why: end_reason and end_detail, the closest pair per step, what tells two runs
// apart, and the plots' markers.

std::string run_dir(const std::string& scene_name, const std::string& args) {
  return testing::TempDir() + "/run-" + scene_name + "-" + std::to_string(std::hash<std::string>{}(args));
}

/// timeseries.csv as rows of named text fields (no quoted fields expected in these scenes).
std::vector<std::map<std::string, std::string>> csv_rows(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream h(line);
  for (std::string name; std::getline(h, name, ',');) names.push_back(name);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::map<std::string, std::string> row;
    std::stringstream v(line);
    std::string value;
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (!std::getline(v, value, ',')) value.clear();
      row[names[i]] = value;
    }
    rows.push_back(row);
  }
  return rows;
}

std::set<std::string> panda_links() {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
  std::set<std::string> names;
  for (const Body& b : model.bodies()) names.insert(b.name);
  return names;
}

/// The row whose time is closest to t.
const std::map<std::string, std::string>& row_at(const std::vector<std::map<std::string, std::string>>& rows,
                                                 double t) {
  std::size_t best = 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (std::abs(std::stod(rows[i].at("t")) - t) < std::abs(std::stod(rows[best].at("t")) - t)) best = i;
  }
  return rows.at(best);
}

TEST(RunCommandWhy, CollisionNamesTheFirstAndTheDeepestContact) {
  const std::string args = "--strategy global";
  const auto r = test::run_nullspace("run " + scene("surprise") + " " + args + " -o '" +
                                     run_dir("surprise", args) + "'");
  ASSERT_EQ(r.status, 3) << r.err;
  std::ifstream in(run_dir("surprise", args) + "/metrics.json");
  const auto m = nlohmann::json::parse(in);
  ASSERT_TRUE(m["collided"].get<bool>());
  // The cause is the collision, whatever ended the loop afterwards (global keeps going).
  EXPECT_EQ(m["end_reason"], "collision");
  const auto& d = m["end_detail"];
  const std::set<std::string> ended = {"goal reached", "protective stop", "time limit"};
  EXPECT_TRUE(ended.count(d["ended_by"].get<std::string>())) << d.dump();
  const auto links = panda_links();
  const auto& first = d["first_contact"];
  const auto& deep = d["deepest_contact"];
  ASSERT_TRUE(first.is_object()) << d.dump();
  ASSERT_TRUE(deep.is_object()) << d.dump();
  for (const auto* c : {&first, &deep}) {
    EXPECT_TRUE(links.count((*c)["link"].get<std::string>())) << c->dump();
    EXPECT_EQ((*c)["obstacle"], "surprise_box") << "the table is known: the plan keeps away from it";
    EXPECT_GT((*c)["depth_m"].get<double>(), 0.0);
    EXPECT_GT((*c)["time_s"].get<double>(), 0.0);
    EXPECT_LE((*c)["time_s"].get<double>(), m["duration_s"].get<double>());
  }
  EXPECT_LE(first["time_s"].get<double>(), deep["time_s"].get<double>());
  EXPECT_GE(deep["depth_m"].get<double>(), first["depth_m"].get<double>());
  // The deepest penetration is the negative minimum clearance: one measure, two views.
  EXPECT_NEAR(deep["depth_m"].get<double>(), -m["min_clearance_m"].get<double>(), 1e-12);
  EXPECT_TRUE(d["protective_stop"].is_null());  // global never latches one
  EXPECT_TRUE(d["time_limit"].is_null());
  // The time series agrees: at the first contact the closest pair is that link and obstacle, inside.
  const auto rows = csv_rows(run_dir("surprise", args) + "/timeseries.csv");
  ASSERT_FALSE(rows.empty());
  const auto& at = row_at(rows, first["time_s"].get<double>());
  EXPECT_EQ(at.at("closest_obstacle"), "surprise_box");
  EXPECT_LT(std::stod(at.at("closest_distance")), 0.0);
  EXPECT_GT(std::stoi(at.at("contacts")), 0);
  // Before it, no step had a contact.
  for (const auto& row : rows) {
    if (std::stod(row.at("t")) < first["time_s"].get<double>() - 1e-9) {
      ASSERT_EQ(row.at("contacts"), "0") << row.at("t");
    }
  }
  // The summary line names it, and the plots mark it.
  EXPECT_NE(r.out.find(": collision at "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("into obstacle 'surprise_box'"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("link '" + first["link"].get<std::string>() + "'"), std::string::npos) << r.out;
  const std::string top = test::read_file(run_dir("surprise", args) + "/top_view.svg");
  EXPECT_NE(top.find("class=\"marker-contact\""), std::string::npos);
  EXPECT_NE(top.find("first contact at"), std::string::npos);
  EXPECT_EQ(top.find("class=\"marker-stop\""), std::string::npos);
}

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

void expect_stop_named(const std::string& scene_name, const std::string& args,
                       const std::string& scene_file = "") {
  SCOPED_TRACE(scene_name + " " + args);
  // Its own folder: run() writes run_dir(scene_name, args) for the same arguments, and ctest runs
  // the two tests at once.
  const std::string dir =
      run_dir(scene_name + "-stop-" + std::to_string(std::hash<std::string>{}(scene_file)), args);
  std::filesystem::remove_all(dir);
  const std::string file = scene_file.empty() ? scene(scene_name) : scene_file;  // quoted
  const auto r = test::run_nullspace("run " + file + " " + args + " -o '" + dir + "'");
  ASSERT_EQ(r.status, 3) << r.err;
  std::ifstream in(dir + "/metrics.json");
  const auto m = nlohmann::json::parse(in);
  ASSERT_TRUE(m["protective_stop"].get<bool>()) << m.dump();
  ASSERT_FALSE(m["collided"].get<bool>());
  EXPECT_EQ(m["end_reason"], "protective stop");
  const auto& e = m["end_detail"]["protective_stop"];
  ASSERT_TRUE(e.is_object()) << m["end_detail"].dump();
  EXPECT_TRUE(panda_links().count(e["link"].get<std::string>())) << e.dump();
  ASSERT_TRUE(e["obstacle"].is_string()) << e.dump();
  const std::set<std::string> u = {"u_bottom", "u_near_side", "u_far_side"};
  EXPECT_TRUE(u.count(e["obstacle"].get<std::string>())) << e.dump();
  // A sensed pair: within the influence distance, and (no contact) outside the obstacle.
  const double distance = e["distance_m"].get<double>();
  EXPECT_GT(distance, 0.0);
  EXPECT_LT(distance, 0.15);
  const double t = e["time_s"].get<double>();
  EXPECT_GE(t, 0.0);
  EXPECT_LT(t, m["duration_s"].get<double>());
  EXPECT_TRUE(m["end_detail"]["first_contact"].is_null());
  // The time series' closest pair at that instant is no farther than the pair that stopped it.
  const auto rows = csv_rows(dir + "/timeseries.csv");
  EXPECT_LE(std::stod(row_at(rows, t).at("closest_distance")), distance + 1e-6);
  char when[64];
  std::snprintf(when, sizeof when, ": protective stop at %.3f s, link '", t);
  EXPECT_NE(r.out.find(when + e["link"].get<std::string>() + "' "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mm from obstacle '" + e["obstacle"].get<std::string>() + "'"), std::string::npos)
      << r.out;
  const std::string top = test::read_file(dir + "/top_view.svg");
  EXPECT_NE(top.find("class=\"marker-stop\""), std::string::npos);
  EXPECT_NE(top.find("protective stop at"), std::string::npos);
}

TEST(RunCommandWhy, ProtectiveStopNamesThePairThatLatchedIt) {
  // Without the yield (it would hold the arm off the U instead, below).
  const std::string no_yield = scene_with_control("trap", "trap-no-yield.yaml", "control:\n  yield: false\n");
  expect_stop_named("trap", "--strategy local --avoidance exact", no_yield);  // kinematic controller
  expect_stop_named("trap", "--strategy local --controller dynamic --avoidance virtual-force",
                    no_yield);  // dynamic
}

// The yield (the default, both levels): in the trap the straight line runs into the U's bottom;
// the tracking task yields to the avoidance, so the arm stays off the U without a stop and stalls
// there until the time limit, which says so.
TEST(RunCommandWhy, InTheTrapTheYieldHoldsTheArmOffTheObstacleAndTheTimeLimitSaysItStalled) {
  for (const std::string args :
       {"--strategy local --avoidance exact", "--strategy local --controller dynamic"}) {
    SCOPED_TRACE(args);
    const auto m = run("trap", args, 3);
    EXPECT_EQ(m["end_reason"], "time limit") << m.dump();
    EXPECT_FALSE(m["protective_stop"].get<bool>());
    EXPECT_FALSE(m["collided"].get<bool>());
    EXPECT_GE(m["min_clearance_m"].get<double>(), 0.01) << "the safety distance";
    EXPECT_TRUE(m["end_detail"]["time_limit"]["stalled"].get<bool>()) << m["end_detail"].dump();
    EXPECT_TRUE(m["limits_exceeded"].empty()) << m["limits_exceeded"].dump();
    EXPECT_GT(m["final_position_error_m"].get<double>(), 0.1) << "short of the goal behind the U";
  }
}

TEST(RunCommandWhy, SuccessSaysGoalReachedAndNamesWhatTellsRunsApart) {
  const auto m = run("shelf", "--strategy hybrid --avoidance exact --seed 3", 0);
  EXPECT_EQ(m["end_reason"], "goal reached");
  const auto& d = m["end_detail"];
  EXPECT_EQ(d["ended_by"], "goal reached");
  for (const char* key : {"first_contact", "deepest_contact", "protective_stop", "time_limit"}) {
    EXPECT_TRUE(d[key].is_null()) << key;
  }
  EXPECT_EQ(m["seed"], 3);
  EXPECT_EQ(m["planner"], "rrtconnect");
  EXPECT_EQ(m["sensing"], "exact");
  EXPECT_EQ(m["priority"]["avoidance"], "lower");
  EXPECT_EQ(m["priority"]["scheme"], "augmented");
  const std::string digest = m["settings_digest"].get<std::string>();
  EXPECT_EQ(digest.size(), 16u);
  EXPECT_EQ(digest.find_first_not_of("0123456789abcdef"), std::string::npos) << digest;

  // local: no planner. A different effective setting, a different digest, even where the
  // outcome is the same (a longer time limit than the run needs); the same settings, the same.
  const auto local = run("surprise", "--strategy local", 0);
  EXPECT_TRUE(local["planner"].is_null());
  const auto longer = run("surprise", "--strategy local --time-limit 60", 0);
  EXPECT_EQ(local["duration_s"], longer["duration_s"]);
  EXPECT_NE(local["settings_digest"], longer["settings_digest"]);
  const auto seeded = run("surprise", "--strategy local --seed 9", 0);
  EXPECT_NE(local["settings_digest"], seeded["settings_digest"]);
  const auto again = run("surprise", "--strategy local --avoidance exact", 0);  // exact is the default
  EXPECT_EQ(local["settings_digest"], again["settings_digest"]);
  // The avoidance priority, whatever the outcome.
  const std::string args = "--strategy local --priority higher";
  test::run_nullspace("run " + scene("surprise") + " " + args + " -o '" + run_dir("surprise", args) + "'");
  std::ifstream in(run_dir("surprise", args) + "/metrics.json");
  const auto higher = nlohmann::json::parse(in);
  EXPECT_EQ(higher["priority"]["avoidance"], "higher");
  EXPECT_NE(local["settings_digest"], higher["settings_digest"]);
}

TEST(RunCommandWhy, TimeLimitGivesTheFinalErrorAndWhetherProgressStalled) {
  // Two arms' targets out of reach at once: neither is reached, and the compromise holds still.
  const auto m = run("lecture_multi_arm", "", 3);
  ASSERT_EQ(m["end_reason"], "time limit") << m["end_detail"].dump();
  const auto& t = m["end_detail"]["time_limit"];
  ASSERT_TRUE(t.is_object());
  EXPECT_EQ(t["final_position_error_m"], m["final_position_error_m"]);
  EXPECT_GT(t["final_position_error_m"].get<double>(), 0.02);
  EXPECT_NEAR(t["window_s"].get<double>(), 1.0, 1e-9);
  EXPECT_TRUE(t["stalled"].get<bool>()) << t.dump();
  EXPECT_LT(t["position_progress_m"].get<double>(), 1e-3);  // the documented rule
  EXPECT_EQ(m["priority"]["tasks"].size(), 2u) << m["priority"].dump();
  EXPECT_TRUE(m["priority"]["tracking"].is_number());
}

TEST(RunCommandWhy, TimeSeriesCarriesTheClosestPairPerStep) {
  run("crossing", "--strategy hybrid --avoidance exact", 0);
  const auto rows = csv_rows(run_dir("crossing", "--strategy hybrid --avoidance exact") + "/timeseries.csv");
  ASSERT_FALSE(rows.empty());
  const auto links = panda_links();
  std::set<std::string> obstacles;
  for (const auto& row : rows) {
    ASSERT_TRUE(row.count("closest_link") && row.count("closest_obstacle") && row.count("closest_distance"));
    EXPECT_TRUE(links.count(row.at("closest_link"))) << row.at("closest_link");
    obstacles.insert(row.at("closest_obstacle"));
    EXPECT_DOUBLE_EQ(std::stod(row.at("closest_distance")), std::stod(row.at("min_clearance")));
  }
  // Scene obstacles only; the ball, crossing the arm, is the closest one for a while.
  for (const auto& o : obstacles) EXPECT_TRUE(o == "table" || o == "ball") << o;
  EXPECT_TRUE(obstacles.count("ball"));
}

TEST(RunCommand, BadInputIsOneLineAndExit2) {
  for (const std::string args : {"--strategy sideways", "--avoidance magic", "--controller fuzzy",
                                 "--strategy global --planner astar"}) {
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
  while (std::getline(h, name, ',') && std::getline(v, value, ',')) {
    char* end = nullptr;
    const double x = std::strtod(value.c_str(), &end);
    if (!value.empty() && *end == '\0') row[name] = x;  // the numeric columns (not the names)
  }
  return row;
}

// Joint limits at every tick (docs/commands.md, "Joint limits"): with a low acceleration limit
// that binds, both levels keep it (the metric, and per step in timeseries.csv), and for the
// kinematic level a second route agrees: the simulated arm's velocities, which follow the
// command within the step, change by at most a_max dt.
TEST(RunLimits, BothLevelsKeepAnAccelerationLimitThatBinds) {
  constexpr double kAmax = 4.0;  // rad/s²: the default 25 would not bind on this scene
  const std::string path =
      scene_with_control("surprise", "surprise-amax.yaml", "control:\n  max_acceleration: 4\n");
  for (const std::string args : {"--strategy hybrid", "--strategy local", "--strategy global",
                                 "--strategy hybrid --controller dynamic"}) {
    const std::string dir =
        testing::TempDir() + "/run-amax-" + std::to_string(std::hash<std::string>{}(args));
    std::filesystem::remove_all(dir);
    const auto r = test::run_nullspace("run " + path + " " + args + " -o '" + dir + "'");
    ASSERT_TRUE(r.status == 0 || r.status == 3) << r.out << r.err;
    std::ifstream in(dir + "/metrics.json");
    const auto m = nlohmann::json::parse(in);
    SCOPED_TRACE(args + ": " + r.out);
    const double ratio = m["max_joint_acceleration_ratio"].get<double>();
    EXPECT_LE(ratio, 1.0 + 1e-3);
    EXPECT_GT(ratio, 0.9) << "the limit should bind here";
    EXPECT_GT(m["limited_steps"].get<int>(), 0);
    EXPECT_EQ(m["replans"], 0);
    const bool kept = m["limits_exceeded"].empty();
    if (m["success"].get<bool>()) {
      EXPECT_TRUE(kept);
    }
    if (!kept) {
      EXPECT_EQ(m["end_reason"], m["collided"].get<bool>()          ? "collision"
                                 : m["protective_stop"].get<bool>() ? "protective stop"
                                                                    : "limit exceeded");
    }
    const auto rows = csv_rows(dir + "/timeseries.csv");
    ASSERT_FALSE(rows.empty());
    double column = 0.0, measured = 0.0;
    std::vector<double> previous;
    double t_prev = 0.0;
    for (const auto& row : rows) {
      column = std::max(column, std::stod(row.at("acceleration_ratio")));
      std::vector<double> qd;
      for (const auto& [key, value] : row)
        if (key.rfind("qd_", 0) == 0) qd.push_back(std::stod(value));
      const double t = std::stod(row.at("t"));
      if (!previous.empty() && row.at("contacts") == "0") {
        for (std::size_t i = 0; i < qd.size(); ++i)
          measured = std::max(measured, std::abs(qd[i] - previous[i]) / (t - t_prev) / kAmax);
      }
      previous = qd;
      t_prev = t;
    }
    EXPECT_NEAR(column, ratio, 1e-5);
    if (m["controller"] == "kinematic" && !m["collided"].get<bool>()) {
      EXPECT_LE(measured, 1.0 + 1e-3);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// The null-space objectives set from a scene (docs/commands.md, "Null-space objective"), in closed
// loop: the LWR moves its tip 8 cm (position only: 4 redundant DOF) with and without one
// objective. The measure ends better with it than without, by both the run's metrics and a
// second route (the measure recomputed from the final joints of timeseries.csv), and the task is
// undisturbed: the tip follows the same path at the same times.

struct ObjectiveRun {
  nlohmann::json metrics;
  std::vector<std::map<std::string, std::string>> rows;
};

ObjectiveRun run_with_objective(const std::string& controller, const std::string& objective) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  Eigen::VectorXd q0(7);
  q0 << 0.3, 1.0, -0.2, -0.4, 0.4, 0.8, 0.1;  // a stretched elbow: κ 8.3, far from its best
  RobotData data(model);
  forward_kinematics(model, data, q0);
  const Eigen::Vector3d p0 = frame_pose(model, data, model.default_tip_frame()).p;
  const Eigen::Vector3d p1 = p0 + Eigen::Vector3d(0.05, -0.04, 0.05);
  const std::string name = controller + "-" + std::to_string(std::hash<std::string>{}(objective));
  const std::string path = testing::TempDir() + "/objective-" + name + ".yaml";
  std::ofstream(path) << fmt::format(
      "name: objective\nrobot:\n  urdf: '{}'\n  start: [0.3, 1.0, -0.2, -0.4, 0.4, 0.8, 0.1]\n"
      "goal:\n  pose: {{xyz: [{:.9f}, {:.9f}, {:.9f}]}}\n  axes: [x, y, z]\n  tolerance: {{position: "
      "0.002}}\n"
      "control:\n  strategy: local\n  controller: {}\n  joint_limit_weight: 0\n{}"
      "world:\n  bounds: {{min: [-1, -1, -0.5], max: [1, 1, 1.5]}}\n",
      test::source_path("models/urdf/lwr4.urdf"), p1.x(), p1.y(), p1.z(), controller, objective);
  const std::string dir = testing::TempDir() + "/run-objective-" + name;
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("run '" + path + "' -o '" + dir + "'");
  EXPECT_EQ(r.status, 0) << r.out << r.err;
  std::ifstream in(dir + "/metrics.json");
  ObjectiveRun run;
  if (in.good()) run.metrics = nlohmann::json::parse(in);
  run.rows = csv_rows(dir + "/timeseries.csv");
  return run;
}

/// The final joints of a run, from timeseries.csv.
Eigen::VectorXd final_joints(const ObjectiveRun& run, const RobotModel& model) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) q[i] = std::stod(run.rows.back().at("q_" + model.joints()[i].name));
  return q;
}

/// The largest distance between the tips of two runs at the same times (over the shorter run).
double tip_path_difference(const ObjectiveRun& a, const ObjectiveRun& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.rows.size(), b.rows.size()); ++k) {
    double d2 = 0.0;
    for (const char* axis : {"x", "y", "z"}) {
      const double d = std::stod(a.rows[k].at(axis)) - std::stod(b.rows[k].at(axis));
      d2 += d * d;
    }
    worst = std::max(worst, std::sqrt(d2));
  }
  return worst;
}

TEST(RunObjectives, ConditionNumberAndGravityTorqueFromTheSceneImproveTheirMeasureOnly) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  RobotData data(model);
  Matrix6Xd J(6, model.dof());
  auto kappa_at = [&](const Eigen::VectorXd& q) {
    forward_kinematics(model, data, q);
    frame_jacobian(model, data, model.default_tip_frame(), J);
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(J.topRows(3));
    return svd.singularValues()[0] / svd.singularValues()[2];
  };
  auto gravity_at = [&](const Eigen::VectorXd& q) {
    const Eigen::VectorXd g = gravity_torque(model, data, q);
    return (g.array() / model.effort_limits().array()).square().sum();  // gᵀWg, W = diag(1/τ_max²)
  };
  for (const std::string controller : {"kinematic", "dynamic"}) {
    const ObjectiveRun none = run_with_objective(controller, "");
    ASSERT_TRUE(none.metrics.value("success", false)) << controller;
    struct Case {
      std::string yaml, metric;
      std::function<double(const Eigen::VectorXd&)> measure;
    };
    for (const Case& c : {Case{"  condition_number_weight: 10\n", "final_condition_number", kappa_at},
                          Case{"  condition_number_weight: 10\n  condition_measure: kappa\n",
                               "final_condition_number", kappa_at},
                          Case{"  gravity_torque_weight: 20\n", "final_gravity_torque_norm", gravity_at}}) {
      SCOPED_TRACE(controller + ", " + c.yaml);
      const ObjectiveRun with = run_with_objective(controller, c.yaml);
      ASSERT_TRUE(with.metrics.value("success", false)) << with.metrics.dump();
      const double before = none.metrics[c.metric].get<double>();
      const double after = with.metrics[c.metric].get<double>();
      const double recomputed = c.measure(final_joints(with, model));
      std::printf(
          "%s, %s: %s %.4f without the objective, %.4f with it (recomputed %.4f); tip paths %.2e m apart\n",
          controller.c_str(), c.yaml.substr(2, c.yaml.find(':') - 2).c_str(), c.metric.c_str(), before, after,
          recomputed, tip_path_difference(none, with));
      EXPECT_NEAR(recomputed, after, 1e-6 * after) << "metric against the final joints";
      EXPECT_NEAR(c.measure(final_joints(none, model)), before, 1e-6 * before);
      // Measured: κ 6.96 → 6.29 (kinematic), 9.24 → 6.13 (dynamic); gᵀWg 0.074 → 0.064, 0.078 → 0.062.
      EXPECT_LT(after, 0.95 * before) << "the objective must improve its measure";
      EXPECT_LT(tip_path_difference(none, with), 2e-3) << "the null-space motion must leave the task alone";
      EXPECT_LT(with.metrics["final_position_error_m"].get<double>(), 0.002);
    }
  }
}

TEST(RunObjectives, BadObjectiveSettingsAreOneLineAndExit2) {
  for (const auto& [file, control, key] :
       {std::tuple{"objective-neg.yaml", "control:\n  condition_number_weight: -1\n",
                   "condition_number_weight"},
        std::tuple{"objective-measure.yaml", "control:\n  condition_measure: sigma\n", "condition_measure"},
        std::tuple{"objective-list.yaml", "control:\n  gravity_torque_weight: [1]\n",
                   "gravity_torque_weight"}})
    expect_refused(scene_with_control("surprise", file, control), "", key);
}

TEST(RunPath, BadPathSettingsAreOneLineAndExit2) {
  const std::string arc = "  path:\n    arc: {center: [0.3, 0, 0.5], axis: [0, 0, 1]}\n";
  for (const auto& [file, control, key] :
       {std::tuple{"path-hybrid.yaml", "control:\n  strategy: hybrid\n" + arc, "control.path"},
        std::tuple{"path-axis.yaml",
                   std::string("control:\n  path:\n    arc: {center: [0, 0, 0], axis: [0, 0, 0]}\n"),
                   "control.path.arc.axis"},
        std::tuple{"path-key.yaml", std::string("control:\n  path:\n    circle: {}\n"), "control.path"},
        std::tuple{"path-frame.yaml", std::string("control:\n  task_frame: path\n"), "control.task_frame"},
        std::tuple{"path-frame-value.yaml", "control:\n  strategy: local\n  task_frame: tool\n" + arc,
                   "control.task_frame"},
        // The Panda's operational point at the start of `surprise` is (0.4736, 0.3989, 0.3442): on this axis.
        std::tuple{"path-on-axis.yaml",
                   std::string("control:\n  strategy: local\n  path:\n    arc: {center: [0.4736006894962866, "
                               "0.39890835774202493, 0], axis: [0, 0, 1]}\n"),
                   "control.path.arc"}})
    expect_refused(scene_with_control("surprise", file, control), "", key);
  expect_refused(scene_with_control("surprise", "path-flag.yaml", "control:\n  strategy: local\n" + arc),
                 "--strategy global", "control.path");
}

TEST(RunLimits, BadAccelerationLimitsAreOneLineAndExit2) {
  expect_refused(scene_with_control("surprise", "surprise-yield.yaml", "control:\n  yield: 3\n"), "",
                 "yield");
  expect_refused(
      scene_with_control("surprise", "surprise-yield-margin.yaml", "control:\n  yield_margin: -0.1\n"), "",
      "yield_margin");
  expect_refused(
      scene_with_control("surprise", "surprise-amax-neg.yaml", "control:\n  max_acceleration: -1\n"), "",
      "max_acceleration");
  expect_refused(
      scene_with_control("surprise", "surprise-amax-len.yaml", "control:\n  max_acceleration: [1, 2]\n"), "",
      "max_acceleration");
  expect_refused(scene_with_control("surprise", "surprise-amax-zero.yaml",
                                    "control:\n  max_acceleration: [1, 2, 3, 0, 5, 6, 7]\n"),
                 "", "max_acceleration");
}

TEST(RunCommandDynamic, LocalOnSurpriseAvoidsTheBoxWithEveryKey) {
  for (const std::string method : {"", "impedance"}) {
    SCOPED_TRACE(method);
    const auto m =
        run("surprise",
            "--strategy local --controller dynamic" + (method.empty() ? "" : " --avoidance " + method), 0);
    expect_every_contract_key(m);
    EXPECT_EQ(m["controller"], "dynamic");
    EXPECT_EQ(m["avoidance"],
              method.empty() ? "virtual-force" : method);  // virtual-force: the dynamic default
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
    // Where the joint limits cut back the avoidance the controller gives it back through the
    // other joints, up to the torque limits; the few steps where that meets them are counted
    // (measured: 30 and 7 of 6183), never more than 1 %.
    EXPECT_LE(m["saturated_steps"].get<int>(), m["steps"].get<int>() / 100);
    EXPECT_EQ(m["invalid_input_steps"].get<int>(), 0);
    EXPECT_GT(m["control_step_us"]["mean"].get<double>(), 0.0);
  }
}

TEST(RunCommandDynamic, GlobalTracksThePlan) {
  // trap: the U is known, so the plan goes around it and tracking the plan succeeds.
  const std::string dir = testing::TempDir() + "/run-trap-global-dynamic";
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace("run " + scene("trap") + " --strategy global --controller dynamic -o '" +
                                     dir + "'");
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
  const std::string path =
      scene_with_control("surprise", "surprise-ki.yaml", "control:\n  dynamic: {ki_position: 300}\n");
  const std::string dir = testing::TempDir() + "/run-model-error";
  std::filesystem::remove_all(dir);
  const auto r = test::run_nullspace(
      "run " + path + " --strategy local --controller dynamic --model-error 1.1 -o '" + dir + "'");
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
  expect_refused(s, "--controller kinematic --avoidance impedance",
                 "not a method of the kinematic controller");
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
  const auto r = test::run_nullspace(
      "compare " + scene("surprise") +
      " --strategies global,local --controller kinematic,dynamic --jobs 2 -o '" + dir + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(dir + "/compare.json");
  const auto all = nlohmann::json::parse(in);
  std::set<std::string> combos;
  for (const auto& m : all) {
    combos.insert(m["strategy"].get<std::string>() + "/" + m["controller"].get<std::string>() + "/" +
                  m["avoidance"].get<std::string>());
    EXPECT_FALSE(m.contains("error")) << m.dump();
  }
  const std::set<std::string> expected = {"global/kinematic/none",     "local/kinematic/exact",
                                          "local/kinematic/redefined", "local/kinematic/approximate",
                                          "global/dynamic/none",       "local/dynamic/virtual-force",
                                          "local/dynamic/impedance"};
  EXPECT_EQ(combos, expected);
  EXPECT_EQ(all.size(), expected.size());
  EXPECT_NE(r.out.find("| dynamic | virtual-force |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| dynamic | impedance |"), std::string::npos) << r.out;

  // A method list that leaves a controller without a method is bad input.
  const std::string bad = testing::TempDir() + "/compare-bad";
  std::filesystem::remove_all(bad);
  const auto e = test::run_nullspace("compare " + scene("surprise") +
                                     " --controller dynamic --avoidance exact -o '" + bad + "'");
  EXPECT_EQ(e.status, 2);
  EXPECT_EQ(e.err.rfind("error: ", 0), 0u) << e.err;
  EXPECT_FALSE(std::filesystem::exists(bad));
}

TEST(CompareCommand, TableAndJsonForEveryCombination) {
  const std::string dir = testing::TempDir() + "/compare";
  std::filesystem::remove_all(dir);
  // The scene's own description (its `description:` line, one double-quoted string).
  const std::string yaml = test::read_file(test::source_path("world/scenes/surprise.yaml"));
  const auto key = yaml.find("\ndescription: \"");
  ASSERT_NE(key, std::string::npos);
  const auto from = key + std::string("\ndescription: \"").size();
  const std::string description = yaml.substr(from, yaml.find("\"\n", from) - from);
  const auto r = test::run_nullspace("compare " + scene("surprise") +
                                     " --strategies global,hybrid --avoidance exact,redefined --jobs 2 -o '" +
                                     dir + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  std::ifstream in(dir + "/compare.json");
  const auto all = nlohmann::json::parse(in);
  ASSERT_EQ(all.size(), 3u);  // global (none), hybrid exact, hybrid redefined
  EXPECT_NE(r.err.find("compare: [3/3]"), std::string::npos) << r.err;
  const std::string text = test::read_file(dir + "/report.md");
  EXPECT_NE(text.find("| [hybrid]"), std::string::npos);
  EXPECT_NE(r.out.find("## surprise"), std::string::npos);
  // It explains itself first, then the verdicts, then each scene with its description.
  const auto guide = text.find("## How to read this report");
  const auto verdicts = text.find("## Verdicts");
  const auto scene_section = text.find("## surprise");
  ASSERT_NE(guide, std::string::npos) << text;
  ASSERT_NE(verdicts, std::string::npos) << text;
  ASSERT_NE(scene_section, std::string::npos);
  EXPECT_LT(guide, verdicts);
  EXPECT_LT(verdicts, scene_section);
  for (const char* word :
       {"**global**", "**local**", "**hybrid**", "| min clearance [m] |", "| why it ended |"}) {
    EXPECT_NE(text.substr(guide, verdicts - guide).find(word), std::string::npos) << word;
  }
  EXPECT_NE(text.find(description, scene_section), std::string::npos);
  EXPECT_EQ(text.find("docs/metrics.md"), std::string::npos);
  // The verdict row: global collides (with its depth), hybrid succeeds with both methods.
  const auto row = text.find("| surprise |", verdicts);
  ASSERT_NE(row, std::string::npos);
  const std::string line = text.substr(row, text.find('\n', row) - row);
  EXPECT_NE(line.find("| collided ("), std::string::npos) << line;
  EXPECT_NE(line.find(" deep) |"), std::string::npos) << line;
  EXPECT_NE(line.find("exact: success<br>redefined: success"), std::string::npos) << line;
  // The collided row's cells give the depth; no clearance prints as -0.0000.
  EXPECT_NE(text.find("| yes ("), std::string::npos);
  EXPECT_EQ(text.find("-0.0000"), std::string::npos);
  EXPECT_NE(text.find("| collision at "), std::string::npos);  // why it ended
}

// compare runs its episodes in-process on threads: --jobs 1 and --jobs 3 give the same metrics,
// the same as `nullspace run` of that combination, and each run folder has run's files.
TEST(CompareCommand, SameMetricsWhateverJobsAndAsRun) {
  const std::string base = testing::TempDir() + "/compare-jobs";
  std::filesystem::remove_all(base);
  auto strip = [](nlohmann::json m) {
    for (const char* k : {"wall_time_s", "control_step_us", "plan_time_s", "dir"}) m.erase(k);
    return m;
  };
  std::vector<nlohmann::json> results;
  for (const char* jobs : {"1", "3"}) {
    const std::string dir = base + "/j" + jobs;
    const auto r = test::run_nullspace("compare " + scene("crossing") +
                                       " --strategies global,local,hybrid --avoidance exact --jobs " + jobs +
                                       " -o '" + dir + "'");
    ASSERT_EQ(r.status, 0) << r.err;
    nlohmann::json all = nlohmann::json::parse(test::read_file(dir + "/compare.json"));
    ASSERT_EQ(all.size(), 3u);
    for (auto& m : all) {
      for (const char* f : {"metrics.json", "timeseries.csv", "replay.html", "top_view.svg", "run.log"})
        EXPECT_TRUE(std::filesystem::exists(m["dir"].get<std::string>() + "/" + f)) << m["dir"] << f;
      m = strip(m);
    }
    results.push_back(all);
  }
  EXPECT_EQ(results[0], results[1]);
  const std::string alone = base + "/run";
  const auto r = test::run_nullspace("run " + scene("crossing") +
                                     " --strategy hybrid --avoidance exact -o '" + alone + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  nlohmann::json m = strip(nlohmann::json::parse(test::read_file(alone + "/metrics.json")));
  nlohmann::json from_compare = results[0][2];
  for (const char* k : {"scene", "exit_status"}) from_compare.erase(k), m.erase(k);
  EXPECT_EQ(from_compare, m);
}

}  // namespace
}  // namespace nullspace
