// The dynamic-level (torque) controller of the lecture: task-space computed-torque control with
// the dynamically consistent inverse (Khatib, "A unified approach for motion and force control of
// robot manipulators: the operational space formulation", IEEE J. Robot. Autom. 3(1), 1987),
//     τ = H (J̄ (ẍ_c − J̇q̇) + N̄ q̈_n) + h + g + τ_avoid,
//     J̄ = H⁻¹Jᵀ(JH⁻¹Jᵀ)⁻¹,   N̄ = I − J̄J,   ẍ_c = ẍ_d + K_v (ė + ν v_c),  v_c = K_v⁻¹K_p e,
//     q̈_n = K_n (φ̇ − q̇) + K_s N̄ (φ − q) + a_n   (H N̄ q̈_n = N̄ᵀ H q̈_n, a_n: set_null_acceleration),
// the self-motion: φ̇ = P gain · (w_m ∇w − w_l ∇H_lim − w_g ∇(gᵀWg) − w_p (q − q_p)) capped at
// max_speed, with P the orthogonal projector on null(J) (so that φ̇ climbs the measure within the
// null space; N̄ is the identity on it), damped with K_n as in the lecture; φ is the self-motion's
// reference, integrated from φ̇
// (φ ← q + N̄(φ − q) + dt φ̇ every tick, so that it only ever differs from q in the null space). The
// stiffness K_s holds the self-motion against model error (with K_s = 0 a wrong gravity model
// makes it drift at a constant speed, resisted only by the damping). Optional task integral action
// K_i ∫e (clamped, frozen while the task torque is scaled) removes the steady task error a wrong
// model leaves (K_p e_ss = the task-space acceleration error). Obstacle avoidance by forces on the
// critical points (reactive/virtual_forces.hpp):
//  - VirtualForce: τ_avoid = N̄ᵀ Σ J_o,iᵀ F_o,i, which cannot accelerate the task
//    (J H⁻¹ N̄ᵀ = 0): the links move away through self-motion, the task is untouched;
//  - Impedance: τ_avoid = Σ J_o,iᵀ F_o,i unprojected, F_o,i from a mass–spring–damper law at
//    each critical point: the whole robot, end-effector included, yields like an impedance,
//    Λ(ë + K_v ė + K_p e) = −Λ J H⁻¹ τ_avoid (the lecture's operational-space dynamics).
// e = [p_d − p; angle-axis of R_d Rᵀ], ė = V_d − J q̇ and ẍ_d are taken in the task frame of the
// reference (axes mask of the PoseTask); a moving task frame's own rotation rate is neglected.
// v_c is the velocity with which the law corrects the error; ν scales its position part and,
// separately, its orientation part down to max_correction_speed and
// max_correction_angular_speed (the velocity saturation of Khatib 1987, applied to the
// correction only: the reference's own V_d and ẍ_d pass unchanged). While neither is capped,
// ν = 1 and the law is the plain ẍ_d + K_v ė + K_p e; far from the reference (an arm held back by
// an obstacle, a limit, a stop) the operational point returns at a bounded speed instead of with
// an acceleration that grows with the error, and DynamicOutput::time_scale = ν tells the loop to
// slow the reference by as much. ν is continuous in e (a norm's cap).
//
// Every tick, in this order:
//  1. inputs are checked (sizes, finite values, unit normals, valid bodies); bad input gives
//     InvalidInput and the braking command (below) from what is still valid, nothing else;
//  2. a latched protective stop keeps braking (ProtectiveStop) until reset(); a stop that a
//     critical point latched (step 6) evades instead (options.evade) while an obstacle within
//     its influence distance approaches (n_oᵀv_obstacle > 1 mm/s), as the kinematic controller's
//     does: the tick runs as a yield with μ = 1 towards the operational point where the stop
//     latched (the task brakes that point, the avoidance forces act on the whole arm, the
//     self-motion is only damped, K_n (0 − q̇)), through the torque and joint limits of steps 4
//     and 5, still ProtectiveStop — braking to rest in front of a moving obstacle is no escape
//     from it. The look-ahead of step 6 then applies only to obstacles that do not approach: a
//     critical point the evasion would bring closer to one, within the safety distance, ends
//     the evasion (the stop brakes from then on, until reset()). Once nothing approaches it
//     brakes to rest;
//  3. H (CRBA), h + g (RNEA at q̈ = 0), the critical points, the yield μ (options.yield: the
//     task brakes the operational point and the virtual forces act on the whole arm by μ), J,
//     J̇q̇, the tasks and the avoidance forces;
//  4. torque limits (URDF effort · torque_scale): the bias h + g is kept, then the avoidance
//     torque is scaled by the largest α ∈ [0, 1] that fits, then the task torque by s, then the
//     self-motion torque by β, each keeping its direction: τ = b + α τ_avoid + s τ_task + β τ_null
//     (Limited). Only if the bias alone exceeds a limit is τ clipped there (Saturated, with the
//     count of clipped joints): nothing is clipped silently;
//  5. joint limits (when max_acceleration is set): the acceleration the model expects,
//     q̈ = H⁻¹(τ − b), must keep every joint within a_max, and close on its velocity limit and on the fastest
//     speed that can still brake before a position limit (braking_speed of reactive/velocity_limits.hpp,
//     braking at a_b = min(max_deceleration, a_max, ½(τ_max − |b|)/H_ii) — no more than half of what the
//     drive has beyond the bias, the rest left to the coupling of the other joints — and never
//     planned below a tenth of min(max_deceleration, a_max)) no faster than
//     (v_bound − q̇)/T, T = 10 ms (so that it eases off instead of stopping its q̈ at once). A
//     joint outside that interval gets its q̈ clipped into it (Limited), and the joints still
//     inside take up what the clipping took from the task's acceleration J q̈ (restore_rows of
//     reactive/velocity_limits.hpp: saturation in the null space, Flacco, De Luca & Khatib,
//     IEEE T-RO 31(3) 2015), so that a self-motion driven into a bound gives way instead of
//     pulling the operational point off its path. Where the interval is empty (a velocity
//     already beyond what a_max can bring back in one period) the bound nearest to it is taken.
//     What all this took from the normal acceleration of the most threatened critical point is
//     given back through the joints with room left (recover_avoidance). Then τ = b + γ H q̈ with
//     the largest γ ∈ [0, 1] within the torque limits (q̈ scaled, not τ clipped: it stays within
//     every interval that holds 0), clipped only where the bias alone exceeds a limit (Saturated);
//  6. safety: if a critical point is closer than the safety distance, or the command would bring
//     it there within one period and half a stop (d + dt ḋ + ½dt² d̈ under the model, plus
//     ½ t_stop min(0, J_d q̇) with t_stop = ‖q̇‖∞ / max_deceleration: the robot's own approach, as the
//     kinematic controller looks ahead), the controller latches ProtectiveStop and brakes.
// Braking: q̈_b = sat_{a_max}(−2ω q̇ − ω² (q − q_hold)) per joint, with q_hold following q while the
// joint still moves faster than 0.02 rad/s, through τ = b + s H q̈_b scaled to the torque limits:
// the robot comes to rest and is held there.
//
// The controller's model may differ from the robot's (RobotModel::with_scaled_inertia) to study
// model error. Everything is sized in the constructor; update() never allocates and never throws.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <span>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/activation.hpp"
#include "nullspace/reactive/generalized_inverse.hpp"
#include "nullspace/reactive/objective.hpp"
#include "nullspace/reactive/tasks.hpp"
#include "nullspace/reactive/velocity_limits.hpp"
#include "nullspace/reactive/virtual_forces.hpp"

