// The collision part of scene validation: a start state, or a joint goal, in collision with a
// known obstacle (or with itself) makes the scene invalid.
#pragma once

#include <optional>

#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace {

struct SceneStates {
  StateCheck start;
  std::optional<StateCheck> goal;  // joint goals only
};

/// Checks the start and a joint goal. Throws InputError
/// "FILE:LINE:COL: robot.start: link 'L' is in collision with obstacle 'O' (...)" (or
/// goal.joints) for the first one that is not valid.
SceneStates check_scene_states(const Scene& scene, CollisionChecker& checker);

}  // namespace nullspace
