#include "nullspace/world/obstacle.hpp"

namespace nullspace {

std::string_view to_string(ObstacleShape shape) {
  switch (shape) {
    case ObstacleShape::Box:
      return "box";
    case ObstacleShape::Sphere:
      return "sphere";
    case ObstacleShape::Cylinder:
      return "cylinder";
    case ObstacleShape::Capsule:
      return "capsule";
    case ObstacleShape::Octomap:
      return "octomap";
    case ObstacleShape::Points:
      return "points";
  }
  return "?";
}

Transform Obstacle::pose_at(double t) const {
  if (motion.empty()) return X_WO;
  Transform X = X_WO;
  if (t <= motion.front().t) {
    X.p = motion.front().xyz;
  } else if (t >= motion.back().t) {
    X.p = motion.back().xyz;
  } else {
    std::size_t k = 1;
    while (motion[k].t < t) ++k;
    const MotionWaypoint& a = motion[k - 1];
    const MotionWaypoint& b = motion[k];
    const double s = (t - a.t) / (b.t - a.t);
    X.p = (1.0 - s) * a.xyz + s * b.xyz;
  }
  return X;
}

Eigen::Vector3d Obstacle::velocity_at(double t) const {
  if (motion.size() < 2 || t < motion.front().t || t >= motion.back().t) return Eigen::Vector3d::Zero();
  std::size_t k = 1;
  while (motion[k].t <= t) ++k;
  const MotionWaypoint& a = motion[k - 1];
  const MotionWaypoint& b = motion[k];
  return (b.xyz - a.xyz) / (b.t - a.t);
}

}  // namespace nullspace
