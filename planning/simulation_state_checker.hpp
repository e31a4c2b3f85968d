// A StateChecker on the simulation's exact (Bullet GJK/EPA) distances to a scene's known
// obstacles, self contacts included: the planner's collision space of `nullspace run` and of the
// problem generator (planning/problem_generator.hpp), one code so that the generator's plan is
// the run's plan.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "nullspace/planning/state_checker.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace {

/// The obstacles of the scene that are known (the plan's world).
std::vector<Obstacle> known_obstacles(const Scene& scene);

/// The simulation's clearance at (q, q̇, t): the smallest distance to an obstacle or between
/// robot bodies, a contact's penetration counted negative. Resets the simulation to that state.
double simulated_clearance(Simulation& sim, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t);
/// The same at rest (q̇ = 0).
double simulated_clearance(Simulation& sim, const Eigen::VectorXd& q, double t = 0.0);

/// The margin a plan keeps, `margin`, capped below the start's and (for a joint goal) the goal's
/// own clearance (0.9 of the smaller), so that a scene whose start is closer than the margin to
/// an obstacle can still be planned. Clearances ≤ 0 leave the margin as it is.
double capped_plan_margin(double margin, double start_clearance, std::optional<double> goal_clearance);

class SimulationStateChecker final : public StateChecker {
 public:
  explicit SimulationStateChecker(const Scene& scene, double margin = 0.0);
  int dof() const override { return model_.dof(); }
  double clearance(const Eigen::Ref<const Eigen::VectorXd>& q, double cap) override;
  double margin() const override { return margin_; }
  ClosestPair closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) override;

 private:
  const RobotModel& model_;
  std::vector<std::string> names_;
  Simulation sim_;
  Eigen::VectorXd q_, zero_;
  double margin_;
};

}  // namespace nullspace
