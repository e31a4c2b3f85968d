#include "apps/scene_validation.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "nullspace/episode/goal_states.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace::apps {

SceneSections validate_scene_sections(const Scene& scene) {
  SceneSections s;
  s.plan = episode::plan_section_from_scene(scene);
  s.settings = episode::settings_from_scene(scene);
  s.multi = episode::multi_task_settings(scene, s.settings);
  s.sensing = sensing_from_scene(scene);
  return s;
}

ArmReach arm_reach(const Scene& scene) {
  const RobotModel& model = scene.model;
  RobotData data(model);
  forward_kinematics(model, data, scene.robot.start);
  const Frame& tip = model.frames()[scene.robot.tip_frame];
  const std::vector<int>& support = model.support(tip.body);  // tip body up to the root
  const std::vector<int> chain(support.rbegin(), support.rend());
  auto body_origin = [&](int body) {
    return frame_pose(model, data, model.frame_index(model.bodies()[body].name)).p;
  };
  ArmReach r;
  r.reach = (tip.X_BF * scene.robot.X_TO).p.norm();  // the operational point in the tip's body
  if (chain.empty()) {
    r.base = scene.operational_point(data).p;
    r.base_name = fmt::format("link '{}'", tip.name);
    r.reach = 0.0;
    return r;
  }
  for (std::size_t k = 0; k < chain.size(); ++k) {
    const Body& b = model.bodies()[chain[k]];
    const Joint& j = model.joints()[chain[k] - 1];
    const bool prismatic = j.type == JointType::Prismatic;
    if (k == 0 && !prismatic) {
      r.base = body_origin(chain[k]);
      r.base_name = fmt::format("joint '{}'", j.name);
      continue;
    }
    if (k == 0) {
      r.base = body_origin(b.parent);
      r.base_name = fmt::format("link '{}'", model.bodies()[b.parent].name);
    }
    r.reach += b.X_PJ.p.norm() + (prismatic ? std::max(std::abs(j.lower), std::abs(j.upper)) : 0.0);
  }
  return r;
}

void check_goal_within_reach(const Scene& scene) {
  if (scene.goal.kind != GoalKind::Pose) return;
  const std::vector<int>& axes = scene.goal.axes;
  if (std::none_of(axes.begin(), axes.end(), [](int a) { return a < 3; })) return;
  const ArmReach r = arm_reach(scene);
  const Eigen::Vector3d d = scene.goal.X_WG.p - r.base;
  double d2 = 0.0;
  for (int a : axes) d2 += a < 3 ? d[a] * d[a] : 0.0;
  const double distance = std::sqrt(d2);
  if (distance <= r.reach + scene.goal.position_tolerance) return;
  const Eigen::Vector3d& g = scene.goal.X_WG.p;
  YamlReader(scene.path)
      .fail(scene.marks.goal_pose, "goal.pose",
            fmt::format("[{:.4g}, {:.4g}, {:.4g}] is {:.3f} m from the arm's {} at [{:.4g}, {:.4g}, {:.4g}], "
                        "beyond its reach of {:.3f} m (expected a position within reach)",
                        g.x(), g.y(), g.z(), distance, r.base_name, r.base.x(), r.base.y(), r.base.z(),
                        r.reach));
}

SceneValidation::SceneValidation(const Scene& scene, std::optional<CollisionMode> mode, std::uint32_t seed) {
  sections_ = validate_scene_sections(scene);
  check_goal_within_reach(scene);
  if (scene.goal.kind == GoalKind::Pose) reach_ = arm_reach(scene);
  CollisionSpace::Options options;
  options.mode = mode.value_or(scene.collision.mode);
  space_ = std::make_unique<CollisionSpace>(CollisionSpace::build(scene, options));
  collision_ = std::make_unique<CollisionChecker>(CollisionChecker::for_scene(scene, *space_));
  states_ = check_scene_states(scene, *collision_);
  checker_ = std::make_unique<CollisionSpaceChecker>(*collision_);
  // The planner's own validity threshold: a goal valid here is valid for `plan`.
  const double threshold = std::max(checker_->margin(), kMinStateClearance);
  goals_ = episode::goal_states(scene, *checker_, threshold, seed);
}

}  // namespace nullspace::apps
