#include "nullspace/reactive/velocity_strategy.hpp"

namespace nullspace::reactive {

const char* to_string(AvoidanceMethod method) {
  switch (method) {
    case AvoidanceMethod::None:
      return "none";
    case AvoidanceMethod::Exact:
      return "exact";
    case AvoidanceMethod::Redefined:
      return "redefined";
    case AvoidanceMethod::Approximate:
      return "approximate";
  }
  return "?";
}

const char* to_string(AvoidancePriority priority) {
  switch (priority) {
    case AvoidancePriority::Lower:
      return "lower";
    case AvoidancePriority::Higher:
      return "higher";
    case AvoidancePriority::Blended:
      return "blended";
  }
  return "?";
}

ObstacleRows obstacle_rows(AvoidanceMethod method) {
  return method == AvoidanceMethod::Exact ? ObstacleRows::Point : ObstacleRows::Normal;
}

Scheme default_scheme(AvoidanceMethod method, AvoidancePriority priority) {
  if (priority == AvoidancePriority::Blended) return Scheme::Blended;
  return method == AvoidanceMethod::Approximate ? Scheme::Successive : Scheme::Augmented;
}

VelocityStrategy::VelocityStrategy(int dof, int max_task_rows, int max_pairs, int max_extra_rows)
    : stack_(dof, 3 + max_pairs, max_task_rows + 3 * max_pairs + max_extra_rows),
      solver_(dof, max_task_rows + 3 * max_pairs + max_extra_rows) {}

void VelocityStrategy::build(const PoseTask& tracking, const ObstacleTasks& obstacles,
                             const AvoidanceOptions& options, const ExtraTasks& extra,
                             const Scheme* scheme_override) {
  scheme_ = scheme_override != nullptr ? *scheme_override : default_scheme(options.method, options.priority);
  stack_.clear();
  const bool avoid = options.method != AvoidanceMethod::None;
  const bool obstacles_first = avoid && options.priority != AvoidancePriority::Lower;
  const double p_low = options.low_priority_weight;
  const ObstacleRows rows = obstacle_rows(options.method);
  const double alpha = options.priority == AvoidancePriority::Blended ? options.blend_alpha : 1.0;
  int level = 0;
  first_obstacle_ = -1;
  obstacle_count_ = 0;
  auto add_obstacles = [&](double p) {
    const int before = stack_.size();
    obstacle_count_ = obstacles.add_to(stack_, rows, level, p, alpha);
    if (obstacle_count_ > 0) {
      first_obstacle_ = before;
      ++level;
    }
  };
  if (obstacles_first) add_obstacles(1.0);
  tracking_ = tracking.add_to(stack_, level++, 1.0, obstacles_first ? p_low : 1.0);
  if (avoid && !obstacles_first) add_obstacles(p_low);
  if (extra.com != nullptr) extra.com->add_to(stack_, level++, 1.0, p_low);
  if (extra.posture != nullptr) extra.posture->add_to(stack_, level++, 1.0, p_low);
}

void VelocityStrategy::build_avoidance(const ObstacleTasks& obstacles, const AvoidanceOptions& options,
                                       const Scheme* scheme_override) {
  scheme_ = scheme_override != nullptr ? *scheme_override : default_scheme(options.method, options.priority);
  stack_.clear();
  tracking_ = -1;
  first_obstacle_ = -1;
  obstacle_count_ = 0;
  if (options.method == AvoidanceMethod::None) return;
  const double alpha = options.priority == AvoidancePriority::Blended ? options.blend_alpha : 1.0;
  obstacle_count_ = obstacles.add_to(stack_, obstacle_rows(options.method), 0, 1.0, alpha);
  if (obstacle_count_ > 0) first_obstacle_ = 0;
}

SolveReport VelocityStrategy::solve(const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                                    Eigen::Ref<Eigen::VectorXd> qd_task, Eigen::Ref<Eigen::VectorXd> qd_null,
                                    const SolverOptions& options) {
  return solver_.solve(scheme_, stack_, qd_n, qd_task, qd_null, options);
}

}  // namespace nullspace::reactive
