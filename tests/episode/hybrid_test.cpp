// The hybrid strategy's admission of the known static obstacles (episode/episode.hpp,
// planned_activation): on the plan they act only inside the plan's clearance; off it they act
// from the default influence distance, continuously in the deviation. And in closed loop, a
// generated problem whose crossing ball pushes the planar 4R off its plan: the arm, avoiding the
// ball at the dynamic level with virtual forces, does not then swing into the known floor (it did
// while the floor's pairs were admitted only inside the plan's 3 cm).
#include <gtest/gtest.h>

#include <cmath>

#include "nullspace/episode/episode.hpp"
#include "nullspace/planning/problem_generator.hpp"
#include "test_util.hpp"

namespace nullspace::episode {
namespace {

TEST(HybridAdmission, KnownObstaclesActFromThePlansClearanceOnThePlanAndFromTheirOwnOffIt) {
  reactive::ActivationParams base;
  base.influence_distance = 0.15;
  base.unity_gain_distance = 0.07;
  const double clearance = 0.03, safety = 0.01;
  for (double dev : {0.0, 0.01, kPlanDeviationStart}) {
    const reactive::ActivationParams p = planned_activation(base, clearance, safety, dev);
    EXPECT_DOUBLE_EQ(p.influence_distance, clearance);
    EXPECT_DOUBLE_EQ(p.unity_gain_distance, 0.5 * (clearance + safety));
  }
  for (double dev : {kPlanDeviationFull, 0.5, 3.0}) {
    const reactive::ActivationParams p = planned_activation(base, clearance, safety, dev);
    EXPECT_DOUBLE_EQ(p.influence_distance, base.influence_distance);
    EXPECT_DOUBLE_EQ(p.unity_gain_distance, base.unity_gain_distance);
  }
  // Between them linear, so λ(d) is continuous in the deviation: d_o moves by at most
  // (d_o − clearance) / (full − start) per radian, and monotonically.
  const double slope = (base.influence_distance - clearance) / (kPlanDeviationFull - kPlanDeviationStart);
  double last = clearance;
  for (int k = 1; k <= 1000; ++k) {
    const double dev = 0.15 * k / 1000.0;
    const reactive::ActivationParams p = planned_activation(base, clearance, safety, dev);
    EXPECT_GE(p.influence_distance, last);
    EXPECT_LE(p.influence_distance - last, slope * 0.15 / 1000.0 * (1 + 1e-9));
    EXPECT_GT(p.influence_distance, p.unity_gain_distance);
    last = p.influence_distance;
  }
  const double mid = 0.5 * (kPlanDeviationStart + kPlanDeviationFull);
  EXPECT_NEAR(planned_activation(base, clearance, safety, mid).influence_distance,
              0.5 * (clearance + base.influence_distance), 1e-12);
}

TEST(HybridAdmission, AnArmPushedOffItsPlanDoesNotSwingIntoTheKnownFloor) {
  ProblemSpec spec;
  spec.urdf = test::source_path("models/urdf/planar4r.urdf");
  spec.scene_dir = testing::TempDir();
  spec.family = ProblemFamily::Crossing;
  spec.meet_region = MeetRegion::Middle;
  spec.speed_min = 0.10;
  spec.speed_max = 0.30;
  const GeneratedProblem g = generate_problem(spec, 11);
  ASSERT_EQ(g.scene.name, "planar4r-crossing-11");
  RunOverrides o;
  o.strategy = "hybrid";
  o.controller = "dynamic";
  o.avoidance = "virtual-force";
  const Episode e = run_episode(g.scene, resolve_settings(g.scene, o), &g.plan, g.plan_time_s);
  EXPECT_FALSE(e.metrics["collided"].get<bool>()) << e.metrics["end_detail"].dump(1);
  EXPECT_EQ(e.metrics["joint_limit_violations"].get<int>(), 0);
  EXPECT_LE(e.metrics["max_joint_velocity_ratio"].get<double>(), 1.0 + 1e-3);
}

}  // namespace
}  // namespace nullspace::episode
