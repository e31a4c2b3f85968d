// Random obstacle primitives for the world tests (distance field, voxel map).
#pragma once

#include <Eigen/Core>
#include <random>

#include "nullspace/world/shape_distance.hpp"
#include "test_util.hpp"

namespace nullspace::test {

/// A primitive of the given type, randomly posed within 0.1 m of the origin, 1–20 cm in size.
inline ConvexShape random_primitive(ConvexShape::Type type, std::mt19937& rng) {
  const Eigen::Matrix3d R = random_rotation(rng);  // drawn first: the order of the draws is fixed
  const Transform X(
      R, Eigen::Vector3d(uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1)));
  using T = ConvexShape::Type;
  switch (type) {
    case T::Sphere:
      return ConvexShape::sphere(X.p, uniform(rng, 0.03, 0.2));
    case T::Capsule:
      return ConvexShape::capsule(X, uniform(rng, 0.02, 0.1), uniform(rng, 0.0, 0.2));
    case T::Box:
      return ConvexShape::box(
          X, Eigen::Vector3d(uniform(rng, 0.01, 0.2), uniform(rng, 0.01, 0.2), uniform(rng, 0.01, 0.2)));
    case T::Cylinder:
      return ConvexShape::cylinder(X, uniform(rng, 0.02, 0.15), uniform(rng, 0.01, 0.2));
    case T::Hull:  // robot geometry only, not an obstacle shape
      break;
  }
  return {};
}

}  // namespace nullspace::test
