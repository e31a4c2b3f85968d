// The simulation's virtual depth sensor (internal to world/; includes Bullet and OctoMap
// headers). Each scan casts one ray per pixel against the obstacles of a Bullet world (the
// robot's colliders are filtered out, so the robot never becomes an obstacle), inserts the
// hits into an OctoMap with free-space clearing along every ray (so a voxel an obstacle has
// left is cleared once rays pass through it again), and updates the distance field
// (world/distance_field.hpp) of the occupied voxels. Only the part of the view inside the
// settings' bounds is kept: each voxel is updated once per scan, occupied if a ray ended on an
// obstacle in it, else free if a ray crossed it — OctoMap's insertPointCloud rule, with the
// deduplication done on a dense stamp grid instead of hash sets.
//
// What makes a scan cheap without changing its result (tests/world/depth_sensor_test.cpp
// compares against the same sensor with every shortcut off, and the field against one built
// from scratch): a ray that crosses the box of no obstacle that moved since the last scan is
// not cast again; a ray whose end did not move and whose voxels are all at the free clamp,
// none of them newly hit, is not traversed; a dense mirror of the tree's log-odds (OctoMap's
// float arithmetic) is the map a scan works on, and the tree receives the final value of each
// voxel that changed when it is read; the distance field follows the voxels whose occupancy or
// owner changed (IncrementalDistanceField), also when it is read. occupied() is always current.
#pragma once

#include <btBulletCollisionCommon.h>
#include <octomap/OcTree.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "nullspace/world/distance_field.hpp"
#include "nullspace/world/sensing.hpp"
#include "nullspace/world/voxel_grid.hpp"

namespace nullspace::detail {

class DepthSensor {
 public:
  /// max_distance (m): the distance field's range (what the proximity queries need).
  /// filter_group, filter_mask: Bullet collision filter of the rays (the obstacles' group in
  /// the mask, the robot's not). An obstacle's btCollisionObject user index is its index.
  /// shortcuts: leave out the ray casts, ray traversals and tree updates whose results cannot
  /// change anything (the map is the same either way; false is for the tests that show it).
  DepthSensor(const SensingSettings& settings, double max_distance, int num_obstacles, int filter_group,
              int filter_mask, bool shortcuts = true);
  DepthSensor(const DepthSensor&) = delete;
  DepthSensor& operator=(const DepthSensor&) = delete;

  /// Forgets everything perceived.
  void clear();
  /// One scan of the world as it is (obstacle AABBs must be current), then the field rebuild.
  void scan(const btCollisionWorld& world);

  const SensingSettings& settings() const { return settings_; }
  const octomap::OcTree& octree() const;
  /// The field of the occupied voxels in the bounds, brought up to date by an incremental
  /// update when read; null before the first scan.
  const DistanceField* field() const;
  /// The occupied voxels in the bounds, each with the obstacle last hit in it.
  const VoxelGrid& occupied() const { return occupied_; }
  /// Occupied voxels in the bounds attributed to obstacle i after the last scan.
  long voxel_count(int obstacle) const { return counts_[obstacle]; }
  int scans() const { return scans_; }
  /// Distance-field builds and updates since construction (a read after scans that changed no
  /// voxel's occupancy or owner does neither).
  long field_builds() const { return field_builds_; }
  /// Rays of the last scan that hit an obstacle.
  int hits() const { return hits_; }
  /// Rays the last scan cast (the others met no moved obstacle) and traversed for free space
  /// (the others were settled).
  int rays_cast() const { return cast_; }
  int rays_traversed() const { return traversed_; }

 private:
  struct RayTile {
    Eigen::Vector3d axis = Eigen::Vector3d::UnitX();  // sensor frame
    double half_angle = 0.0;                          // rad: every ray of the tile is within it of axis
    std::vector<int> rays;
  };
  static constexpr int kTile = 8;
  struct RayHit {
    bool hit = false;   // the ray ended on an obstacle
    long cell = -1;     // the bounds cell of the hit, −1 if outside or none
    int obstacle = -1;  // its obstacle
  };
  struct Box {
    Eigen::Vector3d lo = Eigen::Vector3d::Zero(), hi = Eigen::Vector3d::Zero();
    btTransform pose = btTransform::getIdentity();
    const btCollisionObject* object = nullptr;  // whose box (per slot of the world's object array)
  };
  void unsettle_rays_near_new_hits();
  /// The boxes swept since the last scan by the obstacles the rays can hit (the union of each
  /// moved one's old and new AABB); false when every ray must be cast (first scan, an object
  /// added, removed or reordered). Obstacles touching at a point where a ray ends can make a
  /// cast name either; a kept hit names the one it named.
  bool collect_moved_obstacles(const btCollisionWorld& world);
  bool crosses_moved_obstacle(const Eigen::Vector3d& o, const Eigen::Vector3d& delta) const;

  SensingSettings settings_;
  bool shortcuts_;
  double max_distance_;
  int filter_group_, filter_mask_;
  std::vector<Eigen::Vector3d> rays_S_;  // unit directions in the sensor frame
  mutable octomap::OcTree tree_;
  mutable bool inner_dirty_ = false;  // leaves changed since the inner nodes were updated
  // OctoMap's log-odds of every node in the bounds, mirrored (0 and known_ 0: no node yet).
  std::vector<float> logodds_;
  std::vector<std::uint8_t> known_;
  float hit_log_, miss_log_, clamp_min_log_, clamp_max_log_, occupied_log_;
  // Scan scratch: ray ends (hit or range), per-cell stamps of the current scan, the keys to update.
  std::vector<Eigen::Vector3d> ends_;
  std::vector<RayHit> ray_hits_;  // per ray, from the last scan that cast it
  std::vector<Box> aabbs_;        // per collision object of the world at the last scan
  std::vector<Box> moved_boxes_;
  // Per ray: its end at the scan that last traversed it, and whether that traversal left every
  // voxel on its way at the free clamp with none of them hit (then it can be skipped).
  std::vector<Eigen::Vector3d> previous_ends_;
  std::vector<std::uint8_t> settled_;
  std::vector<RayTile> tiles_;
  octomap::KeyRay key_ray_;
  std::uint32_t stamp_ = 0;
  std::vector<std::uint32_t> occupied_stamp_, free_stamp_;
  std::vector<octomap::OcTreeKey> occupied_keys_, free_keys_;
  VoxelGrid grid_shape_;                  // the bounds' grid (for cell indices)
  std::vector<std::uint16_t> hit_owner_;  // per grid cell: 1 + obstacle last hit there, 0 never
  VoxelGrid occupied_;                    // the tree's occupied voxels in the bounds, with owners
  // Cells whose value (tree) or occupancy or owner (field) changed since the tree or the field
  // was last brought up to date, each listed once (the flags).
  mutable std::vector<long> tree_pending_, field_pending_;
  mutable std::vector<std::uint8_t> tree_pending_flag_, field_pending_flag_;
  mutable std::unique_ptr<IncrementalDistanceField> field_;
  void sync_field() const;
  mutable long field_builds_ = 0;
  std::vector<long> counts_;
  int scans_ = 0;
  int hits_ = 0;
  int traversed_ = 0;
  int cast_ = 0;
};

}  // namespace nullspace::detail
