// A dense voxel grid over a box, aligned with OctoMap's voxels at one resolution: cell (i,j,k)
// is the OctoMap voxel with key (i,j,k) + key_min. Each cell records which obstacle occupies
// it (the first one rasterized there), so a voxel can be named.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <vector>

#include "nullspace/world/shape_distance.hpp"

namespace octomap {
class OcTree;
}

namespace nullspace {

class VoxelGrid {
 public:
  static constexpr int kMaxCells = 1 << 30;

  /// Every OctoMap voxel of edge `resolution` that overlaps [min, max]. Throws
  /// std::length_error beyond kMaxCells cells.
  VoxelGrid(const Eigen::Vector3d& min, const Eigen::Vector3d& max, double resolution);

  double resolution() const { return resolution_; }
  const Eigen::Vector3i& size() const { return size_; }
  long num_cells() const { return static_cast<long>(size_.x()) * size_.y() * size_.z(); }
  /// OctoMap key of cell (0, 0, 0).
  const Eigen::Vector3i& key_min() const { return key_min_; }
  /// Corner of cell (0, 0, 0) and the opposite corner of the last cell: the box the grid covers.
  Eigen::Vector3d lower_corner() const;
  Eigen::Vector3d upper_corner() const;

  /// OctoMap's key of a coordinate, with OctoMap's arithmetic (floor(x / r) + 32768).
  static int coord_to_key(double x, double resolution);
  /// Centre of the voxel with that key.
  static double key_to_coord(int key, double resolution);

  Eigen::Vector3d centre(const Eigen::Vector3i& cell) const;
  /// The cell containing p; false if p is outside the grid.
  bool cell_of(const Eigen::Vector3d& p, Eigen::Vector3i& cell) const;
  long index(const Eigen::Vector3i& c) const {
    return (static_cast<long>(c.x()) * size_.y() + c.y()) * size_.z() + c.z();
  }
  Eigen::Vector3i cell(long index) const;

  bool occupied(const Eigen::Vector3i& c) const { return owner_[index(c)] != 0; }
  bool occupied(long index) const { return owner_[index] != 0; }
  /// The obstacle that occupies the cell (its index as given to the rasterizer), or −1.
  int owner(long index) const { return static_cast<int>(owner_[index]) - 1; }
  long count() const { return count_; }
  /// Per cell: 0 free, k + 1 occupied by obstacle k.
  const std::vector<std::uint16_t>& owners() const { return owner_; }

  /// Marks every voxel whose cube shares interior points with the shape (touching faces do
  /// not count). Returns the number of voxels the shape touches inside the grid.
  long add_shape(const ConvexShape& shape, int obstacle);
  /// Marks the voxel containing p; false if p is outside the grid.
  bool add_point(const Eigen::Vector3d& p, int obstacle);
  /// Marks every voxel of `other` (same resolution and alignment) that is occupied there.
  void add_grid(const VoxelGrid& other);
  /// Frees every cell.
  void clear();
  /// Sets the cell's owner: obstacle k ≥ 0 occupies it, −1 frees it (an online map's edit).
  void set_owner(long index, int obstacle);

  /// An OctoMap with every occupied cell at maximum occupancy (pruned).
  std::unique_ptr<octomap::OcTree> to_octree() const;

  /// Exact signed distance from a sphere or capsule to the union of occupied voxel cubes,
  /// looking only at voxels within `limit` of the shape: returns `limit` when none is closer.
  /// Sets the obstacle of the closest voxel (−1 if none) and, if given, the closest points; of
  /// equally near voxels the one with the lowest cell index. Its cost grows with (shape size +
  /// limit) / resolution, never with the map, and little in empty space: the blocks of kBlock³
  /// cells in reach are visited nearest first, empty ones and ones no nearer than the best voxel
  /// so far skipped whole. free_distance (optional, one per cell): a lower bound on the
  /// distance from each cell's centre to the nearest occupied voxel centre (a DistanceField's),
  /// to jump over the cells it proves free. Allocates nothing.
  /// exclude (optional, n_exclude obstacles): voxels of these obstacles do not count.
  double voxel_distance(const ConvexShape& shape, double limit, int& obstacle,
                        Eigen::Vector3d* p_shape = nullptr, Eigen::Vector3d* p_voxel = nullptr,
                        const float* free_distance = nullptr, const int* exclude = nullptr,
                        int n_exclude = 0) const;

  static constexpr int kBlock = 8;
  const Eigen::Vector3i& blocks() const { return blocks_; }
  /// Occupied cells in each block (blocks in x, y, z order).
  const std::vector<std::uint16_t>& block_counts() const { return block_count_; }
  long block_of(const Eigen::Vector3i& c) const {
    return (static_cast<long>(c.x() / kBlock) * blocks_.y() + c.y() / kBlock) * blocks_.z() + c.z() / kBlock;
  }

 private:
  void mark(long index, int obstacle);

  double resolution_;
  Eigen::Vector3i key_min_;
  Eigen::Vector3i size_;
  std::vector<std::uint16_t> owner_;  // 0: free; k + 1: obstacle k
  long count_ = 0;
  Eigen::Vector3i blocks_;
  std::vector<std::uint16_t> block_count_;
};

}  // namespace nullspace
