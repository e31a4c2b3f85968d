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
#include <vector>

#include "nullspace/world/voxel_grid.hpp"

namespace nullspace {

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
  long occupied_count() const { return occupied_; }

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

  /// Exact signed distance from a sphere or capsule to the union of occupied voxel cubes,
  /// looking only at voxels within `limit` of the shape: returns `limit` when none is closer.
  /// Its cost grows with (shape size + limit) / resolution, never with the map. Sets the
  /// obstacle of the closest voxel (−1 if none) and, if given, the closest points.
  double voxel_distance(const ConvexShape& shape, double limit, int& obstacle,
                        Eigen::Vector3d* p_shape = nullptr, Eigen::Vector3d* p_voxel = nullptr) const;

 private:
  long index_clamped(const Eigen::Vector3d& p) const;
  Eigen::Vector3d clamp_to_box(const Eigen::Vector3d& p) const;

  double resolution_;
  double max_distance_;
  Eigen::Vector3i size_;
  Eigen::Vector3d origin_;         // centre of cell (0, 0, 0)
  Eigen::Vector3d lower_, upper_;  // the box the cells cover
  long occupied_ = 0;
  std::vector<float> dist_;            // m
  std::vector<std::int32_t> closest_;  // linear index of the nearest occupied cell, −1 if beyond max_distance
  std::vector<std::uint16_t> owners_;  // per cell: 0 free, k + 1 occupied by obstacle k
};

}  // namespace nullspace
