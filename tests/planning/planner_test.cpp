// The planner on small scenes: a planar 4R arm around a post and through a window, an
// infeasible scene, invalid starts and goals, a Cartesian goal for a 7-DOF arm, every planner,
// and reproducibility. Every returned path is re-checked densely by FCL (independent of the
// checker the planner used) and its timing against the limits.
#include "nullspace/planning/planner.hpp"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <ompl/base/MotionValidator.h>
#include <ompl/base/ScopedState.h>
#include <ompl/base/SpaceInformation.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <chrono>
#include <functional>
#include <random>

#include "fcl_checker.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/planning/collision_space_checker.hpp"
#include "nullspace/planning/ik.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "planning_test_util.hpp"
#include "sphere_checker.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string planar_scene(const std::string& obstacles, const std::string& start, const std::string& goal) {
  return fmt::format(R"(
robot:
  urdf: {}
  start: {}
goal:
  joints: {}
world:
  bounds: {{min: [-2.5, -1, -0.5], max: [2.5, 1, 2.5]}}
  obstacles:
    - {{name: floor, shape: box, size: [5, 1, 0.1], pose: {{xyz: [0, 0, -0.25]}}}}
{}
)",
                     test::source_path("models/urdf/planar4r.urdf"), start, goal, obstacles);
}

struct Solved {
  PlanResult result;
  test::RecheckResult recheck;
};