namespace nullspace::reactive {

enum class DynamicStatus {
  Ok,            // tasks solved, no torque limit active
  Limited,       // tasks solved, some parts scaled down to respect the torque limits
  Saturated,     // h + g alone exceeds a torque limit: clipped there (saturated_joints > 0)
  InvalidInput,  // non-finite or wrongly sized input, or a mass matrix that is not positive definite: braking
  ProtectiveStop,  // safety distance could not be kept: latched, braking to rest
};

const char* to_string(DynamicStatus status);

enum class DynamicAvoidance { None, VirtualForce, Impedance };

const char* to_string(DynamicAvoidance avoidance);

/// The null-space term: φ̇ = the objective's q̇_n (reactive/objective.hpp) projected on null(J),
/// capped at max_speed (∞-norm), and q̈_n = damping · (φ̇ − q̇) + stiffness · N̄(φ − q), by N̄.
struct SelfMotionOptions : NullSpaceObjective {
  double damping = 10.0;    // K_n, 1/s
  double stiffness = 25.0;  // K_s, 1/s² (0: the lecture's pure velocity damping)
};

struct DynamicControllerOptions {
  /// Operational point (frame, tool offset p_F) and axes mask; its kp_* gains are not used here.
  PoseTaskOptions pose;
  double kp_position = 100.0;     // K_p, 1/s²
  double kv_position = 20.0;      // K_v, 1/s
  double kp_orientation = 100.0;  // 1/s²
  double kv_orientation = 20.0;   // 1/s
  double ki_position = 0.0;       // K_i, 1/s³ (0: no integral action)
  double ki_orientation = 0.0;    // 1/s³
  double max_integral = 0.05;     // clamp of each component of ∫e, m·s (rad·s)
  /// The velocity saturation of the task's correction (step 3 of the file comment): the
  /// position and orientation parts of v_c = K_v⁻¹K_p e capped at these norms, m/s and rad/s
  /// (∞: the plain law ẍ_c = ẍ_d + K_v ė + K_p e at any error).
  double max_correction_speed = INFINITY;
  double max_correction_angular_speed = INFINITY;
  /// Inverse of the task part, weighted with H. MoorePenrose gives J̄ exactly (rank-aware); a
  /// damped kind trades task accuracy for bounded torques near singularities. N̄ is always exact.
  InverseOptions inverse{InverseKind::MoorePenrose};
  SelfMotionOptions null_space;
  DynamicAvoidance avoidance = DynamicAvoidance::VirtualForce;
  ActivationParams activation;  // d_o, d_m (the speeds are not used at this level)
  /// Per obstacle (by ProximityPair::obstacle): that obstacle's d_o and d_m instead of
  /// `activation`, as KinematicControllerOptions::obstacle_activation (the hybrid strategy's known
  /// static obstacles, whose forces then ramp from 0 at the plan's clearance).
  std::vector<ActivationParams> obstacle_activation;
  VirtualForceParams virtual_force;
  ImpedanceParams impedance;
  int max_pairs = 16;              // proximity pairs used per tick (the closest ones)
  double dt = 1e-3;                // control period, s
  double safety_distance = 0.01;   // m
  double torque_scale = 1.0;       // fraction of the URDF effort limits used
  double max_deceleration = 10.0;  // a_max of braking, rad/s² (m/s²)
  /// Joint limits at the acceleration level (step 5 of the file comment): the fraction of the
  /// URDF velocity limits used, and a_max per joint (rad/s², dim dof; empty: no step 5 at all,
  /// only the torque limits; `run` always sets it).
  double velocity_scale = 1.0;
  Eigen::VectorXd max_acceleration;
  /// Yield before a protective stop (the kinematic controller's, at torque level): as the
  /// distance the velocity leads to over a whole stop closes from safety_distance + yield_margin
  /// to safety_distance, μ rises from 0 to 1 (released over no less than yield_release); the task
  /// torque is scaled by 1 − μ and a virtual force acts on the whole arm by μ (unprojected).
  bool yield = true;
  /// The evasive stop (step 2 of the file comment): a stop latched by a critical point keeps
  /// avoiding while an obstacle within its influence distance approaches; false: it only brakes.
  bool evade = true;
  double yield_margin = 0.01;      // m
  double yield_release = 0.2;      // s
  double brake_bandwidth = 20.0;   // ω of braking, rad/s
  bool compensate_damping = true;  // add the URDF viscous damping d q̇ to the bias
};

struct DynamicOutput {
  DynamicStatus status = DynamicStatus::Ok;
  Eigen::VectorXd tau;           // the command τ (dim dof)
  Eigen::VectorXd tau_bias;      // b = h + g (+ d q̇)
  Eigen::VectorXd tau_task;      // H J̄ (ẍ_c − J̇q̇), unscaled
  Eigen::VectorXd tau_null;      // N̄ᵀ H q̈_n, unscaled
  Eigen::VectorXd tau_avoid;     // N̄ᵀ τ_o (virtual force) or τ_o (impedance), unscaled
  Eigen::VectorXd qdd;           // joint acceleration the model expects: H⁻¹(τ − b)
  Eigen::VectorXd xdd_c;         // ẍ_c, task rows
  Eigen::VectorXd phi_dot;       // φ̇, on null(J)
  Eigen::VectorXd integral;      // ∫e, task rows
  double avoidance_scale = 1.0;  // α
  double task_scale = 1.0;       // s
  double null_scale = 1.0;       // β
  int saturated_joints = 0;
  int limited_joints = 0;  // joints whose q̈ was clipped into the joint limits (step 5)
  int rank = 0;            // numerical rank of J H^{-1/2}
  int active_pairs = 0;
  int dropped_pairs = 0;           // beyond max_pairs
  double min_distance = INFINITY;  // over the evaluated pairs, m
  double max_force = 0.0;          // largest |F_o,i|, N
  double yield = 0.0;              // μ ∈ [0, 1], the task's yield to the avoidance
  /// ν ∈ (0, 1]: the smaller of the correction's saturation factors (step 3), 1 while neither
  /// part is capped: the rate at which a reference may run on while the arm lags behind it.
  double time_scale = 1.0;
};

class DynamicController {
 public:
  /// Throws std::invalid_argument on bad options (no tip frame, no axis, sizes, non-positive dt).
  /// `model` is the controller's model (it may be deliberately wrong) and must outlive it.
  DynamicController(const RobotModel& model, const DynamicControllerOptions& options);

