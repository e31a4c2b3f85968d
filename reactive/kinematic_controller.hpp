// The kinematic-level controller of the lecture:
//     q̇ = J⁺ẋ_c + N q̇_n,   ẋ_c = ẋ_d + K_p e,   N = I − J⁺J,
// extended with the velocity-strategy obstacle avoidance (VelocityStrategy), optional COM and
// posture tasks, and a null-space objective q̇_n built from the gradients of the measures.
//
// Every tick, in this order:
//  1. inputs are checked (sizes, finite values, valid bodies); bad input gives InvalidInput and a
//     deceleration towards rest, nothing else;
//  2. a latched protective stop keeps decelerating (ProtectiveStop) until reset(); a stop that a
//     critical point latched (step 5) evades instead (options.evade) while an obstacle within
//     its influence distance approaches (n_oᵀv_obstacle > 1 mm/s): the tracking task is given
//     up, the operational point is held where the stop latched, the avoidance is solved above
//     it, and that command is fitted into the limits (step 4), the most threatened point's
//     escape raised with the joints left free (JointVelocityLimits::raise_along), and sent, still
//     ProtectiveStop — braking to rest in front of a moving obstacle is no escape from it. Once
//     nothing approaches, the stop decelerates to rest from the last evasive command;
//  3. the tasks are solved into q̇_task (tracking and avoidance) and q̇_null (from q̇_n);
//  4. limits: per joint the velocity must lie in [lo, hi], the velocity limits intersected with
//     the fastest approach to a position limit that braking still stops there (never pushing a
//     joint that is already past a limit further out). The task part is scaled by the
//     largest s ∈ [0, 1] that fits, keeping its direction, then the null-space part by the
//     largest β ∈ [0, 1] that fits in what is left: q̇* = s q̇_task + β q̇_null. When the avoidance
//     is above tracking (priority higher, a yield, an evasive stop) what it asks for by itself,
//     q̇_first, is fitted before the rest of the task part, q̇* = s₁ q̇_first + s (q̇_task − q̇_first)
//     + β q̇_null: joints that cannot afford both give up tracking before the escape. The command
//     then moves from the last one towards q̇* within the acceleration limits (JointVelocityLimits);
//  5. safety: if a critical point is closer than the safety distance, or the command would bring
//     it there within one period plus half the time a stop takes from this command
//     (‖q̇‖∞ / a_max; a braking-distance estimate), the avoidance is infeasible: the controller
//     latches ProtectiveStop and decelerates every joint to rest within its deceleration limit
//     (and the position limits). Before that, the tracking task yields (options.yield): once the
//     distance d̂ the command leads to over one period and a whole stop (turning an approach
//     into a retreat takes about as long as stopping) falls below d_s + yield_margin, the same tasks are
//     solved once more with the avoidance above tracking (the task keeps only what the
//     avoidance's null space leaves it: for a moving obstacle standing still is no escape), and
//     the two solutions are blended, q̇ = (1 − μ) q̇_lower + μ q̇_higher, μ = (d_s + m − d̂)/m in
//     [0, 1], before the same fit and look-ahead. μ is continuous in d̂, so the command stays a
//     continuous function of the distances; it is released no faster than over yield_release
//     (else the yield, which opens the distance again, would hand back at once and chatter).
//     ControlOutput::yield reports μ.
// Steps 1, 2, 4 and 5 (the yield aside) are KinematicCommand, below, which the multi-task
// controller (multi_task_controller.hpp) shares, as it shares the objective's cap
// (ObjectiveGradient::velocity).
// Everything is sized in the constructor; update() never allocates and never throws.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/objective.hpp"
#include "nullspace/reactive/task_solver.hpp"
#include "nullspace/reactive/tasks.hpp"
#include "nullspace/reactive/velocity_limits.hpp"
#include "nullspace/reactive/velocity_strategy.hpp"

