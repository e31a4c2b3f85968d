// Signed distances between convex primitives: spheres, capsules, boxes and cylinders, in any
// pose. These are the exact robot–obstacle distances of the default collision mode: a robot
// element (sphere, capsule, box) against a known primitive obstacle (box, sphere, cylinder,
// capsule).
//
// Separated shapes: `distance` is the Euclidean distance and p_A, p_B are closest points.
// Touching or penetrating shapes: `distance` <= 0. Its magnitude is the penetration depth for
// every pair with a sphere, and for box–box (separating axes over the 15 candidate axes);
// for a capsule it is the depth of the deepest point of its segment plus its radius (at most
// the true depth); for box–cylinder and cylinder–cylinder it is the smallest overlap over a
// set of candidate axes (at least the true depth). A convex hull (a mesh's, world/convex_hull)
// against a sphere: exact, inside too; against a capsule whose segment is outside the hull:
// exact; otherwise, overlapping, the smallest overlap along the hull's face normals and the
// other shape's axes (at least the true depth). The sign is exact in every case.
#pragma once

#include <Eigen/Core>

#include "nullspace/models/convex_hull.hpp"
#include "nullspace/models/spatial.hpp"

namespace nullspace {

/// A convex shape in the world. Capsules and cylinders have their axis along the local z axis
/// of X_WS and are centred on its origin; a box is centred on it; a hull's vertices and faces
/// are in the X_WS frame (the ConvexHull is not owned: it lives in the RobotModel).
struct ConvexShape {
  enum class Type { Sphere, Capsule, Box, Cylinder, Hull };
  Type type = Type::Sphere;
  Transform X_WS;
  double radius = 0.0;  // sphere, capsule, cylinder
  double half_length =
      0.0;  // capsule: half the distance between the sphere centres; cylinder: half its height
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // box
  const ConvexHull* hull = nullptr;                        // hull

  static ConvexShape sphere(const Eigen::Vector3d& c, double r);
  static ConvexShape capsule(const Transform& X, double r, double half_length);
  static ConvexShape box(const Transform& X, const Eigen::Vector3d& half_extents);
  static ConvexShape cylinder(const Transform& X, double r, double half_length);
  static ConvexShape convex_hull(const Transform& X, const ConvexHull* hull);

  /// Radius of the smallest sphere about X_WS.p that contains the shape.
  double bounding_radius() const;
  /// Support point: the point of the shape farthest along direction u (any length).
  Eigen::Vector3d support(const Eigen::Vector3d& u) const;
};

struct ShapeDistance {
  double distance = 0.0;                              // signed, m (see the file comment)
  Eigen::Vector3d p_A = Eigen::Vector3d::Zero();      // on A, world
  Eigen::Vector3d p_B = Eigen::Vector3d::Zero();      // on B, world
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // unit, from B toward A: p_A − p_B = distance·normal
};

/// Signed distance between two shapes (any pair of types).
ShapeDistance shape_distance(const ConvexShape& A, const ConvexShape& B);

/// Signed distance from a point to a shape (negative inside), with the closest point on the
/// shape's surface and the outward unit normal there (p − closest = distance·normal).
double point_shape_distance(const ConvexShape& S, const Eigen::Vector3d& p,
                            Eigen::Vector3d* closest = nullptr, Eigen::Vector3d* normal = nullptr);

/// The lower-level pieces, exposed for testing and for the voxelizer.
namespace geometry {

/// Signed distance from p to the box [−h, h] (its own frame), closest surface point, outward normal.
double point_box(const Eigen::Vector3d& p, const Eigen::Vector3d& h, Eigen::Vector3d* closest = nullptr,
                 Eigen::Vector3d* normal = nullptr);
/// Signed distance from p to the cylinder of radius r and half-height hz about the z axis (its own frame).
double point_cylinder(const Eigen::Vector3d& p, double r, double hz, Eigen::Vector3d* closest = nullptr,
                      Eigen::Vector3d* normal = nullptr);
/// Closest points of segments [p1, q1] and [p2, q2]: parameters s, t in [0, 1]; returns the squared distance.
double segment_segment(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                       const Eigen::Vector3d& q2, double& s, double& t);
/// min over t in [0, 1] of the box's signed distance at a + t (b − a) (box frame), exactly;
/// returns that minimum and sets t.
double segment_box(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& h, double& t);
/// The same for a cylinder (convex one-dimensional minimization, to about 1e-10 m).
double segment_cylinder(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double r, double hz, double& t);

/// Gilbert–Johnson–Keerthi distance between two convex shapes given by support points
/// (Gilbert, Johnson, Keerthi, IEEE J. Robotics and Automation 4(2), 1988). Returns false if
/// they intersect; else the distance and closest points.
bool gjk_distance(const ConvexShape& A, const ConvexShape& B, double& distance, Eigen::Vector3d& p_A,
                  Eigen::Vector3d& p_B);

}  // namespace geometry
}  // namespace nullspace
