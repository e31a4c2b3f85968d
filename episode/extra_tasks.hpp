// Extra tasks of `nullspace run` (the optional `control.tasks:` list, docs/commands.md): a
// centre-of-mass task, further operational points (a second arm's tip) and a joint posture,
// each with an integer priority relative to the scene goal's tracking task, solved by
// reactive::MultiTaskController (reactive/multi_task_controller.hpp). Here: the scene's keys,
// the controller's options from the run's settings, the extra pose tasks' references and each
// extra task's errors; also the additional metrics every run writes (manipulability, motion in
// the free axes, centre of mass).
#pragma once

#include <Eigen/Core>
#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "nullspace/episode/reference.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/reactive/multi_task_controller.hpp"
#include "nullspace/reactive/task_solver.hpp"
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

/// The multi-task controller's options for a run: kinematic_controller_options (the tracking
/// task, the avoidance, the objective, the limits) with the extra tasks, the tracking and
/// avoidance priorities and the scheme of `multi`, a centre-of-mass target left unset taken at
/// the start, and room for max_pairs proximity pairs (the simulation's max_pairs(): every pair
/// the sensing can give). What depends on the plan (the hybrid strategy's per-obstacle
/// activation and posture task) is the episode's to set, as for the kinematic controller.
reactive::MultiTaskControllerOptions multi_task_controller_options(const RunSettings& settings,
                                                                   const Scene& scene,
                                                                   const MultiTaskSettings& multi,
                                                                   int max_pairs);

/// A run's reactive::MultiTaskController and what the run adds to it: the extra pose tasks'
/// references, straight lines from their start poses to their goals at the scene's reference
/// speeds on the loop's reference clock, as the tracking reference, and each extra task's largest
/// error against its reference over the run. update() never allocates.
class MultiTaskRun {
 public:
  /// `options` from multi_task_controller_options for the same settings.
  MultiTaskRun(const Scene& scene, const RunSettings& settings, const MultiTaskSettings& multi,
               const reactive::MultiTaskControllerOptions& options);
  ~MultiTaskRun();

  /// The loop's reference clock: the time t at which references are read and the rate at which
  /// it runs (the last tick's time_scale), which scales their velocities.
  struct Clock {
    double t = 0.0;
    double rate = 1.0;
  };
  /// One tick: the pose tasks' references at the clock, the controller (q_ref: the plan's
  /// joints, the posture task's reference, or null), the errors.
  const reactive::ControlOutput& update(const RobotState& state, const reactive::PoseReference& tracking,
                                        Clock clock, std::span<const ProximityPair> pairs,
                                        const Eigen::VectorXd* q_ref);
  const reactive::MultiTaskController& controller() const { return controller_; }
  /// Clears a latched protective stop.
  void reset() { controller_.reset(); }
  /// Latches its protective stop (a reflex of the loop, episode/faults.hpp).
  void latch_protective_stop() { controller_.latch_protective_stop(); }
  void set_obstacle_activation(int obstacle, const reactive::ActivationParams& params) {
    controller_.set_obstacle_activation(obstacle, params);
  }

  /// Each extra task's errors: the final one against its target at q, the largest against
  /// its reference over the run.
  nlohmann::json task_metrics(const Eigen::VectorXd& q);

 private:
  struct Entry;
  const RobotModel& model_;
  RobotData data_;
  reactive::MultiTaskController controller_;
  std::vector<Entry> entries_;  // the extra tasks, in file order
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
                       const Eigen::Matrix3d& R_WT, MultiTaskRun* multi);

}  // namespace nullspace::episode
