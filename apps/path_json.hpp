// PATH.json (docs/planning.md): joint_names, points (t, q, qd), planner, plan_time_s, seed,
// min_clearance_m.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"

namespace nullspace::apps {

/// How far (rad, or m for a prismatic joint) a path's first point may be from the scene's start.
/// `nullspace plan` writes the start itself, so only a path planned elsewhere differs.
constexpr double kPathStartTolerance = 1e-6;

/// Reads a PATH.json for model: joint names must match the model's actuated joints (count and
/// names, in order); times strictly increasing; every q within the joint limits; the first q
/// within kPathStartTolerance of `start` in every joint. InputError (naming the file and the
/// mismatch) otherwise.
JointTrajectory read_path_json(const std::string& path, const RobotModel& model,
                               const Eigen::VectorXd& start);
/// The same from the file's text; `path` names it in messages.
JointTrajectory parse_path_json(const std::string& text, const std::string& path, const RobotModel& model,
                                const Eigen::VectorXd& start);

void write_path_json(const std::string& path, const JointTrajectory& trajectory, const std::string& planner,
                     double plan_time_s, std::uint32_t seed, double min_clearance_m = -1.0);

}  // namespace nullspace::apps
