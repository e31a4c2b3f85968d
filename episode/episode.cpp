// run_episode: the plan, the controller in the loop, the record (episode.hpp).
#include "nullspace/episode/episode.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <span>
#include <stdexcept>

#include "nullspace/episode/extra_tasks.hpp"
#include "nullspace/episode/faults.hpp"
#include "nullspace/episode/goal_states.hpp"
#include "nullspace/episode/reference.hpp"
#include "nullspace/episode/replanner.hpp"
#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/planning/planning_world.hpp"
#include "nullspace/planning/time_parameterization.hpp"
#include "nullspace/reactive/dynamic_controller.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace::episode {
namespace {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// The controller in the loop: one interface for the kinematic joint tracker (global), the
// kinematic controller (local, hybrid) and the dynamic controller (every strategy).

/// What a controller gets each tick (pointers and spans into the loop's own buffers).
struct TickInput {
  const RobotState* state = nullptr;
  reactive::PoseReference pose;            // the controller frame's reference
  Vector6d A_WD = Vector6d::Zero();        // its acceleration feed-forward (dynamic)
  const Eigen::VectorXd* q_ref = nullptr;  // the plan's joints at t (global, hybrid), else null
  const Eigen::VectorXd* qd_ref = nullptr;
  const Eigen::VectorXd* qdd_ref = nullptr;
  std::span<const ProximityPair> pairs;
  double t_ref = 0.0;  // the reference clock (see the loop) and its rate σ
  double rate = 1.0;
};

/// What the loop records of a tick.
struct TickReport {
  int active_pairs = 0;
  bool limited = false;    // scaled to respect velocity or torque limits
  bool saturated = false;  // torque clipped (dynamic: h + g alone beyond a limit)
  bool invalid = false;    // the controller refused its input
  // how far the task part was scaled into the limits (kinematic), or the correction's saturation
  // factor ν (dynamic, reactive/dynamic_controller.hpp)
  double time_scale = 1.0;
  const Eigen::VectorXd* expected_qdd = nullptr;  // torque mode: the controller's commanded q̈
};

class LoopController {
 public:
  virtual ~LoopController() = default;
  virtual CommandMode mode() const = 0;
  /// Takes the exact sensor's proximity pairs.
  virtual bool senses() const = 0;
  /// The command (velocities or torques, by mode()). Never allocates.
  virtual const Eigen::VectorXd& update(const TickInput& in, TickReport& report) = 0;
  virtual bool protective_stop_latched() const = 0;
  /// While latched: the pair that latched the stop, an index into that tick's TickInput::pairs.
  virtual int protective_stop_pair() const = 0;
  /// Clears a latched protective stop (replan: tracking a new plan from rest).
  virtual void reset() = 0;
  /// Latches the protective stop from outside (a reflex of the loop, episode/faults.hpp): the
  /// controller brings the arm to rest within its limits from the next update().
  virtual void latch_stop() = 0;
  /// Obstacle i's pairs take these activation parameters from now on (replan: a perceived
  /// obstacle the new plan clears). Outside the tick.
  virtual void set_obstacle_activation(int /*obstacle*/, const reactive::ActivationParams& /*params*/) {}
  /// The activation parameters the controller's pairs take by default.
  virtual const reactive::ActivationParams* activation() const { return nullptr; }
  /// What the drives applied of the last command (their report), after update().
  virtual void applied(const Eigen::VectorXd& /*command*/) {}
  /// The drives' report of which joints they limited (then `applied` is that joint's limit),
  /// after applied(): a controller that plans with torques takes it as the drive's true limit.
  virtual void drives_limited(const std::vector<char>& /*clipped*/, const Eigen::VectorXd& /*applied*/) {}
  /// The joint readings the controller gets are another sensor's from now on (the motor side,
  /// after the encoders disagreed): what was estimated from the old ones is dropped.
  virtual void readings_replaced() {}
};

/// Kinematic global: q̇ = q̇_ref + K_q (q_ref − q), scaled into the velocity and position bounds
/// and ramped within the acceleration limits (reactive::JointVelocityLimits).
class JointTracker final : public LoopController {
 public:
  JointTracker(const RobotModel& model, double kp, const RunSettings& s)
      : kp_(kp),
        limits_(model, s.velocity_scale, s.dt, s.max_deceleration, acceleration_limits(s, model.dof())),
        task_(model.dof()),
        zero_(Eigen::VectorXd::Zero(model.dof())),
        cmd_(Eigen::VectorXd::Zero(model.dof())) {}
  CommandMode mode() const override { return CommandMode::Velocity; }
  bool senses() const override { return false; }
  bool protective_stop_latched() const override { return latched_; }
  int protective_stop_pair() const override { return -1; }
  void reset() override { latched_ = false; }
  void latch_stop() override { latched_ = true; }
  const Eigen::VectorXd& update(const TickInput& in, TickReport& report) override {
    limits_.set_bounds(in.state->q);
    if (latched_) {  // to rest within the deceleration limits, as the other controllers' stop
      limits_.decelerate(*in.state, cmd_);
      limits_.accept(cmd_);
      return cmd_;
    }
    task_ = *in.qd_ref + kp_ * (*in.q_ref - in.state->q);
    const reactive::JointVelocityLimits::Fit fit = limits_.fit(task_, zero_, cmd_);
    limits_.accept(cmd_);
    report.limited = fit.limited;
    return cmd_;
  }

 private:
  double kp_;
  reactive::JointVelocityLimits limits_;
  Eigen::VectorXd task_, zero_, cmd_;
  bool latched_ = false;
};

/// Kinematic local and hybrid: reactive::KinematicController, the plan's joints (if any) as the
/// posture task's reference.
class KinematicLoop final : public LoopController {
 public:
  KinematicLoop(const RobotModel& model, const reactive::KinematicControllerOptions& o)
      : controller_(model, o) {}
  CommandMode mode() const override { return CommandMode::Velocity; }
  bool senses() const override { return true; }
  bool protective_stop_latched() const override { return controller_.protective_stop_latched(); }
  int protective_stop_pair() const override { return controller_.protective_stop_pair(); }
  void reset() override { controller_.reset(); }
  void latch_stop() override { controller_.latch_protective_stop(); }
  void set_obstacle_activation(int i, const reactive::ActivationParams& p) override {
    controller_.set_obstacle_activation(i, p);
  }
  const reactive::ActivationParams* activation() const override {
    return &controller_.options().avoidance.activation;
  }
  const Eigen::VectorXd& update(const TickInput& in, TickReport& report) override {
    if (in.q_ref) controller_.set_posture_reference(*in.q_ref, *in.qd_ref);
    const reactive::ControlOutput& o = controller_.update(*in.state, in.pose, in.pairs);
    report.active_pairs = o.active_pairs;
    report.time_scale = o.task_scale;
    report.limited = o.status == reactive::ControlStatus::Limited;
    report.invalid = o.status == reactive::ControlStatus::InvalidInput;
    return o.qd;
  }

