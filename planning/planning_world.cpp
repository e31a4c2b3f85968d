#include "nullspace/planning/planning_world.hpp"

#include "nullspace/planning/simulated_clearance.hpp"  // capped_plan_margin

namespace nullspace {

PlanningWorld::PlanningWorld(const Scene& scene, std::optional<double> margin,
                             std::optional<CollisionMode> mode)
    : scene_(scene) {
  CollisionSpace::Options options;
  options.mode = mode.value_or(scene.collision.mode);
  space_ = std::make_unique<CollisionSpace>(CollisionSpace::build(scene, options));
  CollisionCheckerOptions o = CollisionCheckerOptions::from(scene.collision);
  if (margin) o.margin = *margin;
  collision_ = std::make_unique<CollisionChecker>(scene.model, *space_, o);
  checker_ = std::make_unique<CollisionSpaceChecker>(*collision_);
}

void PlanningWorld::set_margin(double margin) {
  CollisionCheckerOptions o = collision_->options();
  o.margin = margin;
  checker_.reset();
  collision_ = std::make_unique<CollisionChecker>(scene_.model, *space_, o);
  checker_ = std::make_unique<CollisionSpaceChecker>(*collision_);
}

double run_plan_margin(PlanningWorld& world, const Scene& scene, double wanted) {
  // Exact below wanted / 0.9, where the cap can bind (a clearance above it leaves `wanted`).
  StateChecker& c = world.checker();
  const double cap = wanted / 0.9 + 1e-9;
  const double start = c.clearance(scene.robot.start, cap);
  const std::optional<double> goal =
      scene.goal.kind == GoalKind::Joints ? std::optional(c.clearance(scene.goal.joints, cap)) : std::nullopt;
  return capped_plan_margin(wanted, start, goal);
}

}  // namespace nullspace
