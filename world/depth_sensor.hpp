// The simulation's virtual depth sensor (internal to world/; includes Bullet and OctoMap
// headers). Each scan casts one ray per pixel against the obstacles of a Bullet world (the
// robot's colliders are filtered out, so the robot never becomes an obstacle), inserts the
// hits into an OctoMap with free-space clearing along every ray (so a voxel an obstacle has
// left is cleared once rays pass through it again), and rebuilds the distance field
// (world/distance_field.hpp) of the occupied voxels. Only the part of the view inside the
// settings' bounds is kept: each voxel is updated once per scan, occupied if a ray ended on an
// obstacle in it, else free if a ray crossed it — OctoMap's insertPointCloud rule, with the
// deduplication done on a dense stamp grid instead of hash sets.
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
  DepthSensor(const SensingSettings& settings, double max_distance, int num_obstacles, int filter_group,
              int filter_mask);
  DepthSensor(const DepthSensor&) = delete;
  DepthSensor& operator=(const DepthSensor&) = delete;

  /// Forgets everything perceived.
  void clear();
  /// One scan of the world as it is (obstacle AABBs must be current), then the field rebuild.
  void scan(const btCollisionWorld& world);

  const SensingSettings& settings() const { return settings_; }
  const octomap::OcTree& octree() const { return tree_; }
  /// The field of the occupied voxels in the bounds; null before the first scan.
  const DistanceField* field() const { return field_.get(); }
  /// Occupied voxels in the bounds attributed to obstacle i after the last scan.
  long voxel_count(int obstacle) const { return counts_[obstacle]; }
  int scans() const { return scans_; }
  /// Distance fields built since construction (a scan that changes nothing builds none).
  long field_builds() const { return field_builds_; }
  /// Rays of the last scan that hit an obstacle.
  int hits() const { return hits_; }

 private:
  SensingSettings settings_;
  double max_distance_;
  int filter_group_, filter_mask_;
  std::vector<Eigen::Vector3d> rays_S_;  // unit directions in the sensor frame
  octomap::OcTree tree_;
  // Scan scratch: ray ends (hit or range), per-cell stamps of the current scan, the keys to update.
  std::vector<Eigen::Vector3d> ends_;
  octomap::KeyRay key_ray_;
  std::uint32_t stamp_ = 0;
  std::vector<std::uint32_t> occupied_stamp_, free_stamp_;
  std::vector<octomap::OcTreeKey> occupied_keys_, free_keys_;
  VoxelGrid grid_shape_;                  // the bounds' grid (for cell indices)
  std::vector<std::uint16_t> hit_owner_;  // per grid cell: 1 + obstacle last hit there, 0 never
  std::unique_ptr<DistanceField> field_;
  std::vector<std::uint16_t> field_owners_;  // the grid field_ was built from
  long field_builds_ = 0;
  std::vector<long> counts_;
  int scans_ = 0;
  int hits_ = 0;
};

}  // namespace nullspace::detail