 private:
  reactive::KinematicController controller_;
};

/// Torque level: reactive::DynamicController. With a plan (global, hybrid) the plan's joints
/// guide the self-motion: the joint acceleration K_post (q_ref − q) + K_n q̇_ref + q̈_ref added to
/// the controller's own q̈_n (DynamicController::set_null_acceleration), whose torque N̄ᵀ H q̈_n,
/// with the damping K_n (φ̇ − q̇) there, makes the self-motion track q_ref(t) and goes through the
/// controller's torque and joint limits with the rest of its command: kept apart and added after
/// them, a pull that cancels part of the avoidance's would have been clipped as if it did not.
/// Global takes no pairs.
/// Kinematic local and hybrid with `control.tasks`: reactive::MultiTaskController (MultiTaskRun,
/// extra_tasks.hpp), the plan's joints (if any) as the posture task's reference.
class MultiTaskLoop final : public LoopController {
 public:
  explicit MultiTaskLoop(MultiTaskRun& run) : run_(run) {}
  CommandMode mode() const override { return CommandMode::Velocity; }
  bool senses() const override { return true; }
  bool protective_stop_latched() const override { return run_.controller().protective_stop_latched(); }
  int protective_stop_pair() const override { return run_.controller().protective_stop_pair(); }
  void reset() override { run_.reset(); }
  void latch_stop() override { run_.latch_protective_stop(); }
  void set_obstacle_activation(int i, const reactive::ActivationParams& p) override {
    run_.set_obstacle_activation(i, p);
  }
  const reactive::ActivationParams* activation() const override {
    return &run_.controller().options().avoidance.activation;
  }
  const Eigen::VectorXd& update(const TickInput& in, TickReport& report) override {
    const reactive::ControlOutput& o =
        run_.update(*in.state, in.pose, {in.t_ref, in.rate}, in.pairs, in.q_ref);
    report.active_pairs = o.active_pairs;
    report.time_scale = o.task_scale;
    report.limited = o.status == reactive::ControlStatus::Limited;
    report.invalid = o.status == reactive::ControlStatus::InvalidInput;
    return o.qd;
  }

 private:
  MultiTaskRun& run_;
};

/// A stop latched by the loop's reflexes (latch_stop(), episode/faults.hpp) brakes and then holds
/// in joint space: q̈ = K_p (q_hold − q) − K_d q̇ within ±a_max, τ = H q̈ + h + g of the model
/// (+ the observer's δ̂, below) within the controller's torque limits (effort × torque_scale),
/// q_hold following q while any joint is faster than kHoldSpeed (so braking is
/// pure damping) and fixed after. A hold, not only a brake: the reflexes fire when the arm does
/// not do what the model says (a payload, weak drives), where braking to zero velocity alone
/// would let it sag under the gravity the model gets wrong. K_p = ω², K_d = 2ω with ω the
/// protective stop's braking bandwidth (control.dynamic.brake_bandwidth). Unlike the controller's
/// own stop (DynamicController::brake, which pulls back to where it latched), the hold follows
/// the arm while it is fast: braking is pure damping, then it holds where the arm came to rest.
///
/// With an observer bandwidth ω_o > 0 a disturbance observer estimates the torque the model misses
/// (a payload, wrong inertias, friction), from the torque the drives applied over the last period
/// and the acceleration the joints made in it: r = τ_applied − H(q) (q̇_k+1 − q̇_k)/dt − b(q, q̇)
/// with the model's H and b at that period's state, filtered to first order,
/// δ̂ ← δ̂ + α (r − δ̂), α = ω_o dt / (1 + ω_o dt); the controller adds δ̂ to its bias
/// (DynamicController::set_bias_correction), so its torques, its expected q̈ and the limits it
/// keeps on it are those of the arm as observed (after Ohnishi's disturbance observer). A residual
/// beyond a joint's effort limit is not taken (a reading's glitch).
class DynamicLoop final : public LoopController {
 public:
  DynamicLoop(const RobotModel& controller_model, const reactive::DynamicControllerOptions& o, bool sense,
              double posture_stiffness, double hold_bandwidth, const Eigen::VectorXd& max_acceleration,
              double observer_bandwidth)
      : model_(controller_model),
        controller_(controller_model, o),
        data_(controller_model),
        sense_(sense),
        posture_stiffness_(posture_stiffness),
        hold_kp_(hold_bandwidth * hold_bandwidth),
        hold_kd_(2.0 * hold_bandwidth),
        max_acceleration_(max_acceleration),
        cmd_(controller_model.dof()),
        a_(controller_model.dof()),
        posture_(controller_model.dof()),
        q_hold_(controller_model.dof()),
        observer_alpha_(observer_bandwidth * o.dt / (1.0 + observer_bandwidth * o.dt)),
        dt_(o.dt),
        delta_(Eigen::VectorXd::Zero(controller_model.dof())),
        residual_(controller_model.dof()),
        dqd_(controller_model.dof()),
        q_prev_(controller_model.dof()),
        qd_prev_(controller_model.dof()),
        tau_prev_(controller_model.dof()) {}
  CommandMode mode() const override { return CommandMode::Torque; }
  bool senses() const override { return sense_; }
  bool protective_stop_latched() const override { return controller_.protective_stop_latched(); }
  int protective_stop_pair() const override { return controller_.protective_stop_pair(); }
  void reset() override { controller_.reset(), hold_ = false; }
  void latch_stop() override { controller_.latch_protective_stop(), hold_ = true, have_hold_ = false; }
  void set_obstacle_activation(int i, const reactive::ActivationParams& p) override {
    controller_.set_obstacle_activation(i, p);
  }
  const reactive::ActivationParams* activation() const override { return &controller_.options().activation; }
  void readings_replaced() override {
    delta_.setZero(), have_prev_ = false, updated_ = false;
    have_hold_ = false;  // the hold is taken again where the new reading puts the arm
  }
  void applied(const Eigen::VectorXd& command) override {
    // A period whose update() the controller missed (an overrun) has no state of its own to
    // pair the torque with: the next residual is skipped.
    if (observer_alpha_ > 0.0) tau_prev_ = command, have_prev_ = updated_;
    updated_ = false;
  }
  void drives_limited(const std::vector<char>& clipped, const Eigen::VectorXd& applied) override {
    // A drive that limited a torque delivers no more than what it applied: the controller plans
    // (its torque budget, its braking, the hold below) with that from now on (docs/faults.md).
    for (int i = 0; i < applied.size(); ++i) {
      if (clipped[static_cast<std::size_t>(i)]) controller_.lower_torque_limit(i, std::abs(applied[i]));
    }
  }
  const Eigen::VectorXd& update(const TickInput& in, TickReport& report) override {
    using reactive::DynamicStatus;
    if (observer_alpha_ > 0.0) observe(*in.state);
    if (hold_) return hold(*in.state, report);
    posture_.setZero();
    if (in.q_ref && posture_stiffness_ > 0.0) {  // the plan's joints guide the self-motion
      posture_ = posture_stiffness_ * (*in.q_ref - in.state->q) +
                 controller_.options().null_space.damping * *in.qd_ref + *in.qdd_ref;
      if (!posture_.allFinite()) posture_.setZero();  // a bad reading: the controller answers it
    }
    controller_.set_null_acceleration(posture_);
    const reactive::DynamicOutput& o = controller_.update(*in.state, in.pose, in.A_WD, in.pairs);
    cmd_ = o.tau;
    report.active_pairs = o.active_pairs;
    report.limited = o.status == DynamicStatus::Limited;
    report.saturated = o.status == DynamicStatus::Saturated;
    report.invalid = o.status == DynamicStatus::InvalidInput;
    report.time_scale = o.time_scale;  // the reference waits for an arm held back (the correction's cap)
    report.expected_qdd = &o.qdd;
    return cmd_;
  }

