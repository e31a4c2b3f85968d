// Property runs over generated problems (issue 13, "How it is judged"): the seeded generator
// (planning/problem_generator.hpp) makes problems with the planar 4R, the LWR and the Panda, of
// the families surprise and crossing; each is checked with `nullspace check` and run with
// `nullspace run` under hybrid and local with every kinematic (exact, redefined, approximate)
// and dynamic (virtual-force, impedance) method, and once under global (it must hit the ball:
// the problem is a real surprise). Per run:
//
//   finite       metrics.json has a finite number wherever one is due (no null, no NaN), and
//                timeseries.csv no nan or inf
//   limits       joint_limit_violations == 0
//   velocity     max_joint_velocity_ratio <= 1 + 1e-3
//   acceleration max_joint_acceleration_ratio <= 1 + 1e-3 (the commanded joint accelerations)
//   contact      hybrid with exact, redefined or virtual-force only: collided == false
//   explained    a failed run says why: exit status 3 with an end_reason of "collision" (with
//                end_detail.first_contact), "protective stop" (with end_detail.protective_stop),
//                "limit exceeded" (with limits_exceeded naming them) or "time limit" (with
//                end_detail.time_limit); success exactly when the exit status is 0
//   global hits  global only: it touches the ball (collided, or min_clearance_m <= 0.1 mm: Bullet's
//                contact solver can hold a blocked link at +1e-9 m, which `collided` does not
//                count), and its plan (path.json) is the generator's plan
// Global is judged on finite, acceleration, explained and global hits only: it is the baseline that must hit
// the ball, and the contact may push the arm past its limits. The table's "touched only" column
// counts the runs that came within 0.1 mm of an obstacle without a contact counted (see global
// hits): `collided` false, and yet the arm may have been blocked by the ball.
//
// Two binaries from this file:
//  - apps_property_long_test (label long): 34 problems per robot × family (204 in all, 2244
//    runs), and the moving-obstacle cells below for all three robots, every property asserted.
//    Each test prints its table of violations per method (and appends it to
//    NULLSPACE_PROPERTY_REPORT). The controllers still violate properties on some problems, so
//    this suite fails until they are fixed; the table is its report.
//  - apps_property_test (label e2e, CI): one problem for each robot (planar 4R crossing, LWR
//    surprise, Panda crossing) and the Panda's six moving-obstacle cells, every property
//    asserted. The tables are printed all the same.
//
// Environment: NULLSPACE_PROPERTY_PER_CELL (problems per robot × family), NULLSPACE_PROPERTY_FIRST_SEED
// (default 1), NULLSPACE_PROPERTY_JOBS (runs at a time, default 2), NULLSPACE_PROPERTY_REPORT (a
// file the tables are appended to).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <ostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/planning/problem_generator.hpp"
#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

#ifdef NULLSPACE_PROPERTY_LONG
constexpr int kDefaultPerCell = 34;
constexpr bool kLong = true;
#else
constexpr int kDefaultPerCell = 1;
constexpr bool kLong = false;
#endif

enum Property {
  kFinite,
  kLimits,
  kVelocity,
  kAcceleration,
  kContact,
  kExplained,
  kGlobalHits,
  kNumProperties
};
constexpr const char* kPropertyNames[kNumProperties] = {"finite",  "limits",    "velocity",   "acceleration",
                                                        "contact", "explained", "global hits"};

struct Method {
  std::string strategy, controller, avoidance;
  std::string label() const { return strategy + " " + (avoidance.empty() ? controller : avoidance); }
  bool contact_free() const {
    return strategy == "hybrid" &&
           (avoidance == "exact" || avoidance == "redefined" || avoidance == "virtual-force");
  }
};

