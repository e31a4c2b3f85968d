// A seeded generator of random problems: scene files (docs/scenes.md) for any URDF with a tip,
// each with a random start and goal, a few known boxes, a plan over the known obstacles, and the
// obstacles of its family:
//
//   surprise  a static unknown ball centred on a link (middle links preferred) where the plan
//             puts it at a random fraction 0.3–0.7 of its duration;
//   crossing  an unknown ball moving on a straight line across the planned motion at 2–30 cm/s,
//             through that same point at the time the plan reaches it, where the arm can get
//             out of its way: the meeting point can leave the ball's line sideways at least
//             twice as fast as the ball comes (within the velocity limits, first order);
//   trap      a known U across the straight line just before the goal, open toward the start
//             (world/scenes/trap.yaml): the straight line runs into its bottom;
//   shelf     the goal between two known horizontal boards with a back wall, the shelf opening
//             the way the goal's last link points (world/scenes/shelf.yaml);
//   window    a known wall (a rim of 20–35 cm) across the straight line halfway, with a square
//             opening (25–40 cm) near the line (a planar arm: a gap in a wall across its plane);
//   clutter   3–6 more known boxes (5–20 cm) around the straight line;
//   blocked   an unknown wall across the planned motion where the plan's tip passes at a random
//             fraction 0.3–0.7 of its duration, its face normal to the tip's travel (the tip's
//             own path runs into it), with a route around it (a certified plan exists with the
//             wall known): what the `replan` strategy is for;
//   moving-blocker  the same wall, sliding in from beside the corridor at 10–30 cm/s and
//             closing it when the plan is halfway to the meeting time, then staying.
//
// In surprise, crossing, blocked and moving-blocker, tracking the plan blindly (the `global` strategy) hits
// the unknown ball or wall; the other families have known obstacles only, where the plan is what matters.
// Every draw is checked before use: the start and the goal within the joint limits, clear of the known
// obstacles and of the robot itself, clear of the unknown ball by a distance, a certified plan
// over the known obstacles. A rejected draw is redrawn from the next seed and counted with its
// reason. The families of one seed share its start, goal and random known boxes (paired
// problems; each family draws its own obstacles from a stream of its own). The same spec and
// seed give byte-identical YAML, in one process or in several (fixed-precision numbers; uniform
// draws of our own on std::mt19937_64, which the standard specifies exactly, so they do not
// depend on the standard library's distributions).
//
// The plan is the one `nullspace run --strategy hybrid|global` computes for the written scene:
// the same collision model of the known obstacles (planning/planning_world.hpp), margin (the safety distance
// plus the plan margin, capped at 0.9 × the start's and the goal's clearance), planner, timing and seed, all
// pinned in the scene's `plan:` section.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include "nullspace/models/spatial.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace {

enum class ProblemFamily { Surprise, Crossing, Trap, Shelf, Window, Clutter, Blocked, MovingBlocker };

std::string_view to_string(ProblemFamily family);
/// The families by name, in enum order.
const std::vector<std::string>& problem_family_names();
/// The family of that name; std::invalid_argument for an unknown one.
ProblemFamily problem_family(std::string_view name);

enum class GoalForm { Joints, Pose };

/// surprise, crossing: which links of the chain the unknown ball meets: any (middle links
/// preferred), or only those of the chain's first, middle or last third (the base, the middle,
/// the tip; all of them where a third is empty).
enum class MeetRegion { Any, Base, Middle, Tip };

struct ProblemSpec {
  std::string urdf;  // the robot's URDF file (as a path to read)
  std::string
      scene_dir;     // the folder the YAML is meant for: robot.urdf is written relative to it (empty: cwd)
  std::string name;  // prefix of the scene's name (empty: the URDF's robot name)
  std::string tip;   // link of the operational point (empty: the robot's unique end link)
  Transform base;    // robot.base
  ProblemFamily family = ProblemFamily::Surprise;