  /// One control tick with the task acceleration feed-forward A_WD = [p̈_d; ω̇_d] (world).
  /// Never allocates, never throws.
  const DynamicOutput& update(const RobotState& state, const PoseReference& reference, const Vector6d& A_WD,
                              std::span<const ProximityPair> pairs = {});
  /// The same with ẍ_d = 0.
  const DynamicOutput& update(const RobotState& state, const PoseReference& reference,
                              std::span<const ProximityPair> pairs = {}) {
    return update(state, reference, Vector6d::Zero(), pairs);
  }

  /// y = N̄ᵀ x at the last solved tick (dim dof each): a torque that cannot accelerate the task.
  void project_null_torque(const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::Ref<Eigen::VectorXd> y) const;

  /// A joint acceleration a added to the self-motion's from the next update() on, q̈_n + a, so
  /// that its torque N̄ᵀ H a cannot accelerate the task and passes through the torque and joint
  /// limits of steps 4 and 5 with the rest of the command (the episode's pull towards the plan's
  /// joints). Size dof; zero to remove it. Not applied while a stop brakes or evades. Never
  /// allocates.
  void set_null_acceleration(const Eigen::Ref<const Eigen::VectorXd>& a) { null_acceleration_ = a; }

  /// Clears a latched protective stop.
  void reset() { latched_ = false, evade_blocked_ = false, stop_pair_ = -1, yield_ = 0.0; }
  /// Latches the protective stop from outside (a reflex of the loop: a sensor timeout, say):
  /// the controller brakes to rest from its next update(); protective_stop_pair() is −1.
  void latch_protective_stop() { latched_ = true, stop_pair_ = -1; }
  /// A torque δ added to the model's bias b = h + g (+ d q̇) from the next update() on: the
  /// estimate of what the model misses (a disturbance observer's, episode/episode.cpp), so that
  /// the torques, the expected q̈ and every limit kept on it are those of the arm as observed.
  /// Size dof. Never allocates.
  void set_bias_correction(const Eigen::Ref<const Eigen::VectorXd>& delta) {
    bias_correction_ = delta, correct_bias_ = true;
  }
  /// Joint i's drive delivers at most `limit` (N·m or N), below the URDF effort × torque_scale the
  /// controller was made with: from the next update() on, every limit kept on the torques (steps
  /// 4 and 5, braking) is kept on this one. Limits only fall; a non-finite or negative limit is
  /// ignored. Never allocates.
  void lower_torque_limit(int i, double limit) {
    if (i >= 0 && i < tau_max_.size() && limit >= 0.0 && limit < tau_max_[i]) tau_max_[i] = limit;
  }
  /// Obstacle `obstacle`'s pairs take `params` from now on (obstacle_activation; the others keep
  /// theirs). Outside the tick: it may allocate.
  void set_obstacle_activation(int obstacle, const ActivationParams& params);
  bool protective_stop_latched() const { return latched_; }
  /// While latched: the pair that latched the stop, as an index into the `pairs` of that
  /// update() (the one whose distance, now or one period ahead, was smallest); −1 otherwise.
  int protective_stop_pair() const { return stop_pair_; }

