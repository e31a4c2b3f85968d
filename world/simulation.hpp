// The simulated world: the robot as a Bullet btMultiBody (double precision) among its
// obstacles, stepped at a fixed period, with ground-truth contacts and clearances and a
// proximity sensor for the online controller: exact, or a depth sensor's online OctoMap
// (world/sensing.hpp). The referee of every result the project reports.
//
// Bullet stays behind this interface (pimpl): users see Eigen and models/ types only.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/world/obstacle.hpp"
#include "nullspace/world/sensing.hpp"

namespace octomap {
class OcTree;
}

namespace nullspace {

class DistanceField;
class VoxelGrid;

enum class CommandMode {
  Torque,    ///< joint torques, added to the simulated dynamics as given
  Velocity,  ///< joint velocities, held by the drives' inner loop (see docs/simulation.md)
};

struct SimulationOptions {
  double dt = 1e-3;  // s, fixed step (1 kHz)
  CommandMode mode = CommandMode::Velocity;
  bool joint_limits = true;  // btMultiBodyJointLimitConstraint on bounded joints
  bool gravity = true;       // the model's gravity
  /// m: the exact sensor reports pairs closer than this; link–obstacle distances are exact
  /// below it (lower bounds beyond), the overall minimum always exact.
  double influence_distance = 0.3;
  double voxel_size = 0.02;  // m: edge of the boxes that stand for the points of a point file
  int solver_iterations = 10;
  /// What sense() reports: exact (default) or a depth sensor's perception (octomap).
  SensingSettings sensing;
  /// Robot self-contacts are looked for between the body pairs the collision checker checks
  /// (world/collision_checker.hpp): not parent and child, not in contact at the reference
  /// configuration, and not among these link pairs (a scene's collision.ignore and robot.srdf).
  bool self_collision = true;
  std::vector<std::pair<std::string, std::string>> self_ignore;
};

/// One robot contact.
struct Contact {
  int body = -1;                                    // robot body
  int obstacle = -1;                                // obstacle index, −1 for a self-contact
  int other_body = -1;                              // self-contact: the other body
  double depth = 0.0;                               // penetration, m (≥ 0)
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // on the robot, world frame
};

/// Ground truth after a step.
struct GroundTruth {
  std::vector<Contact> contacts;  // robot–obstacle and robot–robot (non-adjacent bodies)
  /// Per (body, obstacle): the true signed distance where below the influence distance, else a
  /// lower bound at or beyond it (bounding spheres, sphere covers, or a bound carried from the
  /// last step). Row-major: body * num_obstacles + obstacle.
  std::vector<double> distance;
  double min_distance = 1e9;  // over all bodies and obstacles, m: always exact
  int min_body = -1;
  int min_obstacle = -1;
  Eigen::Vector3d min_point_robot = Eigen::Vector3d::Zero();     // that distance's witness points,
  Eigen::Vector3d min_point_obstacle = Eigen::Vector3d::Zero();  // world (zero without an obstacle)
};

class Simulation {
 public:
  /// Every obstacle, known or not, becomes a Bullet collider: primitives as themselves, OctoMap
  /// and point obstacles as their occupied voxels, merged along x into larger boxes. Moving
  /// obstacles are kinematic bodies that follow their waypoints exactly.
  Simulation(const RobotModel& model, std::vector<Obstacle> obstacles, const SimulationOptions& options = {});
  ~Simulation();
  Simulation(const Simulation&) = delete;
  Simulation& operator=(const Simulation&) = delete;

  const RobotModel& model() const;
  const std::vector<Obstacle>& obstacles() const;
  const SimulationOptions& options() const;

  /// Puts the robot at q, qd and the clock at t (obstacles follow), then updates the ground truth.
  void reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, double t = 0.0);
  /// The command for the following steps (torques or velocities, by options().mode; dim dof).
  void set_command(const Eigen::VectorXd& command);
  /// Advances by one dt, then updates the ground truth.
  void step();

  double time() const;
  const RobotState& state() const;
  const GroundTruth& ground_truth() const;
  /// World pose of obstacle i now.
  Transform obstacle_pose(int i) const;

  /// Proximity pairs for the online controller, closer than options().influence_distance.
  /// Exact sensing: one pair per (body, obstacle), from Bullet's closest points (it sees
  /// unknown and moving obstacles, and a moving obstacle's velocity, v_obstacle). Octomap sensing: one pair
  /// per (body, obstacle) too, to the closest occupied voxel of the perceived map that the sensor saw
  /// that obstacle's surface in (its shape: the body's collision shape that is closest); none for the
  /// root body, which cannot move (the floor under a base would read up to √3·v closer than it is).
  /// Allocation-free when out has capacity (max_pairs()). A pair that does not fit is dropped and counted
  /// (dropped_pairs).
  void sense(std::vector<ProximityPair>& out) const;
  /// The most pairs sense() can give: bodies × obstacles (one per body and obstacle, both modes).
  int max_pairs() const;
  /// Pairs sense() dropped since construction because `out` was full (0 when it had max_pairs()).
  long dropped_pairs() const;

  /// Octomap sensing: scans so far since the last reset (0 in exact mode). A scan happens at
  /// reset and then every 1/rate_hz of simulated time, at the end of the step that reaches it.
  int sensor_scans() const;
  /// Octomap sensing: the perceived OctoMap (null in exact mode).
  const octomap::OcTree* perceived_octree() const;
  /// Octomap sensing: occupied voxels of the perceived map inside the sensing bounds that are
  /// attributed to obstacle i (0 in exact mode).
  long perceived_voxels(int obstacle) const;
  /// Octomap sensing: the occupied voxels of the perceived map inside the sensing bounds, each
  /// owned by the obstacle last hit in it, and their distance field (kept current by
  /// incremental updates); null in exact mode and, for the field, before the first scan.
  const VoxelGrid* perceived_grid() const;
  const DistanceField* perceived_field() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace nullspace
