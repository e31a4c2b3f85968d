// Robot–world proximity and state validity on a CollisionSpace.
//
// The robot is its RobotModel collision shapes (spheres, capsules, boxes, mesh hulls; many per
// body). A hull's conservative sphere cover culls far pairs before its exact distance.
// Against known primitives (exact mode) distances are exact (world/shape_distance.hpp);
// against voxel obstacles they come from the distance field read at a fixed set of points per
// element, chosen at construction (a sphere: its centre; a capsule: points along its segment;
// a box: the centres of a grid of sub-boxes; a hull: its cover's spheres), each with the radius of the ball
// that covers its part of the element, minus the field's conservative bound. So a query's cost depends on the
// robot, never on the size of the map, and a voxel distance is never larger than the truth.
//
// Self-collision is checked between body pairs that are not parent and child, not listed in
// the ignore list, and not already in contact at the model's reference configuration (each
// joint at 0, or mid-range where 0 is outside its limits): those overlap by construction.
//
// Nothing here allocates after construction (the proximity output vector is reserved once);
// one checker per thread (it holds its RobotData). Copyable.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/world/collision_space.hpp"

namespace nullspace {

struct CollisionCheckerOptions {
  /// A state is valid when its clearance (every checked robot–world and self distance) is
  /// >= margin, m. The default 0 accepts contact-free grasps however close (the
  /// MotionBenchMaker goals come within 0.7 mm).
  double margin = 0.0;
  bool self_collision = true;
  bool joint_limits = true;
  /// Voxel obstacles: when the distance field's bound is inconclusive, compute the exact
  /// distance to the occupied voxel cubes near the element (what FCL does against an octree).
  /// Off: decide on the field's conservative bound alone.
  bool exact_voxels = true;
  /// Link pairs (URDF names) never checked against each other.
  std::vector<std::pair<std::string, std::string>> ignore;

  static CollisionCheckerOptions from(const CollisionSettings& settings);
};

/// Each joint at 0, or in the middle of its range where 0 is outside the limits.
Eigen::VectorXd reference_configuration(const RobotModel& model);

enum class Validity { Valid, OutsideJointLimits, WorldCollision, SelfCollision };

/// The outcome of a full check.
struct StateCheck {
  Validity status = Validity::Valid;
  double clearance = std::numeric_limits<double>::infinity();        // min of the two below, m
  double world_clearance = std::numeric_limits<double>::infinity();  // robot–known obstacles
  double self_clearance = std::numeric_limits<double>::infinity();   // checked self pairs
  /// The pair that decides `clearance` (for a collision: the offending one).
  int body = -1, shape = -1;              // robot body and collision shape
  int obstacle = -1;                      // obstacle index in the scene, −1 for a self pair
  int other_body = -1, other_shape = -1;  // self pair
  int joint = -1;                         // OutsideJointLimits: the first joint outside
  bool valid() const { return status == Validity::Valid; }
};

struct ProximityOptions {
  /// Pairs farther than this are left out, m.
  double max_distance = std::numeric_limits<double>::infinity();
  /// One pair per (body, obstacle) instead of one per body (its closest obstacle).
  bool per_obstacle = false;
  bool self = true;  // also the checked self pairs (one per body pair)
};

class CollisionChecker {
 public:
  CollisionChecker(const RobotModel& model, const CollisionSpace& space,
                   const CollisionCheckerOptions& options = {});
  /// With the scene's collision settings (margin, self_collision, ignore).
  static CollisionChecker for_scene(const Scene& scene, const CollisionSpace& space);
  CollisionChecker(const CollisionChecker& other);
  CollisionChecker& operator=(const CollisionChecker& other);
  CollisionChecker(CollisionChecker&& other) noexcept;
  CollisionChecker& operator=(CollisionChecker&& other) noexcept;
  ~CollisionChecker() = default;

  const RobotModel& model() const { return *model_; }
  const CollisionSpace& space() const { return *space_; }
  const CollisionCheckerOptions& options() const { return options_; }
  double margin() const { return options_.margin; }
  /// Body pairs checked for self-collision (a < b).
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }

  // --- Hot path: q has dim dof; forward kinematics into the checker's own RobotData. ---
  /// Joints within limits, and clearance >= margin. Stops at the first violation.
  bool is_valid(const Eigen::Ref<const Eigen::VectorXd>& q);
  /// The smallest signed distance over the checked pairs (robot–world and self), as a lower
  /// bound (exact for primitives): exact below `cap`; some value >= cap when the clearance is
  /// at least cap (far pairs are skipped). Joint limits are not looked at.
  double clearance(const Eigen::Ref<const Eigen::VectorXd>& q,
                   double cap = std::numeric_limits<double>::infinity());
  /// Everything: status, clearances and the deciding pair.
  StateCheck check(const Eigen::Ref<const Eigen::VectorXd>& q);

  /// The state at q, for the functions below (forward kinematics into the checker's RobotData).
  void set_configuration(const Eigen::Ref<const Eigen::VectorXd>& q);

  // --- On a state the caller has already computed (forward_kinematics on `data`). ---
  void set_state(const RobotData& data);
  double world_clearance(double cap = std::numeric_limits<double>::infinity());
  double self_clearance(double cap = std::numeric_limits<double>::infinity());
  /// The signed distance between two robot bodies' collision shapes at the current state, whether
  /// or not the pair is checked: exact below `cap`, some value >= cap otherwise; +inf when
  /// either body has no collision shape.
  double body_distance(int a, int b, double cap = std::numeric_limits<double>::infinity());
  /// Proximity pairs of the current state (after set_state or one of the q functions):
  /// for each robot body its closest obstacle (or each obstacle), and the checked self pairs.
  /// `out` is cleared and filled; it allocates only the first time.
  void proximity(const ProximityOptions& options, std::vector<ProximityPair>& out);
  void proximity(const RobotData& data, const ProximityOptions& options, std::vector<ProximityPair>& out);