// Plans with the sphere checker, then re-checks with FCL and the limits.
Solved plan_and_recheck(const Scene& scene, PlannerOptions options,
                        const std::vector<Eigen::VectorXd>& goals) {
  test::SphereChecker checker(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  Planner planner(scene.model, checker, options);
  Solved s;
  s.result = planner.plan(scene.robot.start, goals);
  if (s.result.status == PlanStatus::Solved) {
    test::FclChecker fcl(scene.model, scene.world.obstacles, 0.0, checker.self_pairs());
    s.recheck = test::dense_recheck(fcl, s.result.trajectory);
    EXPECT_EQ(s.recheck.collisions, 0) << "first at t = " << s.recheck.first_collision_t;
    // The reported clearance is a lower bound (FCL sees the true shapes, the checker a cover).
    EXPECT_GE(s.recheck.min_distance, s.result.min_clearance - 1e-6);
    EXPECT_GT(s.result.min_clearance, 0.0);
    test::expect_within_limits(s.result.trajectory, planner.options().timing);
    EXPECT_LT((s.result.trajectory.points.front().q - scene.robot.start).norm(), 1e-12);
    EXPECT_GE(s.result.goal, 0);
    if (s.result.goal >= 0) {
      EXPECT_LT((s.result.trajectory.points.back().q - goals[s.result.goal]).norm(), 1e-9);
    }
  }
  return s;
}

const char* kPost = "    - {name: post, shape: box, size: [0.3, 0.4, 0.3], pose: {xyz: [0, 0, 1.5]}}";

TEST(Planner, PlanarArmAroundAPost) {
  const Scene scene = load_scene_from_string(
      planar_scene(kPost, "[0.5, 0.3, 0.2, 0.1]", "[2.6, -0.3, -0.2, -0.1]"), "post.yaml");
  const Solved s = plan_and_recheck(scene, {}, {scene.goal.joints});
  ASSERT_EQ(s.result.status, PlanStatus::Solved) << s.result.message;
  EXPECT_GT(s.recheck.samples, 100);
  // The straight line is blocked, so the path bends.
  EXPECT_GE(s.result.path.size(), 3u);
  EXPECT_EQ(s.result.trajectory.joint_names.front(), "planar4r_joint_1");
}

TEST(Planner, NarrowPassageThroughAWindow) {
  // A wall at x ∈ [0.9, 1.0] with a window around where the goal's third link crosses it.
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/planar4r.urdf"));
  RobotData data(model);
  Eigen::VectorXd goal(4);
  goal << 1.0, -0.6, -0.3, 0.2;
  forward_kinematics(model, data, goal);
  const Eigen::Vector3d a = data.X_WB[3].p, b = data.X_WB[4].p;  // joints 3 and 4
  const double z = a.z() + (0.95 - a.x()) / (b.x() - a.x()) * (b.z() - a.z());
  const double lo = z - 0.09, hi = z + 0.09;  // 18 cm for an 8 cm thick link
  const std::string wall = fmt::format(
      "    - {{name: wall_low, shape: box, size: [0.1, 0.4, {}], pose: {{xyz: [0.95, 0, {}]}}}}\n"
      "    - {{name: wall_high, shape: box, size: [0.1, 0.4, {}], pose: {{xyz: [0.95, 0, {}]}}}}",
      lo + 0.3, 0.5 * (lo - 0.3), 2.5 - hi, 0.5 * (hi + 2.5));
  const Scene scene = load_scene_from_string(
      planar_scene(wall, "[2.0, 0.5, 0.5, 0.5]", "[1.0, -0.6, -0.3, 0.2]"), "window.yaml");
  PlannerOptions options;
  // About 0.5 s in Release; the budget is wall-clock time, and under the sanitizers every check
  // is many times slower (10 s was not enough there).
  options.time = test::kSanitized ? 90.0 : 10.0;
  const Solved s = plan_and_recheck(scene, options, {scene.goal.joints});
  ASSERT_EQ(s.result.status, PlanStatus::Solved) << s.result.message;
  // Through the window: the clearance on the way is at most the window's slack.
  EXPECT_LT(s.result.min_checked_clearance, 0.05 + 1e-3);
}

TEST(Planner, InfeasibleSceneEndsWithinTheBudget) {
  // Two walls on rays from near the base enclose the goal's sector: link 1 cannot cross them.
  const std::string walls =
      "    - {name: wall_a, shape: box, size: [1.9, 0.4, 0.02], pose: {xyz: [1.028, 0, 0.704], rpy: [0, "
      "-0.6, 0]}}\n"
      "    - {name: wall_b, shape: box, size: [1.9, 0.4, 0.02], pose: {xyz: [0.212, 0, 1.232], rpy: [0, "
      "-1.4, 0]}}";
  const Scene scene =
      load_scene_from_string(planar_scene(walls, "[2.0, 0.3, 0.3, 0.3]", "[1.0, 0, 0, 0]"), "enclosed.yaml");
  test::SphereChecker checker(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  // How far past the budget a planner may end: its last iteration, which it does not cut short
  // (a PRM roadmap step connects a milestone to up to ten neighbours). Under the sanitizers every
  // check is many times slower, and CI runs two tests at a time: PRM ended 0.49 s late there once.
  const double slack = test::kSanitized ? 2.0 : 0.3;
  for (const std::string name : {"rrtconnect", "prm"}) {
    PlannerOptions options;
    options.planner = name;
    options.time = 0.5;
    Planner planner(scene.model, checker, options);
    const auto t0 = std::chrono::steady_clock::now();
    const PlanResult r = planner.plan(scene.robot.start, {scene.goal.joints});
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_EQ(r.status, PlanStatus::NotFound) << name << ": " << r.message;
    EXPECT_LT(elapsed, options.time + slack) << name;
    EXPECT_GE(elapsed, options.time * 0.9) << name;
    EXPECT_TRUE(r.trajectory.points.empty());
  }
}

TEST(Planner, StartOrGoalInCollisionNamesTheLinkAndTheObstacle) {
  const std::string block =
      "    - {name: block, shape: box, size: [0.3, 0.4, 0.3], pose: {xyz: [1.0, 0, 0]}}";
  // q = 0 lays the arm along +x through the block.
  const Scene scene =
      load_scene_from_string(planar_scene(block, "[1.5, 0, 0, 0]", "[0, 0, 0, 0]"), "block.yaml");
  test::SphereChecker checker(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  Planner planner(scene.model, checker);
  const PlanResult bad_goal = planner.plan(scene.robot.start, {scene.goal.joints});
  EXPECT_EQ(bad_goal.status, PlanStatus::InvalidGoal);
  EXPECT_EQ(bad_goal.collision.obstacle, "block");
  EXPECT_EQ(bad_goal.collision.link, "planar4r_link_2");
  EXPECT_NE(bad_goal.message.find("'planar4r_link_2'"), std::string::npos) << bad_goal.message;
  EXPECT_NE(bad_goal.message.find("'block'"), std::string::npos) << bad_goal.message;
  const PlanResult bad_start = planner.plan(scene.goal.joints, {scene.robot.start});
  EXPECT_EQ(bad_start.status, PlanStatus::InvalidStart);
  EXPECT_EQ(bad_start.collision.obstacle, "block");
  Eigen::VectorXd outside = scene.robot.start;
  outside[0] = 3.0;
  EXPECT_EQ(planner.plan(outside, {scene.robot.start}).status, PlanStatus::InvalidStart);
}

// smooth_corners against OMPL's PathSimplifier::smoothBSpline, the rule it follows: the same
// waypoints bit for bit on random Panda paths, with a motion predicate that refuses some of the
// moves (a motion whose midpoint has sin(7 q₀ + 3 q₃) > 0.4), through one to four passes.
TEST(Planner, SmoothCornersFollowsOmplsBSplineSmoothing) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
  const int n = model.dof();
  const MotionBound bound(model);
  auto space = std::make_shared<ompl::base::RealVectorStateSpace>(n);
  ompl::base::RealVectorBounds limits(n);
  for (int j = 0; j < n; ++j) {
    limits.setLow(j, model.lower_limits()[j]);
    limits.setHigh(j, model.upper_limits()[j]);
  }
  space->setBounds(limits);
  auto si = std::make_shared<ompl::base::SpaceInformation>(space);
  si->setStateValidityChecker([](const ompl::base::State*) { return true; });
  auto refused = [&](const double* a, const double* b) {
    const double q0 = 0.5 * (a[0] + b[0]), q3 = 0.5 * (a[3] + b[3]);
    return std::sin(7.0 * q0 + 3.0 * q3) > 0.4;
  };
  class Predicate : public ompl::base::MotionValidator {
   public:
    Predicate(const ompl::base::SpaceInformationPtr& si, std::function<bool(const double*, const double*)> f)
        : ompl::base::MotionValidator(si), refused_(std::move(f)) {}
    bool checkMotion(const ompl::base::State* a, const ompl::base::State* b) const override {
      return !refused_(a->as<ompl::base::RealVectorStateSpace::StateType>()->values,
                       b->as<ompl::base::RealVectorStateSpace::StateType>()->values);
    }
    bool checkMotion(const ompl::base::State*, const ompl::base::State*,
                     std::pair<ompl::base::State*, double>&) const override {
      return false;
    }

   private:
    std::function<bool(const double*, const double*)> refused_;
  };
  si->setMotionValidator(std::make_shared<Predicate>(si, refused));
  si->setup();
  std::mt19937 rng(5);
  int moved = 0, kept = 0;
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<Eigen::VectorXd> path;
    const int waypoints = 3 + trial % 6;
    for (int i = 0; i < waypoints; ++i) {
      Eigen::VectorXd q(n);
      for (int j = 0; j < n; ++j) {
        q[j] = std::uniform_real_distribution<double>(model.lower_limits()[j], model.upper_limits()[j])(rng);
      }
      path.push_back(q);
    }
    ompl::geometric::PathGeometric geometric(si);
    ompl::base::ScopedState<> s(space);
    for (const Eigen::VectorXd& q : path) {
      for (int j = 0; j < n; ++j) s[j] = q[j];
      geometric.append(s.get());
    }
    const int passes = 1 + trial % 4;
    ompl::geometric::PathSimplifier(si).smoothBSpline(geometric, passes);
    std::vector<Eigen::VectorXd> ours = path;
    smooth_corners(ours, passes, bound, [&](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
      return !refused(a.data(), b.data());
    });
    ASSERT_EQ(ours.size(), geometric.getStateCount()) << "trial " << trial;
    for (std::size_t i = 0; i < ours.size(); ++i) {
      const double* v = geometric.getState(i)->as<ompl::base::RealVectorStateSpace::StateType>()->values;
      for (int j = 0; j < n; ++j) ASSERT_EQ(ours[i][j], v[j]) << "trial " << trial << ", waypoint " << i;
      if (i % 2 == 0 && i > 0 && i + 1 < ours.size()) {
        // An even inner waypoint of the last pass moved unless a motion was refused.
        bool on_chord = true;
        for (int j = 0; j < n; ++j)
          on_chord = on_chord && ours[i][j] == 0.5 * (ours[i - 1][j] + ours[i + 1][j]);
        moved += !on_chord;
        kept += on_chord;
      }
    }
  }
  EXPECT_GT(moved, 20);
  EXPECT_GT(kept, 5);
}

TEST(Planner, SameSeedSamePath) {
  const Scene scene = load_scene_from_string(
      planar_scene(kPost, "[0.5, 0.3, 0.2, 0.1]", "[2.6, -0.3, -0.2, -0.1]"), "post.yaml");
  test::SphereChecker checker(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  PlannerOptions options;
  options.seed = 7;
  Planner planner(scene.model, checker, options);
  const PlanResult a = planner.plan(scene.robot.start, {scene.goal.joints});
  const PlanResult b = planner.plan(scene.robot.start, {scene.goal.joints});
  ASSERT_EQ(a.status, PlanStatus::Solved);
  ASSERT_EQ(b.status, PlanStatus::Solved);
  ASSERT_EQ(a.raw_path.size(), b.raw_path.size());
  for (std::size_t i = 0; i < a.raw_path.size(); ++i) EXPECT_EQ(a.raw_path[i], b.raw_path[i]);
  ASSERT_EQ(a.trajectory.points.size(), b.trajectory.points.size());
  for (std::size_t i = 0; i < a.trajectory.points.size(); ++i) {
    EXPECT_EQ(a.trajectory.points[i].q, b.trajectory.points[i].q);
    EXPECT_EQ(a.trajectory.points[i].t, b.trajectory.points[i].t);
  }
}

TEST(Planner, CartesianGoalForASevenDofArm) {
  const std::string text = fmt::format(R"(
robot:
  urdf: {}
  start: [0, -0.3, 0, -2.2, 0, 2.0, 0.8]
goal:
  pose: {{xyz: [0.5, -0.3, 0.35], rpy: [3.14159, 0, 0]}}
  tolerance: {{position: 0.005, orientation: 0.02}}
world:
  bounds: {{min: [-1, -1, -0.1], max: [1, 1, 1.5]}}
  obstacles:
    - {{name: table, shape: box, size: [0.6, 1.2, 0.05], pose: {{xyz: [0.6, 0, 0.1]}}}}
    - {{name: pillar, shape: cylinder, radius: 0.05, length: 0.8, pose: {{xyz: [0.25, -0.4, 0.5]}}}}
)",
                                       test::source_path("models/urdf/panda.urdf"));
  const Scene scene = load_scene_from_string(text, "pose.yaml");
  ASSERT_EQ(scene.goal.kind, GoalKind::Pose);
  test::SphereChecker checker(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  const PoseTarget target = pose_target(scene);
  Planner planner(scene.model, checker);
  const IkResult ik =
      solve_pose_goal(scene.model, target, scene.robot.start, &checker, planner.valid_threshold());
  ASSERT_GE(ik.solutions.size(), 2u) << "converged " << ik.converged << ", in collision " << ik.in_collision;
  for (const auto& q : ik.solutions) {
    double p, o;
    pose_error(scene.model, target, q, p, o);
    EXPECT_LE(p, target.position_tolerance);
    EXPECT_LE(o, target.orientation_tolerance);
    EXPECT_GE(checker.clearance(q), planner.valid_threshold());
    for (int j = 0; j < scene.model.dof(); ++j) {
      EXPECT_GE(q[j], scene.model.lower_limits()[j]);
      EXPECT_LE(q[j], scene.model.upper_limits()[j]);
    }
  }
  const Solved s = plan_and_recheck(scene, {}, ik.solutions);
  ASSERT_EQ(s.result.status, PlanStatus::Solved) << s.result.message;
  double p, o;
  pose_error(scene.model, target, s.result.trajectory.points.back().q, p, o);
  EXPECT_LE(p, target.position_tolerance);
  EXPECT_LE(o, target.orientation_tolerance);
}

// The real Panda with its collision meshes, planned with the checker the commands use (exact
// distances to the hulls): the certified path is collision-free when FCL re-checks it densely
// against the same hulls as convex shapes.
TEST(Planner, TheMeshPandaPathIsCertifiedAgainstItsHulls) {
  test::TempDir dir;
  const std::string file = dir.write("mesh.yaml", fmt::format(R"(
robot:
  urdf: {}
  start: [-0.9, -0.3, 0, -2.2, 0, 2.0, 0.8]
goal:
  joints: [0.9, -0.3, 0, -2.2, 0, 2.0, 0.8]
world:
  bounds: {{min: [-1, -1, -0.05], max: [1, 1, 1.5]}}
  obstacles:
    - {{name: wall, shape: box, size: [0.1, 0.1, 0.5], pose: {{xyz: [0.45, 0, 0.25]}}}}
)",
                                                              test::real_robot_path("panda_arm.urdf")));
  const Scene scene = load_scene(file);
  ASSERT_EQ(scene.model.collision_shapes().front().type, CollisionShape::Type::Hull);
  const CollisionSpace space = CollisionSpace::build(scene);
  CollisionChecker collision = CollisionChecker::for_scene(scene, space);
  CollisionSpaceChecker checker(collision);
  PlannerOptions options;
  options.seed = 3;
  Planner planner(scene.model, checker, options);
  const PlanResult r = planner.plan(scene.robot.start, {scene.goal.joints});
  ASSERT_EQ(r.status, PlanStatus::Solved) << r.message;
  test::FclChecker fcl(scene.model, scene.world.obstacles, 0.0, collision.self_pairs());
  // The certified clearance is a lower bound on FCL's distances to the same hulls.
  test::expect_certified(fcl, r.trajectory, r.min_clearance);
}

TEST(Ik, UnreachablePoseHasNoSolution) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
  PoseTarget target;
  target.frame = model.default_tip_frame();
  target.X_WG.p = Eigen::Vector3d(2.0, 0, 0.5);  // beyond the reach
  IkOptions options;
  options.seeds = 20;
  const IkResult ik =
      solve_pose_goal(model, target, Eigen::VectorXd::Zero(model.dof()), nullptr, 0.0, options);
  EXPECT_TRUE(ik.solutions.empty());
  EXPECT_EQ(ik.converged, 0);
  EXPECT_GT(ik.best_position_error, 0.5);
}

