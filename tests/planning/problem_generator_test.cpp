// The seeded problem generator (planning/problem_generator.hpp): the same seed gives the same
// bytes, every problem loads and is valid, and its unknown ball sits on the planned motion.
#include "nullspace/planning/problem_generator.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <ostream>
#include <set>
#include <string>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/planning/planning_world.hpp"
#include "nullspace/planning/time_parameterization.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene_states.hpp"
#include "nullspace/world/simulation.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

struct Case {
  std::string robot;
  ProblemFamily family;
};

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.robot << " " << to_string(c.family);
}

std::string case_name(const testing::TestParamInfo<Case>& info) {
  std::string name = info.param.robot + "_" + std::string(to_string(info.param.family));
  std::replace(name.begin(), name.end(), '-', '_');  // moving-blocker: a test name has no '-'
  return name;
}

ProblemSpec spec_for(const Case& c) {
  ProblemSpec spec;
  spec.urdf = test::source_path("models/urdf/" + c.robot + ".urdf");
  spec.scene_dir = testing::TempDir();
  spec.family = c.family;
  return spec;
}

// The true distance between the robot at q and the scene's obstacles (those listed) at time t.
double clearance(const Scene& scene, const std::vector<Obstacle>& obstacles, const Eigen::VectorXd& q,
                 double t) {
  Simulation sim(scene.model, obstacles, SimulationOptions{});
  sim.reset(q, Eigen::VectorXd::Zero(q.size()), t);
  double c = sim.ground_truth().min_distance;
  for (const Contact& k : sim.ground_truth().contacts) c = std::min(c, -k.depth);
  return c;
}

bool has_ball(ProblemFamily f) {
  return f == ProblemFamily::Surprise || f == ProblemFamily::Crossing;
}

bool is_blocker(ProblemFamily f) {
  return f == ProblemFamily::Blocked || f == ProblemFamily::MovingBlocker;
}

// Blocked and moving-blocker: an unknown wall that the plan's tip runs into at the meeting time
// (where a sliding one has arrived by then), clear of the start and the goal, that does not run
// into the arm on its way in, with a route around it: a plan over the scene with the wall known
// where it ends up, which a dense Bullet re-check finds clear of it.
void check_blocker(const GeneratedProblem& g, const ProblemSpec& spec, bool moving) {
  const Scene& scene = g.scene;
  ASSERT_GE(g.unknown_obstacle, 0);
  const Obstacle& wall = scene.world.obstacles[g.unknown_obstacle];
  EXPECT_FALSE(wall.known);
  EXPECT_EQ(wall.shape, ObstacleShape::Box);
  EXPECT_EQ(wall.moving(), moving);
  const Eigen::VectorXd& start = scene.robot.start;
  const Eigen::VectorXd& end = g.plan.points.back().q;
  const double duration = g.plan.duration();
  const double settled = moving ? wall.motion.back().t : 0.0;
  EXPECT_GE(clearance(scene, {wall}, start, 0.0), spec.unknown_clearance - 1e-3);
  EXPECT_GE(clearance(scene, {wall}, end, std::max(duration, settled)), spec.unknown_clearance - 1e-3);
  EXPECT_GE(g.meet_fraction, spec.fraction_min - 1e-3);
  EXPECT_LE(g.meet_fraction, spec.fraction_max + 1e-3);
  EXPECT_LE(settled, g.meet_time) << "a sliding wall has closed the corridor before the tip gets there";
  EXPECT_LT((wall.pose_at(g.meet_time).p - g.meet_point).norm(), 2e-3);
  EXPECT_LT(clearance(scene, {wall}, g.meet_q, g.meet_time), 0.0) << "the plan runs into the wall";
  const int n = scene.model.dof();
  Eigen::VectorXd q(n), qd(n);
  for (double t = 0.0; moving && t <= settled; t += 0.01) {
    g.plan.sample(t, q, qd);
    EXPECT_GE(clearance(scene, {wall}, q, t), 0.0) << "the sliding wall hits the arm at " << t;
  }
  // A route around it.
  Scene known = scene;
  Obstacle& placed = known.world.obstacles[g.unknown_obstacle];
  placed.known = true;
  placed.X_WO = wall.pose_at(1e9);
  placed.motion.clear();
  PlanningWorld world(known);
  world.set_margin(run_plan_margin(world, known, spec.safety_distance + spec.plan_margin));
  PlannerOptions po;
  po.timing = default_timing(scene.model, spec.plan_velocity_scale);
  po.max_iterations = spec.plan_iterations;
  po.time = 30.0;
  po.seed = spec.plan_seed;
  Planner planner(scene.model, world.checker(), po);
  const PlanResult r = planner.plan(start, {scene.goal.joints});
  ASSERT_EQ(r.status, PlanStatus::Solved) << r.message;
  double least = 1e9;
  for (double t = 0.0; t <= r.trajectory.duration(); t += 2e-3) {
    r.trajectory.sample(t, q, qd);
    least = std::min(least, clearance(known, {placed}, q, 0.0));
  }
  EXPECT_GT(least, 0.0) << "the route around the wall is clear of it";
}

