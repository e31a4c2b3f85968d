// The kinematic controller of a task list (the lecture's stability and multi-arm examples): the
// tracking task of the operational point, extra tasks — the centre of mass, further operational
// points (a second arm's tip), a joint posture — each with an integer priority, and the obstacle
// tasks at a priority of their own, stacked in priority order (equal priorities share a level,
// their rows solved together) and solved by one scheme (TaskStack, TaskSolver); the null-space
// objective below all; optionally a posture task (a plan's joints) at the lowest level.
//
// The tick is KinematicController's (kinematic_controller.hpp) with this task stack in place of
// the velocity strategy's: the input checks, the latched stop, the limits and the protective
// stop are the same code (KinematicCommand), and so is the objective (ObjectiveGradient::
// velocity). What KinematicController does and this one does not: the yield before a stop
// (options.yield, yield_margin and yield_release are not used; the stop latches at once) and the
// blended avoidance priority (refused).
// Everything is sized in the constructor; update() never allocates and never throws.
#pragma once

#include <Eigen/Core>
#include <array>
#include <memory>
#include <optional>
#include <span>
#include <utility>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/reactive/objective.hpp"
#include "nullspace/reactive/task_solver.hpp"
#include "nullspace/reactive/task_stack.hpp"
#include "nullspace/reactive/tasks.hpp"

namespace nullspace::reactive {

/// One extra task of a MultiTaskController.
struct TaskSpec {
  enum class Kind { Com, Pose, Posture };
  Kind kind = Kind::Com;
  int priority = 2;   // 0 is the highest; the tracking task has tracking_priority
  double gain = 5.0;  // K of ẋ = ẋ_d + K e, 1/s (pose: of position and orientation)
  // Com: the controlled world axes and the target (unset: the centre of mass at the first update).
  std::array<bool, 3> com_axes = {true, true, false};
  std::optional<Eigen::Vector3d> com_target;
  // Pose: the operational point (frame, point p_F in it) and its controlled axes; its reference
  // comes from MultiTaskController::set_pose_reference.
  int frame = -1;
  Eigen::Vector3d p_F = Eigen::Vector3d::Zero();
  AxesMask axes = kAllAxes;
  // Posture: the joint target (dim dof; empty: q at the first update).
  Eigen::VectorXd q_target;
};

/// KinematicController's options (what they mean there they mean here: the tracking task's pose,
/// the avoidance's method, priority, activation and per-obstacle activation, the scheme, solver,
/// objective, pair capacity max_pairs, period, safety distance, limits, and the posture task at
/// the lowest priority, posture_task and posture_gain) and the task list.
///  - scheme unset: the avoidance method's (default_scheme), as KinematicController's;
///  - avoidance.priority: where the obstacle tasks go without avoidance_priority, half a step
///    below the tracking task (Lower) or above it (Higher); Blended is refused;
///  - avoidance.low_priority_weight: p of ExtendedPriorityDls, level L weighted by p^L;
///  - com_task (and com_axes, com_gain) is refused: give a TaskSpec of kind Com instead;
///  - yield, yield_margin, yield_release are not used (no yield; see the file comment).
struct MultiTaskControllerOptions : KinematicControllerOptions {
  std::vector<TaskSpec> tasks;  // the extra tasks; among equal priorities in this order
  int tracking_priority = 1;
  // The obstacle tasks' own priority; unset: half a step below or above the tracking task
  // (avoidance.priority).
  std::optional<int> avoidance_priority;
};

class MultiTaskController {
 public:
  /// Throws std::invalid_argument on bad options (KinematicController's, a pose task's frame,
  /// a posture target's size, com_task, the blended priority).
  MultiTaskController(const RobotModel& model, const MultiTaskControllerOptions& options);
  ~MultiTaskController();
  MultiTaskController(const MultiTaskController&) = delete;
  MultiTaskController& operator=(const MultiTaskController&) = delete;

  /// The reference of extra task `task` (an index into options.tasks, kind Pose) for the next
  /// updates; until the first call, its pose at the first update, held. Never allocates; throws
  /// std::out_of_range or std::invalid_argument for another index.
  void set_pose_reference(int task, const PoseReference& reference);
  /// The posture task's reference (options.posture_task; default: q at the first update, held).
  void set_posture_reference(const Eigen::Ref<const Eigen::VectorXd>& q) {
    posture_ref_ = q, have_posture_ref_ = true;
  }

  /// One control tick (the file comment). Never allocates, never throws. The output's yield is
  /// always 0.
  const ControlOutput& update(const RobotState& state, const PoseReference& reference,
                              std::span<const ProximityPair> pairs = {});

  /// Clears a latched protective stop.
  void reset() { command_.reset(); }
  /// Latches the protective stop from outside (KinematicCommand::latch).
  void latch_protective_stop() { command_.latch(); }
  /// Obstacle `obstacle`'s pairs take `params` from now on (obstacle_activation; the others keep
  /// theirs). Outside the tick: it may allocate.
  void set_obstacle_activation(int obstacle, const ActivationParams& params);
  bool protective_stop_latched() const { return command_.latched(); }
  /// While latched: the pair that latched the stop, as an index into the `pairs` of that
  /// update() (JointVelocityLimits::breach); −1 otherwise.
  int protective_stop_pair() const { return command_.stop_pair(); }

  const ControlOutput& output() const { return out_; }
  const MultiTaskControllerOptions& options() const { return options_; }
  const PoseTask& pose_task() const { return tracking_; }
  const ObstacleTasks& obstacles() const { return obstacles_; }
  /// Extra task `task` as evaluated at the last update that solved the tasks: its PoseTask,
  /// ComTask or PostureTask (null when it is of another kind), and a Com task's target.
  const PoseTask* extra_pose_task(int task) const;
  const ComTask* extra_com_task(int task) const;
  const PostureTask* extra_posture_task(int task) const;
  const Eigen::Vector3d& com_target(int task) const;
  /// Per-joint velocity bounds of the last tick ([lo, hi], from velocity and position limits).
  const Eigen::VectorXd& lower_bound() const { return command_.limits().lower(); }
  const Eigen::VectorXd& upper_bound() const { return command_.limits().upper(); }

 private:
  struct Entry;

  const RobotModel& model_;
  MultiTaskControllerOptions options_;
  RobotData data_;
  PoseTask tracking_;
  ObstacleTasks obstacles_;
  PostureTask posture_;
  std::vector<std::unique_ptr<Entry>> entries_;  // the extra tasks, in the order of options.tasks
  static constexpr int kTrackingItem = -1, kObstacleItem = -2;
  std::vector<std::pair<double, int>> order_;  // (priority, item: entry index or k*Item), sorted
  Scheme scheme_;
  TaskStack stack_;
  TaskSolver solver_;
  ObjectiveGradient objective_;
  KinematicCommand command_;
  ControlOutput out_;
  Eigen::VectorXd qd_n_, posture_ref_;
  bool have_posture_ref_ = false;
};

}  // namespace nullspace::reactive