const std::vector<Method>& methods() {
  static const std::vector<Method> m = {
      {"global", "kinematic", ""},
      {"hybrid", "kinematic", "exact"},
      {"hybrid", "kinematic", "redefined"},
      {"hybrid", "kinematic", "approximate"},
      {"hybrid", "dynamic", "virtual-force"},
      {"hybrid", "dynamic", "impedance"},
      {"local", "kinematic", "exact"},
      {"local", "kinematic", "redefined"},
      {"local", "kinematic", "approximate"},
      {"local", "dynamic", "virtual-force"},
      {"local", "dynamic", "impedance"},
  };
  return m;
}

int env_int(const char* name, int fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::atoi(v) : fallback;
}

// Which properties a method is judged on: global is the baseline that must hit the ball (its
// contact may push the arm past its position and velocity limits; its commands must still keep
// the acceleration limits).
bool applies(const Method& m, Property p) {
  if (m.strategy == "global")
    return p == kFinite || p == kExplained || p == kGlobalHits || p == kAcceleration;
  if (p == kGlobalHits) return false;
  if (p == kContact) return m.contact_free();
  return true;
}

struct RunOutcome {
  bool violated[kNumProperties] = {};
  bool success = false, collided = false;
  bool touched = false;  // min_clearance_m <= kTouch (with or without a contact counted)
  bool outrun = false;   // collided, and at the first contact the ball outran the point it hit
  std::string detail;    // what was violated, for the failure message
};

constexpr double kTouch = 1e-4;  // m

// Whether, at a first contact with the unknown ball, the ball approached the point it hit faster
// than that point could move away within the velocity limits the controller uses: with n the unit
// vector from the ball's centre to the point, J the point's Jacobian at the recorded q and v_max
// the URDF velocity limits × control.velocity_scale, max nᵀṗ = Σ_i |nᵀJ_i| v_max,i < nᵀv_ball.
// Then nothing the controller commanded at that instant could have kept the distance (an earlier
// reaction might have; this is a necessary condition of an escape, not a sufficient one).
bool outrun_at_contact(const GeneratedProblem& g, const nlohmann::json& contact,
                       const std::string& csv_path) {
  if (!contact.is_object() || g.unknown_obstacle < 0) return false;
  const Obstacle& ball = g.scene.world.obstacles[g.unknown_obstacle];
  if (contact.value("obstacle", std::string()) != ball.name || !ball.moving()) return false;
  const RobotModel& model = g.scene.model;
  int body = -1;
  for (int b = 0; b < model.num_bodies(); ++b) {
    if (model.bodies()[b].name == contact.value("link", std::string())) body = b;
  }
  if (body < 0) return false;
  const double t = contact["time_s"].get<double>();
  // q at the contact: the time series row nearest t.
  std::ifstream in(csv_path);
  std::string line;
  std::getline(in, line);
  Eigen::VectorXd q(model.dof());
  double best = INFINITY;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    std::getline(row, cell, ',');
    const double tr = std::stod(cell);
    if (std::abs(tr - t) >= best) continue;
    best = std::abs(tr - t);
    for (int i = 0; i < model.dof(); ++i) {
      std::getline(row, cell, ',');
      q[i] = std::stod(cell);
    }
  }
  if (!std::isfinite(best)) return false;
  RobotData data(model);
  forward_kinematics(model, data, q);
  const Eigen::Vector3d p(contact["point_m"][0].get<double>(), contact["point_m"][1].get<double>(),
                          contact["point_m"][2].get<double>());
  const Eigen::Vector3d c = ball.pose_at(t).p;
  if ((p - c).norm() < 1e-9) return false;
  const Eigen::Vector3d n = (p - c).normalized();
  Matrix6Xd J(6, model.dof());
  point_jacobian(model, data, body, p, J);
  const episode::RunSettings defaults;
  double escape = 0.0;
  for (int i = 0; i < model.dof(); ++i)
    escape += std::abs(n.dot(J.col(i).head<3>())) * model.joints()[i].velocity * defaults.velocity_scale;
  return escape < n.dot(ball.velocity_at(t));
}

bool is_finite_number(const nlohmann::json& v) {
  return v.is_number() && std::isfinite(v.get<double>());
}