 private:
  // The disturbance observer's step (class comment): from the last period's state and applied
  // torque to this state's velocity.
  void observe(const RobotState& state) {
    if (have_prev_ && state.q.allFinite() && state.qd.allFinite()) {
      const Eigen::MatrixXd& H = mass_matrix(model_, data_, q_prev_);
      dqd_ = state.qd - qd_prev_;
      residual_.noalias() = H * dqd_;
      residual_ /= -dt_;
      residual_ += tau_prev_;
      residual_ -= bias_torque(model_, data_, q_prev_, qd_prev_);
      residual_ -= gravity_torque(model_, data_, q_prev_);
      for (int i = 0; i < residual_.size(); ++i) residual_[i] -= model_.joints()[i].damping * qd_prev_[i];
      // A residual no drive could exert (beyond a joint's effort) is a reading's glitch, not the
      // arm's: it is not taken (a frozen encoder's first period reads a velocity step).
      const Eigen::VectorXd& effort = model_.effort_limits();
      bool plausible = residual_.allFinite();
      for (int i = 0; i < residual_.size() && plausible; ++i) plausible = std::abs(residual_[i]) <= effort[i];
      if (plausible) delta_ += observer_alpha_ * (residual_ - delta_);
      controller_.set_bias_correction(delta_);
    }
    q_prev_ = state.q;
    qd_prev_ = state.qd;
    have_prev_ = false;  // until the drives report this period's torque
    updated_ = true;
  }

  const Eigen::VectorXd& hold(const RobotState& state, TickReport& report) {
    const Eigen::VectorXd& q = state.q;
    const Eigen::VectorXd& qd = state.qd;
    if (!have_hold_ || qd.cwiseAbs().maxCoeff() >= kHoldSpeed) q_hold_ = q;
    have_hold_ = true;
    for (int i = 0; i < q.size(); ++i) {
      a_[i] = std::clamp(hold_kp_ * (q_hold_[i] - q[i]) - hold_kd_ * qd[i], -max_acceleration_[i],
                         max_acceleration_[i]);
    }
    const Eigen::MatrixXd& H = mass_matrix(model_, data_, q);
    cmd_.noalias() = H * a_;
    cmd_ += bias_torque(model_, data_, q, qd);
    cmd_ += gravity_torque(model_, data_, q);
    if (observer_alpha_ > 0.0) cmd_ += delta_;
    const Eigen::VectorXd& effort = controller_.torque_limits();  // as low as a drive reported
    for (int i = 0; i < q.size(); ++i) {
      if (std::isfinite(effort[i])) cmd_[i] = std::clamp(cmd_[i], -effort[i], effort[i]);
    }
    report.expected_qdd = &a_;
    return cmd_;
  }

  const RobotModel& model_;
  reactive::DynamicController controller_;
  RobotData data_;
  bool sense_;
  double posture_stiffness_;
  double hold_kp_, hold_kd_;
  Eigen::VectorXd max_acceleration_;
  Eigen::VectorXd cmd_, a_, posture_, q_hold_;
  bool hold_ = false, have_hold_ = false;
  double observer_alpha_, dt_;
  Eigen::VectorXd delta_, residual_, dqd_, q_prev_, qd_prev_, tau_prev_;
  bool have_prev_ = false, updated_ = false;
};

void check_choice(const std::string& flag, const std::string& value,
                  std::initializer_list<const char*> allowed) {
  std::string list;
  for (const char* a : allowed) {
    if (value == a) return;
    list += (list.empty() ? "" : ", ") + std::string(a);
  }
  throw InputError(fmt::format("{} '{}': unknown value (expected one of: {})", flag, value, list));
}
}  // namespace

RunSettings resolve_settings(const Scene& scene, const RunOverrides& o) {
  RunSettings s = settings_from_scene(scene);
  if (o.strategy) s.strategy = *o.strategy;
  if (o.controller) s.controller = *o.controller;
  if (o.avoidance) s.avoidance = *o.avoidance;
  if (o.priority) s.priority = *o.priority;
  if (o.planner) s.planner = *o.planner;
  if (o.seed) s.seed = *o.seed;
  if (o.time_limit) s.time_limit = *o.time_limit;
  if (o.plan_time) s.plan_time = *o.plan_time;
  check_choice("--strategy", s.strategy, {"global", "local", "hybrid", "replan"});
  check_choice("--controller", s.controller, {"kinematic", "dynamic"});
  check_choice("--avoidance", s.avoidance.empty() ? std::string("none") : s.avoidance,
               {"exact", "redefined", "approximate", "virtual-force", "impedance", "none"});
  check_choice("--priority", s.priority, {"lower", "higher", "blended"});
  const std::vector<std::string>& methods = avoidance_methods(s.controller);
  if (s.avoidance.empty()) s.avoidance = methods.front();
  if (std::find(methods.begin(), methods.end(), s.avoidance) == methods.end()) {
    std::string list;
    for (const auto& m : methods) list += (list.empty() ? "" : ", ") + m;
    throw InputError(fmt::format("{} {}: not a method of the {} controller (expected one of: {})",
                                 o.avoidance ? "--avoidance" : scene.path + ": control.avoidance",
                                 s.avoidance, s.controller, list));
  }
  if (o.model_error) {
    if (!(*o.model_error > 0.0))
      throw InputError("--model-error must be positive (a factor of the inertias)");
    s.dynamic.model_error = *o.model_error;
  }
  if (s.controller != "dynamic" && s.dynamic.model_error != 1.0) {
    throw InputError("--model-error: only the dynamic controller uses a model of the inertias");
  }
  if (s.strategy == "global") s.avoidance = "none";
  s.faults.insert(s.faults.end(), o.faults.begin(), o.faults.end());
  check_faults(parse_faults(s.faults, scene), s.controller, s.strategy != "global");
  if (s.arc_center && s.strategy != "local") {
    throw InputError(fmt::format("--strategy {}: {}: control.path is the local strategy's reference",
                                 s.strategy, scene.path));
  }
  return s;
}

