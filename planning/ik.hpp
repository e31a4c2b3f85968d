// Goal configurations for a Cartesian goal: damped least squares inverse kinematics from many
// seeds, with the joint-limit distance as a secondary objective in the null space of the
// controlled axes (Liégeois, "Automatic supervisory control of the configuration and behavior
// of multibody mechanisms", IEEE T-SMC 7(12), 1977; Wampler, "Manipulator inverse kinematic
// solutions based on vector formulations and damped least-squares methods", IEEE T-SMC 16(1),
// 1986), keeping the distinct solutions that are valid for a StateChecker.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/planning/state_checker.hpp"

namespace nullspace {

/// A pose goal for an operational point: X_WF · X_FT of frame `frame` should reach X_WG in
/// the controlled axes (rows 0..5 = x, y, z, rx, ry, rz; rotations about world axes).
struct PoseTarget {
  int frame = -1;  // RobotModel frame (URDF link) index
  Transform X_FT;  // operational point in that frame (a tool offset)
  Transform X_WG;  // goal pose, world frame
  std::vector<int> axes{0, 1, 2, 3, 4, 5};
  double position_tolerance = 0.005;    // m
  double orientation_tolerance = 0.02;  // rad
};

struct Scene;
/// The pose goal of a scene whose goal is a pose (goal.pose): its tip frame and tool offset,
/// the goal pose, the controlled axes and the tolerances.
PoseTarget pose_target(const Scene& scene);

struct IkOptions {
  int seeds = 200;              // initial guesses: the given one, then uniform within the limits
  int iterations = 200;         // per seed
  int max_solutions = 8;        // stop after this many valid, distinct solutions
  double min_separation = 0.3;  // rad (Euclidean): solutions closer than this count once
  double damping = 0.05;        // λ of the damped least squares step
  double limit_gain = 0.5;      // gain of the joint-limit gradient in the null space
  std::uint32_t seed = 1;
};

struct IkResult {
  std::vector<Eigen::VectorXd>
      solutions;          // valid, distinct, within tolerance (first from the given seed, if any)
  int converged = 0;      // seeds that reached the pose
  int in_collision = 0;   // of those, how many the checker refused
  ClosestPair collision;  // the closest pair of the first refused one
  double best_position_error = std::numeric_limits<double>::infinity();     // m, over all seeds
  double best_orientation_error = std::numeric_limits<double>::infinity();  // rad
};

/// Position error (m) and orientation error (rad) of q in the target's controlled axes.
void pose_error(const RobotModel& model, const PoseTarget& target, const Eigen::VectorXd& q, double& position,
                double& orientation);

/// Solves from `first_seed` (dim dof), then from seeded random guesses. A solution is kept when it
/// is within the tolerances, within the joint limits and, if checker is given, its clearance is
/// at least valid_threshold.
IkResult solve_pose_goal(const RobotModel& model, const PoseTarget& target, const Eigen::VectorXd& first_seed,
                         StateChecker* checker, double valid_threshold, const IkOptions& options = {});

}  // namespace nullspace
