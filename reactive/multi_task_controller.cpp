#include "nullspace/reactive/multi_task_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/velocity_strategy.hpp"

namespace nullspace::reactive {
namespace {

const MultiTaskControllerOptions& checked(const RobotModel& model, const MultiTaskControllerOptions& o) {
  if (o.max_pairs < 1) throw std::invalid_argument("MultiTaskController: max_pairs must be at least 1");
  if (o.com_task) {
    throw std::invalid_argument("MultiTaskController: com_task is not used (give a TaskSpec of kind Com)");
  }
  if (o.avoidance.priority == AvoidancePriority::Blended) {
    throw std::invalid_argument(
        "MultiTaskController: the avoidance priority is lower or higher (not blended)");
  }
  for (const TaskSpec& t : o.tasks) {
    if (t.kind == TaskSpec::Kind::Posture && t.q_target.size() != 0 && t.q_target.size() != model.dof()) {
      throw std::invalid_argument("MultiTaskController: a posture task's target has the wrong size");
    }
  }
  return o;
}

// Rows the stack can hold: the tracking task (at most 6), 3 per pair (ObstacleRows::Point), the
// posture task (dof) and per extra task at most max(6, dof).
int max_rows(const RobotModel& model, const MultiTaskControllerOptions& o) {
  const int n = model.dof();
  return 6 + 3 * o.max_pairs + n + static_cast<int>(o.tasks.size()) * std::max(6, n);
}

}  // namespace

struct MultiTaskController::Entry {
  std::unique_ptr<PoseTask> pose;
  std::unique_ptr<ComTask> com;
  std::unique_ptr<PostureTask> posture;
  PoseReference reference;  // pose
  Eigen::Vector3d c_target = Eigen::Vector3d::Zero();
  Eigen::VectorXd q_target;
  bool have_target = false;  // the reference (pose) or target (com, posture) is set
};

MultiTaskController::MultiTaskController(const RobotModel& model, const MultiTaskControllerOptions& options)
    : model_(model),
      options_(checked(model, options)),
      data_(model),
      tracking_(model, options.pose),
      obstacles_(model, options.max_pairs),
      posture_(model, options.posture_gain),
      scheme_(options.scheme ? *options.scheme
                             : default_scheme(options.avoidance.method, options.avoidance.priority)),
      stack_(model.dof(), 2 + static_cast<int>(options.tasks.size()) + options.max_pairs,
             max_rows(model, options)),
      solver_(model.dof(), max_rows(model, options)),
      objective_(model, options.objective),
      command_(model, options) {
  const int n = model.dof();
  for (const TaskSpec& spec : options_.tasks) {
    auto e = std::make_unique<Entry>();
    switch (spec.kind) {
      case TaskSpec::Kind::Pose: {
        PoseTaskOptions o;
        o.frame = spec.frame;
        o.p_F = spec.p_F;
        o.axes = spec.axes;
        o.kp_position = spec.gain;
        o.kp_orientation = spec.gain;
        e->pose = std::make_unique<PoseTask>(model_, o);
        break;
      }
      case TaskSpec::Kind::Com:
        e->com = std::make_unique<ComTask>(model_, spec.com_axes, spec.gain);
        if (spec.com_target) e->c_target = *spec.com_target, e->have_target = true;
        break;
      case TaskSpec::Kind::Posture:
        e->posture = std::make_unique<PostureTask>(model_, spec.gain);
        e->q_target = Eigen::VectorXd::Zero(n);
        if (spec.q_target.size() == n) e->q_target = spec.q_target, e->have_target = true;
        break;
    }
    entries_.push_back(std::move(e));
  }
  // The stack's order: by priority; the tracking task first among equals (they share a level),
  // the obstacles at their own priority or half a step below the tracking task (priority lower)
  // or above it (higher).
  const double tp = options_.tracking_priority;
  order_.emplace_back(tp, kTrackingItem);
  order_.emplace_back(options_.avoidance_priority ? *options_.avoidance_priority
                      : options_.avoidance.priority == AvoidancePriority::Higher ? tp - 0.5
                                                                                 : tp + 0.5,
                      kObstacleItem);
  for (std::size_t i = 0; i < entries_.size(); ++i)
    order_.emplace_back(options_.tasks[i].priority, static_cast<int>(i));
  std::stable_sort(order_.begin(), order_.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  out_.qd = Eigen::VectorXd::Zero(n);
  out_.qd_task = Eigen::VectorXd::Zero(n);
  out_.qd_null = Eigen::VectorXd::Zero(n);
  out_.qd_first = Eigen::VectorXd::Zero(n);
  qd_n_ = Eigen::VectorXd::Zero(n);
  posture_ref_ = Eigen::VectorXd::Zero(n);
}

MultiTaskController::~MultiTaskController() = default;

void MultiTaskController::set_pose_reference(int task, const PoseReference& reference) {
  Entry& e = *entries_.at(static_cast<std::size_t>(task));
  if (!e.pose) throw std::invalid_argument("MultiTaskController::set_pose_reference: not a pose task");
  e.reference = reference;
  e.have_target = true;
}

const PoseTask* MultiTaskController::extra_pose_task(int task) const {
  return entries_.at(static_cast<std::size_t>(task))->pose.get();
}
const ComTask* MultiTaskController::extra_com_task(int task) const {
  return entries_.at(static_cast<std::size_t>(task))->com.get();
}
const PostureTask* MultiTaskController::extra_posture_task(int task) const {
  return entries_.at(static_cast<std::size_t>(task))->posture.get();
}
const Eigen::Vector3d& MultiTaskController::com_target(int task) const {
  return entries_.at(static_cast<std::size_t>(task))->c_target;
}

const ControlOutput& MultiTaskController::update(const RobotState& state, const PoseReference& reference,
                                                 std::span<const ProximityPair> pairs) {
  if (!command_.begin(state, reference, pairs, out_)) return out_;

  // Tasks.
  forward_kinematics(model_, data_, state.q);
  tracking_.update(model_, data_, reference);
  const AvoidanceMethod method = options_.avoidance.method;
  const bool avoid = method != AvoidanceMethod::None;
  obstacles_.update(model_, data_, pairs, options_.avoidance.activation, options_.obstacle_activation);
  out_.active_pairs = obstacles_.active();
  out_.dropped_pairs = obstacles_.dropped();
  out_.min_distance = obstacles_.min_distance();
  for (auto& e : entries_) {
    if (e->pose) {
      if (!e->have_target) {  // held where it is at the first update
        e->reference = PoseReference{};
        e->reference.X_WD = frame_pose(model_, data_, e->pose->frame());
        e->reference.X_WD.p += e->reference.X_WD.R * e->pose->options().p_F;
        e->have_target = true;
      }
      e->pose->update(model_, data_, e->reference);
    } else if (e->com) {
      if (!e->have_target) e->c_target = center_of_mass(model_, data_), e->have_target = true;
      e->com->update(model_, data_, e->c_target);
    } else {
      if (!e->have_target) e->q_target = state.q, e->have_target = true;
      e->posture->update(state.q, e->q_target);
    }
  }
  if (options_.posture_task) {
    if (!have_posture_ref_) posture_ref_ = state.q, have_posture_ref_ = true;
    posture_.update(state.q, posture_ref_);
  }

  // The stack in priority order (order_, built in the constructor); equal priorities share a
  // level; the posture task comes last.
  stack_.clear();
  const bool extended_priority = scheme_ == Scheme::ExtendedPriorityDls;
  int level = 0;
  bool used = false;
  double current = -std::numeric_limits<double>::infinity();
  auto at = [&](double priority) {
    if (priority != current) {
      if (used) ++level;
      used = false;
      current = priority;
    }
    return extended_priority ? std::pow(options_.avoidance.low_priority_weight, level) : 1.0;
  };
  const ObstacleRows rows = obstacle_rows(method);
  for (const auto& [priority, item] : order_) {
    const double w = at(priority);
    if (item == kTrackingItem) {
      used |= tracking_.add_to(stack_, level, 1.0, w) >= 0;
    } else if (item == kObstacleItem) {
      if (avoid) used |= obstacles_.add_to(stack_, rows, level, w) > 0;
    } else {
      const Entry& e = *entries_[item];
      int i = -1;
      if (e.pose) i = e.pose->add_to(stack_, level, 1.0, w);
      if (e.com) i = e.com->add_to(stack_, level, 1.0, w);
      if (e.posture) i = e.posture->add_to(stack_, level, 1.0, w);
      used |= i >= 0;
    }
  }
  if (options_.posture_task) {
    const double w = at(std::numeric_limits<double>::max());
    posture_.add_to(stack_, level, 1.0, w);
  }
  objective_.velocity(data_, state.q, tracking_.jacobian_world(), tracking_.row_map(), qd_n_);
  out_.solve = solver_.solve(scheme_, stack_, qd_n_, out_.qd_task, out_.qd_null, options_.solver);
  if (!out_.qd_task.allFinite() || !out_.qd_null.allFinite()) {
    out_.qd_task.setZero();
    out_.qd_null.setZero();
  }

  // Limits, then the protective stop: KinematicController's code.
  const JointVelocityLimits::Fit fit = command_.fit(out_);
  if (avoid) out_.avoidance_velocity_error = avoidance_velocity_error(obstacles_, out_.qd_task, out_.qd_null);
  if (!command_.finish(state, obstacles_, out_)) return out_;
  out_.status = fit.limited ? ControlStatus::Limited : ControlStatus::Ok;
  return out_;
}

void MultiTaskController::set_obstacle_activation(int obstacle, const ActivationParams& params) {
  reactive::set_obstacle_activation(options_.obstacle_activation, obstacle, options_.avoidance.activation,
                                    params);
}

}  // namespace nullspace::reactive
