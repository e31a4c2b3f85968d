// The collision model every plan of a scene is made on — `nullspace plan`, the plans of `run`,
// `compare` and `study`, and the problem generator's: the collision space of the scene's known
// obstacles (exact primitives and meshes, the distance field of its voxel sources), the
// collision checker with the scene's settings (self pairs, ignore list, SRDF), a margin, and the
// StateChecker the planner and its motion certificates query. One model, so that a plan `run`
// makes is certified exactly as `plan` certifies it (the checker's clearance is a lower bound on
// the true distance: planning/state_checker.hpp).
#pragma once

#include <memory>
#include <optional>

#include "nullspace/planning/collision_space_checker.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace {

class PlanningWorld {
 public:
  /// The scene's known obstacles in `mode` (default: the scene's collision.mode), checked with the
  /// scene's collision settings; `margin` replaces the scene's collision.margin when given.
  explicit PlanningWorld(const Scene& scene, std::optional<double> margin = std::nullopt,
                         std::optional<CollisionMode> mode = std::nullopt);
  PlanningWorld(const PlanningWorld&) = delete;
  PlanningWorld& operator=(const PlanningWorld&) = delete;

  const CollisionSpace& space() const { return *space_; }
  CollisionChecker& collision() { return *collision_; }
  StateChecker& checker() { return *checker_; }
  double margin() const { return collision_->margin(); }
  /// The same world with another margin (the checker is rebuilt; the space is kept).
  void set_margin(double margin);

 private:
  const Scene& scene_;
  std::unique_ptr<CollisionSpace> space_;
  std::unique_ptr<CollisionChecker> collision_;
  std::unique_ptr<CollisionSpaceChecker> checker_;
};

/// The margin a run's plan keeps: the safety distance plus the plan margin (`wanted`), capped
/// below the start's and a joint goal's own clearance (capped_plan_margin) on this world.
double run_plan_margin(PlanningWorld& world, const Scene& scene, double wanted);

}  // namespace nullspace
