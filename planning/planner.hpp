// The offline global planner: an OMPL joint-space problem on a StateChecker, solved by a
// planner chosen by name, then shortcut, smoothed, blended and timed, with every motion
// certified free (MotionCertifier) at each stage. OMPL stays behind this header.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/planning/motion_bound.hpp"
#include "nullspace/planning/motion_certifier.hpp"
#include "nullspace/planning/state_checker.hpp"
#include "nullspace/planning/time_parameterization.hpp"

namespace nullspace {

/// The planners by name (lower case), the default (rrtconnect) first.
const std::vector<std::string>& planner_names();
/// True for the asymptotically optimal ones (they use the whole time budget).
bool is_optimizing_planner(const std::string& name);

/// Sets OMPL's process-wide seed (ompl::RNG::setSeed). OMPL accepts it once per process and
/// only before its first random number; later calls change nothing and return false. The
/// planner seeds its own samplers per plan, so RRTConnect's plans repeat within a process too.
bool seed_ompl(std::uint32_t seed);

/// Whether the straight motion from a to b is certified free (the planner's motion check).
using MotionCheck = std::function<bool(const Eigen::VectorXd&, const Eigen::VectorXd&)>;

/// B-spline smoothing by corner cutting, the rule of OMPL's PathSimplifier::smoothBSpline
/// (which the tests compare it with): each pass halves every segment, then moves every second
/// waypoint to the midpoint of its neighbours' midpoints, q_i ← ((q_{i−1} + q_i)/2 +
/// (q_i + q_{i+1})/2)/2 (along the joints' shorter ways, MotionBound::interpolate), where
/// certified(a, b) accepts both new motions; passes stop after `passes` or when nothing moved.
/// Every segment stays certified if the path's were: a half of a certified straight motion is
/// made of its configurations, and a moved waypoint's two motions are certified before it moves.
void smooth_corners(std::vector<Eigen::VectorXd>& path, int passes, const MotionBound& bound,
                    const MotionCheck& certified);

/// Smallest clearance (m) the planner accepts for a state, whatever the checker's margin: a
/// state in contact cannot start a certified motion.
constexpr double kMinStateClearance = 1e-4;

enum class PlanObjective { Length, Clearance };

struct PlannerOptions {
  std::string planner = "rrtconnect";
  double time = 1.0;  // s: budget of the planner's solve
  /// > 0: the solve also stops after this many checks of its termination condition (about one
  /// per iteration of the tree planners): a budget that does not depend on the machine's speed or
  /// load, so that a found-or-not verdict repeats (the problem generator's, with a time budget
  /// that does not bind).
  long max_iterations = 0;
  std::uint32_t seed = 1;  // > 0
  double range = 1.0;  // rad: longest motion of the tree planners (0: OMPL's default, a fifth of the space)
  PlanObjective objective = PlanObjective::Length;  // optimizing planners
  /// Clearance (m) required of every checked configuration inside a motion (at least the
  /// checker's margin); every configuration of a motion keeps half of it (see MotionCertifier).
  double motion_margin = 2e-3;
  int shortcut_attempts = 30;  // random shortcuts tried after the plan
  int smoothing_steps = 2;     // B-spline smoothing passes (OMPL's PathSimplifier::smoothBSpline)
  /// Limits and blending for the time parameterization; empty limits: default_timing(model).
  TimingOptions timing;
};

enum class PlanStatus {
  Solved,        // an exact solution, certified and timed
  NotFound,      // no exact solution within the budget (approximate solutions count as none)
  InvalidStart,  // the start is outside the limits or in collision
  InvalidGoal,   // no goal is valid
};

std::string_view to_string(PlanStatus status);

struct PlanResult {
  PlanStatus status = PlanStatus::NotFound;
  std::string message;  // one line: what happened
  std::string planner;
  ClosestPair collision;  // InvalidStart / InvalidGoal: the pair in collision
  int goal = -1;          // index of the goal reached
  /// The planner's path, and the one after shortcutting and smoothing (waypoints, dim dof).
  std::vector<Eigen::VectorXd> raw_path, path;
  JointTrajectory trajectory;  // Solved: t, q, q̇ from rest to rest
  /// Wall-clock time of the solve, the simplification, the timing and everything (s), and the
  /// calling thread's CPU time of each (planners that spawn threads, like prm, use more).
  double plan_time_s = 0.0, simplify_time_s = 0.0, parameterize_time_s = 0.0, total_time_s = 0.0;
  double plan_cpu_s = 0.0, simplify_cpu_s = 0.0, parameterize_cpu_s = 0.0, total_cpu_s = 0.0;
  double path_length = 0.0;  // rad, Euclidean joint-space length of `path`
  /// NotFound after an approximate solution: its joint-space distance to the goal (rad); else inf.
  double approximate_distance = std::numeric_limits<double>::infinity();
  /// Solved: a guaranteed lower bound on the clearance along the whole trajectory (m), and the
  /// smallest clearance measured at a checked configuration (m).
  double min_clearance = 0.0, min_checked_clearance = 0.0;
  std::int64_t clearance_checks = 0;                  // clearance queries, all stages
  std::int64_t plan_checks = 0, simplify_checks = 0;  // of which in the solve, in simplification
  /// Configurations classified by the batch path (StateChecker::classify), all stages, and of
  /// which in the solve; motions it decided without the exact path.
  std::int64_t batch_states = 0, plan_batch_states = 0, batch_motions = 0, batch_undecided = 0;
};

class Planner {
 public:
  /// The checker must outlive the planner.
  Planner(const RobotModel& model, StateChecker& checker, PlannerOptions options = {});

  const PlannerOptions& options() const { return options_; }
  const MotionBound& bound() const { return bound_; }
  /// A state is valid when it is within the limits and its clearance is at least this (m).
  double valid_threshold() const;

  /// Plans from start to any of the goals (each dim dof, within the joint limits). A name
  /// unknown to planner_names() is a programmer error (std::invalid_argument).
  PlanResult plan(const Eigen::VectorXd& start, const std::vector<Eigen::VectorXd>& goals);

 private:
  const RobotModel& model_;
  StateChecker& checker_;
  PlannerOptions options_;
  MotionBound bound_;
};

}  // namespace nullspace