// Under the sanitizers, one problem per case and the ball and blocker families only (the
// structures' draws cost the most, and run the same code).
class ProblemGenerator : public testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    if (test::kSanitized && !has_ball(GetParam().family) && !is_blocker(GetParam().family))
      GTEST_SKIP() << "sanitized tree: ball families only";
  }
};

TEST_P(ProblemGenerator, SameSeedSameBytesAndOtherSeedsDiffer) {
  const ProblemSpec spec = spec_for(GetParam());
  const GeneratedProblem a = generate_problem(spec, 11);
  const GeneratedProblem b = generate_problem(spec, 11);
  EXPECT_EQ(a.yaml, b.yaml);
  EXPECT_EQ(a.draw_seed, b.draw_seed);
  EXPECT_EQ(a.draw_seed, a.seed + static_cast<std::uint64_t>(a.rejected()));  // redrawn from the next seed
  // The accepted draw alone gives the same bytes.
  const ProblemDraw d = draw_problem(spec, a.draw_seed);
  ASSERT_TRUE(d.accepted) << d.reason;
  EXPECT_EQ(d.problem.yaml, a.yaml);
  if (!has_ball(GetParam().family)) return;  // the rest as for every family; the structures' draws cost more
  // Consecutive problems are distinct draws with distinct bytes.
  const std::vector<GeneratedProblem> list = generate_problems(spec, a.draw_seed + 1, 2);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_GT(list[1].draw_seed, list[0].draw_seed);
  EXPECT_NE(list[0].yaml, a.yaml);
  EXPECT_NE(list[1].yaml, list[0].yaml);
}