  const DynamicOutput& output() const { return out_; }
  const DynamicControllerOptions& options() const { return options_; }
  const RobotModel& model() const { return model_; }
  const PoseTask& pose_task() const { return pose_; }
  const ObstacleTasks& obstacles() const { return obstacles_; }
  const CriticalPointForces& forces() const { return forces_; }
  /// The weighted inverse of the last solved tick (J̄ and the W-orthonormal basis Z of null(J),
  /// N̄ = Z Zᵀ H).
  const GeneralizedInverse& inverse() const { return inv_; }
  /// Torque limits used (dim dof, +inf where the URDF has none).
  const Eigen::VectorXd& torque_limits() const { return tau_max_; }

 private:
  bool valid(const RobotState& state, const PoseReference& reference, const Vector6d& A_WD,
             std::span<const ProximityPair> pairs) const;
  void self_motion(const Eigen::VectorXd& q);
  void brake(const RobotState& state, bool q_valid, bool qd_valid);
  double fit(const Eigen::VectorXd& base, const Eigen::Ref<const Eigen::VectorXd>& part) const;
  bool keep_joint_limits(const RobotState& state);
  void recover_avoidance(const RobotState& state);
  void correct(const Eigen::VectorXd& e);
  /// The distance of critical point i after one period and a whole stop (‖q̇‖∞ / max_deceleration)
  /// at its present rate, d + (dt + t_stop) min(0, ḋ − ḋ_obstacle): the yield's and the recovery's.
  double stop_ahead(int i, const Eigen::VectorXd& qd) const;
  /// t_stop = ‖q̇‖∞ / max_deceleration: how long braking from q̇ takes (an estimate).
  double stop_time(const Eigen::VectorXd& qd) const;

