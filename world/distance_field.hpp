// Euclidean distance field over the occupied voxels of a VoxelGrid, computed with DynamicEDT3D
// (Lau, Sprunk, Burgard, "Efficient grid-based spatial representations for robot navigation
// in dynamic environments", Robotics and Autonomous Systems 61(10), 2013) and stored flat for
// constant-time reads.
//
// What is stored, per cell: the distance from the cell's centre to the centre of the nearest
// occupied voxel (exact, clamped at max_distance) and that voxel. What a query at a point p
// means: p lies in some cell, and p can be up to the quantization bound √3·r/2 (r: voxel edge)
// from that cell's centre; an occupied voxel's cube reaches √3·r/2 beyond its centre. Hence
//   lower_bound(p) = cell_distance(p) − √3·r  ≤  distance from p to the occupied cubes,
// and every collision decision built on lower_bound is conservative: it never reports free
// space where an occupied voxel (or the part of an obstacle inside it) is closer.
// refined_lower_bound uses the eight cell centres around p (the field is 1-Lipschitz) and is
// never below lower_bound.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "nullspace/world/voxel_grid.hpp"

namespace nullspace {

class EuclideanTransform;  // DynamicEDT3D with direct reads of its cells (distance_field.cpp)

class DistanceField {
 public:
  /// Builds the field over the grid's box. max_distance (m): distances are exact up to it and
  /// reported as max_distance beyond.
  DistanceField(const VoxelGrid& grid, double max_distance);

  double resolution() const { return resolution_; }
  double max_distance() const { return max_distance_; }
  /// √3·r/2: how far a point can be from the centre of the cell it is read in.
  double quantization_bound() const { return 0.8660254037844386 * resolution_; }
  const Eigen::Vector3i& size() const { return size_; }
  long occupied_count() const { return grid_.count(); }
  /// The occupied voxels the field was built from.
  const VoxelGrid& grid() const { return grid_; }

  /// Distance between the centre of the cell containing p (p clamped into the grid) and the
  /// centre of the nearest occupied voxel, ≤ max_distance.
  double cell_distance(const Eigen::Vector3d& p) const { return dist_[index_clamped(p)]; }
  /// Lower bound on the distance from p to the union of occupied voxel cubes (see above);
  /// may be negative near or inside them. Points outside the grid are bounded through their
  /// projection onto it (no voxel lies outside).
  double lower_bound(const Eigen::Vector3d& p) const;
  /// A tighter lower bound from the eight surrounding cell centres; >= lower_bound(p).
  double refined_lower_bound(const Eigen::Vector3d& p) const;
  /// Centre of the occupied voxel nearest to p's cell and the obstacle that occupies it;
  /// false if none is within max_distance.
  bool closest_voxel(const Eigen::Vector3d& p, Eigen::Vector3d& centre, int& obstacle) const;

  /// VoxelGrid::voxel_distance over the field's grid, jumping along rows of cells over the
  /// cells the stored distances prove free. Sets the
  /// obstacle of the closest voxel (−1 if none) and, if given, the closest points.
  double voxel_distance(const ConvexShape& shape, double limit, int& obstacle,
                        Eigen::Vector3d* p_shape = nullptr, Eigen::Vector3d* p_voxel = nullptr) const;

  /// Cell for cell the same grid, owners and distances, and a nearest voxel named wherever the
  /// other names one, at the same distance: the voxels named may differ only where several are
  /// equally near (DynamicEDT3D breaks such ties by the order in which cells were occupied).
  /// Every query gives the same result on equivalent fields, closest_voxel up to those ties.
  bool equivalent(const DistanceField& other) const;

 private:
  friend class IncrementalDistanceField;
  struct Empty {};
  /// The geometry of the grid, every cell at max_distance, no transform run.
  DistanceField(const VoxelGrid& grid, double max_distance, Empty);
  /// Stores the cells (x, y, z0 … z1−1) from a transform that is up to date.
  void store_cells(const EuclideanTransform& edt, int x, int y, int z0, int z1);
  long index_clamped(const Eigen::Vector3d& p) const;
  Eigen::Vector3d clamp_to_box(const Eigen::Vector3d& p) const;

  double resolution_;
  double max_distance_;
  Eigen::Vector3i size_;
  Eigen::Vector3d origin_;             // centre of cell (0, 0, 0)
  Eigen::Vector3d lower_, upper_;      // the box the cells cover
  VoxelGrid grid_;                     // the occupied voxels and their owners
  std::vector<float> dist_;            // m
  std::vector<std::int32_t> closest_;  // linear index of the nearest occupied cell, −1 if beyond max_distance
};

/// A DistanceField kept current as cells are occupied and freed (an online map), without a
/// transform from scratch: DynamicEDT3D's incremental update (the raise and lower waves of Lau
/// et al.) from the cells that changed, then a re-read of the stored distances only in the
/// blocks of cells within max_distance of a change (no other cell's clamped distance can
/// change). The result is equivalent to DistanceField(grid, max_distance) built from scratch,
/// cell for cell (see DistanceField::equivalent; tests/world/distance_field_test.cpp checks it
/// over moving-obstacle traces).
class IncrementalDistanceField {
 public:
  IncrementalDistanceField(const VoxelGrid& grid, double max_distance);
  ~IncrementalDistanceField();
  IncrementalDistanceField(const IncrementalDistanceField&) = delete;
  IncrementalDistanceField& operator=(const IncrementalDistanceField&) = delete;

  const DistanceField& field() const { return field_; }
  /// grid: the occupancy after the changes (same geometry as at construction); changed: the
  /// cells whose occupancy or owner changed since the last update, each listed once.
  void update(const VoxelGrid& grid, const std::vector<long>& changed);
  /// Cells re-read from the transform by the last update.
  long cells_refreshed() const { return refreshed_; }

 private:
  DistanceField field_;
  std::unique_ptr<EuclideanTransform> edt_;
  int reach_;                               // cells: the transform's range, ceil(max_distance / r) + 1
  std::vector<std::uint32_t> block_stamp_;  // per block: the update that last marked it
  std::vector<std::int32_t> marked_;        // blocks marked by this update
  std::uint32_t stamp_ = 0;
  long refreshed_ = 0;
};

}  // namespace nullspace
