// PATH.json (docs/planning.md): joint_names, points (t, q, qd), planner, plan_time_s, seed,
// min_clearance_m.
#pragma once

#include <cstdint>
#include <string>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"

namespace nullspace::apps {

/// Reads a PATH.json for model: joint names must match the model's, in order; times strictly
/// increasing; every q within the joint limits. InputError (naming the file) otherwise.
JointTrajectory read_path_json(const std::string& path, const RobotModel& model);

void write_path_json(const std::string& path, const JointTrajectory& trajectory, const std::string& planner,
                     double plan_time_s, std::uint32_t seed, double min_clearance_m = -1.0);

}  // namespace nullspace::apps
