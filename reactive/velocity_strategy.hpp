// Obstacle avoidance at the kinematic level, velocity strategy (Žlajpah & Petrič, "Obstacle
// avoidance for redundant manipulators as control problem", in Serial and Parallel Robot
// Manipulators, InTech 2012; the lecture's "Velocity strategy"). With the tracking task J, ẋ_c,
// N = I − J⁺J, and per critical point J_o (3 × n), n_o, J_do = n_oᵀ J_o and the avoidance speed v:
//  - Exact:        q̇ = J⁺ẋ_c + (J_o N)⁺(ẋ_o − J_o J⁺ẋ_c),             ẋ_o = v n_o
//  - Redefined:    q̇ = J⁺ẋ_c + (J_do N)⁺(v − J_do J⁺ẋ_c)
//  - Approximate:  q̇ = J⁺ẋ_c + N J_do⁺ v
// Several critical points are stacked on one priority level (rows weighted by their activation
// λ(d)); a null-space objective q̇_n joins as the lowest priority. Exact and redefined are the
// augmented scheme on [tracking, obstacles]; approximate is the successive one (no
// compensation of the tracking motion, hence its coupling). Avoidance can also take the higher
// priority ([obstacles, tracking]) or blend between the two orders with (I − αJ_o⁺J_o).
// docs/theory.md derives the equivalences and the activation blending.
#pragma once

#include <Eigen/Core>

#include "nullspace/reactive/activation.hpp"
#include "nullspace/reactive/task_solver.hpp"
#include "nullspace/reactive/task_stack.hpp"
#include "nullspace/reactive/tasks.hpp"

namespace nullspace::reactive {

enum class AvoidanceMethod { None, Exact, Redefined, Approximate };
enum class AvoidancePriority { Lower, Higher, Blended };

const char* to_string(AvoidanceMethod method);
const char* to_string(AvoidancePriority priority);

struct AvoidanceOptions {
  AvoidanceMethod method = AvoidanceMethod::Exact;
  AvoidancePriority priority = AvoidancePriority::Lower;
  ActivationParams activation;
  /// Blended priority: α of (I − α λ J_o⁺J_o); α λ = 1 is strict obstacle priority.
  double blend_alpha = 1.0;
  /// Extended-priority DLS: p of the lower-priority group (the higher one has p = 1).
  double low_priority_weight = 50.0;
};

/// Rows of a method's obstacle tasks.
ObstacleRows obstacle_rows(AvoidanceMethod method);
/// The resolution scheme that realises a method and priority.
Scheme default_scheme(AvoidanceMethod method, AvoidancePriority priority);

/// Optional extra tasks after tracking and avoidance.
struct ExtraTasks {
  const ComTask* com = nullptr;
  const PostureTask* posture = nullptr;
};

/// Stacks the tracking task, the obstacle tasks and extra tasks in priority order and solves
/// them with one scheme. Sized once; solve() never allocates or throws.
class VelocityStrategy {
 public:
  /// For n joints, tracking tasks of up to max_task_rows rows, up to max_pairs obstacle tasks.
  VelocityStrategy(int dof, int max_task_rows, int max_pairs, int max_extra_rows = 0);

  /// Builds the stack for `options` (scheme: the method's default unless `scheme_override`).
  void build(const PoseTask& tracking, const ObstacleTasks& obstacles, const AvoidanceOptions& options,
             const ExtraTasks& extra = {}, const Scheme* scheme_override = nullptr);
  /// Builds a stack of the obstacle tasks alone (no tracking, no extra tasks): what the
  /// avoidance asks for by itself, the part of a solution with the avoidance above tracking that
  /// the limits keep first (JointVelocityLimits::fit).
  void build_avoidance(const ObstacleTasks& obstacles, const AvoidanceOptions& options,
                       const Scheme* scheme_override = nullptr);
  /// Solves the built stack with the null-space velocity q̇_n: q̇ = qd_task + qd_null.
  SolveReport solve(const Eigen::Ref<const Eigen::VectorXd>& qd_n, Eigen::Ref<Eigen::VectorXd> qd_task,
                    Eigen::Ref<Eigen::VectorXd> qd_null, const SolverOptions& options = {});

  /// After solve(): the part of qd_task from the stack's first level (TaskSolver::first_level_part).
  bool first_level_part(Eigen::Ref<Eigen::VectorXd> part) const { return solver_.first_level_part(part); }

  Scheme scheme() const { return scheme_; }
  const TaskStack& stack() const { return stack_; }
  /// Index in the stack of the tracking task, and the first obstacle task (−1 if none).
  int tracking_task() const { return tracking_; }
  int first_obstacle_task() const { return first_obstacle_; }
  int obstacle_tasks() const { return obstacle_count_; }

 private:
  TaskStack stack_;
  TaskSolver solver_;
  Scheme scheme_ = Scheme::Augmented;
  int tracking_ = -1, first_obstacle_ = -1, obstacle_count_ = 0;
};

}  // namespace nullspace::reactive
