// The validation a scene gets from every command that takes one (`check`, `plan`, `run`):
// one function, so that the three give the same verdict on the same scene. Every refusal is an
// InputError "FILE:LINE:COL: what is wrong (expected ...)" at the offending node.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "nullspace/episode/extra_tasks.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/planning/collision_space_checker.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/scene_states.hpp"
#include "nullspace/world/sensing.hpp"

namespace nullspace::apps {

/// The optional sections, read and validated: `control:` (settings_from_scene with
/// multi_task_settings for the scene's own strategy and controller), `plan:`, `sensing:`.
struct SceneSections {
  episode::RunSettings settings;  // control: and plan:
  episode::MultiTaskSettings multi;
  episode::PlanSection plan;
  SensingSettings sensing;
};
SceneSections validate_scene_sections(const Scene& scene);

/// An upper bound on how far the operational point can get from a fixed point of the arm: the
/// origin of the first joint of the tip's chain (a revolute joint's origin lies on its axis,
/// which the robot's base holds still) or, if that joint is prismatic, of the root link. The
/// bound adds up the distances between successive joint origins along the chain (fixed for
/// revolute joints; prismatic ones add their largest travel) and the operational point's
/// offset from the last one.
struct ArmReach {
  Eigen::Vector3d base = Eigen::Vector3d::Zero();  // world frame
  std::string base_name;                           // "joint 'NAME'" or "link 'NAME'"
  double reach = 0.0;                              // m
};
ArmReach arm_reach(const Scene& scene);

/// A pose goal whose position (over the controlled axes x, y, z) is farther from the arm's base
/// than its reach plus the position tolerance: InputError at goal.pose naming both. Joint goals
/// and goals that control no position axis pass.
void check_goal_within_reach(const Scene& scene);

/// Everything a scene must satisfy before any work: the sections, a pose goal within reach, the
/// start and a joint goal free of collision in the collision space (scene setting or `mode`),
/// and for a pose goal at least one collision-free inverse-kinematics solution (seeded by
/// `seed`). Keeps the collision space and checker for the caller (plan plans with them).
class SceneValidation {
 public:
  SceneValidation(const Scene& scene, std::optional<CollisionMode> mode, std::uint32_t seed);

  const SceneSections& sections() const { return sections_; }
  const CollisionSpace& space() const { return *space_; }
  CollisionChecker& collision() { return *collision_; }
  CollisionSpaceChecker& checker() { return *checker_; }
  const SceneStates& states() const { return states_; }
  /// The joint goal, or the valid inverse-kinematics solutions of the pose goal.
  const std::vector<Eigen::VectorXd>& goals() const { return goals_; }
  /// The pose goal's reach bound (pose goals only).
  const std::optional<ArmReach>& reach() const { return reach_; }

 private:
  SceneSections sections_;
  std::unique_ptr<CollisionSpace> space_;
  std::unique_ptr<CollisionChecker> collision_;
  std::unique_ptr<CollisionSpaceChecker> checker_;
  SceneStates states_;
  std::vector<Eigen::VectorXd> goals_;
  std::optional<ArmReach> reach_;
};

}  // namespace nullspace::apps