  /// The goal's controlled rows (0..5 = x y z rx ry rz). Empty: the position axes the tip can
  /// move along (x, z for the planar 4R in the x–z plane; x, y, z for spatial arms).
  std::vector<int> axes;
  GoalForm goal_form = GoalForm::Joints;  // goal.joints (the random configuration) or goal.pose (its FK pose)
  double position_tolerance = 0.01;       // m
  double orientation_tolerance = 0.05;    // rad
  double limit_margin = 0.05;  // start and goal keep this fraction of each joint range from its limits
  double min_goal_distance =
      0.2;  // m between the start's and the goal's operational points (controlled axes)

  /// A floor `floor_gap` below the robot's base geometry (when the tip moves in z), and this
  /// many known boxes at random (each edge 5–25 cm, 30–90 % of the reach from the base).
  bool floor = true;
  double floor_gap = 0.04;
  int known_boxes_min = 0, known_boxes_max = 2;

  double safety_distance = 0.01;    // m: the run's control.safety_distance (its default)
  double known_clearance = 0.03;    // m: start and goal from every known obstacle
  double unknown_clearance = 0.05;  // m: start and goal from the unknown ball (crossing: over its sweep)
  double radius_min = 0.03, radius_max = 0.06;    // m: the unknown ball
  double fraction_min = 0.3, fraction_max = 0.7;  // of the plan's duration: when it meets the ball
  double speed_min = 0.02, speed_max = 0.30;      // m/s: crossing
  double crossing_travel = 0.3;  // m: the least a crossing ball travels after the meeting point
  MeetRegion meet_region = MeetRegion::Any;
  int placement_tries = 20;  // placements of the ball (or the structure, or each clutter box) tried per draw

  /// The plan, written into the scene's `plan:` section so that `nullspace run` plans the same.
  std::string planner = "rrtconnect";
  double plan_time = 2.0;            // s: written into the scene (what `nullspace run` gets)
  long plan_iterations = 20000;      // the generator's own budget: a draw without a plan by then is rejected
  double plan_margin = 0.02;         // m beyond the safety distance
  double plan_velocity_scale = 0.5;  // fraction of the URDF velocity limits
  std::uint32_t plan_seed = 1;       // > 0

  int max_draws = 1000;  // draws tried by generate_problem before it gives up (std::runtime_error)
};

/// One accepted problem.
struct GeneratedProblem {
  std::uint64_t seed = 0;       // the seed asked for
  std::uint64_t draw_seed = 0;  // the seed of the accepted draw (seed + number of rejected draws)
  /// Rejected draws before it, by reason (short fixed phrases, e.g. "start near a known obstacle").
  std::map<std::string, int> rejections;
  int rejected() const;

  std::string yaml;          // the scene file's text
  Scene scene;               // that text, loaded (path: scene_dir/name.yaml)
  JointTrajectory plan;      // the plan over the known obstacles (what `nullspace run` computes)
  double plan_time_s = 0.0;  // the planner's total time for it (wall clock)
  /// surprise, crossing: where the unknown ball meets the planned motion: the plan's time, the robot at that
  /// time, the link and the point on it (world) where the ball's centre is then.
  double meet_time = 0.0;
  double meet_fraction = 0.0;  // meet_time / plan duration
  Eigen::VectorXd meet_q;
  std::string meet_link;
  Eigen::Vector3d meet_point = Eigen::Vector3d::Zero();
  double radius = 0.0;        // m
  double speed = 0.0;         // m/s (crossing; 0 for surprise)
  int unknown_obstacle = -1;  // its index in scene.world.obstacles (−1: a family without one)
};

/// The outcome of one draw: accepted (problem set), or rejected with a reason.
struct ProblemDraw {
  bool accepted = false;
  std::string reason;  // rejected: why
  GeneratedProblem problem;
};

/// One draw from exactly this seed (no redraw).
ProblemDraw draw_problem(const ProblemSpec& spec, std::uint64_t seed);

/// The problem of a seed: draws from seed, seed + 1, ... until one is accepted (at most
/// spec.max_draws; then std::runtime_error with the reasons counted).
GeneratedProblem generate_problem(const ProblemSpec& spec, std::uint64_t seed);

/// `count` distinct problems: the first from first_seed, each next one from the seed after the
/// previous accepted draw, so that no draw is used twice.
std::vector<GeneratedProblem> generate_problems(const ProblemSpec& spec, std::uint64_t first_seed, int count);

}  // namespace nullspace