  /// "link 'panda_hand' is in collision with obstacle 'Object3' (signed distance -3.6 mm)" and
  /// the like, for messages (allocates).
  std::string describe(const StateCheck& check) const;
  /// The URDF link a collision shape came from.
  const std::string& link_name(int shape) const;

 private:
  struct Element {
    int shape = -1;
    int body = 0;
    ConvexShape local;   // in the body frame
    double bound = 0.0;  // bounding radius about the shape's centre
    int first_sample = 0, num_samples = 0;
    double sample_radius = 0.0;  // each sample's ball covers its part of the element (−1: per sample)
  };
  struct BodyBound {
    int first = 0, count = 0;  // elements
    Eigen::Vector3d centre_B = Eigen::Vector3d::Zero();
    double radius = 0.0;
    Eigen::Vector3d centre_W = Eigen::Vector3d::Zero();
  };
  struct Pair {  // the running best of a query
    double d = std::numeric_limits<double>::infinity();
    int a = -1, b = -1;  // elements (b: other robot element) ...
    int obstacle = -1;   // ... or obstacle
  };

  // A known primitive in the form of cheap conservative distance bounds (no square root):
  // it culls the pairs that are certainly farther than the running best, before the exact test.
  struct PrimitiveCull {
    ConvexShape::Type type = ConvexShape::Type::Sphere;
    Eigen::Matrix3d R_SW = Eigen::Matrix3d::Identity();  // world to shape frame
    Eigen::Vector3d p_W = Eigen::Vector3d::Zero();       // shape origin
    Eigen::Vector3d half_extents = Eigen::Vector3d::Zero();
    double radius = 0.0, half_length = 0.0;
  };

  // What a body is measured against. The root body never moves: in octomap mode, where the map
  // holds only the primitives it was made of (CollisionSpace::rasterized_primitives), it is
  // measured against those exactly and not through the map's voxels, whose reach would put a base
  // resting on a table in collision. Every other body, and the root otherwise: the known
  // primitives and the voxel field.
  struct WorldLists {
    const std::vector<PrimitiveObstacle>* lists[2];
    int count;
    bool field;
  };
  WorldLists world_lists(int body) const;

  void forward(const Eigen::Ref<const Eigen::VectorXd>& q);
  void update_bodies();
  const ConvexShape& world_shape(int element);
  // World centres of a body's elements (indexed from the body's first element), for culling.
  const Eigen::Vector3d* body_centres(int body);
  // True when the signed distance from x to the primitive is certainly >= t (a lower bound
  // from a few products and no square root; false means only "not certain").
  static bool beyond(const PrimitiveCull& c, const Eigen::Vector3d& x, double t);
  int violated_joint(const Eigen::Ref<const Eigen::VectorXd>& q) const;
  // True when a hull element's sphere cover is certainly at least t from the obstacle.
  bool hull_beyond(int element, const ConvexShape& obstacle, double t) const;
  // Robot–world, the best pair below `cap` (exact or lower bound); stop early once below `stop`.
  void world_query(double cap, double stop, Pair& best);
  void self_query(double cap, double stop, Pair& best);
  // Distance of an element to the voxel obstacles: a lower bound from the field, made exact
  // (to the voxel cubes) when it falls below `threshold` (searched up to refine_reach_).
  struct VoxelHit {
    double d = std::numeric_limits<double>::infinity();
    int obstacle = -1;
    Eigen::Vector3d p_robot = Eigen::Vector3d::Zero(), p_voxel = Eigen::Vector3d::Zero();
    bool points = false;  // p_robot, p_voxel set
  };
  void element_voxels(int element, double threshold, bool want_points, VoxelHit& hit);
  void fill_check(const Pair& world, const Pair& self, StateCheck& out) const;

  const RobotModel* model_;
  const CollisionSpace* space_;
  CollisionCheckerOptions options_;
  RobotData data_;
  const RobotData* state_ = nullptr;  // the RobotData of the current state
  std::vector<Element> elements_;
  std::vector<Eigen::Vector3d> samples_B_;  // DF sample points, body frames
  std::vector<double> sample_radii_;        // the radius of each sample's ball
  std::vector<BodyBound> bodies_;
  std::vector<std::pair<int, int>> self_pairs_;
  std::vector<ConvexShape> world_;  // element shapes in the world, valid when stamp matches
  std::vector<unsigned> world_stamp_;
  std::vector<PrimitiveCull> cull_;         // one per space_->primitives()
  std::vector<Eigen::Vector3d> centres_B_;  // element centres in their body frames, and ...
  std::vector<double> bounds_;              // ... their bounding radii (compact copies)
  std::vector<Eigen::Vector3d> centres_W_;  // element centres, valid when the body's stamp matches
  std::vector<unsigned> centres_stamp_;     // per body
  unsigned stamp_ = 1;
  double refine_reach_ = 0.0;  // m: how far exact voxel distances are searched
  Pair root_world_;            // the root body against the static world (it never moves)
  bool root_cached_ = false;
};

}  // namespace nullspace