TEST_P(ProblemGenerator, EveryProblemIsValidAndItsBallIsOnThePlannedMotion) {
  const ProblemSpec spec = spec_for(GetParam());
  const std::vector<GeneratedProblem> problems = generate_problems(spec, 1,
                                                                   test::kSanitized              ? 1
                                                                   : has_ball(GetParam().family) ? 3
                                                                                                 : 2);
  for (const GeneratedProblem& g : problems) {
    SCOPED_TRACE(g.scene.name);
    std::string rejected;
    for (const auto& [reason, count] : g.rejections) rejected += "; " + reason + ": " + std::to_string(count);
    std::printf("%s: %d draws rejected%s\n", g.scene.name.c_str(), g.rejected(), rejected.c_str());
    const Scene reloaded = load_scene_from_string(g.yaml, g.scene.path);  // the text loads
    const Scene& scene = g.scene;
    EXPECT_EQ(reloaded.name, scene.name);
    const RobotModel& model = scene.model;

    // `nullspace check`'s validation: start and goal within the limits, not in collision.
    const CollisionSpace space = CollisionSpace::build(scene);
    CollisionChecker checker = CollisionChecker::for_scene(scene, space);
    EXPECT_NO_THROW(check_scene_states(scene, checker));

    // Start and goal clear of every obstacle, known or not, by the safety distance (the goal as
    // the plan ends at it, while the ball is where it is then and later).
    ASSERT_FALSE(g.plan.points.empty());
    const Eigen::VectorXd& start = scene.robot.start;
    const Eigen::VectorXd& end = g.plan.points.back().q;
    const double duration = g.plan.duration();
    EXPECT_LT((g.plan.points.front().q - start).norm(), 1e-9);
    EXPECT_LT((end - scene.goal.joints).norm(), 1e-9);
    EXPECT_GE(clearance(scene, scene.world.obstacles, start, 0.0), spec.safety_distance);
    EXPECT_GE(clearance(scene, scene.world.obstacles, end, duration), spec.safety_distance);
    for (const auto& p : g.plan.points) {
      for (int i = 0; i < model.dof(); ++i) {
        EXPECT_GE(p.q[i], model.lower_limits()[i] - 1e-9);
        EXPECT_LE(p.q[i], model.upper_limits()[i] + 1e-9);
      }
    }
    // The planar 4R moves in the x–z plane: its goal controls x and z.
    if (GetParam().robot == "planar4r") {
      EXPECT_EQ(scene.goal.axes, (std::vector<int>{0, 2}));
    } else {
      EXPECT_EQ(scene.goal.axes, (std::vector<int>{0, 1, 2}));
    }
    if (is_blocker(GetParam().family)) {
      check_blocker(g, spec, GetParam().family == ProblemFamily::MovingBlocker);
      continue;
    }
    if (!has_ball(GetParam().family)) {
      // Known obstacles only: the family's own are there, named after it.
      EXPECT_EQ(g.unknown_obstacle, -1);
      int own = 0;
      for (const Obstacle& o : scene.world.obstacles) {
        EXPECT_TRUE(o.known);
        own += o.name.rfind(std::string(to_string(GetParam().family)), 0) == 0;
      }
      EXPECT_GE(own, GetParam().family == ProblemFamily::Clutter ? 1 : 2);
      continue;
    }
    ASSERT_GE(g.unknown_obstacle, 0);
    const Obstacle& ball = scene.world.obstacles[g.unknown_obstacle];
    EXPECT_FALSE(ball.known);
    EXPECT_EQ(ball.shape, ObstacleShape::Sphere);
    EXPECT_GE(ball.radius, spec.radius_min - 1e-9);
    EXPECT_LE(ball.radius, spec.radius_max + 1e-9);
    EXPECT_GE(clearance(scene, {ball}, start, 0.0), spec.unknown_clearance - 1e-3);
    EXPECT_GE(clearance(scene, {ball}, end, std::max(duration, ball.moving() ? ball.motion.back().t : 0.0)),
              spec.unknown_clearance - 1e-3);

    // The ball meets the planned motion: at the chosen time its centre is on the chosen link, so
    // the robot on its plan penetrates it (tracking the plan blindly would hit it).
    EXPECT_GE(g.meet_fraction, spec.fraction_min - 1e-3);
    EXPECT_LE(g.meet_fraction, spec.fraction_max + 1e-3);
    EXPECT_LT((ball.pose_at(g.meet_time).p - g.meet_point).norm(), 2e-3);
    EXPECT_LT(clearance(scene, {ball}, g.meet_q, g.meet_time), -0.5 * ball.radius);
    if (GetParam().family == ProblemFamily::Crossing) {
      ASSERT_TRUE(ball.moving());
      const double speed = ball.velocity_at(g.meet_time).norm();
      EXPECT_NEAR(speed, g.speed, 0.01 * g.speed + 1e-3);
      EXPECT_GE(speed, spec.speed_min - 1e-3);
      EXPECT_LE(speed, spec.speed_max + 1e-3);
    } else {
      EXPECT_FALSE(ball.moving());
    }
    if (GetParam().robot == "planar4r") {
      EXPECT_NEAR(ball.pose_at(g.meet_time).p.y(), 0.0, 1e-6);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Robots, ProblemGenerator,
    testing::Values(Case{"planar4r", ProblemFamily::Surprise}, Case{"planar4r", ProblemFamily::Crossing},
                    Case{"lwr4", ProblemFamily::Surprise}, Case{"lwr4", ProblemFamily::Crossing},
                    Case{"panda", ProblemFamily::Surprise}, Case{"panda", ProblemFamily::Crossing}),
    case_name);

// The families of known obstacles only, on the same robots.
INSTANTIATE_TEST_SUITE_P(
    Structures, ProblemGenerator,
    testing::Values(Case{"planar4r", ProblemFamily::Trap}, Case{"planar4r", ProblemFamily::Shelf},
                    Case{"planar4r", ProblemFamily::Window}, Case{"planar4r", ProblemFamily::Clutter},
                    Case{"lwr4", ProblemFamily::Trap}, Case{"lwr4", ProblemFamily::Shelf},
                    Case{"lwr4", ProblemFamily::Window}, Case{"lwr4", ProblemFamily::Clutter},
                    Case{"panda", ProblemFamily::Trap}, Case{"panda", ProblemFamily::Shelf},
                    Case{"panda", ProblemFamily::Window}, Case{"panda", ProblemFamily::Clutter}),
    case_name);

// The unknown walls that close the planned corridor (what the replan strategy is for).
INSTANTIATE_TEST_SUITE_P(Blockers, ProblemGenerator,
                         testing::Values(Case{"planar4r", ProblemFamily::Blocked},
                                         Case{"lwr4", ProblemFamily::Blocked},
                                         Case{"panda", ProblemFamily::Blocked},
                                         Case{"panda", ProblemFamily::MovingBlocker},
                                         Case{"lwr4", ProblemFamily::MovingBlocker}),
                         case_name);

TEST(ProblemGenerator, FamiliesOfOneSeedShareStartGoalAndKnownObstacles) {
  ProblemSpec spec = spec_for({"lwr4", ProblemFamily::Surprise});
  const ProblemDraw s = draw_problem(spec, 5);
  spec.family = ProblemFamily::Crossing;
  const ProblemDraw c = draw_problem(spec, 5);
  if (!s.accepted || !c.accepted) GTEST_SKIP() << "seed 5 rejected: " << s.reason << " / " << c.reason;
  EXPECT_EQ(s.problem.scene.robot.start, c.problem.scene.robot.start);
  EXPECT_EQ(s.problem.scene.goal.joints, c.problem.scene.goal.joints);
  EXPECT_EQ(s.problem.plan.duration(), c.problem.plan.duration());
}

// The ball meets a link of the chosen third of the chain (base, middle, tip), at a speed in the
// chosen range; the chain is the tip's support with collision shapes, parents first.
TEST(ProblemGenerator, TheBallMeetsTheChosenThirdOfTheChainAtTheChosenSpeed) {
  const int seeds = test::kSanitized ? 1 : 3;
  for (const char* robot : {"planar4r", "lwr4", "panda"}) {
    for (const auto& [region, third] :
         {std::pair{MeetRegion::Base, 0}, std::pair{MeetRegion::Middle, 1}, std::pair{MeetRegion::Tip, 2}}) {
      ProblemSpec spec = spec_for({robot, ProblemFamily::Crossing});
      spec.meet_region = region;
      spec.speed_min = 0.1;
      spec.speed_max = 0.2;
      for (int seed = 1; seed <= seeds; ++seed) {
        SCOPED_TRACE(std::string(robot) + " third " + std::to_string(third) + " seed " +
                     std::to_string(seed));
        const GeneratedProblem g = generate_problem(spec, static_cast<std::uint64_t>(seed));
        const RobotModel& model = g.scene.model;
        std::vector<int> support = model.support(model.frames()[g.scene.robot.tip_frame].body);
        std::sort(support.begin(), support.end());  // parents first
        std::vector<int> chain;
        for (int b : support) {
          bool shaped = false;
          for (const CollisionShape& sh : model.collision_shapes()) shaped = shaped || sh.body == b;
          if (shaped) chain.push_back(b);
        }
        const int m = static_cast<int>(chain.size());
        int k = -1;
        for (int i = 0; i < m; ++i) {
          if (model.bodies()[chain[i]].name == g.meet_link) k = i;
        }
        ASSERT_GE(k, 0) << g.meet_link << " is not on the chain";
        EXPECT_EQ((3 * k) / m, third) << g.meet_link << ": body " << k << " of " << m;
        EXPECT_GE(g.speed, spec.speed_min);
        EXPECT_LE(g.speed, spec.speed_max);
      }
    }
  }
}

TEST(ProblemGenerator, ATreeWithANamedTip) {
  ProblemSpec spec = spec_for({"dual_arm", ProblemFamily::Crossing});
  spec.tip = "left_tip";
  const GeneratedProblem g = generate_problem(spec, 1);
  EXPECT_NE(g.yaml.find("  tip: left_tip\n"), std::string::npos);
  EXPECT_EQ(g.scene.robot.tip, "left_tip");
  ASSERT_GE(g.unknown_obstacle, 0);
  // The ball meets a link that moves the left tip.
  const RobotModel& model = g.scene.model;
  const int tip_body = model.frames()[g.scene.robot.tip_frame].body;
  bool on_chain = false;
  for (int b : model.support(tip_body)) on_chain = on_chain || model.bodies()[b].name == g.meet_link;
  EXPECT_TRUE(on_chain) << g.meet_link;
}

TEST(ProblemGenerator, PoseGoalsAndBadSpecs) {
  ProblemSpec spec = spec_for({"panda", ProblemFamily::Surprise});
  spec.goal_form = GoalForm::Pose;
  const GeneratedProblem g = generate_problem(spec, 3);
  EXPECT_EQ(g.scene.goal.kind, GoalKind::Pose);
  EXPECT_NE(g.yaml.find("  pose: {xyz: "), std::string::npos);
  ProblemSpec bad = spec;
  bad.radius_min = 0.1;
  bad.radius_max = 0.05;
  EXPECT_THROW(generate_problem(bad, 1), std::invalid_argument);
  bad = spec;
  bad.tip = "no_such_link";
  EXPECT_THROW(generate_problem(bad, 1), std::invalid_argument);
  for (const std::string& name : problem_family_names()) EXPECT_EQ(to_string(problem_family(name)), name);
  EXPECT_THROW(problem_family("nope"), std::invalid_argument);
}

}  // namespace
}  // namespace nullspace
