#include "nullspace/reactive/kinematic_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "nullspace/models/kinematics.hpp"

namespace nullspace::reactive {

const char* to_string(ControlStatus status) {
  switch (status) {
    case ControlStatus::Ok:
      return "ok";
    case ControlStatus::Limited:
      return "limited";
    case ControlStatus::InvalidInput:
      return "invalid_input";
    case ControlStatus::ProtectiveStop:
      return "protective_stop";
  }
  return "?";
}

double avoidance_velocity_error(const ObstacleTasks& obstacles, const Eigen::VectorXd& qd_task,
                                const Eigen::VectorXd& qd_null) {
  double error = 0.0;
  for (int i = 0; i < obstacles.size(); ++i) {
    const ObstaclePoint& pt = obstacles.point(i);
    if (pt.activation < 1.0) continue;
    const double achieved =
        obstacles.normal_jacobian(i).dot(qd_task) + obstacles.normal_jacobian(i).dot(qd_null);
    error = std::max(error, std::abs(achieved - pt.speed));
  }
  return error;
}

KinematicCommand::KinematicCommand(const RobotModel& model, const KinematicControllerOptions& options)
    : model_(model),
      limits_(model, options.velocity_scale, options.dt, options.max_deceleration, options.max_acceleration),
      safety_distance_(options.safety_distance) {}

bool KinematicCommand::start(const RobotState& state, const PoseReference& reference,
                             std::span<const ProximityPair> pairs, ControlOutput& out) {
  out.active_pairs = 0;
  out.dropped_pairs = 0;
  out.avoidance_velocity_error = 0.0;
  out.yield = 0.0;
  if (out.qd_first.size() == model_.dof()) out.qd_first.setZero();
  out.first_scale = 1.0;
  limits_.set_bounds(state.q);
  return valid_state(model_, state, false) && valid_reference(reference) && valid_pairs(model_, pairs);
}

bool KinematicCommand::begin(const RobotState& state, const PoseReference& reference,
                             std::span<const ProximityPair> pairs, ControlOutput& out) {
  if (!start(state, reference, pairs, out)) {
    decelerate(state, out);
    out.status = ControlStatus::InvalidInput;
    return false;
  }
  if (latched_) {
    decelerate(state, out);
    out.status = ControlStatus::ProtectiveStop;
    return false;
  }
  return true;
}

bool KinematicCommand::may_evade(const RobotState& state, const PoseReference& reference,
                                 std::span<const ProximityPair> pairs, ControlOutput& out) {
  return latched_ && stop_pair_ >= 0 && start(state, reference, pairs, out);
}

void KinematicCommand::evade(const ObstacleTasks& obstacles, ControlOutput& out) {
  fit(out);
  int worst = -1;
  double closest = INFINITY;
  for (int i = 0; i < obstacles.size(); ++i) {
    const ObstaclePoint& pt = obstacles.point(i);
    if (!(pt.activation > 0.0)) continue;
    const double ahead = pt.distance + limits_.dt() * std::min(0.0, obstacles.normal_jacobian(i).dot(out.qd) -
                                                                        pt.obstacle_rate);
    if (ahead < closest) closest = ahead, worst = i;
  }
  if (worst >= 0) {
    const ObstaclePoint& pt = obstacles.point(worst);
    limits_.raise_along(obstacles.normal_jacobian(worst), pt.activation * pt.speed, out.qd);
  }
  limits_.accept(out.qd);
  out.status = ControlStatus::ProtectiveStop;
}

JointVelocityLimits::Fit KinematicCommand::fit(ControlOutput& out) const {
  const JointVelocityLimits::Fit fit = limits_.fit(out.qd_first, out.qd_task, out.qd_null, out.qd);
  out.first_scale = fit.first_scale;
  out.task_scale = fit.task_scale;
  out.null_scale = fit.null_scale;
  return fit;
}

bool KinematicCommand::finish(const RobotState& state, const ObstacleTasks& obstacles, ControlOutput& out) {
  const int breach = limits_.breach(obstacles, out.qd, safety_distance_);
  if (breach >= 0) {
    latched_ = true;
    stop_pair_ = obstacles.point(breach).source;
    decelerate(state, out);
    out.status = ControlStatus::ProtectiveStop;
    return false;
  }
  limits_.accept(out.qd);
  return true;
}

void KinematicCommand::decelerate(const RobotState& state, ControlOutput& out) {
  limits_.decelerate(state, out.qd);
  out.qd_task.setZero();
  out.qd_null.setZero();
  if (out.qd_first.size() == model_.dof()) out.qd_first.setZero();
  out.first_scale = 0.0;
  out.task_scale = 0.0;
  out.null_scale = 0.0;
}

KinematicController::KinematicController(const RobotModel& model, const KinematicControllerOptions& options)
    : model_(model),
      options_(options),
      data_(model),
      pose_(model, options.pose),
      obstacles_(model, std::max(1, options.max_pairs)),
      com_(model, options.com_axes, options.com_gain),
      posture_(model, options.posture_gain),
      strategy_(model.dof(), 6, std::max(1, options.max_pairs), 3 + model.dof()),
      objective_(model, options.objective),
      command_(model, options) {
  const int n = model.dof();
  if (options.max_pairs < 1) throw std::invalid_argument("KinematicController: max_pairs must be at least 1");
  out_.qd = Eigen::VectorXd::Zero(n);
  out_.qd_task = Eigen::VectorXd::Zero(n);
  out_.qd_null = Eigen::VectorXd::Zero(n);
  out_.qd_first = Eigen::VectorXd::Zero(n);
  qd_n_ = Eigen::VectorXd::Zero(n);
  alone_null_ = Eigen::VectorXd::Zero(n);
  zero_ = Eigen::VectorXd::Zero(n);
  lower_task_ = Eigen::VectorXd::Zero(n);
  lower_null_ = Eigen::VectorXd::Zero(n);
  posture_ref_ = Eigen::VectorXd::Zero(n);
  posture_qd_ref_ = Eigen::VectorXd::Zero(n);
}

bool KinematicController::evade(const RobotState& state, std::span<const ProximityPair> pairs) {
  if (options_.avoidance.method == AvoidanceMethod::None) return false;
  forward_kinematics(model_, data_, state.q);
  obstacles_.update(model_, data_, pairs, options_.avoidance.activation, options_.obstacle_activation);
  if (!obstacles_.obstacle_approaches()) return false;
  out_.active_pairs = obstacles_.active();
  out_.dropped_pairs = obstacles_.dropped();
  out_.min_distance = obstacles_.min_distance();
  pose_.update(model_, data_, hold_);
  AvoidanceOptions a = options_.avoidance;
  a.priority = AvoidancePriority::Higher;
  qd_n_.setZero();
  if (!solve_tasks(a, ExtraTasks{}, 1.0)) return false;
  command_.evade(obstacles_, out_);
  out_.yield = 1.0;
  return true;
}

bool KinematicController::solve_tasks(const AvoidanceOptions& a, const ExtraTasks& extra,
                                      double first_weight) {
  const Scheme* scheme = options_.scheme ? &*options_.scheme : nullptr;
  const bool first = first_weight > 0.0 && a.method != AvoidanceMethod::None;
  // The avoidance's own part is the first level of the solve with it on top, except in the
  // extended schemes (one level of stacked rows): there the obstacle rows are solved alone first.
  const bool from_solve = solves_by_level(scheme ? *scheme : default_scheme(a.method, a.priority));
  if (first && !from_solve) {
    strategy_.build_avoidance(obstacles_, a, scheme);
    strategy_.solve(zero_, out_.qd_first, alone_null_, options_.solver);
  }
  strategy_.build(pose_, obstacles_, a, extra, scheme);
  out_.solve = strategy_.solve(qd_n_, out_.qd_task, out_.qd_null, options_.solver);
  if (first && from_solve) {
    // Without active obstacle rows the first level is another task's: no avoidance part then.
    if (strategy_.first_obstacle_task() != 0 || !strategy_.first_level_part(out_.qd_first))
      out_.qd_first.setZero();
  }
  if (first) {
    if (!out_.qd_first.allFinite()) out_.qd_first.setZero();
    out_.qd_first *= first_weight;
  }
  if (!out_.qd_task.allFinite() || !out_.qd_null.allFinite()) {
    out_.qd_task.setZero();
    out_.qd_null.setZero();
    out_.qd_first.setZero();
    return false;
  }
  return true;
}

const ControlOutput& KinematicController::update(const RobotState& state, const PoseReference& reference,
                                                 std::span<const ProximityPair> pairs) {
  if (options_.evade && command_.may_evade(state, reference, pairs, out_) && evade(state, pairs)) return out_;
  if (!command_.begin(state, reference, pairs, out_)) return out_;

  // Tasks.
  forward_kinematics(model_, data_, state.q);
  pose_.update(model_, data_, reference);
  const bool avoid = options_.avoidance.method != AvoidanceMethod::None;
  obstacles_.update(model_, data_, pairs, options_.avoidance.activation, options_.obstacle_activation);
  out_.active_pairs = obstacles_.active();
  out_.dropped_pairs = obstacles_.dropped();
  out_.min_distance = obstacles_.min_distance();
  ExtraTasks extra;
  if (options_.com_task) {
    if (!have_com_ref_) {
      com_ref_ = center_of_mass(model_, data_);
      have_com_ref_ = true;
    }
    com_.update(model_, data_, com_ref_);
    extra.com = &com_;
  }
  if (options_.posture_task) {
    if (!have_posture_ref_) {
      posture_ref_ = state.q;
      have_posture_ref_ = true;
    }
    posture_.update(state.q, posture_ref_, posture_qd_ref_);
    extra.posture = &posture_;
  }
  AvoidanceOptions avoidance = options_.avoidance;
  if (!avoid) avoidance.method = AvoidanceMethod::None;
  objective_.velocity(data_, state.q, pose_.jacobian_world(), pose_.row_map(), qd_n_);
  // Above tracking, the avoidance's own part is fitted first (step 4).
  solve_tasks(avoidance, extra, avoidance.priority == AvoidancePriority::Higher ? 1.0 : 0.0);

  // Limits: scale the task part, then fit the null-space part into what is left.
  JointVelocityLimits::Fit fit = command_.fit(out_);
  // The method's own error, before limit scaling and any yield.
  if (avoid) out_.avoidance_velocity_error = avoidance_velocity_error(obstacles_, out_.qd_task, out_.qd_null);

  // Safety: before the protective stop's look-ahead (finish), the yield: avoidance above
  // tracking, blended in as the look-ahead distance closes on the safety distance.
  double mu = 0.0;
  if (avoid && options_.yield && options_.avoidance.priority != AvoidancePriority::Higher) {
    // μ rises with the look-ahead's shortfall and is released at most at dt / yield_release per
    // tick (no chatter between the two orders as the yield itself opens the distance again).
    // The yield's look-ahead is a whole stop long: turning an approach into a retreat within the
    // acceleration limits takes about as long as stopping, and must be under way before the
    // protective stop's look-ahead (half a stop) reaches the safety distance.
    mu = yield_weight(command_.limits().look_ahead(obstacles_, out_.qd, nullptr, 1.0),
                      options_.safety_distance, options_.yield_margin, yield_, options_.dt,
                      options_.yield_release);
  }
  yield_ = mu;
  if (mu > 0.0) {
    lower_task_ = out_.qd_task;
    lower_null_ = out_.qd_null;
    avoidance.priority = AvoidancePriority::Higher;
    solve_tasks(avoidance, extra, mu);
    out_.qd_task = (1.0 - mu) * lower_task_ + mu * out_.qd_task;
    out_.qd_null = (1.0 - mu) * lower_null_ + mu * out_.qd_null;
    fit = command_.fit(out_);
    out_.yield = mu;
  }
  if (!command_.finish(state, obstacles_, out_)) {
    // Latched: the operational point as it is now, for the evasive stop to hold (step 2).
    hold_.X_WD = pose_.pose();
    hold_.V_WD.setZero();
    hold_.R_WT = reference.R_WT;
    return out_;
  }
  out_.status = fit.limited || out_.yield > 0.0 ? ControlStatus::Limited : ControlStatus::Ok;
  return out_;
}

void KinematicController::set_obstacle_activation(int obstacle, const ActivationParams& params) {
  reactive::set_obstacle_activation(options_.obstacle_activation, obstacle, options_.avoidance.activation,
                                    params);
}

}  // namespace nullspace::reactive
