// The occupied voxels of an OctoMap tree or of a VoxelGrid as a set of OctoMap keys, with pruned
// inner nodes expanded into the finest voxels they stand for: two maps of the same resolution
// hold the same voxels iff their sets are equal.
#pragma once

#include <octomap/OcTree.h>

#include <set>
#include <tuple>

#include "nullspace/world/voxel_grid.hpp"

namespace nullspace::test {

using VoxelKey = std::tuple<int, int, int>;

inline std::set<VoxelKey> occupied_keys(const octomap::OcTree& tree) {
  std::set<VoxelKey> keys;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it) {
    if (!tree.isNodeOccupied(*it)) continue;
    const int cube = 1 << (tree.getTreeDepth() - it.getDepth());
    const octomap::OcTreeKey k = it.getIndexKey();
    for (int dx = 0; dx < cube; ++dx)
      for (int dy = 0; dy < cube; ++dy)
        for (int dz = 0; dz < cube; ++dz) keys.emplace(k[0] + dx, k[1] + dy, k[2] + dz);
  }
  return keys;
}

inline std::set<VoxelKey> occupied_keys(const VoxelGrid& g) {
  std::set<VoxelKey> keys;
  for (long i = 0; i < g.num_cells(); ++i) {
    if (!g.occupied(i)) continue;
    const Eigen::Vector3i c = g.cell(i) + g.key_min();
    keys.emplace(c.x(), c.y(), c.z());
  }
  return keys;
}

}  // namespace nullspace::test
