// Parsing helpers shared by the commands.
#pragma once

#include <CLI/CLI.hpp>
#include <Eigen/Core>
#include <string>
#include <vector>

#include "nullspace/models/robot_model.hpp"

namespace nullspace::apps {

/// "v,v,..." → a configuration of model.dof() values within the joint limits, or InputError
/// naming the option.
Eigen::VectorXd parse_configuration(const std::string& text, const RobotModel& model, const std::string& what);

/// 0 for every joint, or the middle of its range where 0 is outside the limits.
Eigen::VectorXd default_configuration(const RobotModel& model);

/// "x,y,z,rx,ry,rz" (any non-empty subset, no repeats) → row indices 0..5 of a 6-row Jacobian.
std::vector<int> parse_axes(const std::string& text, const std::string& what);

/// "a, b, c" of every link name, for error messages.
std::string link_names(const RobotModel& model);

// Validators of numeric flags (CLI11 checks the text before converting it; a refusal is one
// line "--flag: what is wrong, got 'text'", exit status 2).

/// A finite number > 0 (rejects 0, negatives, nan and inf); `unit` names it in the message.
CLI::Validator positive_number(const std::string& unit);
/// A whole number from min to max (decimal digits, an optional leading '-').
CLI::Validator whole_number(long long min, long long max);
/// A seed: a whole number from 0 to 2^32 - 1.
CLI::Validator seed_number();

}  // namespace nullspace::apps
