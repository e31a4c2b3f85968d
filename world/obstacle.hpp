// An obstacle of a scene: a primitive shape (box, sphere, cylinder, capsule) or a voxel
// source (an OctoMap file, a point file), with a pose, a `known` flag and an optional motion.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "nullspace/models/spatial.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace octomap {
class OcTree;
}

namespace nullspace {

enum class ObstacleShape { Box, Sphere, Cylinder, Capsule, Octomap, Points };

std::string_view to_string(ObstacleShape shape);

/// A waypoint of a kinematic obstacle: position of the obstacle frame at time t.
struct MotionWaypoint {
  double t = 0.0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
};

struct Obstacle {
  std::string name;
  ObstacleShape shape = ObstacleShape::Box;
  /// Pose of the shape frame in the world (for octomap and points: of the file's frame).
  /// Cylinders and capsules have their axis along local z and are centred on this frame.
  Transform X_WO;
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  // box: full edge lengths, m
  double radius = 0.0;                             // sphere, cylinder, capsule, m
  double length = 0.0;  // cylinder: height; capsule: distance between the sphere centres, m
  std::string file;     // octomap, points: path as resolved against the scene file
  bool known = true;    // in the offline planner's map
  /// Piecewise-linear positions, times strictly increasing; empty for a static obstacle.
  std::vector<MotionWaypoint> motion;

  /// The voxel source's content in the file frame (loaded with the scene).
  std::shared_ptr<const octomap::OcTree> octree;               // shape == Octomap
  std::shared_ptr<const std::vector<Eigen::Vector3d>> points;  // shape == Points

  SourceMark mark;  // where the obstacle is written in the scene file

  bool moving() const { return !motion.empty(); }
  bool primitive() const {
    return shape == ObstacleShape::Box || shape == ObstacleShape::Sphere ||
           shape == ObstacleShape::Cylinder || shape == ObstacleShape::Capsule;
  }
  /// Pose at time t: the rotation of X_WO and, for a moving obstacle, the position
  /// interpolated linearly between waypoints (held before the first and after the last).
  Transform pose_at(double t) const;
  /// Velocity at time t (world frame, m/s): the slope of the waypoint segment that starts at or
  /// before t; zero before the first and from the last waypoint on, and for a static obstacle.
  Eigen::Vector3d velocity_at(double t) const;
};

}  // namespace nullspace
