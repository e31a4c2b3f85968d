#include "nullspace/planning/collision_space_checker.hpp"

namespace nullspace {

ClosestPair CollisionSpaceChecker::closest_pair(const Eigen::Ref<const Eigen::VectorXd>& q) {
  const StateCheck c = checker_.check(q);
  ClosestPair p;
  p.distance = c.clearance;
  if (c.shape >= 0) p.link = checker_.link_name(c.shape);
  if (c.obstacle >= 0) {
    p.obstacle = checker_.space().obstacle_name(c.obstacle);
  } else if (c.other_shape >= 0) {
    p.obstacle = checker_.link_name(c.other_shape);
    p.self = true;
  }
  return p;
}

}  // namespace nullspace
