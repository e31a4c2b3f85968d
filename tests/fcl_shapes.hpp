// Our geometry as FCL geometry, for the tests and benchmarks that race FCL or re-check with it:
// robot collision shapes, scene obstacles, collision-space primitives, and poses.
#pragma once

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/convex.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>

#include <memory>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/world/obstacle.hpp"
#include "nullspace/world/shape_distance.hpp"

namespace nullspace::test {

inline fcl::Transform3d to_fcl(const Transform& X) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.R;
  T.translation() = X.p;
  return T;
}

/// A robot collision shape (in its own frame; the pose is X_WB · X_BS).
inline std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const CollisionShape& s) {
  switch (s.type) {
    case CollisionShape::Type::Sphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case CollisionShape::Type::Capsule:
      return std::make_shared<fcl::Capsuled>(s.radius, s.length);
    case CollisionShape::Type::Box:
      return std::make_shared<fcl::Boxd>(2.0 * s.half_extents);
    case CollisionShape::Type::Hull: {
      auto vertices = std::make_shared<std::vector<Eigen::Vector3d>>(s.hull->vertices);
      auto faces = std::make_shared<std::vector<int>>();
      for (const auto& loop : s.hull->faces) {
        faces->push_back(static_cast<int>(loop.size()));
        faces->insert(faces->end(), loop.begin(), loop.end());
      }
      return std::make_shared<fcl::Convexd>(vertices, static_cast<int>(s.hull->faces.size()), faces);
    }
  }
  return nullptr;
}

/// A scene obstacle's primitive (pose X_WO); nullptr for voxel sources (octomap, points).
inline std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const Obstacle& o) {
  switch (o.shape) {
    case ObstacleShape::Box:
      return std::make_shared<fcl::Boxd>(o.size);
    case ObstacleShape::Sphere:
      return std::make_shared<fcl::Sphered>(o.radius);
    case ObstacleShape::Cylinder:
      return std::make_shared<fcl::Cylinderd>(o.radius, o.length);
    case ObstacleShape::Capsule:
      return std::make_shared<fcl::Capsuled>(o.radius, o.length);
    default:
      return nullptr;
  }
}

/// A collision-space primitive (pose X_WS).
inline std::shared_ptr<fcl::CollisionGeometryd> fcl_geometry(const ConvexShape& s) {
  switch (s.type) {
    case ConvexShape::Type::Box:
      return std::make_shared<fcl::Boxd>(2.0 * s.half_extents);
    case ConvexShape::Type::Sphere:
      return std::make_shared<fcl::Sphered>(s.radius);
    case ConvexShape::Type::Cylinder:
      return std::make_shared<fcl::Cylinderd>(s.radius, 2.0 * s.half_length);
    case ConvexShape::Type::Capsule:
      return std::make_shared<fcl::Capsuled>(s.radius, 2.0 * s.half_length);
    case ConvexShape::Type::Hull:  // robot geometry only, not a collision-space primitive
      break;
  }
  return nullptr;
}

}  // namespace nullspace::test
