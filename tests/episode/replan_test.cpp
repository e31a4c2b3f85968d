// The replan strategy (episode/replanner.hpp, docs/replanning.md): on a scene where an unknown
// wall closes the planned corridor, hybrid stalls or stops and replan reaches the goal without
// contact; every replanned path, re-checked densely in the Bullet simulation, clears every
// obstacle; the budget of replans and its back-off hold; the same scene gives the same run.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "nullspace/episode/episode.hpp"
#include "nullspace/episode/replanner.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/planning/problem_generator.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/simulation.hpp"
#include "test_util.hpp"

namespace nullspace::episode {
namespace {

std::string blocked_wall_text() {
  std::ifstream in(test::source_path("world/scenes/blocked_wall.yaml"));
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The depth camera of the octomap cases: it sees the whole wall from the start.
const char* kCamera =
    "sensing:\n  mode: octomap\n  sensor: {xyz: [0.6, 1.8, 0.9], rpy: [0, 0.46, -1.5708]}\n"
    "  fov_deg: [60, 56]\n  range_m: 3.0\n";

Scene scene_from(const std::string& text) {
  return load_scene_from_string(text, test::source_path("world/scenes/blocked_wall_test.yaml"));
}

Episode run(const Scene& scene, const std::string& strategy, RunOverrides o = {}) {
  o.strategy = strategy;
  return run_episode(scene, resolve_settings(scene, o));
}

// The smallest true distance (Bullet, exact) from the robot to any obstacle of the scene over the
// trajectory, sampled every millisecond of its time; the obstacles at their pose at time 0.
double dense_clearance(const Scene& scene, const JointTrajectory& path) {
  SimulationOptions so;
  so.self_collision = false;
  Simulation sim(scene.model, scene.world.obstacles, so);
  const int n = scene.model.dof();
  Eigen::VectorXd q(n), qd(n);
  double least = 1e9;
  for (double t = 0.0;; t += 1e-3) {
    const double tt = std::min(t, path.duration());
    path.sample(tt, q, qd);
    sim.reset(q, Eigen::VectorXd::Zero(n));
    least = std::min(least, sim.ground_truth().min_distance);
    if (tt >= path.duration()) break;
  }
  return least;
}

TEST(Replan, HybridIsStuckAtAnUnknownWallAndReplanReachesTheGoalWithoutContact) {
  const Scene scene = scene_from(blocked_wall_text());
  for (const char* avoidance : {"exact", "redefined", "approximate"}) {
    SCOPED_TRACE(avoidance);
    RunOverrides o;
    o.avoidance = avoidance;
    const Episode hybrid = run(scene, "hybrid", o);
    EXPECT_FALSE(hybrid.success());
    const std::string end = hybrid.metrics["end_reason"];
    EXPECT_TRUE(end == "protective stop" || end == "time limit") << end;
    EXPECT_EQ(hybrid.metrics["replans"], 0);

    const Episode replan = run(scene, "replan", o);
    EXPECT_TRUE(replan.success()) << replan.metrics.dump(1);
    EXPECT_EQ(replan.metrics["contact_steps"], 0);
    EXPECT_FALSE(replan.metrics["protective_stop"].get<bool>());
    ASSERT_GE(replan.metrics["replans"].get<int>(), 1);
    const nlohmann::json& first = replan.metrics["replan_events"][0];
    EXPECT_EQ(first["trigger"], "plan blocked");
    EXPECT_EQ(first["status"], "solved");
    EXPECT_EQ(first["perceived"], 1);  // the wall
    // The wall is sensed only once a link comes within d_o: not at the start.
    EXPECT_GT(first["t"].get<double>(), 0.1);
    // Braked within kMaxBraking, then planned.
    EXPECT_LE(first["planned_at"].get<double>() - first["t"].get<double>(), kMaxBraking + 2e-3);
    ASSERT_EQ(replan.replanned.size(), replan.metrics["replans"].get<std::size_t>());
  }
}

TEST(Replan, EveryReplannedPathClearsEveryObstacleWhenReCheckedDensely) {
  // Kinematic and dynamic, exact sensing and the depth camera's online map.
  const std::string base = blocked_wall_text();
  const std::string camera = kCamera;
  struct Case {
    std::string text, controller;
  };
  for (const Case& c : {Case{base, "kinematic"}, Case{base, "dynamic"}, Case{base + camera, "kinematic"}}) {
    SCOPED_TRACE(c.controller + (c.text.size() > base.size() ? " octomap" : " exact"));
    const Scene scene = scene_from(c.text);
    RunOverrides o;
    o.controller = c.controller;
    const Episode e = run(scene, "replan", o);
    EXPECT_TRUE(e.success()) << e.metrics.dump(1);
    ASSERT_FALSE(e.replanned.empty());
    for (const JointTrajectory& path : e.replanned) {
      const double d = dense_clearance(scene, path);
      EXPECT_GT(d, 0.0) << "a replanned path passes through an obstacle";
    }
  }
}

// Generated problems nobody tuned for (planning/problem_generator.hpp): an unknown wall across
// the plan with a route around it, static or sliding in. replan never touches it, keeps every
// limit, and every path it plans around a static wall clears it in a dense Bullet re-check.
TEST(Replan, OnGeneratedBlockedProblemsItNeverTouchesTheWallAndKeepsEveryLimit) {
  int successes = 0, hybrid_successes = 0, runs = 0;
  for (ProblemFamily family : {ProblemFamily::Blocked, ProblemFamily::MovingBlocker}) {
    ProblemSpec spec;
    spec.urdf = test::source_path("models/urdf/panda.urdf");
    spec.scene_dir = testing::TempDir();
    spec.family = family;
    for (const GeneratedProblem& g : generate_problems(spec, 7, test::kSanitized ? 1 : 5)) {
      SCOPED_TRACE(g.scene.name);
      RunOverrides o;
      o.strategy = "replan";
      const RunSettings settings = resolve_settings(g.scene, o);
      const Episode e = run_episode(g.scene, settings, &g.plan, g.plan_time_s);
      ++runs;
      EXPECT_EQ(e.metrics["contact_steps"], 0) << e.metrics["end_detail"].dump();
      EXPECT_TRUE(e.metrics["limits_exceeded"].empty()) << e.metrics["limits_exceeded"].dump();
      successes += e.success();
      o.strategy = "hybrid";
      hybrid_successes +=
          run_episode(g.scene, resolve_settings(g.scene, o), &g.plan, g.plan_time_s).success();
      if (family != ProblemFamily::Blocked) continue;
      for (const JointTrajectory& path : e.replanned) EXPECT_GT(dense_clearance(g.scene, path), 0.0);
    }
  }
  std::printf("replan %d of %d successes, hybrid %d\n", successes, runs, hybrid_successes);
  // Over the ten problems replan succeeds more often than hybrid (7 against 4 when written); the
  // sanitized tree runs two, too few for a comparison, and checks the safety properties only.
  if (!test::kSanitized) {
    EXPECT_GT(successes, hybrid_successes);
  }
}

TEST(Replan, TheBudgetOfReplansAndItsBackOffHold) {
  // An unknown box over the goal: every replan finds the goal blocked by what it perceived.
  const std::string text =
      blocked_wall_text() +
      "    - {name: lid, shape: box, size: [0.3, 0.3, 0.02], pose: {xyz: [0.47, -0.4, 0.42]}, "
      "known: false}\n"
      "    - {name: cup, shape: sphere, radius: 0.03, pose: {xyz: [0.47, -0.4, 0.34]}, "
      "known: false}\n"
      "plan: {replans: 3}\ncontrol: {time_limit: 20}\n";
  const Scene scene = scene_from(text);
  const Episode e = run(scene, "replan");
  EXPECT_FALSE(e.success());
  const nlohmann::json& events = e.metrics["replan_events"];
  ASSERT_EQ(e.metrics["replans"], 3) << events.dump(1);
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0]["status"], "solved");  // around the wall
  for (std::size_t k = 1; k < events.size(); ++k) EXPECT_EQ(events[k]["status"], "invalid goal");
  const double latency = resolve_settings(scene, {}).replan_time;
  double gap = kReplanBackoff;
  for (std::size_t k = 1; k < events.size(); ++k) {
    // Each replan waits for the back-off after the hand-over of the one before (the planning
    // latency after it planned), doubled each time.
    const double handed_over = events[k - 1]["planned_at"].get<double>() + latency;
    EXPECT_GE(events[k]["t"].get<double>() - handed_over, gap - 2e-3) << k;
    gap *= 2.0;
  }
}

// A second unknown obstacle on the new plan's way, perceived while the back-off after the first
// replan runs: the blocked plan is still seen (and replanned) once the back-off is over, not
// left to a stall.
TEST(Replan, AnObstacleSeenDuringTheBackOffStillBlocksThePlanAfterIt) {
  const Scene scene =
      scene_from(blocked_wall_text() +
                 "    - {name: ball, shape: sphere, radius: 0.04, pose: {xyz: [0.614, 0.10, 0.57]}, "
                 "known: false}\n");
  const Episode e = run(scene, "replan");
  const nlohmann::json& events = e.metrics["replan_events"];
  ASSERT_GE(events.size(), 2u) << events.dump(1);
  EXPECT_EQ(events[0]["trigger"], "plan blocked");
  EXPECT_EQ(events[1]["trigger"], "plan blocked") << events.dump(1);
  EXPECT_TRUE(e.success()) << e.metrics.dump(1);
}

// The planner perceives what the sensor reports (docs/replanning.md): in octomap mode the voxels of
// a wall that a missed-obstacle fault hides do not block the plan until the fault ends.
TEST(Replan, InOctomapModeAMissedObstacleBlocksThePlanOnlyOnceTheFaultEnds) {
  const Scene scene = scene_from(blocked_wall_text() + kCamera);
  const auto first_blocked = [](const Episode& e) {
    for (const nlohmann::json& event : e.metrics["replan_events"]) {
      if (event["trigger"] == "plan blocked") return event["t"].get<double>();
    }
    return -1.0;
  };
  const Episode seen = run(scene, "replan");
  const double t_seen = first_blocked(seen);
  ASSERT_GE(t_seen, 0.0) << seen.metrics.dump(1);
  constexpr double kMissedFor = 0.5;
  ASSERT_LT(t_seen, kMissedFor);  // without the fault, the camera's first map blocks the plan

  RunOverrides o;
  o.faults = {fmt::format("missed-obstacle:obstacle=wall,for={}", kMissedFor)};
  const Episode missed = run(scene, "replan", o);
  const double t_missed = first_blocked(missed);
  EXPECT_GE(t_missed, kMissedFor - 1e-9) << missed.metrics["replan_events"].dump(1);
  // Once the fault ends the map's wall counts again, at the next comparison of the map.
  EXPECT_LE(t_missed, kMissedFor + kMapCheckPeriod + 1e-3) << missed.metrics["replan_events"].dump(1);
}

// Braking brings the arm to rest where it is: it does not go back to where the trigger fired.
TEST(Replan, BrakingStopsTheArmWithoutPullingItBack) {
  const Scene scene = scene_from(blocked_wall_text());
  for (const char* controller : {"kinematic", "dynamic"}) {
    SCOPED_TRACE(controller);
    RunOverrides o;
    o.controller = controller;
    const Episode e = run(scene, "replan", o);
    ASSERT_FALSE(e.record.replans.empty());
    const ReplanEvent& ev = e.record.replans.front();
    // The operational point's speed along its path while braking never rises by more than it
    // can within one tick's acceleration, and the arm is at rest within kMaxBraking.
    EXPECT_LT(ev.planned_at - ev.t, kMaxBraking - 1e-3) << "braked before the time cap";
    double previous = -1.0, rise = 0.0, ahead = 0.0, back = 0.0;
    Eigen::Vector3d p0 = Eigen::Vector3d::Zero(), v0 = Eigen::Vector3d::Zero();
    for (std::size_t k = 1; k < e.record.samples.size(); ++k) {
      const RunSample& a = e.record.samples[k - 1];
      const RunSample& b = e.record.samples[k];
      if (b.t <= ev.t || b.t > ev.planned_at) continue;
      if (previous < 0.0) {
        p0 = a.p_op;
        v0 = (b.p_op - a.p_op).normalized();
      }
      const double speed = (b.p_op - a.p_op).norm() / (b.t - a.t);
      if (previous >= 0.0) rise = std::max(rise, speed - previous);
      previous = speed;
      // How far along its direction of travel the point has come, and how much of it it gave back.
      const double along = (b.p_op - p0).dot(v0);
      ahead = std::max(ahead, along);
      back = std::max(back, ahead - along);
    }
    EXPECT_LT(rise, 0.01) << "m/s within a tick: the arm speeds up while braking";
    EXPECT_LT(back, 1e-3) << "m: braking pulled the arm back toward where the trigger fired";
  }
}

TEST(Replan, ExtraTasksAreRefused) {
  const Scene scene =
      scene_from(blocked_wall_text() + "control:\n  tasks:\n    - {kind: posture, priority: 3}\n");
  try {
    run(scene, "replan");
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("control.tasks"), std::string::npos) << e.what();
  }
}

