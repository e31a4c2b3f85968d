#include "nullspace/planning/simulated_clearance.hpp"

#include <algorithm>

namespace nullspace {

std::vector<Obstacle> known_obstacles(const Scene& scene) {
  std::vector<Obstacle> out;
  for (const Obstacle& o : scene.world.obstacles) {
    if (o.known) out.push_back(o);
  }
  return out;
}

double simulated_clearance(Simulation& sim, const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t) {
  sim.reset(q, qd, t);
  const GroundTruth& g = sim.ground_truth();
  double c = g.min_distance;
  for (const Contact& k : g.contacts) c = std::min(c, -k.depth);
  return c;
}

double simulated_clearance(Simulation& sim, const Eigen::VectorXd& q, double t) {
  return simulated_clearance(sim, q, Eigen::VectorXd::Zero(q.size()), t);
}

double capped_plan_margin(double margin, double start_clearance, std::optional<double> goal_clearance) {
  const double c = goal_clearance ? std::min(start_clearance, *goal_clearance) : start_clearance;
  return c > 0.0 ? std::min(margin, 0.9 * c) : margin;
}

}  // namespace nullspace
