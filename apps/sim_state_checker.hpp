// A StateChecker on the simulation's exact (Bullet GJK) distances to the known obstacles: the
// planner's collision space for `run` until world/'s collision space adapter is wired in.
#pragma once

#include "nullspace/planning/state_checker.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace::apps {

class SimStateChecker : public StateChecker {
 public:
  explicit SimStateChecker(const Scene& scene, double margin = 0.0);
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

}  // namespace nullspace::apps
