// What one episode records (every tick's state, contacts, the protective stop's latch) and the
// metrics computed from it (metrics.json, docs/commands.md). The files written from a record
// (time series, plots) are the command line's: apps/run_outputs.hpp.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace {
struct GroundTruth;
}

namespace nullspace::episode {

struct RunSample {
  double t = 0.0;
  Eigen::VectorXd q, qd;
  Eigen::Vector3d p_op = Eigen::Vector3d::Zero();   // operational point, world
  Eigen::Vector3d p_ref = Eigen::Vector3d::Zero();  // its reference at t
  double position_error = 0.0;     // ‖reference − actual‖ over the controlled position axes, m
  double orientation_error = 0.0;  // over the controlled rotation axes, rad
  double min_clearance = 0.0;      // true distance to the nearest obstacle (simulation), m
  int closest_body = -1;           // the robot body and obstacle of that distance (−1: none)
  int closest_obstacle = -1;
  Eigen::Vector3d closest_point_robot = Eigen::Vector3d::Zero();     // that distance's witness points,
  Eigen::Vector3d closest_point_obstacle = Eigen::Vector3d::Zero();  // world
  double goal_position_error = 0.0;     // operational point against the goal (not the reference), m
  double goal_orientation_error = 0.0;  // rad
  int contacts = 0;                     // robot–obstacle contacts this step
  int self_contacts = 0;                // robot–robot contacts this step
  double tick_us = 0.0;                 // controller time for this tick
  double torque_ratio = 0.0;            // torque mode: max |τ_i| / effort limit of the command
  double acceleration_ratio = 0.0;      // max |q̈_i| / a_max,i of the command (RunRecord::max_acceleration)
  bool limited = false;                 // the controller scaled its command into velocity or torque limits
  bool saturated = false;               // dynamic: the bias alone exceeded a torque limit (clipped there)
  bool invalid_input = false;           // the controller refused its input (braking)
  std::vector<double> activations;      // per named task (RunRecord::task_names)
};

/// A robot contact of the run (from the simulation's ground truth).
struct ContactEvent {
  double t = 0.0;                                   // s, simulated
  int body = -1;                                    // robot body
  int obstacle = -1;                                // obstacle index, −1 for a self-contact
  int other_body = -1;                              // self-contact: the other body
  double depth = 0.0;                               // penetration, m (> 0)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // on the robot, world
};

/// The pair that latched a protective stop, as the controller sensed it at that tick.
struct StopEvent {
  double t = 0.0;         // s, simulated: the tick that latched it
  int body = -1;          // robot body of the pair
  int obstacle = -1;      // obstacle index, −1 for a self-proximity pair or when unknown
  int other_body = -1;    // self-proximity: the other body
  double distance = 0.0;  // sensed distance of the pair, m
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // the robot's critical point, world
  Eigen::Vector3d p_op = Eigen::Vector3d::Zero();   // the operational point then, world
  /// Empty: a pair would have come closer than the safety distance. Else the reflex that latched
  /// it (episode/faults.hpp): "sensor timeout", "encoder disagreement", "drive timeout".
  std::string cause;
};

/// One replan of a `replan` run (metrics.json `replan_events`; episode/replanner.hpp).
struct ReplanEvent {
  double t = 0.0;            // s, simulated: when it was triggered
  std::string trigger;       // "stall" | "protective stop" | "plan blocked"
  double planned_at = 0.0;   // s, simulated: when the robot was at rest (or braked 2 s) and the planner ran
  double plan_time_s = 0.0;  // the planner's wall-clock time (solve, simplify, time)
  std::string status;        // "solved" | "not found" | "invalid start" | "invalid goal" | "cut short"
  std::string message;       // the planner's one line on a failure, else empty
  int perceived = 0;         // obstacles (exact) or voxels (octomap) planned around beyond the known
  Eigen::Vector3d p_op = Eigen::Vector3d::Zero();  // the operational point when triggered, world
};

/// What tells two runs apart beyond the scene and the strategy (metrics.json).
struct RunIdentity {
  std::uint32_t seed = 0;
  std::optional<std::string> planner;  // null without a planner (local, or --path)
  std::string sensing;                 // exact | octomap
  nlohmann::json priority;             // avoidance priority, scheme, task priorities
  std::string settings_digest;         // FNV-1a 64 of the effective settings, hex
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
  bool torque_mode = false;   // the dynamic controller commanded torques
  bool goal_reached = false;  // within tolerance at the end
  double final_position_error = 0.0;
  double final_orientation_error = 0.0;
  double wall_time_s = 0.0;
  long dropped_pairs = 0;        // sensed pairs that did not fit the loop's buffer (0: it holds every pair)
  double safety_distance = 0.0;  // drawn on the clearance plot
  double influence_distance = 0.0;   // drawn on the clearance plot
  Eigen::VectorXd max_acceleration;  // a_max per joint the run was held to
  /// What ended the loop: "goal reached", "protective stop" (at rest), "time limit". The
  /// metrics' end_reason names the cause instead (a collision first, see run_metrics).
  std::string ended_by;
  RunIdentity identity;
  std::optional<ContactEvent> first_contact;    // robot–obstacle; the deepest of its step
  std::optional<ContactEvent> deepest_contact;  // robot–obstacle, over the run
  std::optional<ContactEvent> first_self_contact;
  std::optional<StopEvent> stop;     // the protective stop's latch (the first)
  std::vector<ReplanEvent> replans;  // replan strategy: every replan, in order

  /// Notes the contacts of the step that ended at t (first, deepest, first self-contact).
  void note_contacts(double t, const GroundTruth& truth);
};

/// The rule a time-limited run is called stalled by: over the last kStallWindow seconds the
/// operational point's error to the goal fell by less than kStallPosition and its orientation
/// error by less than kStallOrientation.
inline constexpr double kStallWindow = 1.0;        // s
inline constexpr double kStallPosition = 1e-3;     // m
inline constexpr double kStallOrientation = 1e-2;  // rad

/// The metrics of docs/commands.md (every key), from the record, the robot's limits and the scene's
/// names (links, obstacles). `end_reason` is the cause: "collision" (any robot–obstacle contact,
/// even if the goal was reached later), else "protective stop", else "goal reached", else
/// "time limit"; `end_detail` names it (docs/commands.md).
nlohmann::json run_metrics(const RunRecord& record, const Scene& scene);

/// The names the simulation's and the sensor's indices refer to (empty for −1 or out of range).
std::string link_name(const Scene& scene, int body);
std::string obstacle_name(const Scene& scene, int obstacle);

/// A penetration depth for people: "3.1 mm" from 0.1 mm on, else in metres ("3.7e-11 m": Bullet
/// keeps resting contacts that shallow), never rounded to zero.
std::string depth_text(double depth_m);

/// The cause of the end in words, from end_reason and end_detail ("protective stop at 0.512 s,
/// link 'panda_link5' 4.9 mm from obstacle 'ball'"); the bare end_reason for a success.
std::string end_cause(const nlohmann::json& metrics);

/// The replans of a run in words ("2 replans (plan blocked at 0.398 s: solved; stall at 2.240 s:
/// not found)"); empty without any.
std::string replan_summary(const nlohmann::json& metrics);

/// A one-paragraph summary for people (with the replans, if any).
std::string run_summary(const nlohmann::json& metrics);

}  // namespace nullspace::episode