// Every listed planner on the shipped scenes with joint goals, planning over the known
// obstacles only; plan_and_recheck re-checks each path densely with FCL and the limits.
#ifdef NULLSPACE_EVERY_PLANNER_LONG
// The long suite adds the bug trap, where single-tree planners need far longer.
constexpr const char* kEveryPlannerScenes[] = {"surprise", "crossing", "trap"};
constexpr double kEveryPlannerTime = 30.0, kEveryOptimizingTime = 10.0;
#else
constexpr const char* kEveryPlannerScenes[] = {"surprise", "crossing"};
constexpr double kEveryPlannerTime = 5.0, kEveryOptimizingTime = 0.5;
#endif
class EveryPlanner : public ::testing::TestWithParam<std::string> {};

TEST_P(EveryPlanner, SolvesTheShippedScenes) {
  for (const char* name : kEveryPlannerScenes) {
    SCOPED_TRACE(name);
    Scene scene = load_scene(test::source_path(std::string("world/scenes/") + name + ".yaml"));
    ASSERT_EQ(scene.goal.kind, GoalKind::Joints);
    std::vector<Obstacle> known;
    for (const Obstacle& o : scene.world.obstacles) {
      if (o.known) known.push_back(o);
    }
    scene.world.obstacles = known;
    PlannerOptions options;
    options.planner = GetParam();
    options.time = is_optimizing_planner(GetParam()) ? kEveryOptimizingTime : kEveryPlannerTime;
    options.seed = 3;
    const Solved s = plan_and_recheck(scene, options, {scene.goal.joints});
    EXPECT_EQ(s.result.status, PlanStatus::Solved) << GetParam() << ": " << s.result.message;
  }
}

INSTANTIATE_TEST_SUITE_P(Planners, EveryPlanner, ::testing::ValuesIn(planner_names()),
                         [](const auto& param_info) { return param_info.param; });

}  // namespace
}  // namespace nullspace
