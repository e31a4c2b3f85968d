#include "nullspace/world/scene_states.hpp"

#include "nullspace/models/error.hpp"

namespace nullspace {

SceneStates check_scene_states(const Scene& scene, CollisionChecker& checker) {
  const YamlReader reader(scene.path);
  SceneStates out;
  out.start = checker.check(scene.robot.start);
  if (!out.start.valid()) reader.fail(scene.marks.start, "robot.start", checker.describe(out.start));
  if (scene.goal.kind == GoalKind::Joints) {
    out.goal = checker.check(scene.goal.joints);
    if (!out.goal->valid()) reader.fail(scene.marks.goal_joints, "goal.joints", checker.describe(*out.goal));
  }
  return out;
}

}  // namespace nullspace
