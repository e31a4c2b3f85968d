#include "nullspace/planning/simulation_state_checker.hpp"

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

SimulationStateChecker::SimulationStateChecker(const Scene& scene, double margin)
    : model_(scene.model),
      sim_(scene.model, known_obstacles(scene), SimulationOptions{}),
      q_(scene.model.dof()),
      zero_(Eigen::VectorXd::Zero(scene.model.dof())),
      margin_(margin) {
  for (const Obstacle& o : sim_.obstacles()) names_.push_back(o.name);
}

double SimulationStateChecker::clearance(const Eigen::Ref<const Eigen::VectorXd>& q, double) {
  q_ = q;
  return simulated_clearance(sim_, q_, zero_, 0.0);
}

ClosestPair SimulationStateChecker::closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) {
  ClosestPair p;
  p.distance = clearance(q, 0.0);
  const GroundTruth& g = sim_.ground_truth();
  for (const Contact& k : g.contacts) {
    if (-k.depth <= p.distance) {
      p.link = model_.bodies()[k.body].name;
      p.self = k.obstacle < 0;
      p.obstacle = p.self ? model_.bodies()[k.other_body].name : names_[k.obstacle];
      return p;
    }
  }
  if (g.min_body >= 0) {
    p.link = model_.bodies()[g.min_body].name;
    p.obstacle = names_[g.min_obstacle];
  }
  return p;
}

}  // namespace nullspace