namespace nullspace::reactive {

enum class ControlStatus {
  Ok,              // tasks solved, no limit active
  Limited,         // tasks solved, scaled to respect joint velocity or position limits
  InvalidInput,    // non-finite or wrongly sized input: decelerating, input ignored
  ProtectiveStop,  // safety distance could not be kept: latched, decelerating to rest
};

const char* to_string(ControlStatus status);

struct KinematicControllerOptions {
  PoseTaskOptions pose;
  AvoidanceOptions avoidance;
  /// Per obstacle (by ProximityPair::obstacle): that obstacle's activation and speeds instead of
  /// avoidance.activation; empty or no entry: avoidance.activation. E.g. the hybrid strategy's
  /// known static obstacles, which the plan already clears: their λ ramps from 0 at the plan's
  /// clearance instead of at d_o.
  std::vector<ActivationParams> obstacle_activation;
  std::optional<Scheme> scheme;  // unset: the avoidance method's scheme (VelocityStrategy)
  SolverOptions solver{InverseOptions{InverseKind::DampedAdaptive},
                       InverseOptions{InverseKind::DampedAdaptive}};
  NullSpaceObjective objective;
  // Proximity pairs used per tick (the closest ones; ControlOutput::dropped_pairs counts the
  // rest). The default is a size, not a limit of the method: a caller that knows how many pairs
  // its sensing gives (world's Simulation::max_pairs()) passes that.
  int max_pairs = 16;
  double dt = 1e-3;               // control period, s
  double safety_distance = 0.01;  // m; must exceed the braking distance at the expected speeds
  double velocity_scale = 1.0;    // fraction of the URDF velocity limits used
  double max_deceleration = 5.0;  // rad/s² (m/s²), for InvalidInput and ProtectiveStop
  /// a_max per joint, rad/s² (m/s²): the command changes by at most a_max dt per tick (dim dof);
  /// empty: no acceleration limit (single-tick studies; `run` always sets one).
  Eigen::VectorXd max_acceleration;
  bool com_task = false;  // a COM task below tracking and avoidance
  std::array<bool, 3> com_axes = {true, true, false};
  double com_gain = 5.0;
  /// Yield before stopping: avoidance above tracking, blended in over yield_margin (see 5.).
  bool yield = true;
  double yield_margin = 0.01;  // m, above safety_distance
  double yield_release = 0.2;  // s: μ falls from 1 to 0 in no less than this
  bool posture_task = false;   // a joint posture task at the lowest priority
  double posture_gain = 1.0;
  /// The evasive stop (see 2.): a stop latched by an obstacle keeps avoiding while an obstacle
  /// within its influence distance approaches; false: it only decelerates.
  bool evade = true;
};

struct ControlOutput {
  ControlStatus status = ControlStatus::Ok;
  Eigen::VectorXd qd;       // the command q̇ (dim dof)
  Eigen::VectorXd qd_task;  // unscaled task part
  Eigen::VectorXd qd_null;  // unscaled null-space part
  /// The part of qd_task with the higher priority, fitted first (s₁): what the avoidance asks for
  /// by itself when it is above tracking (priority higher, a yield (times μ), an evasive stop);
  /// zero otherwise.
  Eigen::VectorXd qd_first;
  double first_scale = 1.0;  // s₁
  double task_scale = 1.0;   // s
  double null_scale = 1.0;   // β
  int active_pairs = 0;
  int dropped_pairs = 0;           // beyond max_pairs
  double min_distance = INFINITY;  // over the evaluated pairs, m
  // max |n_oᵀ J_o (q̇_task + q̇_null) − v| over pairs with λ = 1, before limit scaling: how far
  // the method misses the avoidance velocity it asks for (the approximate one's coupling), m/s.
  double avoidance_velocity_error = 0.0;
  /// μ ∈ [0, 1]: how far the tracking task yielded to the avoidance this tick (see 5.; status
  /// Limited when above 0).
  double yield = 0.0;
  SolveReport solve;
};

/// max |n_oᵀ J_o (q̇_task + q̇_null) − v| over the critical points with λ = 1
/// (ControlOutput::avoidance_velocity_error; 0 without such points).
double avoidance_velocity_error(const ObstacleTasks& obstacles, const Eigen::VectorXd& qd_task,
                                const Eigen::VectorXd& qd_null);

/// Steps 1, 2, 4 and 5 of the tick (the file comment), the yield aside, as every kinematic
/// controller does them (KinematicController, MultiTaskController): begin() before the tasks,
/// fit() and finish() after them, the tasks in between writing out.qd_task and out.qd_null. Takes
/// the limits (velocity_scale, dt, max_deceleration, max_acceleration) and safety_distance of
/// the options. Sized in the constructor; no member allocates or throws afterwards.
class KinematicCommand {
 public:
  /// Throws std::invalid_argument on bad limits (JointVelocityLimits).
  KinematicCommand(const RobotModel& model, const KinematicControllerOptions& options);