  const RobotModel& model_;
  DynamicControllerOptions options_;
  RobotData data_;
  PoseTask pose_;
  ObstacleTasks obstacles_;
  CriticalPointForces forces_;
  GeneralizedInverse inv_;
  ObjectiveGradient objective_;
  Eigen::LLT<Eigen::MatrixXd> llt_;
  DynamicOutput out_;
  Eigen::MatrixXd H_, gram_;
  Eigen::VectorXd amax_, vmax_, qdd_lo_, qdd_hi_, qdd_wanted_, qdd_torque_, task_wanted_;
  RowRestoreScratch task_restore_;  // keep_joint_limits: the task taken up by the joints with room
  Eigen::VectorXd tau_max_, qdd_, qdd_n_, x_, zero_, base_, q_hold_, q_last_, qd_last_;
  Eigen::VectorXd rhs_, kp_, kv_, ki_, integral_, phi_, delta_;
  Eigen::VectorXd correction_;         // v_c (rows with K_v > 0), then ν v_c
  int linear_rows_ = 0;                // the task's position rows come first, then its orientation rows
  mutable Eigen::VectorXd w_, z_;      // scratch of project_null_torque
  Eigen::VectorXd bias_correction_;    // set_bias_correction
  Eigen::VectorXd null_acceleration_;  // set_null_acceleration
  bool correct_bias_ = false;
  bool have_hold_ = false, have_last_ = false, solved_ = false, have_phi_ = false;
  bool latched_ = false;
  // The latched stop only brakes: its evasion met an obstacle that does not approach.
  bool evade_blocked_ = false;
  int stop_pair_ = -1;
  double yield_ = 0.0;  // μ of the last tick
  PoseReference hold_;  // the evasive stop's: the operational point where the stop latched
};

}  // namespace nullspace::reactive
