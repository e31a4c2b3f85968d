// Extra tasks of `nullspace run` (the optional `control.tasks:` list, docs/commands.md): a
// centre-of-mass task, further operational points (a second arm's tip) and a joint posture,
// each with an integer priority relative to the scene goal's tracking task, solved by a
// multi-task kinematic controller built from the reactive/ task classes (PoseTask, ComTask,
// PostureTask, ObstacleTasks, TaskStack, TaskSolver). Also the additional metrics every run
// writes (manipulability, motion in the free axes, centre of mass) and each extra task's errors.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "nullspace/episode/reference.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/measures.hpp"
#include "nullspace/reactive/task_solver.hpp"
#include "nullspace/reactive/task_stack.hpp"
#include "nullspace/reactive/tasks.hpp"
#include "nullspace/reactive/velocity_limits.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace::episode {

enum class ExtraTaskKind { Com, Pose, Posture };

/// One entry of `control.tasks:`.
struct ExtraTaskSpec {
  ExtraTaskKind kind = ExtraTaskKind::Com;
  int priority = 2;   // 0 is the highest; the goal's tracking task has control.tracking_priority
  double gain = 5.0;  // K of ẋ = ẋ_d + K e, 1/s
  // com: the controlled world axes and the target (default: the start's centre of mass).
  std::array<bool, 3> com_axes = {true, true, false};
  bool has_target = false;
  Eigen::Vector3d com_target = Eigen::Vector3d::Zero();
  // pose: an operational point (tip link and tool), its goal pose and controlled axes.
  std::string tip;
  int frame = -1;
  Transform X_TO;
  Transform X_WG;
  std::vector<int> axes{0, 1, 2, 3, 4, 5};
  // posture: the joint target (default: the start).
  Eigen::VectorXd q_target;
  // com, pose: the position tolerance the task is judged with (m); pose: and the orientation's.
  double tolerance = 0.01;
  double orientation_tolerance = 0.05;
};

/// `control.tasks`, `control.tracking_priority`, `control.scheme`.
struct MultiTaskSettings {
  std::vector<ExtraTaskSpec> tasks;
  int tracking_priority = 1;
  // control.avoidance_priority: the obstacle avoidance's own priority; unset: half a step below
  // the tracking task (control.priority lower) or above it (higher).
  std::optional<int> avoidance_priority;
  reactive::Scheme scheme = reactive::Scheme::Augmented;
  bool active() const { return !tasks.empty(); }
};

/// Reads and validates the keys (errors name file, line and column); refuses extra tasks with
/// the dynamic controller or the global strategy (the multi-task controller is kinematic).
MultiTaskSettings multi_task_settings(const Scene& scene, const RunSettings& settings);

/// The kinematic controller of a task list: the goal's tracking task, the extra tasks and the
/// obstacle tasks (one level just below tracking, or just above it with control.priority
/// higher) in priority order (equal priorities share a level), the null-space objective of
/// control (manipulability of the tracking task, joint limits) below all, and (hybrid) the
/// plan's joints as a posture task at the lowest level. Velocity and position limits, braking
/// and the protective stop as reactive::KinematicController does them. update() never allocates.
class MultiTaskController {
 public:
  MultiTaskController(const Scene& scene, const RunSettings& settings, const MultiTaskSettings& multi);
  ~MultiTaskController();

  struct Report {
    int active_pairs = 0;
    bool limited = false;
    bool invalid = false;
    double time_scale = 1.0;  // s, how far the task part was scaled into the limits (0 when stopping)
  };
  /// The loop's reference clock: the time t at which references are read and the rate at which
  /// it runs (the last tick's time_scale), which scales their velocities.
  struct Clock {
    double t = 0.0;
    double rate = 1.0;
  };
  /// One tick. The extra pose tasks follow the reference clock, as the tracking reference does.
  /// Per obstacle (by index): its activation instead of the settings' (the hybrid strategy's
  /// known static obstacles, as KinematicControllerOptions::obstacle_activation). Call before
  /// the first update (it copies; update never allocates).
  void set_obstacle_activation(std::vector<reactive::ActivationParams> per_obstacle) {
    obstacle_activation_ = std::move(per_obstacle);
  }
  const Eigen::VectorXd& update(const RobotState& state, const reactive::PoseReference& tracking, Clock clock,
                                std::span<const ProximityPair> pairs, const Eigen::VectorXd* q_ref,
                                Report& report);
  bool protective_stop_latched() const { return latched_; }
  /// While latched: the pair that latched the stop, as an index into the `pairs` of that
  /// update() (JointVelocityLimits::breach); −1 otherwise.
  int protective_stop_pair() const { return stop_pair_; }

  /// Each extra task's errors: the final one against its target at q, the largest against
  /// its reference over the run.
  nlohmann::json task_metrics(const Eigen::VectorXd& q);

 private:
  struct Entry;
  void objective(const Eigen::VectorXd& q);

  const Scene& scene_;
  const RobotModel& model_;
  RunSettings settings_;
  MultiTaskSettings multi_;
  RobotData data_;
  reactive::PoseTask tracking_;
  reactive::ObstacleTasks obstacles_;
  reactive::PostureTask plan_posture_;
  std::vector<std::unique_ptr<Entry>> entries_;  // the extra tasks, in file order
  static constexpr int kTrackingItem = -1, kObstacleItem = -2;
  std::vector<std::pair<double, int>> order_;  // (priority, item: entry index or k*Item), sorted
  reactive::TaskStack stack_;
  reactive::TaskSolver solver_;
  reactive::ObjectiveGradient objective_;
  reactive::ActivationParams activation_;  // the settings' (activation_params)
  std::vector<reactive::ActivationParams> obstacle_activation_;
  reactive::JointVelocityLimits limits_;
  Eigen::VectorXd qd_, qd_task_, qd_null_, qd_n_;
  bool latched_ = false;
  int stop_pair_ = -1;
};

/// The task settings as JSON (part of a run's settings digest).
nlohmann::json to_json(const MultiTaskSettings& multi);

/// metrics.json's `priority` (docs/commands.md): how avoidance ranks against tracking
/// (`avoidance`), the resolution scheme (`scheme`), and with extra tasks the tracking task's and
/// each extra task's priority (`tracking`, `tasks`). Null where a run has no such thing.
nlohmann::json priority_json(const RunSettings& settings, const MultiTaskSettings& multi);

/// Additional metrics.json keys of every run (docs/commands.md): `start_`/`final_manipulability`,
/// `_condition_number` and `_gravity_torque_norm` (over the goal's axes at the operational point),
/// `free_axes_change` (start to end, over the axes the goal leaves free, in the task frame R_WT at
/// the goal), `start_com_m`, `final_com_m`, and with extra tasks `tasks`.
void add_extra_metrics(nlohmann::json& metrics, const Scene& scene, const Eigen::VectorXd& q_final,
                       const Eigen::Matrix3d& R_WT, MultiTaskController* multi);

}  // namespace nullspace::episode