  /// Steps 1 and 2: clears out's per-tick figures and sets the bounds at state.q. On bad input
  /// (status InvalidInput) or with the stop latched (ProtectiveStop) out decelerates towards rest
  /// and begin() returns false: the tick ends there. True: the tasks are to be solved.
  bool begin(const RobotState& state, const PoseReference& reference, std::span<const ProximityPair> pairs,
             ControlOutput& out);
  /// Step 4: out.qd = s₁ out.qd_first + s (out.qd_task − out.qd_first) + β out.qd_null within
  /// the bounds, ramped within the acceleration limits (JointVelocityLimits::fit); sets
  /// out.first_scale, out.task_scale and out.null_scale.
  JointVelocityLimits::Fit fit(ControlOutput& out) const;
  /// Step 5 for the command out.qd: when a critical point of `obstacles` would come closer than
  /// the safety distance (JointVelocityLimits::breach), latches the protective stop, decelerates
  /// out (status ProtectiveStop) and returns false; else sends out.qd (the starting point of
  /// the next tick's ramp) and returns true, out.status left to the caller.
  bool finish(const RobotState& state, const ObstacleTasks& obstacles, ControlOutput& out);
  /// The evasive stop (step 2): true when a stop latched by a critical point (stop_pair() ≥ 0)
  /// may evade this tick (valid input): clears out's per-tick figures and sets the bounds at
  /// state.q, as begin() does. False: begin() decides.
  bool may_evade(const RobotState& state, const PoseReference& reference,
                 std::span<const ProximityPair> pairs, ControlOutput& out);
  /// Sends the evasive command: out.qd_task and out.qd_null fitted into the limits (step 4),
  /// then the normal speed the avoidance asks of the most threatened critical point (the smallest
  /// look-ahead distance among the active ones), λ (v(d) + the obstacle's approach), raised
  /// towards with the joints the fit left room in (JointVelocityLimits::raise_along): in a stop
  /// the escape comes before the hold. Status ProtectiveStop.
  void evade(const ObstacleTasks& obstacles, ControlOutput& out);

  /// Clears a latched protective stop.
  void reset() { latched_ = false, stop_pair_ = -1; }
  /// Latches the protective stop from outside (a reflex of the loop: a sensor timeout, say);
  /// stop_pair() is then −1.
  void latch() { latched_ = true, stop_pair_ = -1; }
  bool latched() const { return latched_; }
  /// While latched: the pair that latched the stop (ObstaclePoint::source); −1 otherwise.
  int stop_pair() const { return stop_pair_; }
  const JointVelocityLimits& limits() const { return limits_; }

 private:
  /// What begin() and may_evade() do first: clears out's per-tick figures, sets the bounds at
  /// state.q, and tells whether the input is valid.
  bool start(const RobotState& state, const PoseReference& reference, std::span<const ProximityPair> pairs,
             ControlOutput& out);
  void decelerate(const RobotState& state, ControlOutput& out);

