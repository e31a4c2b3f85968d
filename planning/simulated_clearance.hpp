// Clearances measured in the Bullet simulation (its exact GJK/EPA distances, self contacts
// included), for the problem generator's checks of the unknown ball, and the margin rule of a
// run's plan. Plans themselves are made on planning/planning_world.hpp's collision model.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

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

}  // namespace nullspace