reactive::ActivationParams planned_activation(const reactive::ActivationParams& base, double plan_clearance,
                                              double safety_distance, double deviation) {
  reactive::ActivationParams p = base;
  p.influence_distance = plan_clearance;
  p.unity_gain_distance =
      plan_clearance > safety_distance ? 0.5 * (plan_clearance + safety_distance) : 0.5 * plan_clearance;
  const double w =
      std::clamp((deviation - kPlanDeviationStart) / (kPlanDeviationFull - kPlanDeviationStart), 0.0, 1.0);
  if (!(w > 0.0)) return p;
  p.influence_distance += w * (std::max(base.influence_distance, plan_clearance) - p.influence_distance);
  p.unity_gain_distance +=
      w * (std::max(base.unity_gain_distance, p.unity_gain_distance) - p.unity_gain_distance);
  return p;
}

Episode run_episode(const Scene& scene, const RunSettings& s, const JointTrajectory* path,
                    std::optional<double> path_plan_time_s) {
  const MultiTaskSettings multi = multi_task_settings(scene, s);  // control.tasks (validated)
  const RobotModel& model = scene.model;
  const int n = model.dof();
  if (path && s.strategy == "local") {
    throw InputError(
        "--path: the local strategy tracks no plan (expected --strategy global, hybrid or replan)");
  }
  const bool hybrid = tracks_plan_with_avoidance(s.strategy);  // hybrid, replan
  const bool replanning = s.strategy == "replan";
  if (replanning && multi.active()) {
    throw InputError(fmt::format(
        "--strategy replan: {}: control.tasks are not taken by the replan strategy (their references run "
        "on the plan's clock, which a replan restarts; expected --strategy hybrid)",
        scene.path));
  }
  Episode episode;
  episode.settings = s;

  const auto wall_start = Clock::now();
  RunRecord& rec = episode.record;
  rec.scene = scene.name;
  rec.strategy = s.strategy;
  rec.controller = s.controller;
  rec.avoidance = s.avoidance;
  rec.safety_distance = s.safety_distance;
  rec.influence_distance = s.influence_distance;

  // The plan (global, hybrid).
  JointTrajectory& plan = episode.plan;
  // Hybrid: the clearance the plan keeps from the known obstacles (below, the planner's margin).
  double plan_clearance = s.safety_distance + s.plan_margin;
  if (s.strategy != "local") {
    // Plan with room for the controller: the margin keeps the plan beyond the safety distance,
    // and the timing leaves velocity headroom for tracking. The margin is capped below the
    // start's (and a joint goal's) own clearance, so that a scene whose start is closer than that
    // to an obstacle can still be planned. (A given path of the scene's own plan kept the same.)
    std::optional<PlanningWorld> world;
    if (!path || path_plan_time_s) {
      world.emplace(scene);
      const double margin = run_plan_margin(*world, scene, s.safety_distance + s.plan_margin);
      world->set_margin(margin);
      plan_clearance = margin;
    }
    if (path) {
      plan = *path;
      if (path_plan_time_s) rec.plan_time_s = *path_plan_time_s;
    } else {
      seed_ompl(s.seed);  // once per process; the planner's own draws are seeded per plan
      StateChecker& checker = world->checker();
      PlannerOptions po;
      po.timing = default_timing(model, s.plan_velocity_scale);
      po.planner = s.planner;
      po.time = s.plan_time;
      po.seed = s.seed;
      po.objective = s.plan_objective == "clearance" ? PlanObjective::Clearance : PlanObjective::Length;
      Planner planner(model, checker, po);
      const std::vector<Eigen::VectorXd> goals =
          goal_states(scene, checker, planner.valid_threshold(), s.seed);
      const PlanResult r = planner.plan(scene.robot.start, goals);
      if (r.status == PlanStatus::InvalidStart || r.status == PlanStatus::InvalidGoal) {
        throw InputError(fmt::format("{}: {}", scene.path, r.message));
      }
      if (r.status != PlanStatus::Solved) {
        episode.status = EpisodeStatus::NoPlan;
        episode.message = r.message;
        return episode;
      }
      plan = r.trajectory;
      rec.plan_time_s = r.total_time_s;
    }
  }

  // The reference.
  RobotData data(model);
  forward_kinematics(model, data, scene.robot.start);
  const Transform X_start = scene.operational_point(data);
  std::unique_ptr<TaskReference> reference;
  std::unique_ptr<PlanReference> plan_reference;
  if (s.strategy == "local" && s.arc_center) {
    reference = std::make_unique<ArcReference>(X_start, scene.goal.X_WG, *s.arc_center, *s.arc_axis,
                                               s.max_speed, s.max_angular_speed);
  } else if (s.strategy == "local") {
    reference = std::make_unique<LineReference>(X_start, scene.goal.X_WG, s.max_speed, s.max_angular_speed);
  } else {
    plan_reference = std::make_unique<PlanReference>(model, plan, scene.robot.tip_frame, scene.robot.X_TO.p);
    Transform X;
    Vector6d V;
    for (const auto& point : plan.points) {
      plan_reference->at(point.t, X, V);
      rec.planned_op_path.push_back(X.p);
    }
  }
  // The reference tracked (replan: the latest plan's, from its own t_ref = 0).
  TaskReference* ref = reference ? reference.get() : plan_reference.get();
  double time_limit = s.time_limit > 0 ? s.time_limit : ref->duration() + s.settle_time_limit;

  // Hybrid: the plan keeps the known static obstacles at plan_clearance, so their pairs are
  // admitted only closer than that (the loop below) and their activation ramps from 0 there (to 1
  // halfway down to the safety distance), as every pair's does from d_o, instead of entering at
  // λ ≈ 1 (and the default d_m's speed or force) once closer. Both levels use it. The loop widens
  // it while the arm has been pushed off the plan (planned_activation, episode/episode.hpp).
  auto planned_params = [&](const reactive::ActivationParams& base) {
    return planned_activation(base, plan_clearance, s.safety_distance, 0.0);
  };
  auto planned_obstacle_activation = [&](const reactive::ActivationParams& base) {
    std::vector<reactive::ActivationParams> per_obstacle;
    if (!(plan_clearance > 0.0)) return per_obstacle;
    const reactive::ActivationParams planned = planned_params(base);
    per_obstacle.assign(scene.world.obstacles.size(), base);
    for (std::size_t i = 0; i < scene.world.obstacles.size(); ++i) {
      const Obstacle& o = scene.world.obstacles[i];
      if (o.known && !o.moving()) per_obstacle[i] = planned;
    }
    return per_obstacle;
  };

  // The simulation: every obstacle, known or not. Before the controller, which is sized for every
  // pair it can sense (max_pairs); the dynamic controller commands torques, the others velocities.
  SimulationOptions so;
  so.dt = s.dt;
  so.mode = s.controller == "dynamic" ? CommandMode::Torque : CommandMode::Velocity;
  so.influence_distance = s.influence_distance;
  so.sensing = sensing_from_scene(scene);              // the scene's sensing: section (exact by default)
  so.self_collision = scene.collision.self_collision;  // the planner's self pairs, the same rule
  so.self_ignore = scene.collision.ignore;
  // Faults in the loop (episode/faults.hpp): a payload changes the simulated arm, not the model
  // the controllers and the record use.
  const std::vector<Fault> faults = parse_faults(s.faults, scene);
  RobotModel payload_model;
  const bool payload = simulated_model(faults, scene, payload_model);
  Simulation sim(payload ? payload_model : model, scene.world.obstacles, so);
  sim.reset(scene.robot.start, Eigen::VectorXd::Zero(n));

  // The controller.
  std::unique_ptr<RobotModel> wrong_model;  // the dynamic controller's model under --model-error
  std::unique_ptr<LoopController> controller;
  std::unique_ptr<MultiTaskRun> multi_run;  // with control.tasks
  if (s.controller == "dynamic") {
    const DynamicSettings& d = s.dynamic;
    if (d.model_error != 1.0)
      wrong_model = std::make_unique<RobotModel>(model.with_scaled_inertia(d.model_error));
    // With a plan, the plan's joints hold the self-motion (DynamicLoop), not the controller's φ.
    reactive::DynamicControllerOptions o = dynamic_controller_options(s, scene, plan_reference != nullptr);
    o.max_pairs = std::max(1, sim.max_pairs());  // every pair sensed, not only the closest 16
    if (hybrid) o.obstacle_activation = planned_obstacle_activation(o.activation);
    controller = std::make_unique<DynamicLoop>(wrong_model ? *wrong_model : model, o, s.strategy != "global",
                                               plan_reference ? d.posture_stiffness : 0.0, d.brake_bandwidth,
                                               acceleration_limits(s, n), d.observer_bandwidth);
  } else if (multi.active()) {
    reactive::MultiTaskControllerOptions mo =
        multi_task_controller_options(s, scene, multi, std::max(1, sim.max_pairs()));
    if (hybrid) {
      mo.posture_task = true;
      mo.posture_gain = s.posture_gain;
      mo.obstacle_activation = planned_obstacle_activation(mo.avoidance.activation);
    }
    multi_run = std::make_unique<MultiTaskRun>(scene, s, multi, mo);
    controller = std::make_unique<MultiTaskLoop>(*multi_run);
  } else if (s.strategy == "global") {
    controller = std::make_unique<JointTracker>(model, s.kp_joint, s);
  } else {
    reactive::KinematicControllerOptions ko = kinematic_controller_options(s, scene);
    ko.max_pairs = std::max(1, sim.max_pairs());  // every pair sensed, not only the closest 16
    if (hybrid) {
      ko.posture_task = true;
      ko.posture_gain = s.posture_gain;
      ko.obstacle_activation = planned_obstacle_activation(ko.avoidance.activation);
    }
    controller = std::make_unique<KinematicLoop>(model, ko);
  }
  if (controller->mode() != so.mode) throw std::logic_error("run_episode: the simulation's command mode");

  // What tells this run apart from another (metrics.json): the effective settings.
  rec.identity.seed = s.seed;
  if (plan_reference && (!path || path_plan_time_s)) rec.identity.planner = s.planner;
  rec.identity.sensing = std::string(to_string(so.sensing.mode));
  rec.identity.priority = priority_json(s, multi);
  rec.identity.settings_digest =
      settings_digest({{"run", to_json(s)}, {"sensing", to_json(so.sensing)}, {"tasks", to_json(multi)}});

  // Everything a tick touches is sized here: nothing allocates inside a tick but the record
  // (replan: the blocked-plan check and the planner run between ticks, when perception changed
  // or a trigger fired).
  std::vector<ProximityPair> pairs;
  pairs.reserve(static_cast<std::size_t>(sim.max_pairs()));  // every pair the sensor can give
  Eigen::VectorXd q_ref = Eigen::VectorXd::Zero(n), qd_ref = Eigen::VectorXd::Zero(n),
                  qdd_ref = Eigen::VectorXd::Zero(n);
  const Eigen::Matrix3d R_TO = scene.robot.X_TO.R;
  // The goal's axes in the task frame: the world's, or (task_frame: path) the arc's, which
  // travels with the reference; the goal is judged in its frame at the end of the path.
  const bool path_frame = s.task_frame == "path";
  const Eigen::Matrix3d R_WT_goal =
      path_frame ? ref->task_frame(ref->duration()) : Eigen::Matrix3d::Identity();
  const bool torque_mode = controller->mode() == CommandMode::Torque;
  const Eigen::VectorXd& effort = model.effort_limits();
  TickInput in;
  int settled = 0;
  rec.task_names = {"tracking", "avoidance"};
  rec.ended_by = "time limit";
  Eigen::Vector3d p_op_tick = X_start.p;  // the operational point at the state a tick sees
  rec.torque_mode = torque_mode;
  const std::size_t expected = static_cast<std::size_t>(time_limit / s.dt) + 2;
  rec.samples.reserve(expected);
  // The references run on their own clock t_ref, which advances by dt·σ per step: σ is how far
  // the controller had to scale its task velocity into the joint limits on the last tick (1 when
  // it did not), so a reference the robot cannot follow at full speed slows down instead of
  // running away from it (path-time scaling). Velocities are scaled by σ with it.
  double t_ref = 0.0, sigma = 1.0;
  // The commanded joint accelerations against a_max: velocity mode (q̇_cmd − q̇_cmd,prev)/dt from
  // the start's velocity on, torque mode the q̈ the controller expects of its command.
  const Eigen::VectorXd max_acceleration = acceleration_limits(s, n);
  rec.max_acceleration = max_acceleration;
  Eigen::VectorXd previous_command = sim.state().qd;
  const int num_obstacles = static_cast<int>(scene.world.obstacles.size());
  // Replan (docs/replanning.md): a trigger brakes the robot to rest on a hold reference (the
  // operational point's pose and the joints when it fired), the planner runs, the robot holds
  // for the planning budget of simulated time, then the new plan is tracked from its start.
  enum class ReplanPhase { Tracking, Braking, Holding };
  std::vector<char> planned_static(scene.world.obstacles.size(), 0);  // the plan keeps plan_clearance
  for (int i = 0; i < num_obstacles; ++i) {
    const Obstacle& o = scene.world.obstacles[i];
    planned_static[i] = o.known && !o.moving();
  }
  // Hybrid: the plan's clearance from the known static obstacles holds near the plan only; as the
  // joints leave the plan's, those obstacles' pairs are admitted, and their λ ramps, from farther
  // out (planned_activation): the deviation of the last tick's reading from the plan's joints.
  // Not for impedance: its forces move the operational point too, and a goal the plan reaches
  // within d_o of a known obstacle would then be pushed off (the method is not asked to keep off
  // unknown obstacles without contact either, docs/examples.md).
  const bool widen_admission = hybrid && s.avoidance != "impedance";
  double admit_distance = plan_clearance, plan_deviation = 0.0;
  bool pushed_off = false;
  double admit_unity = planned_params(reactive::ActivationParams{}).unity_gain_distance;
  std::vector<int> around;  // the perceived static obstacles a replan planned around
  std::unique_ptr<Replanner> replanner;
  if (replanning) replanner = std::make_unique<Replanner>(scene, s, plan_clearance);
  std::vector<std::unique_ptr<JointTrajectory>> replanned;  // the plans tracked after the first
  ReplanPhase phase = ReplanPhase::Tracking;
  Transform X_op_tick = X_start, X_hold = X_start;
  Eigen::VectorXd q_hold = scene.robot.start;
  ReplanEvent pending;
  std::optional<JointTrajectory> pending_plan;
  double braking_since = 0.0, next_replan_at = 0.0, backoff = kReplanBackoff;
  int hold_ticks = 0;
  double stall_since = 0.0, stall_error = std::numeric_limits<double>::infinity();
  double clock_since = 0.0, clock_ref = 0.0;
  double next_perception_check = 0.0;
  // A trigger is taken while tracking, within the budget, after the back-off. Perception is
  // compared only then, so that a change seen during the back-off is still seen after it.
  auto can_trigger = [&](double t_now) {
    return phase == ReplanPhase::Tracking && static_cast<int>(rec.replans.size()) < s.max_replans &&
           t_now >= next_replan_at - 1e-12;
  };
  auto trigger = [&](const char* why, double t_now, const Eigen::VectorXd& q_now) {
    if (!can_trigger(t_now)) return false;
    phase = ReplanPhase::Braking;
    braking_since = t_now;
    X_hold = X_op_tick;
    q_hold = q_now;
    pending = ReplanEvent{};
    pending.t = t_now;
    pending.trigger = why;
    pending.p_op = X_op_tick.p;
    return true;
  };
  // Faults between the world and the controller, and the reflexes that answer them
  // (episode/faults.hpp): the controller reads `link` (the motor side once the encoders
  // disagreed), gets the sensor's reading, and its command goes through the drives. Without
  // faults each is the identity and the rate r stays 1.
  FaultLayer fault_layer(faults, model, sim.max_pairs(), s.dt, s.seed);
  if (replanner) replanner->set_faults(&fault_layer);  // it perceives what the sensor reports
  FaultMonitor monitor(model, s.dt, max_acceleration, s.velocity_scale);
  StaleReadingPredictor predictor(model, s.dt, FaultMonitor::kSensorTimeout);
  Eigen::VectorXd applied = Eigen::VectorXd::Zero(n);
  bool drive_limited = false, fault_stop = false, motor_side = false;
  const double no_stamp = std::numeric_limits<double>::quiet_NaN();
  long tick = 0;
  while (sim.time() < time_limit - 0.5 * s.dt) {
    const RobotState& state = sim.state();
    const double t_tick = state.t;
    const double t = t_ref;
    const bool holding = phase != ReplanPhase::Tracking;
    const RobotState& link = fault_layer.read(state);
    predictor.push(t_tick, monitor.use_motor_side() ? state.q : link.q);
    double stamp = no_stamp;
    pairs.clear();
    if (widen_admission && plan_clearance > 0.0 && controller->activation()) {
      const reactive::ActivationParams p = planned_activation(
          *controller->activation(), plan_clearance, s.safety_distance, pushed_off ? plan_deviation : 0.0);
      if (p.influence_distance != admit_distance || p.unity_gain_distance != admit_unity) {
        admit_distance = p.influence_distance;  // the obstacles' parameters are sized: no allocation
        admit_unity = p.unity_gain_distance;
        for (int i = 0; i < num_obstacles; ++i) {
          if (planned_static[i]) controller->set_obstacle_activation(i, p);
        }
      }
    }
    if (controller->senses()) {
      sim.sense(pairs);                             // exact sensing includes the obstacles' velocities
      stamp = fault_layer.sense(t_tick, pairs);     // the reading the controller gets, and when it was taken
      predictor.predict(stamp, pairs);              // a reading not of now, carried to now
      if (replanner) replanner->note_pairs(pairs);  // replan, exact sensing: what it has perceived
      // Hybrid: the plan already keeps the known static obstacles at plan_clearance; the online
      // avoidance takes them up only where the robot has come closer than that (it left the
      // plan's shape, e.g. avoiding an unknown one). Unknown and moving obstacles always count.
      // Every controller ramps the known static pairs' λ from 0 at plan_clearance
      // (obstacle_activation), so a pair admitted here enters at λ = 0.
      // Pairs left out here are also left out of the protective stop's check, as before.
      // Replan: so are the perceived static obstacles the current plan was made around.
      if (hybrid) {
        std::erase_if(pairs, [&](const ProximityPair& pr) {
          if (pr.obstacle < 0 || pr.obstacle >= num_obstacles) return false;
          return planned_static[pr.obstacle] && pr.distance >= admit_distance;
        });
        // Pushed off the plan: something the plan did not clear (unknown, moving, perceived) is
        // within its influence distance, and from then on until the joints are back near the
        // plan's. Only then does the deviation widen the known obstacles' admission: a lag of
        // the tracking alone does not, nor does the avoidance of the known obstacles themselves
        // (which would otherwise feed the deviation that widens it).
        bool unplanned_near = false;
        const double d_o = controller->activation() ? controller->activation()->influence_distance : 0.0;
        for (const ProximityPair& pr : pairs) {
          const bool planned = pr.obstacle >= 0 && pr.obstacle < num_obstacles && planned_static[pr.obstacle];
          if (!planned && pr.other_body < 0 && pr.distance < d_o) unplanned_near = true;
        }
        pushed_off = unplanned_near || (pushed_off && plan_deviation > kPlanDeviationStart);
      }
    }
    // The reflexes: the reference's rate r, and a protective stop when one is due.
    const double r = monitor.update(t_tick, stamp, link, state, drive_limited);
    if (monitor.stop() && !fault_stop) {
      // A reflex's stop is the run's stop whatever stop came before it (a replan clears those).
      fault_stop = true;
      controller->latch_stop();
      StopEvent e;
      e.t = t_tick;
      e.p_op = p_op_tick;
      e.cause = monitor.stop_cause();
      rec.stop = e;
    }
    if (monitor.use_motor_side() && !motor_side) {  // from now on the controller reads the motor side
      motor_side = true;
      controller->readings_replaced();
    }
    const double rate = sigma * r;
    if (phase == ReplanPhase::Braking && state.qd.cwiseAbs().maxCoeff() >= kHoldSpeed) {
      // Braking: the reference follows the arm, at rest, while it is fast, so that the
      // controller brings it to rest within its acceleration limits from where it is instead of
      // pulling it back to where the trigger fired; below kHoldSpeed it holds there (against the
      // avoidance, which would otherwise keep it creeping away from a close obstacle).
      X_hold = X_op_tick;
      q_hold = state.q;
    }
    Transform X_WD;
    Vector6d V_WD;
    if (holding) {
      X_WD = X_hold;
      V_WD.setZero();
    } else {
      ref->at(t, X_WD, V_WD);
    }
    in.state = monitor.use_motor_side() ? &state : &link;
    in.t_ref = t;
    in.rate = holding ? 0.0 : rate;
    in.pose.X_WD = Transform(X_WD.R * R_TO.transpose(), X_WD.p);
    if (path_frame) in.pose.R_WT = ref->task_frame(t);
    in.pose.V_WD = rate * V_WD;
    if (torque_mode) {
      if (holding) {
        in.A_WD.setZero();
      } else {
        ref->acceleration(t, in.A_WD);
      }
    }
    if (plan_reference) {
      if (holding) {
        q_ref = q_hold;
        qd_ref.setZero();
        qdd_ref.setZero();
      } else {
        plan_reference->joints_at(t, q_ref, qd_ref);
        plan_deviation = (state.q - q_ref).cwiseAbs().maxCoeff();
        qd_ref *= rate;
        if (torque_mode) plan_reference->joint_acceleration_at(t, qdd_ref);
      }
      in.q_ref = &q_ref;
      in.qd_ref = &qd_ref;
      in.qdd_ref = &qdd_ref;
    }
    in.pairs = pairs;
    TickReport report;
    const auto tick_start = Clock::now();
    // An overrun: the controller misses this period, the drives hold what they applied.
    const bool missed = fault_layer.misses(tick, t_tick);
    if (missed) report.time_scale = sigma;
    const Eigen::VectorXd* cmd = missed ? nullptr : &controller->update(in, report);
    const double tick_us = std::chrono::duration<double, std::micro>(Clock::now() - tick_start).count();
    drive_limited = fault_layer.actuate(t_tick, cmd, controller->mode(), applied);
    controller->applied(applied);
    if (drive_limited) controller->drives_limited(fault_layer.clipped(), applied);
    // The ratios are of what the drives applied.
    double torque_ratio = 0.0;
    if (torque_mode) {
      for (int i = 0; i < n; ++i) {
        if (std::isfinite(effort[i]) && effort[i] > 0.0)
          torque_ratio = std::max(torque_ratio, std::abs(applied[i]) / effort[i]);
      }
    }
    double acceleration_ratio = 0.0;
    for (int i = 0; i < n; ++i) {
      const double a = torque_mode ? (report.expected_qdd ? (*report.expected_qdd)[i] : 0.0)
                                   : (applied[i] - previous_command[i]) / s.dt;
      acceleration_ratio = std::max(acceleration_ratio, std::abs(a) / max_acceleration[i]);
    }
    if (!torque_mode) previous_command = applied;
    if (!rec.stop && controller->protective_stop_latched()) {
      // The tick that latched it: the pair it named, as sensed (the pairs are this tick's).
      StopEvent e;
      e.t = t_tick;
      e.p_op = p_op_tick;
      const int k = controller->protective_stop_pair();
      if (k >= 0 && k < static_cast<int>(pairs.size())) {
        const ProximityPair& pr = pairs[k];
        e.body = pr.body;
        e.obstacle = pr.obstacle;
        e.other_body = pr.other_body;
        e.distance = pr.distance;
        e.point = pr.p_robot;
      }
      rec.stop = e;
    }
    sim.set_command(applied);
    sim.step();
    ++tick;
    if (!holding) {  // the reference clock stands while the robot holds for a replan
      sigma = std::clamp(report.time_scale, 0.0, 1.0);
      t_ref += sigma * r * s.dt;
    }

    // Record the state reached.
    const RobotState& now = sim.state();
    forward_kinematics(model, data, now.q);
    const Transform X = scene.operational_point(data);
    RunSample sample;
    sample.t = now.t;
    sample.q = now.q;
    sample.qd = now.qd;
    sample.p_op = X.p;
    sample.p_ref = X_WD.p;
    pose_errors(X_WD, X, scene.goal.axes, in.pose.R_WT, sample.position_error, sample.orientation_error);
    double ep = 0.0, eo = 0.0;
    pose_errors(scene.goal.X_WG, X, scene.goal.axes, R_WT_goal, ep, eo);
    sample.goal_position_error = ep;
    sample.goal_orientation_error = eo;
    p_op_tick = X.p;
    X_op_tick = X;
    const GroundTruth& g = sim.ground_truth();
    sample.min_clearance = g.min_distance;
    sample.closest_body = g.min_body;
    sample.closest_obstacle = g.min_obstacle;
    sample.closest_point_robot = g.min_point_robot;
    sample.closest_point_obstacle = g.min_point_obstacle;
    for (const Contact& c : g.contacts) (c.obstacle >= 0 ? sample.contacts : sample.self_contacts) += 1;
    rec.note_contacts(now.t, g);
    sample.tick_us = tick_us;
    sample.torque_ratio = torque_ratio;
    sample.acceleration_ratio = acceleration_ratio;
    sample.limited = report.limited;
    sample.saturated = report.saturated;
    sample.invalid_input = report.invalid;
    sample.activations = {1.0, report.active_pairs > 0 ? 1.0 : 0.0};
    rec.samples.push_back(std::move(sample));

    const double speed = now.qd.cwiseAbs().maxCoeff();
    const bool at_rest = speed < 1e-3;
    if (replanner && !fault_stop) {  // a reflex's stop is not a replan's cause
      const bool stopped = controller->protective_stop_latched();
      if (phase == ReplanPhase::Tracking) {
        // Stalled: the error (to the reference while it runs, to the goal after) above its
        // tolerance has not fallen by kStallPosition within kStallWindow.
        const bool past_end = t_ref >= ref->duration();
        const double e = past_end ? ep : rec.samples.back().position_error;
        const double tolerance = past_end ? scene.goal.position_tolerance : kReplanTrackingError;
        if (e <= tolerance || e < stall_error - kStallPosition) {
          stall_since = now.t;
          stall_error = e;
        }
        // ... or the plan's clock, while it runs, advanced less than kStallClock within kStallWindow
        // (the controller scaled its task to nearly nothing: held by the avoidance or the limits).
        if (past_end || t_ref - clock_ref >= kStallClock) {
          clock_since = now.t;
          clock_ref = t_ref;
        }
        if (stopped && at_rest) {
          trigger("protective stop", now.t, now.q);
        } else if (!stopped && (now.t - stall_since >= kStallWindow || now.t - clock_since >= kStallWindow)) {
          trigger("stall", now.t, now.q);
        } else if (can_trigger(now.t) && now.t >= next_perception_check) {
          // What is perceived changed: does it block the rest of the plan? (Octomap: the map is
          // compared every kMapCheckPeriod; exact: every tick, allocation-free until it changed.)
          if (sim.perceived_grid()) next_perception_check = now.t + kMapCheckPeriod;
          if (replanner->perception_changed(sim) &&
              replanner->plan_blocked(plan_reference->trajectory(), t_ref, sim))
            trigger("plan blocked", now.t, now.q);
        }
      }
      if (phase == ReplanPhase::Braking && (speed < kBrakedSpeed || now.t - braking_since >= kMaxBraking)) {
        pending.planned_at = now.t;
        JointTrajectory next;
        replanner->replan(now.q, sim, s.seed + static_cast<std::uint32_t>(rec.replans.size()) + 1, pending,
                          next, around);
        if (pending.status == "solved") pending_plan = std::move(next);
        phase = ReplanPhase::Holding;
        hold_ticks = static_cast<int>(std::ceil(s.replan_time / s.dt - 1e-9));
      } else if (phase == ReplanPhase::Holding && --hold_ticks <= 0) {
        // The planning budget has passed: track the new plan from its start (or, without one,
        // resume the old plan where it was); either way a latched stop is cleared.
        if (pending_plan) {
          replanned.push_back(std::make_unique<JointTrajectory>(std::move(*pending_plan)));
          pending_plan.reset();
          plan_reference = std::make_unique<PlanReference>(model, *replanned.back(), scene.robot.tip_frame,
                                                           scene.robot.X_TO.p);
          ref = plan_reference.get();
          t_ref = 0.0;
          sigma = 1.0;
          if (!(s.time_limit > 0))
            time_limit = std::max(time_limit, now.t + ref->duration() + s.settle_time_limit);
          // What the new plan clears at plan_clearance is treated as the known static obstacles
          // are: admitted closer than that, λ ramping from 0 there.
          for (int i : around) {
            if (planned_static[i] || !(plan_clearance > 0.0) || !controller->activation()) continue;
            planned_static[i] = 1;
            controller->set_obstacle_activation(i, planned_params(*controller->activation()));
          }
        }
        controller->reset();
        rec.replans.push_back(pending);
        next_replan_at = now.t + backoff;
        backoff *= 2.0;
        phase = ReplanPhase::Tracking;
        stall_since = clock_since = now.t;
        stall_error = std::numeric_limits<double>::infinity();
        clock_ref = t_ref;
      }
    }
    if (controller->protective_stop_latched()) {
      rec.protective_stop = true;
      // At rest: the end, unless a replan is under way or may still come.
      const bool may_replan =
          replanner && !fault_stop &&
          (phase != ReplanPhase::Tracking || static_cast<int>(rec.replans.size()) < s.max_replans);
      if (at_rest && !may_replan) {
        rec.ended_by = "protective stop";
        break;
      }
    }
    const bool at_goal = ep <= scene.goal.position_tolerance && eo <= scene.goal.orientation_tolerance;
    settled = (t_ref >= ref->duration() && at_goal && speed < 0.05) ? settled + 1 : 0;
    if (settled >= static_cast<int>(0.2 / s.dt)) {
      rec.ended_by = "goal reached";
      break;
    }
  }
  if (phase != ReplanPhase::Tracking) {   // the run ended while a replan was under way
    if (phase == ReplanPhase::Braking) {  // nothing planned yet
      pending.status = "cut short";
      pending.planned_at = sim.time();
    }
    rec.replans.push_back(pending);
    if (pending_plan) replanned.push_back(std::make_unique<JointTrajectory>(std::move(*pending_plan)));
  }
  for (const auto& p : replanned) episode.replanned.push_back(*p);
  {
    forward_kinematics(model, data, sim.state().q);
    const Transform X = scene.operational_point(data);
    pose_errors(scene.goal.X_WG, X, scene.goal.axes, R_WT_goal, rec.final_position_error,
                rec.final_orientation_error);
    rec.goal_reached = rec.final_position_error <= scene.goal.position_tolerance &&
                       rec.final_orientation_error <= scene.goal.orientation_tolerance;
  }
  rec.dropped_pairs = sim.dropped_pairs();
  rec.wall_time_s = std::chrono::duration<double>(Clock::now() - wall_start).count();

  episode.metrics = run_metrics(rec, scene);
  add_extra_metrics(episode.metrics, scene, sim.state().q, R_WT_goal, multi_run.get());
  if (!faults.empty()) {  // docs/faults.md: only in a run with faults, so that the others stay as they were
    episode.metrics["faults"] = faults_json(faults);
    episode.metrics["fault_events"] = monitor.events_json();
    episode.metrics["min_reference_rate"] = monitor.min_rate();
  }
  return episode;
}

}  // namespace nullspace::episode
