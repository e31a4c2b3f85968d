// The 300 MotionBenchMaker problems (benchmarks/mbm-panda/): under the default
// check every start and goal is valid except the goal of table_pick 0041, and the measured
// facts of the benchmark's README hold (start clearance, goal clearance distribution). The
// octomap mode's rejections at 2 cm and 1 cm are counted and printed (label "long").
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "nullspace/models/error.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/scene_states.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::vector<std::string> problems() {
  std::vector<std::string> out = test::mbm_problems();
  std::sort(out.begin(), out.end());
  return out;
}

bool is_0041(const std::string& path) {
  return path.find("table_pick_panda-0041") != std::string::npos;
}

#ifndef NULLSPACE_MBM_LONG
TEST(MotionBenchMaker, EveryStartAndGoalValidExceptOne) {
  const auto files = problems();
  ASSERT_EQ(files.size(), 300u) << test::missing_data(test::mbm_path(""));
  std::vector<double> start_clearance, goal_clearance;
  int invalid = 0;
  for (const auto& f : files) {
    const Scene scene = load_scene(f);
    const CollisionSpace space = CollisionSpace::build(scene);
    CollisionChecker checker = CollisionChecker::for_scene(scene, space);
    const StateCheck s = checker.check(scene.robot.start);
    EXPECT_TRUE(s.valid()) << f << ": start " << checker.describe(s);
    start_clearance.push_back(s.world_clearance);
    const StateCheck g = checker.check(scene.goal.joints);
    EXPECT_EQ(checker.is_valid(scene.goal.joints), g.valid()) << f;
    if (is_0041(f)) {
      ++invalid;
      EXPECT_EQ(g.status, Validity::WorldCollision);
      EXPECT_EQ(checker.link_name(g.shape), "panda_hand");
      EXPECT_EQ(space.obstacle_name(g.obstacle), "Object3");
      EXPECT_NEAR(g.world_clearance, -0.0036, 0.0002);
      // And the scene is refused, with the message naming both.
      try {
        check_scene_states(scene, checker);
        ADD_FAILURE() << "table_pick 0041 was accepted";
      } catch (const InputError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("goal.joints: link 'panda_hand' is in collision with obstacle 'Object3'"),
                  std::string::npos)
            << what;
      }
    } else {
      EXPECT_TRUE(g.valid()) << f << ": goal " << checker.describe(g);
      goal_clearance.push_back(g.world_clearance);
    }
  }
  EXPECT_EQ(invalid, 1);
  // The README's facts, measured independently of this project.
  std::sort(goal_clearance.begin(), goal_clearance.end());
  const double min_start = *std::min_element(start_clearance.begin(), start_clearance.end());
  const double median = goal_clearance[goal_clearance.size() / 2];
  const double p10 = goal_clearance[goal_clearance.size() / 10];
  std::printf("starts: min clearance %.1f mm; goals: closest %.2f mm, 10%% under %.1f mm, median %.1f mm\n",
              1000 * min_start, 1000 * goal_clearance.front(), 1000 * p10, 1000 * median);
  EXPECT_GE(min_start, 0.033 - 0.0005);
  EXPECT_NEAR(goal_clearance.front(), 0.0007, 0.0001);
  EXPECT_NEAR(median, 0.018, 0.001);
  EXPECT_NEAR(p10, 0.013, 0.001);
}

#endif

struct Rejections {
  int goals = 0, starts = 0, goals_field_only = 0;
};

Rejections octomap_rejections(double resolution, int stride) {
  Rejections r;
  const auto files = problems();
  EXPECT_EQ(files.size(), 300u) << test::missing_data(test::mbm_path(""));
  for (std::size_t i = 0; i < files.size(); i += stride) {
    Scene scene = load_scene(files[i]);
    scene.world.resolution = resolution;
    CollisionSpace::Options opt;
    opt.mode = CollisionMode::Octomap;
    opt.max_distance = 0.0;  // only what the robot needs
    const CollisionSpace space = CollisionSpace::build(scene, opt);
    CollisionChecker checker = CollisionChecker::for_scene(scene, space);
    CollisionCheckerOptions field_only = CollisionCheckerOptions::from(scene.collision);
    field_only.exact_voxels = false;
    CollisionChecker coarse(scene.model, space, field_only);
    const bool start_ok = checker.is_valid(scene.robot.start);
    const bool goal_ok = checker.is_valid(scene.goal.joints);
    r.starts += start_ok ? 0 : 1;
    r.goals += goal_ok ? 0 : 1;
    r.goals_field_only += coarse.is_valid(scene.goal.joints) ? 0 : 1;
    // Never optimistic: what the exact check rejects (0041's goal), octomap mode rejects too;
    // and the field's bound alone is at least as strict as with exact voxel distances.
    if (is_0041(files[i])) {
      EXPECT_FALSE(goal_ok);
    }
    if (!goal_ok) {
      EXPECT_FALSE(coarse.is_valid(scene.goal.joints)) << files[i];
    }
  }
  return r;
}

#ifndef NULLSPACE_MBM_LONG
TEST(MotionBenchMaker, OctomapModeSampleAt2cm) {
  // Every 20th problem: enough to check the relations, quick enough for the default suite.
  const Rejections r = octomap_rejections(0.02, 20);
  std::printf(
      "octomap mode at 2 cm on 15 problems: %d goals rejected (%d by the field's bound alone), %d starts\n",
      r.goals, r.goals_field_only, r.starts);
  EXPECT_GE(r.goals_field_only, r.goals);
}

#else
class OctomapRejections : public ::testing::TestWithParam<double> {};

TEST_P(OctomapRejections, CountedOverAllProblems) {
  const double res = GetParam();
  const Rejections r = octomap_rejections(res, 1);
  std::printf(
      "octomap mode at %.0f cm: %d of 300 goals rejected (%d with the distance field's bound alone), %d of "
      "300 "
      "starts\n",
      100 * res, r.goals, r.goals_field_only, r.starts);
  EXPECT_GE(r.goals, 1);  // 0041 at least
  EXPECT_GE(r.goals_field_only, r.goals);
}

INSTANTIATE_TEST_SUITE_P(Resolutions, OctomapRejections, ::testing::Values(0.02, 0.01), [](const auto& p) {
  return p.param > 0.015 ? std::string("2cm") : std::string("1cm");
});
#endif

}  // namespace
}  // namespace nullspace