RunOutcome judge(const Method& method, const test::CommandResult& r, const std::string& dir,
                 const GeneratedProblem& g) {
  RunOutcome o;
  auto violate = [&](Property p, const std::string& why) {
    o.violated[p] = true;
    o.detail += std::string(o.detail.empty() ? "" : "; ") + kPropertyNames[p] + ": " + why;
  };
  std::ifstream in(dir + "/metrics.json");
  if (!in.good()) {
    violate(kExplained, "no metrics.json (exit " + std::to_string(r.status) + "): " + r.err.substr(0, 200));
    for (Property p : {kFinite, kLimits, kVelocity, kAcceleration, kContact, kGlobalHits})
      o.violated[p] = true;
    return o;
  }
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    violate(kFinite, std::string("metrics.json does not parse: ") + e.what());
    return o;
  }
  // finite
  std::vector<std::string> due = {"min_clearance_m",
                                  "final_position_error_m",
                                  "final_orientation_error_rad",
                                  "duration_s",
                                  "path_length_ee_m",
                                  "tracking_error_rms_m",
                                  "joint_limit_violations",
                                  "max_joint_velocity_ratio",
                                  "wall_time_s",
                                  "contact_steps",
                                  "steps"};
  if (method.strategy != "local") due.push_back("plan_time_s");
  if (method.controller == "dynamic") due.push_back("max_torque_ratio");
  for (const auto& key : due) {
    if (!m.contains(key) || !is_finite_number(m[key]))
      violate(kFinite, key + " = " + (m.contains(key) ? m[key].dump() : "missing"));
  }
  for (const char* key : {"mean", "p99", "max"}) {
    if (!m.contains("control_step_us") || !is_finite_number(m["control_step_us"][key]))
      violate(kFinite, std::string("control_step_us.") + key);
  }
  {
    const std::string csv = test::read_file(dir + "/timeseries.csv");
    if (csv.find("nan") != std::string::npos || csv.find("inf") != std::string::npos)
      violate(kFinite, "timeseries.csv has nan or inf");
  }
  const bool success = m.value("success", false);
  const bool collided = m.value("collided", false);
  const bool stop = m.value("protective_stop", false);
  o.success = success;
  o.collided = collided;
  o.touched = m.contains("min_clearance_m") && m["min_clearance_m"].is_number() &&
              m["min_clearance_m"].get<double>() <= kTouch;
  // limits, velocity
  if (m.contains("joint_limit_violations") && m["joint_limit_violations"].is_number() &&
      m["joint_limit_violations"].get<double>() != 0.0)
    violate(kLimits, "joint_limit_violations = " + m["joint_limit_violations"].dump());
  if (m.contains("max_joint_velocity_ratio") && m["max_joint_velocity_ratio"].is_number() &&
      m["max_joint_velocity_ratio"].get<double>() > 1.0 + 1e-3)
    violate(kVelocity, "max_joint_velocity_ratio = " + m["max_joint_velocity_ratio"].dump());
  if (!m.contains("max_joint_acceleration_ratio") || !m["max_joint_acceleration_ratio"].is_number() ||
      m["max_joint_acceleration_ratio"].get<double>() > 1.0 + 1e-3)
    violate(kAcceleration, "max_joint_acceleration_ratio = " +
                               m.value("max_joint_acceleration_ratio", nlohmann::json()).dump());
  // contact
  if (collided) o.outrun = outrun_at_contact(g, m["end_detail"]["first_contact"], dir + "/timeseries.csv");
  if (method.contact_free() && collided)
    violate(kContact, "collided (" + m["contact_steps"].dump() + " steps, min clearance " +
                          m["min_clearance_m"].dump() + (o.outrun ? "; outrun by the ball" : "") + ")");
  // explained
  const std::string reason = m.value("end_reason", std::string());
  if ((r.status == 0) != success)
    violate(kExplained, "exit " + std::to_string(r.status) + " with success " + (success ? "true" : "false"));
  if (r.status != 0 && r.status != 3) violate(kExplained, "exit " + std::to_string(r.status));
  if (!success) {
    // The cause and its detail: the first contact, the pair of the stop, or the final errors.
    const nlohmann::json& detail = m.contains("end_detail") ? m["end_detail"] : nlohmann::json();
    auto has = [&](const char* key) {
      return detail.is_object() && detail.contains(key) && !detail[key].is_null();
    };
    const bool why = (reason == "collision" && collided && has("first_contact")) ||
                     (reason == "protective stop" && stop && has("protective_stop")) ||
                     (reason == "limit exceeded" && m.contains("limits_exceeded") &&
                      m["limits_exceeded"].is_array() && !m["limits_exceeded"].empty()) ||
                     (reason == "time limit" && has("time_limit"));
    if (!why) violate(kExplained, "failed with end_reason '" + reason + "' and end_detail " + detail.dump());
  }
  // global hits: the ball is on the plan, and the run's plan is the generator's
  if (method.strategy == "global") {
    if (!collided && !o.touched)
      violate(kGlobalHits,
              "global did not touch the ball (min clearance " + m["min_clearance_m"].dump() + ")");
    std::ifstream pin(dir + "/path.json");
    if (!pin.good()) {
      violate(kGlobalHits, "no path.json");
    } else {
      const nlohmann::json path = nlohmann::json::parse(pin);
      const auto& points = path["points"];
      const double duration = points.empty() ? 0.0 : points.back()["t"].get<double>();
      if (points.size() != g.plan.points.size() || std::abs(duration - g.plan.duration()) > 1e-6)
        violate(kGlobalHits, "the run's plan is not the generator's (" + std::to_string(points.size()) +
                                 " points, " + std::to_string(duration) + " s against " +
                                 std::to_string(g.plan.points.size()) + ", " +
                                 std::to_string(g.plan.duration()) + " s)");
    }
  }
  return o;
}

