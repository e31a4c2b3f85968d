// Replanner (replanner.hpp): the perceived worlds, the blocked-plan check, the replan.
#include "nullspace/episode/replanner.hpp"

#include <algorithm>
#include <optional>

#include "nullspace/episode/faults.hpp"
#include "nullspace/episode/goal_states.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/planning/planning_world.hpp"
#include "nullspace/planning/simulated_clearance.hpp"
#include "nullspace/planning/time_parameterization.hpp"
#include "nullspace/world/voxel_grid.hpp"

namespace nullspace::episode {
namespace {

/// The obstacles the offline plan kept its margin from: known and static.
bool planned_around(const Obstacle& o) {
  return o.known && !o.moving();
}

}  // namespace

Replanner::Replanner(const Scene& scene, const RunSettings& settings, double plan_clearance)
    : scene_(scene),
      settings_(settings),
      plan_clearance_(plan_clearance),
      seen_(scene.world.obstacles.size(), 0),
      resting_(scene.world.obstacles.size(), 0) {}

Replanner::~Replanner() = default;

void Replanner::note_pairs(std::span<const ProximityPair> pairs) {
  for (const ProximityPair& p : pairs) {
    if (p.obstacle < 0 || p.obstacle >= static_cast<int>(seen_.size())) continue;
    if (planned_around(scene_.world.obstacles[p.obstacle]) || seen_[p.obstacle]) continue;
    seen_[p.obstacle] = 1;
    fresh_ = true;
  }
}

bool Replanner::hidden(int owner, double t) const {
  return faults_ && faults_->hides(owner, t);
}

bool Replanner::perception_changed(const Simulation& sim) {
  if (sim.perceived_grid()) {
    if (faults_ && faults_->blind(sim.time())) return false;  // no reading arrived
    const long voxels = unexplained_voxels(sim);
    const bool changed = voxels != voxels_;
    voxels_ = voxels;
    return changed;
  }
  bool changed = fresh_;
  fresh_ = false;
  for (std::size_t i = 0; i < seen_.size(); ++i) {
    const Obstacle& o = scene_.world.obstacles[i];
    if (!seen_[i] || !o.moving()) continue;
    const char resting = o.velocity_at(sim.time()).squaredNorm() == 0.0;
    if (resting != resting_[i]) {
      resting_[i] = resting;
      changed = changed || resting;
    }
  }
  return changed;
}

long Replanner::unexplained_voxels(const Simulation& sim) const {
  const VoxelGrid* grid = sim.perceived_grid();
  if (!grid) return 0;
  long n = 0;
  const int num = static_cast<int>(scene_.world.obstacles.size());
  const double t = sim.time();
  for (std::uint16_t owner : grid->owners()) {
    if (owner == 0) continue;
    const int k = owner - 1;
    if (k >= num) {
      ++n;
      continue;
    }
    // Neither the known static obstacles' voxels nor those of one in motion (they cannot block
    // the plan: plan_blocked leaves them out, and counting them would rebuild its world each check).
    const Obstacle& o = scene_.world.obstacles[k];
    n += !planned_around(o) && !(o.moving() && o.velocity_at(t).squaredNorm() > 0.0) && !hidden(k, t);
  }
  return n;
}

std::unique_ptr<Scene> Replanner::perceived_scene(const Simulation& sim, const Eigen::VectorXd& q,
                                                  bool with_known, bool with_moving, int& perceived,
                                                  std::vector<int>* around) const {
  auto copy = std::make_unique<Scene>(scene_);
  copy->robot.start = q;
  copy->world.obstacles.clear();
  perceived = 0;
  if (around) around->clear();
  const double t = sim.time();
  const int num = static_cast<int>(scene_.world.obstacles.size());
  for (int i = 0; i < num; ++i) {
    const Obstacle& o = scene_.world.obstacles[i];
    if (planned_around(o)) {
      if (with_known) copy->world.obstacles.push_back(o);
      continue;
    }
    // A moving obstacle blocks a plan only while it stands still (it stopped where it is).
    const bool in_motion = o.moving() && o.velocity_at(t).squaredNorm() > 0.0;
    if (sim.perceived_grid() || !seen_[i] || (in_motion && !with_moving)) continue;
    Obstacle now = o;  // as perceived: static at its pose now, in the planner's map
    now.X_WO = o.pose_at(t);
    now.motion.clear();
    now.known = true;
    copy->world.obstacles.push_back(std::move(now));
    ++perceived;
    if (around && !o.moving()) around->push_back(i);
  }
  if (const VoxelGrid* grid = sim.perceived_grid()) {
    // Octomap: the voxels the known static obstacles do not explain, at their centres.
    auto points = std::make_shared<std::vector<Eigen::Vector3d>>();
    for (long k = 0; k < grid->num_cells(); ++k) {
      const int owner = grid->owner(k);
      if (owner < 0) continue;
      if (owner < num) {
        const Obstacle& o = scene_.world.obstacles[owner];
        const bool in_motion = o.moving() && o.velocity_at(t).squaredNorm() > 0.0;
        if (planned_around(o) || (in_motion && !with_moving) || hidden(owner, t)) continue;
        if (around && !o.moving() && std::find(around->begin(), around->end(), owner) == around->end())
          around->push_back(owner);
      }
      points->push_back(grid->centre(grid->cell(k)));
    }
    perceived = static_cast<int>(points->size());
    if (!points->empty()) {
      Obstacle cloud;
      cloud.name = "perceived";
      cloud.shape = ObstacleShape::Points;
      cloud.known = true;
      cloud.points = std::move(points);
      copy->world.obstacles.push_back(std::move(cloud));
    }
  }
  return copy;
}

bool Replanner::plan_blocked(const JointTrajectory& plan, double t_from, const Simulation& sim) {
  if (plan.points.empty()) return false;
  int perceived = 0;
  std::unique_ptr<Scene> world_scene =
      perceived_scene(sim, plan.points.front().q, /*with_known=*/false, /*with_moving=*/false, perceived);
  if (perceived == 0) return false;
  world_scene->collision.self_collision = false;  // the perceived obstacles only
  PlanningWorld world(*world_scene, 0.0);
  StateChecker& checker = world.checker();
  const int n = scene_.model.dof();
  Eigen::VectorXd q(n), qd(n);
  const double d_s = settings_.safety_distance;
  for (double t = std::max(t_from, 0.0);; t += kCheckStep) {
    const double tt = std::min(t, plan.duration());
    plan.sample(tt, q, qd);
    if (checker.clearance(q, d_s) < d_s) return true;
    if (tt >= plan.duration()) return false;
  }
}

void Replanner::replan(const Eigen::VectorXd& q, const Simulation& sim, std::uint32_t seed,
                       ReplanEvent& event, JointTrajectory& trajectory, std::vector<int>& around) {
  int perceived = 0;
  std::unique_ptr<Scene> world_scene =
      perceived_scene(sim, q, /*with_known=*/true, /*with_moving=*/true, perceived, &around);
  event.perceived = perceived;
  PlanningWorld world(*world_scene);
  const double wanted = std::max(plan_clearance_, settings_.safety_distance + settings_.plan_margin);
  {
    // As run_plan_margin: below the start's (and a joint goal's) clearance, but a goal that what is
    // perceived now blocks caps nothing (the planner reports it).
    StateChecker& c = world.checker();
    const double cap = wanted / 0.9 + 1e-9;
    std::optional<double> goal;
    if (scene_.goal.kind == GoalKind::Joints) {
      const double g = c.clearance(scene_.goal.joints, cap);
      if (g > 0.0) goal = g;
    }
    world.set_margin(capped_plan_margin(wanted, c.clearance(q, cap), goal));
  }
  StateChecker& checker = world.checker();
  PlannerOptions po;
  po.timing = default_timing(scene_.model, settings_.plan_velocity_scale);
  po.planner = settings_.planner;
  // Found or not by a count of iterations, so that a replan's verdict does not depend on the
  // machine or its load; the clock is a safety net that should never bind (as the problem
  // generator's).
  po.max_iterations = settings_.replan_iterations;
  po.time = kReplanTimeSafetyNet;
  po.seed = seed;
  po.objective = settings_.plan_objective == "clearance" ? PlanObjective::Clearance : PlanObjective::Length;
  Planner planner(scene_.model, checker, po);
  std::vector<Eigen::VectorXd> goals;
  try {
    goals = goal_states(*world_scene, checker, planner.valid_threshold(), seed);
  } catch (const InputError& e) {
    event.status = "invalid goal";  // every goal state is blocked by what is perceived now
    event.message = e.what();
    return;
  }
  const PlanResult r = planner.plan(q, goals);
  event.plan_time_s = r.total_time_s;
  if (r.status != PlanStatus::Solved) event.message = r.message;
  switch (r.status) {
    case PlanStatus::Solved:
      event.status = "solved";
      trajectory = r.trajectory;
      break;
    case PlanStatus::NotFound:
      event.status = "not found";
      break;
    case PlanStatus::InvalidStart:
      event.status = "invalid start";
      break;
    case PlanStatus::InvalidGoal:
      event.status = "invalid goal";
      break;
  }
}

}  // namespace nullspace::episode
