// RobotModel: the immutable kinematic tree of a robot, loaded from URDF.
//
// The tree is reduced to one rigid *body* per actuated joint plus the root body (index 0):
// links connected by fixed joints are merged into the body they hang from, with their
// inertia added and their frames kept as named *frames* on that body. Body i > 0 is moved
// by actuated joint i − 1, so q[i − 1] is body i's joint coordinate. Bodies are ordered
// parents first; among the bodies whose parent is already placed, URDF file order decides,
// so for every chain and for trees written root-first the order of q is the order of the
// actuated joints in the file.
#pragma once

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "nullspace/models/convex_hull.hpp"
#include "nullspace/models/spatial.hpp"

namespace nullspace {

enum class JointType { Revolute, Continuous, Prismatic };

std::string_view to_string(JointType type);

/// An actuated joint with its limits (SI units: rad or m, rad/s or m/s, N·m or N).
struct Joint {
  std::string name;
  JointType type = JointType::Revolute;
  double lower = 0.0;     // −inf for continuous joints
  double upper = 0.0;     // +inf for continuous joints
  double velocity = 0.0;  // |q̇| limit; +inf if the URDF gives 0 or none
  double effort = 0.0;    // |τ| limit; +inf if the URDF gives 0 or none
  double damping = 0.0;   // viscous damping from <dynamics>
  double friction = 0.0;  // Coulomb friction from <dynamics>
  bool bounded() const { return type != JointType::Continuous; }
};

/// One rigid body of the reduced tree.
struct Body {
  std::string name;  // the URDF link whose frame is the body frame
  int parent = -1;   // parent body, −1 for the root
  Transform X_PJ;    // body frame in the parent body frame at q = 0 (the joint origin)
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // joint axis, unit, in the body frame
  int axis_index = -1;       // 0, 1, 2 if axis is ±x, ±y, ±z; −1 for a general axis
  double axis_sign = 1.0;    // sign of that principal axis
  spatial::Inertia inertia;  // merged inertia of the body and everything fixed to it, body frame
  // Set by the model for the algorithms: X_PJ.R = P (1 + E) with P a signed permutation
  // (column c of P is R_sign[c] · e_{R_perm[c]}) and E a residual with at most four non-zero
  // entries, listed in R_residual_*. Joint frames turned by quarter turns have no residual
  // (entries within 1e-10 of 0 or ±1 are then snapped, so X_PJ.R is exact: π/2 written to
  // 11 digits counts as a quarter turn); a quarter turn plus a turn about one axis leaves a
  // residual. R_perm[0] = −1 for other rotations.
  std::array<int, 3> R_perm{-1, -1, -1};
  std::array<double, 3> R_sign{1.0, 1.0, 1.0};
  int R_residuals = 0;
  std::array<int, 4> R_residual_row{}, R_residual_col{};
  std::array<double, 4> R_residual{};
};

/// A URDF link: which body it is fixed to and where.
struct Frame {
  std::string name;
  int body = 0;
  int parent = -1;  // frame of the parent link, −1 for the root link
  Transform X_BF;   // link frame in its body's frame
};

/// Collision geometry. Cylinders from URDF become capsules with the same radius whose segment
/// (distance between the two sphere centres) is the cylinder's length: a conservative cover.
/// Meshes become their convex hull (models/convex_hull.hpp). A capsule's, a box's and a
/// hull's local frame is centred on the shape, and a capsule's axis is its local z.
struct CollisionShape {
  enum class Type { Sphere, Capsule, Box, Hull };
  Type type = Type::Sphere;
  int body = 0;                                            // body the shape is fixed to
  int frame = 0;                                           // URDF link the shape came from
  Transform X_BS;                                          // shape frame in the body frame
  double radius = 0.0;                                     // sphere, capsule
  double length = 0.0;                                     // capsule: distance between the sphere centres
  Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();  // box
  std::shared_ptr<const ConvexHull> hull;                  // hull: vertices, faces, sphere cover
  bool generated = false;  // made from the link skeleton (missing geometry, or a mesh not used)
};

std::string_view to_string(CollisionShape::Type type);

/// Radius of the smallest ball about the shape's frame origin that contains it.
double bounding_radius(const CollisionShape& shape);

/// Options for building a model.
struct ModelOptions {
  Transform X_WR;                            // pose of the URDF root link in the world
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  // in the world frame, m/s²
  double skeleton_radius = 0.04;             // radius of capsules generated for links without geometry, m
  /// Collision meshes: their convex hulls (the default), or capsules along the link skeleton as
  /// for a link without collision geometry (the behaviour before meshes were read).
  enum class Meshes { Hull, Skeleton };
  Meshes meshes = Meshes::Hull;
  /// A collision mesh whose file is not found: an error (the default), or the link skeleton with
  /// a warning.
  bool missing_meshes_as_skeleton = false;
  /// Spheres per collision hull in its conservative cover (the fast path of voxel distances; each
  /// part of a concave mesh has its own cover).
  int sphere_budget = 8;
  /// Concave collision meshes: at most this many convex hulls per mesh
  /// (models/convex_decomposition.hpp); 1: one hull per mesh, however concave.
  int convex_parts = 8;
  /// How concave a mesh may be and stay one hull, and the least gain of a split: a closed mesh
  /// whose volume is within this fraction of its hull's is one hull; a part is split only where
  /// that shrinks its hull volume by at least this fraction.
  double concavity = 0.1;
  /// package:// URIs: package name → its folder, looked at first; then each folder of
  /// package_path, then of the ROS_PACKAGE_PATH environment variable (':'-separated), holding
  /// the package as a sub-folder or being the package folder itself.
  std::map<std::string, std::string> packages;
  std::vector<std::string> package_path;
};

/// Where a URDF mesh URI points: package://NAME/rest (resolved as ModelOptions says), file://path,
/// an absolute path, or a path relative to `base_dir` (the URDF's folder). Returns "" when no
/// file is there, with the places looked at in `tried` (for the message).
std::string resolve_mesh_uri(const std::string& uri, const std::string& base_dir, const ModelOptions& options,
                             std::string* tried = nullptr);

/// The mesh URIs a viewer draws: of each link's <visual> geometry, or of its <collision> geometry
/// where it has no visual; in document order, each once (no file is read; resolve them with
/// resolve_mesh_uri). Empty for malformed XML.
std::vector<std::string> drawn_mesh_uris(const std::string& urdf_xml);

class RobotModel {
 public:
  /// Loads a URDF file. Throws ModelError (with a one-line message naming the file, the
  /// element and, where known, the line) on bad input. Warnings go to warnings(). Relative
  /// mesh paths are relative to the file's folder.
  static RobotModel from_urdf_file(const std::string& path, const ModelOptions& options = {});
  /// The same from text; relative mesh paths are relative to source_name's folder when it
  /// names a file, else to the current directory.
  static RobotModel from_urdf_string(const std::string& xml, const std::string& source_name,
                                     const ModelOptions& options = {});

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  int dof() const { return static_cast<int>(joints_.size()); }
  int num_bodies() const { return static_cast<int>(bodies_.size()); }
  const std::vector<Joint>& joints() const { return joints_; }
  const std::vector<Body>& bodies() const { return bodies_; }
  const std::vector<Frame>& frames() const { return frames_; }
  const std::vector<CollisionShape>& collision_shapes() const { return shapes_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  const Transform& root_pose() const { return X_WR_; }
  const Eigen::Vector3d& gravity() const { return gravity_; }
  double total_mass() const { return total_mass_; }

  /// Joint limits as vectors (continuous joints: ∓inf).
  const Eigen::VectorXd& lower_limits() const { return lower_; }
  const Eigen::VectorXd& upper_limits() const { return upper_; }
  const Eigen::VectorXd& velocity_limits() const { return velocity_; }
  const Eigen::VectorXd& effort_limits() const { return effort_; }

  /// Index of the frame (URDF link) with that name, or −1.
  int frame_index(std::string_view link) const;
  /// Index of the actuated joint with that name, or −1.
  int joint_index(std::string_view joint) const;
  /// The default tip: the unique leaf frame of the actuated tree farthest down its chain
  /// (the last link fixed below the last actuated joint). −1 if the robot has several
  /// actuated leaves (a tree) or no joints.
  int default_tip_frame() const;
  /// True if body a is b or one of b's ancestors.
  bool is_ancestor(int a, int b) const;
  /// Bodies whose joint moves body b: the path from b up to (excluding) the root.
  const std::vector<int>& support(int body) const { return support_[body]; }

  /// A copy with every body's mass and rotational inertia scaled by factor (for studying
  /// controllers under model error).
  RobotModel with_scaled_inertia(double factor) const;
  /// A copy with a point mass added to body `body` at c (body frame): a payload the model
  /// does not know of (docs/faults.md).
  RobotModel with_point_mass(int body, double mass, const Eigen::Vector3d& c) const;

  /// Applies a rigid transform to where the root sits in the world (used by scenes).
  RobotModel with_root_pose(const Transform& X_WR) const;

 private:
  friend class UrdfLoader;
  void finalize();

  std::string name_;
  std::string source_;
  std::vector<Joint> joints_;
  std::vector<Body> bodies_;
  std::vector<Frame> frames_;
  std::vector<CollisionShape> shapes_;
  std::vector<std::string> warnings_;
  std::vector<std::vector<int>> support_;
  std::vector<std::vector<int>> children_;
  Transform X_WR_;
  Eigen::Vector3d gravity_{0.0, 0.0, -9.81};
  double total_mass_ = 0.0;
  Eigen::VectorXd lower_, upper_, velocity_, effort_;
};

}  // namespace nullspace
