// The MotionBenchMaker problems (benchmarks/mbm-panda/, read in place): every valid
// problem is solved, the one invalid goal (table_pick 0041) is refused naming the link and the
// obstacle, and every returned path passes FCL's dense re-check. The default suite runs a
// subset (MBM_SUBSET); the whole set is the "long" test.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "nullspace/planning/planner.hpp"
#include "nullspace/world/scene.hpp"
#include "planning_test_util.hpp"
#include "sphere_checker.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::vector<std::string> problems() {
  std::vector<std::string> all;
  for (const char* family : {"table_pick", "box", "bookshelf_small"}) {
    // Never throws (the list is built while the binary registers its tests); a missing folder
    // gives no problems and fails MotionBenchMakerData.AllProblemsPresent below.
    const std::vector<std::string> files = test::files_in(test::mbm_path(family), ".yaml");
#ifdef MBM_SUBSET
    // A few of each family, and the invalid one.
    for (std::size_t i = 0; i < files.size(); ++i) {
      if (i < MBM_SUBSET || files[i].find("table_pick_panda-0041") != std::string::npos)
        all.push_back(files[i]);
    }
#else
    all.insert(all.end(), files.begin(), files.end());
#endif
  }
  return all;
}

class MotionBenchMaker : public ::testing::TestWithParam<std::string> {};

TEST_P(MotionBenchMaker, SolvedAndCollisionFreeOrRefused) {
  const Scene scene = load_scene(GetParam());
  test::SphereChecker checker(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  PlannerOptions options;
  options.time = 10.0;
  Planner planner(scene.model, checker, options);
  const PlanResult r = planner.plan(scene.robot.start, {scene.goal.joints});
  if (scene.name == "mbm-table_pick_panda-0041") {
    // A panda_hand sphere 3.6 mm inside Object3 (the benchmark's README).
    ASSERT_EQ(r.status, PlanStatus::InvalidGoal) << r.message;
    EXPECT_EQ(r.collision.link, "panda_hand");
    EXPECT_EQ(r.collision.obstacle, "Object3");
    EXPECT_NEAR(r.collision.distance, -0.0036, 0.0005);
    return;
  }
  ASSERT_EQ(r.status, PlanStatus::Solved) << r.message;
  test::FclChecker fcl(scene.model, scene.world.obstacles, 0.0, checker.self_pairs());
  test::expect_certified(fcl, r.trajectory, r.min_clearance);
  test::expect_within_limits(r.trajectory, planner.options().timing);
  EXPECT_LT((r.trajectory.points.back().q - scene.goal.joints).norm(), 1e-9);
}

// Without the data folder the suite below has no instances; this test says why.
TEST(MotionBenchMakerData, AllProblemsPresent) {
  EXPECT_EQ(test::mbm_problems().size(), 300u) << test::missing_data(test::mbm_path(""));
}
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(MotionBenchMaker);

INSTANTIATE_TEST_SUITE_P(Problems, MotionBenchMaker, ::testing::ValuesIn(problems()),
                         [](const ::testing::TestParamInfo<std::string>& param) {
                           std::string s = std::filesystem::path(param.param).stem().string();
                           for (char& c : s) {
                             if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
                           }
                           return s;
                         });

}  // namespace
}  // namespace nullspace
