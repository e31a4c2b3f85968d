// The collision space: what the offline planner sees of a scene's KNOWN obstacles.
//
// - Exact mode (default): every known primitive (box, sphere, cylinder, capsule) is kept as a
//   shape for exact signed distances; voxel sources (OctoMap files, point files) are
//   rasterized and go through a distance field.
// - Octomap mode: every known obstacle is rasterized into one voxel map at the scene's
//   resolution and every query goes through its distance field (as MoveIt does with an
//   octomap); primitives lose the precision of their exact shape. The one exception is the
//   robot's root body, which cannot move (rasterized_primitives).
//
// The voxel map of every known obstacle (what `nullspace map` writes) is built on request in
// exact mode and always in octomap mode. Rasterization marks every voxel whose cube shares
// interior points with the shape; voxels outside the world bounds are dropped. Obstacles with
// a motion are placed at their pose at Options::time.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "nullspace/world/distance_field.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/shape_distance.hpp"
#include "nullspace/world/voxel_grid.hpp"

namespace octomap {
class OcTree;
}

namespace nullspace {

/// A known primitive obstacle, in the world.
struct PrimitiveObstacle {
  int obstacle = -1;  // index in the scene's obstacles
  ConvexShape shape;
};

class CollisionSpace {
 public:
  struct Options {
    CollisionMode mode = CollisionMode::Exact;
    double time = 0.0;  // s: where moving known obstacles are placed
    double max_distance =
        0.4;  // m: the distance field is exact up to this (raised by build() to what the robot needs)
    bool build_map = false;  // also rasterize the primitives in exact mode (for map())
  };

  /// The most memory the voxel grids and the distance field of one collision space may take:
  /// a larger estimate (estimated_bytes) is refused before anything is allocated.
  static constexpr double kMaxGridBytes = 2.0 * 1024 * 1024 * 1024;  // 2 GiB
  /// Bytes per grid cell. A VoxelGrid's owner array takes 2. A distance field takes its own
  /// arrays (float distance, int32 nearest cell, uint16 owner: 10) and, while it is built,
  /// DynamicEDT3D's cells (a 24-byte dataCell and a 1-byte occupancy map) and its queues.
  /// Measured: the peak resident memory of `nullspace check --collision octomap` (one grid and
  /// its field) grows by 37.3 bytes a cell from 0.8 to 15 million cells, 37.8 in
  /// tests/world/grid_memory_test.cpp; 40 for the field leaves room for the queues of maps
  /// denser in obstacles.
  static constexpr double kVoxelGridBytesPerCell = 2.0;
  static constexpr double kDistanceFieldBytesPerCell = 40.0;
  /// Estimated peak bytes of the grids (and field) that a space over `world` with `options`
  /// allocates: the cells over the bounds times the bytes per cell of each grid it needs.
  static double estimated_bytes(const SceneWorld& world, const Options& options);

  /// The known obstacles of `world`. Throws InputError (naming world.resolution) if the voxel
  /// grids over the bounds would take more than kMaxGridBytes (estimated_bytes) or more cells
  /// than a grid can index.
  CollisionSpace(const SceneWorld& world, const Options& options, const SourceMark& resolution_mark = {},
                 const std::string& file = {});
  /// The space of a scene, with its collision settings unless overridden by options.mode, and
  /// a distance-field range large enough for every collision element of the scene's robot.
  static CollisionSpace build(const Scene& scene, Options options);
  static CollisionSpace build(const Scene& scene);

  CollisionMode mode() const { return options_.mode; }
  const Options& options() const { return options_; }
  const SceneWorld& world() const { return *world_; }
  const std::string& obstacle_name(int obstacle) const { return world_->obstacles[obstacle].name; }

  /// Primitives checked exactly (exact mode); empty in octomap mode.
  const std::vector<PrimitiveObstacle>& primitives() const { return primitives_; }
  /// Octomap mode, when every known obstacle is a primitive: those primitives with their exact
  /// shapes (else empty). The collision checker measures the robot's root body against them
  /// instead of the map: the root cannot move, so its distance is no property of a motion, and
  /// the map reaches past the surfaces it is made of (a table top under a base would read as a
  /// collision). With voxel sources in the map the root goes through the map like every body.
  const std::vector<PrimitiveObstacle>& rasterized_primitives() const { return rasterized_; }
  /// Distance field of the voxel obstacles (exact mode: voxel sources; octomap mode:
  /// everything); null when there are none.
  const DistanceField* field() const { return field_.get(); }
  /// Voxels of every known obstacle; null unless octomap mode or Options::build_map.
  const VoxelGrid* map() const { return map_.get(); }
  /// The OctoMap of map() (requires map()).
  std::unique_ptr<octomap::OcTree> make_octree() const;

  /// Number of known obstacles, and of those, parts that fell outside the bounds (warnings).
  int known_count() const { return known_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

  /// Seconds spent building the distance field (0 if none).
  double field_build_seconds() const { return field_seconds_; }

 private:
  void rasterize(const Obstacle& o, int index, VoxelGrid& grid, bool warn);

  Options options_;
  std::shared_ptr<const SceneWorld> world_;
  std::vector<PrimitiveObstacle> primitives_, rasterized_;
  std::unique_ptr<VoxelGrid> map_;
  std::unique_ptr<DistanceField> field_;
  std::vector<std::string> warnings_;
  int known_ = 0;
  double field_seconds_ = 0.0;
};

}  // namespace nullspace