TEST(Replan, TheSameSceneGivesTheSameRun) {
  const Scene scene = scene_from(blocked_wall_text());
  nlohmann::json a = run(scene, "replan").metrics, b = run(scene, "replan").metrics;
  for (nlohmann::json* m : {&a, &b}) {
    for (const char* key : {"wall_time_s", "control_step_us", "plan_time_s"}) m->erase(key);
    for (nlohmann::json& event : (*m)["replan_events"]) event.erase("plan_time_s");
  }
  EXPECT_EQ(a.dump(), b.dump());
}

TEST(Replan, ItsSettingsAreReadFromThePlanSectionAndChecked) {
  const Scene scene = scene_from(blocked_wall_text() + "plan: {replan_time: 0.2, replans: 2}\n");
  const RunSettings s = resolve_settings(scene, {});
  EXPECT_DOUBLE_EQ(s.replan_time, 0.2);
  EXPECT_EQ(s.max_replans, 2);
  for (const char* bad : {"plan: {replans: 1.5}\n", "plan: {replans: -1}\n", "plan: {replan_time: 0}\n"}) {
    SCOPED_TRACE(bad);
    const Scene b = scene_from(blocked_wall_text() + bad);
    try {
      resolve_settings(b, {});
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("blocked_wall_test.yaml:"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("plan.replan"), std::string::npos) << e.what();
    }
  }
  RunOverrides o;
  o.strategy = "replanning";
  EXPECT_THROW(resolve_settings(scene, o), InputError);
}

}  // namespace
}  // namespace nullspace::episode
