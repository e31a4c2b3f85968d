// The goal states a plan may end at: a scene's joint goal, or the collision-free inverse-
// kinematics solutions of its pose goal (shared by `plan` and `run`).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "nullspace/planning/state_checker.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace::episode {

/// The joint goal, or several valid IK solutions of the pose goal (damped least squares from many
/// seeds, the first from the start). No solution: InputError at the goal's position in the file,
/// saying whether none converged (with the closest errors) or all were in collision (with one
/// colliding link and obstacle).
std::vector<Eigen::VectorXd> goal_states(const Scene& scene, StateChecker& checker, double valid_threshold,
                                         std::uint32_t seed);

}  // namespace nullspace::episode
