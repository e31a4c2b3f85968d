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

Scene scene_from(const std::string& text) {
  return load_scene_from_string(text, test::source_path("world/scenes/blocked_wall_test.yaml"));
}

Episode run(const Scene& scene, const std::string& strategy, RunOverrides o = {}) {
  o.strategy = strategy;
  return run_episode(scene, resolve_settings(scene, o));
}

// The smallest true distance (Bullet, exact) from the robot to any obstacle of the scene over the
// trajectory, sampled every millisecond of its time; the obstacles at their pose at time t_obstacles.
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
    EXPECT_GE(first["planned_at"].get<double>(), first["t"].get<double>());
    ASSERT_EQ(replan.replanned.size(), replan.metrics["replans"].get<std::size_t>());
  }
}

TEST(Replan, EveryReplannedPathClearsEveryObstacleWhenReCheckedDensely) {
  // Kinematic and dynamic, exact sensing and the depth camera's online map.
  const std::string base = blocked_wall_text();
  const std::string camera =
      "sensing:\n  mode: octomap\n  sensor: {xyz: [0.6, 1.8, 0.9], rpy: [0, 0.46, -1.5708]}\n"
      "  fov_deg: [60, 56]\n  range_m: 3.0\n";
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
  if (test::kSanitized) {
    EXPECT_GE(successes, hybrid_successes);  // two problems only
  } else {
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
  double gap = kReplanBackoff;
  for (std::size_t k = 1; k < events.size(); ++k) {
    // Each replan waits for the back-off after the hand-over of the one before, doubled each time.
    EXPECT_GE(events[k]["t"].get<double>() - events[k - 1]["planned_at"].get<double>(), gap - 1e-9);
    gap *= 2.0;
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