  const RobotModel& model_;
  JointVelocityLimits limits_;
  double safety_distance_;
  bool latched_ = false;
  int stop_pair_ = -1;
};

class KinematicController {
 public:
  /// Throws std::invalid_argument on bad options (no tip frame, no axis, sizes).
  KinematicController(const RobotModel& model, const KinematicControllerOptions& options);

  /// One control tick. Never allocates, never throws.
  const ControlOutput& update(const RobotState& state, const PoseReference& reference,
                              std::span<const ProximityPair> pairs = {});

  /// References of the optional COM and posture tasks (default: held at the first tick).
  void set_com_reference(const Eigen::Vector3d& c) { com_ref_ = c, have_com_ref_ = true; }
  void set_posture_reference(const Eigen::Ref<const Eigen::VectorXd>& q) {
    posture_ref_ = q, posture_qd_ref_.setZero(), have_posture_ref_ = true;
  }
  /// A moving posture reference (a joint path): q and its velocity q̇ as feed-forward.
  void set_posture_reference(const Eigen::Ref<const Eigen::VectorXd>& q,
                             const Eigen::Ref<const Eigen::VectorXd>& qd) {
    posture_ref_ = q, posture_qd_ref_ = qd, have_posture_ref_ = true;
  }

  /// Clears a latched protective stop.
  void reset() { command_.reset(), yield_ = 0.0; }
  /// Latches the protective stop from outside (KinematicCommand::latch).
  void latch_protective_stop() { command_.latch(); }
  /// Obstacle `obstacle`'s pairs take `params` from now on (obstacle_activation; the others keep
  /// theirs). Outside the tick: it may allocate.
  void set_obstacle_activation(int obstacle, const ActivationParams& params);
  bool protective_stop_latched() const { return command_.latched(); }
  /// While latched: the pair that latched the stop, as an index into the `pairs` of that
  /// update() (the one that breached worst, JointVelocityLimits::breach); −1 otherwise.
  int protective_stop_pair() const { return command_.stop_pair(); }

  const ControlOutput& output() const { return out_; }
  const KinematicControllerOptions& options() const { return options_; }
  const PoseTask& pose_task() const { return pose_; }
  const ObstacleTasks& obstacles() const { return obstacles_; }
  const VelocityStrategy& strategy() const { return strategy_; }
  /// Per-joint velocity bounds of the last tick ([lo, hi], from velocity and position limits).
  const Eigen::VectorXd& lower_bound() const { return command_.limits().lower(); }
  const Eigen::VectorXd& upper_bound() const { return command_.limits().upper(); }

 private:
  bool evade(const RobotState& state, std::span<const ProximityPair> pairs);
  /// The tasks in the priority order of `a` (the extra tasks below) into out_.qd_task and
  /// out_.qd_null, and out_.qd_first = first_weight × what the avoidance asks for by itself
  /// (first_weight > 0 only with the avoidance above tracking; else it stays zero). False, and
  /// all three zero, when the solution is not finite.
  bool solve_tasks(const AvoidanceOptions& a, const ExtraTasks& extra, double first_weight);

  const RobotModel& model_;
  KinematicControllerOptions options_;
  RobotData data_;
  PoseTask pose_;
  ObstacleTasks obstacles_;
  ComTask com_;
  PostureTask posture_;
  VelocityStrategy strategy_;
  ObjectiveGradient objective_;
  KinematicCommand command_;
  ControlOutput out_;
  Eigen::VectorXd qd_n_, lower_task_, lower_null_, alone_null_, zero_, posture_ref_, posture_qd_ref_;
  Eigen::Vector3d com_ref_ = Eigen::Vector3d::Zero();
  bool have_com_ref_ = false, have_posture_ref_ = false;
  double yield_ = 0.0;  // μ of the last tick
  PoseReference hold_;  // the evasive stop's: the operational point where the stop latched
};

}  // namespace nullspace::reactive
