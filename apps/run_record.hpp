// What one `nullspace run` records, and everything written from it: metrics.json, the CSV time
// series and the SVG plots (clearance, tracking error, joints against limits, top and side
// views of the scene with the robot drawn at several instants).
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace::apps {

struct RunSample {
  double t = 0.0;
  Eigen::VectorXd q, qd;
  Eigen::Vector3d p_op = Eigen::Vector3d::Zero();   // operational point, world
  Eigen::Vector3d p_ref = Eigen::Vector3d::Zero();  // its reference at t
  double position_error = 0.0;     // ‖reference − actual‖ over the controlled position axes, m
  double orientation_error = 0.0;  // over the controlled rotation axes, rad
  double min_clearance = 0.0;      // true distance to the nearest obstacle (simulation), m
  int contacts = 0;                // robot–obstacle contacts this step
  int self_contacts = 0;           // robot–robot contacts this step
  double tick_us = 0.0;            // controller time for this tick
  double torque_ratio = 0.0;       // torque mode: max |τ_i| / effort limit of the command
  bool limited = false;            // the controller scaled its command into velocity or torque limits
  bool saturated = false;          // dynamic: the bias alone exceeded a torque limit (clipped there)
  bool invalid_input = false;      // the controller refused its input (braking)
  std::vector<double> activations; // per named task (RunRecord::task_names)
};

struct RunRecord {
  std::string scene;
  std::string strategy;
  std::string controller;
  std::string avoidance;
  std::optional<double> plan_time_s;
  std::vector<Eigen::Vector3d> planned_op_path;  // operational point along the plan (hybrid/global)
  std::vector<std::string> task_names;
  std::vector<RunSample> samples;
  bool protective_stop = false;
  bool torque_mode = false;  // the dynamic controller commanded torques
  bool goal_reached = false;  // within tolerance at the end
  double final_position_error = 0.0;
  double final_orientation_error = 0.0;
  double wall_time_s = 0.0;
  double safety_distance = 0.0;     // drawn on the clearance plot
  double influence_distance = 0.0;  // drawn on the clearance plot
  std::string end_reason;           // "goal reached", "protective stop", "time limit"
};

/// The metrics of docs/commands.md (every key), from the record and the robot's limits.
nlohmann::json run_metrics(const RunRecord& record, const RobotModel& model);

/// time, q_i, qd_i, operational point and reference, errors, clearance, contacts, activations.
void write_time_series_csv(const std::string& path, const RunRecord& record, const RobotModel& model);

/// clearance.svg, tracking_error.svg, joints.svg, top_view.svg, side_view.svg in dir.
void write_run_plots(const std::string& dir, const RunRecord& record, const Scene& scene);

/// A one-paragraph summary for people.
std::string run_summary(const nlohmann::json& metrics);

}  // namespace nullspace::apps