struct Cell {
  std::string robot;
  ProblemFamily family;
  // Moving-obstacle cells: where the ball meets the arm, how fast it goes (m/s), and only the
  // methods that must not touch it (hybrid exact, redefined, virtual-force).
  MeetRegion region = MeetRegion::Any;
  double speed_min = 0.02, speed_max = 0.30;
  bool contact_free_only = false;
};

const char* region_name(MeetRegion r) {
  switch (r) {
    case MeetRegion::Any:
      return "any";
    case MeetRegion::Base:
      return "base";
    case MeetRegion::Middle:
      return "middle";
    case MeetRegion::Tip:
      return "tip";
  }
  return "?";
}

void PrintTo(const Cell& c, std::ostream* os) {
  *os << c.robot << " " << to_string(c.family) << " " << region_name(c.region) << " " << c.speed_min << "–"
      << c.speed_max << " m/s";
}

std::string cell_name(const testing::TestParamInfo<Cell>& info) {
  const Cell& c = info.param;
  std::string name = c.robot + "_" + std::string(to_string(c.family));
  if (c.region != MeetRegion::Any)
    name += std::string("_") + region_name(c.region) + "_" +
            std::to_string(static_cast<int>(100 * c.speed_min)) + "to" +
            std::to_string(static_cast<int>(100 * c.speed_max)) + "cms";
  return name;
}

class PropertyRuns : public testing::TestWithParam<Cell> {};

TEST_P(PropertyRuns, OverGeneratedProblems) {
  const Cell& cell = GetParam();
  const int per_cell = env_int("NULLSPACE_PROPERTY_PER_CELL", kDefaultPerCell);
  const int first_seed = env_int("NULLSPACE_PROPERTY_FIRST_SEED", 1);
  const int jobs = std::max(1, env_int("NULLSPACE_PROPERTY_JOBS", 2));
  const std::string family(to_string(cell.family));
  const std::string dir =
      testing::TempDir() + (kLong ? "/property-long-" : "/property-") + cell.robot + "-" + family +
      (cell.region == MeetRegion::Any ? "" : std::string("-") + region_name(cell.region)) +
      (cell.contact_free_only ? "-" + std::to_string(static_cast<int>(100 * cell.speed_min)) : "");
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);

  const auto t0 = std::chrono::steady_clock::now();
  ProblemSpec spec;
  spec.urdf = test::source_path("models/urdf/" + cell.robot + ".urdf");
  spec.scene_dir = dir;
  spec.family = cell.family;
  spec.meet_region = cell.region;
  spec.speed_min = cell.speed_min;
  spec.speed_max = cell.speed_max;
  const std::vector<GeneratedProblem> problems =
      generate_problems(spec, static_cast<std::uint64_t>(first_seed), per_cell);
  int rejected = 0;
  std::map<std::string, int> reasons;
  std::vector<std::string> files;
  for (const GeneratedProblem& g : problems) {
    rejected += g.rejected();
    for (const auto& [k, v] : g.rejections) reasons[k] += v;
    const std::string file = dir + "/" + g.scene.name + ".yaml";
    std::ofstream(file) << g.yaml;
    files.push_back(file);
    // Every generated file is a valid scene for `nullspace check`.
    const auto c = test::run_nullspace("check '" + file + "'");
    EXPECT_EQ(c.status, 0) << file << "\n" << c.err;
  }
  const double generate_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // Every run, `jobs` at a time.
  std::vector<Method> ms;
  for (const Method& m : methods()) {
    if (!cell.contact_free_only || m.contact_free()) ms.push_back(m);
  }
  const std::size_t total = problems.size() * ms.size();
  std::vector<RunOutcome> outcomes(total);
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t k = next++; k < total; k = next++) {
      const std::size_t p = k / ms.size(), mi = k % ms.size();
      const Method& method = ms[mi];
      const std::string out = dir + "/" + problems[p].scene.name + "/" + method.strategy + "-" +
                              method.controller + (method.avoidance.empty() ? "" : "-" + method.avoidance);
      std::string args =
          "run '" + files[p] + "' --strategy " + method.strategy + " --controller " + method.controller;
      if (!method.avoidance.empty()) args += " --avoidance " + method.avoidance;
      const auto r = test::run_nullspace(args + " -o '" + out + "'");
      outcomes[k] = judge(method, r, out, problems[p]);
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < jobs; ++j) threads.emplace_back(worker);
  for (auto& t : threads) t.join();
  const double total_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  // The table: per method, runs, successes, and the runs that violate each property.
  std::string table = "\n### " + cell.robot + " × " + family +
                      (cell.region == MeetRegion::Any
                           ? std::string()
                           : std::string(" near the ") + region_name(cell.region) + " at " +
                                 std::to_string(static_cast<int>(100 * cell.speed_min)) + "–" +
                                 std::to_string(static_cast<int>(100 * cell.speed_max)) + " cm/s") +
                      ": " + std::to_string(problems.size()) + " problems (" + std::to_string(rejected) +
                      " draws rejected";
  for (const auto& [k, v] : reasons) table += "; " + k + ": " + std::to_string(v);
  table += "), generated in " + std::to_string(static_cast<int>(generate_s)) + " s, all runs in " +
           std::to_string(static_cast<int>(total_s)) + " s\n\n";
  table += "| method | runs | success | collided | outrun | touched only |";
  for (int p = 0; p < kNumProperties; ++p) table += std::string(" ") + kPropertyNames[p] + " |";
  table += "\n|---|---|---|---|---|---|";
  for (int p = 0; p < kNumProperties; ++p) table += "---|";
  table += "\n";
  for (std::size_t mi = 0; mi < ms.size(); ++mi) {
    int success = 0, collided = 0, outrun = 0, touched = 0, count[kNumProperties] = {};
    for (std::size_t p = 0; p < problems.size(); ++p) {
      const RunOutcome& o = outcomes[p * ms.size() + mi];
      success += o.success;
      collided += o.collided;
      outrun += o.outrun;
      touched += o.touched && !o.collided;
      for (int q = 0; q < kNumProperties; ++q)
        count[q] += o.violated[q] && applies(ms[mi], static_cast<Property>(q));
    }
    table += "| ";
    table += ms[mi].label();
    table += " | " + std::to_string(problems.size());
    table += " | " + std::to_string(success);
    table += " | " + std::to_string(collided);
    table += " | " + std::to_string(outrun);
    table += " | " + std::to_string(touched);
    table += " |";
    for (int q = 0; q < kNumProperties; ++q) {
      table += " ";
      table += applies(ms[mi], static_cast<Property>(q)) ? std::to_string(count[q]) : std::string("–");
      table += " |";
    }
    table += "\n";
  }
  std::printf("%s", table.c_str());
  std::fflush(stdout);
  if (const char* report = std::getenv("NULLSPACE_PROPERTY_REPORT"); report && *report) {
    static std::mutex mutex;
    std::lock_guard<std::mutex> lock(mutex);
    std::ofstream(report, std::ios::app) << table;
  }

  // The assertions.
  for (std::size_t k = 0; k < total; ++k) {
    const RunOutcome& o = outcomes[k];
    for (int q = 0; q < kNumProperties; ++q) {
      if (o.violated[q] && applies(ms[k % ms.size()], static_cast<Property>(q))) {
        ADD_FAILURE() << problems[k / ms.size()].scene.name << ", " << ms[k % ms.size()].label() << ": "
                      << o.detail;
        break;
      }
    }
  }
}

#ifdef NULLSPACE_PROPERTY_LONG
INSTANTIATE_TEST_SUITE_P(
    Long, PropertyRuns,
    testing::Values(Cell{"planar4r", ProblemFamily::Surprise}, Cell{"planar4r", ProblemFamily::Crossing},
                    Cell{"lwr4", ProblemFamily::Surprise}, Cell{"lwr4", ProblemFamily::Crossing},
                    Cell{"panda", ProblemFamily::Surprise}, Cell{"panda", ProblemFamily::Crossing}),
    cell_name);
#else
// The slice: one problem for each robot, both families among them (35 s with two runs at a time).
INSTANTIATE_TEST_SUITE_P(Slice, PropertyRuns,
                         testing::Values(Cell{"planar4r", ProblemFamily::Crossing},
                                         Cell{"lwr4", ProblemFamily::Surprise},
                                         Cell{"panda", ProblemFamily::Crossing}),
                         cell_name);
#endif

// Item 3 of the reactive-control issue: unknown balls crossing the plan near the base, the middle
// and the tip of each arm, slow (2–10 cm/s) and fast (10–30 cm/s), every property asserted for the
// three methods that must not touch them (hybrid exact, redefined, virtual-force). The long suite
// runs all 18 cells (planar 4R, LWR, Panda; NULLSPACE_PROPERTY_PER_CELL problems each); the CI
// slice runs the Panda's six, one problem each. Measured on the first problem of each cell: the
// Panda's 18 runs keep every property; on the planar 4R and the LWR virtual-force touches the ball
// in 3 of 12 cells (planar 4R base 10–30 and middle 2–10 cm/s, LWR base 2–10 cm/s) and on the
// planar 4R's base 10–30 cm/s cell exact and redefined too (a 29 cm/s ball at link 1).
std::vector<Cell> moving_cells(bool all_robots) {
  std::vector<Cell> cells;
  for (const char* robot : {"planar4r", "lwr4", "panda"}) {
    if (!all_robots && std::string(robot) != "panda") continue;
    for (MeetRegion region : {MeetRegion::Base, MeetRegion::Middle, MeetRegion::Tip}) {
      for (const auto& [lo, hi] : {std::pair{0.02, 0.10}, std::pair{0.10, 0.30}}) {
        cells.push_back(Cell{robot, ProblemFamily::Crossing, region, lo, hi, true});
      }
    }
  }
  return cells;
}
INSTANTIATE_TEST_SUITE_P(Moving, PropertyRuns, testing::ValuesIn(moving_cells(kLong)), cell_name);

}  // namespace
}  // namespace nullspace
