#include "nullspace/world/distance_field.hpp"

#include <dynamicEDT3D/dynamicEDT3D.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

namespace nullspace {

// DynamicEDT3D, its cells read in place (a row of z at a time) instead of through
// getDistance/getClosestObstacle, and the stored distance of every squared cell distance it
// can report looked up rather than computed. DynamicEDT3D has virtual functions and a
// non-virtual destructor; this class is final and owned as itself (never deleted through the
// base), which is what -Wnon-virtual-dtor guards against.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wnon-virtual-dtor"
class EuclideanTransform final : public DynamicEDT3D {
 public:
  EuclideanTransform(int reach, double resolution, double max_distance)
      : DynamicEDT3D(reach * reach), stored_(static_cast<std::size_t>(reach) * reach + 1) {
    for (int sq = 0; sq <= reach * reach; ++sq) {
      // What a cell at squared distance sq stores (−1: beyond max_distance, not stored). The
      // transform's own distance (a float) decides the cut; the value stored is the exact
      // centre distance, rounded down to a float.
      const float dist = static_cast<float>(std::sqrt(static_cast<double>(sq)));
      if (resolution * dist >= max_distance) {
        stored_[static_cast<std::size_t>(sq)] = -1.0f;
        continue;
      }
      const double exact = resolution * std::sqrt(static_cast<double>(sq));
      float f = static_cast<float>(exact);
      if (static_cast<double>(f) > exact) f = std::nextafter(f, 0.0f);  // never round up
      stored_[static_cast<std::size_t>(sq)] = f;
    }
  }
  struct Cell {
    int obst_x, obst_y, obst_z, sqdist;
  };
  /// Row (x, y): the nearest obstacle and squared distance of each cell z.
  Cell cell(int x, int y, int z) const {
    const dataCell& c = data[x][y][z];
    return {c.obstX, c.obstY, c.obstZ, c.sqdist};
  }
  /// The stored distance for a squared distance, or −1 if it is not stored (beyond max_distance).
  float stored(int sq) const {
    return sq >= 0 && sq < static_cast<int>(stored_.size()) ? stored_[static_cast<std::size_t>(sq)] : -1.0f;
  }

 private:
  std::vector<float> stored_;
};
#pragma GCC diagnostic pop

namespace {
constexpr double kSlack = 1e-9;  // m, covers rounding in the cell lookup
}

namespace {

int transform_reach(double max_distance, double resolution) {
  return static_cast<int>(std::ceil(max_distance / resolution)) + 1;
}

// A transform over the grid's cells that tracks distances up to `reach` cells.
std::unique_ptr<EuclideanTransform> make_transform(const Eigen::Vector3i& size, int reach, double resolution,
                                                   double max_distance) {
  auto edt = std::make_unique<EuclideanTransform>(reach, resolution, max_distance);
  try {
    edt->initializeEmpty(size.x(), size.y(), size.z(), true);
  } catch (...) {
    // Out of memory part way: DynamicEDT3D's destructor would free every row of its grid, the
    // ones never allocated too, and crash. Leave the rows it did allocate and report the error.
    static_cast<void>(edt.release());
    throw;
  }
  return edt;
}

}  // namespace

DistanceField::DistanceField(const VoxelGrid& grid, double max_distance, Empty)
    : resolution_(grid.resolution()),
      max_distance_(max_distance),
      size_(grid.size()),
      lower_(grid.lower_corner()),
      upper_(grid.upper_corner()),
      grid_(grid) {
  origin_ = lower_ + Eigen::Vector3d::Constant(0.5 * resolution_);
  float cap = static_cast<float>(max_distance_);
  if (static_cast<double>(cap) > max_distance_) cap = std::nextafter(cap, 0.0f);  // never round a bound up
  const auto n = static_cast<std::size_t>(grid.num_cells());
  dist_.assign(n, cap);
  closest_.assign(n, -1);
}

DistanceField::DistanceField(const VoxelGrid& grid, double max_distance)
    : DistanceField(grid, max_distance, Empty{}) {
  if (grid_.count() == 0) return;
  const std::unique_ptr<EuclideanTransform> edt =
      make_transform(size_, transform_reach(max_distance_, resolution_), resolution_, max_distance_);
  const long n = grid.num_cells();
  for (long i = 0; i < n; ++i) {
    if (!grid.occupied(i)) continue;
    const Eigen::Vector3i c = grid.cell(i);
    edt->occupyCell(c.x(), c.y(), c.z());
  }
  edt->update(true);
  for (int x = 0; x < size_.x(); ++x)
    for (int y = 0; y < size_.y(); ++y) store_cells(*edt, x, y, 0, size_.z());
}

void DistanceField::store_cells(const EuclideanTransform& edt, int x, int y, int z0, int z1) {
  float cap = static_cast<float>(max_distance_);
  if (static_cast<double>(cap) > max_distance_) cap = std::nextafter(cap, 0.0f);
  const long row = (static_cast<long>(x) * size_.y() + y) * size_.z();
  for (int z = z0; z < z1; ++z) {
    const EuclideanTransform::Cell c = edt.cell(x, y, z);
    const float d = edt.stored(c.sqdist);
    // No obstacle within the transform's reach (its invalid marker is out of the grid), or
    // one beyond max_distance: the cap.
    if (c.obst_x < 0 || c.obst_x >= size_.x() || c.obst_y < 0 || c.obst_y >= size_.y() || c.obst_z < 0 ||
        c.obst_z >= size_.z() || d < 0.0f) {
      dist_[row + z] = cap;
      closest_[row + z] = -1;
      continue;
    }
    dist_[row + z] = d;
    closest_[row + z] = static_cast<std::int32_t>(
        (static_cast<long>(c.obst_x) * size_.y() + c.obst_y) * size_.z() + c.obst_z);
  }
}

bool DistanceField::equivalent(const DistanceField& o) const {
  if (resolution_ != o.resolution_ || max_distance_ != o.max_distance_ || size_ != o.size_ ||
      lower_ != o.lower_ || grid_.count() != o.grid_.count() || dist_ != o.dist_ ||
      grid_.owners() != o.grid_.owners() || grid_.block_counts() != o.grid_.block_counts())
    return false;
  const long yz = static_cast<long>(size_.y()) * size_.z();
  auto cell = [&](long c) { return Eigen::Vector3i(c / yz, (c / size_.z()) % size_.y(), c % size_.z()); };
  for (std::size_t i = 0; i < closest_.size(); ++i) {
    const long a = closest_[i], b = o.closest_[i];
    if (a == b) continue;
    if (a < 0 || b < 0 || !grid_.occupied(a) || !grid_.occupied(b)) return false;
    const Eigen::Vector3i c = cell(static_cast<long>(i));
    if ((cell(a) - c).squaredNorm() != (cell(b) - c).squaredNorm()) return false;
  }
  return true;
}

IncrementalDistanceField::IncrementalDistanceField(const VoxelGrid& grid, double max_distance)
    : field_(grid, max_distance, DistanceField::Empty{}),
      reach_(transform_reach(max_distance, grid.resolution())) {
  const Eigen::Vector3i& size = field_.size_;
  edt_ = make_transform(size, reach_, field_.resolution_, max_distance);
  block_stamp_.assign(field_.grid_.block_counts().size(), 0);
  // Start from an empty map and occupy the grid's cells as changes.
  field_.grid_.clear();
  std::vector<long> all;
  for (long i = 0; i < grid.num_cells(); ++i)
    if (grid.occupied(i)) all.push_back(i);
  update(grid, all);
}

IncrementalDistanceField::~IncrementalDistanceField() = default;

void IncrementalDistanceField::update(const VoxelGrid& grid, const std::vector<long>& changed) {
  DistanceField& f = field_;
  refreshed_ = 0;
  if (changed.empty()) return;
  if (++stamp_ == 0) {  // wrapped: forget the old marks
    std::fill(block_stamp_.begin(), block_stamp_.end(), 0);
    stamp_ = 1;
  }
  marked_.clear();
  const Eigen::Vector3i& size = f.size_;
  const Eigen::Vector3i& blocks = f.grid_.blocks();
  constexpr int kBlock = VoxelGrid::kBlock;
  bool transform_changed = false;
  for (const long i : changed) {
    const bool now = grid.occupied(i), before = f.grid_.occupied(i);
    f.grid_.set_owner(i, grid.owner(i));
    if (now == before) continue;  // a new owner only: the distances stay
    transform_changed = true;
    const Eigen::Vector3i c = grid.cell(i);
    if (now) {
      edt_->occupyCell(c.x(), c.y(), c.z());
    } else {
      edt_->clearCell(c.x(), c.y(), c.z());
    }
    // Every block within reach of the cell may hold a cell whose clamped distance changes.
    Eigen::Vector3i lo, hi;
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::max(0, c[k] - reach_) / kBlock;
      hi[k] = std::min(size[k] - 1, c[k] + reach_) / kBlock;
    }
    for (int bx = lo.x(); bx <= hi.x(); ++bx)
      for (int by = lo.y(); by <= hi.y(); ++by)
        for (int bz = lo.z(); bz <= hi.z(); ++bz) {
          const std::int32_t b = (bx * blocks.y() + by) * blocks.z() + bz;
          if (block_stamp_[static_cast<std::size_t>(b)] == stamp_) continue;
          block_stamp_[static_cast<std::size_t>(b)] = stamp_;
          marked_.push_back(b);
        }
  }
  if (!transform_changed) return;
  edt_->update(true);
  for (const std::int32_t b : marked_) {
    const int bx = b / (blocks.y() * blocks.z()), by = (b / blocks.z()) % blocks.y(), bz = b % blocks.z();
    const int x1 = std::min(size.x(), (bx + 1) * kBlock), y1 = std::min(size.y(), (by + 1) * kBlock),
              z1 = std::min(size.z(), (bz + 1) * kBlock);
    for (int x = bx * kBlock; x < x1; ++x)
      for (int y = by * kBlock; y < y1; ++y) f.store_cells(*edt_, x, y, bz * kBlock, z1);
    refreshed_ += static_cast<long>(x1 - bx * kBlock) * (y1 - by * kBlock) * (z1 - bz * kBlock);
  }
}

Eigen::Vector3d DistanceField::clamp_to_box(const Eigen::Vector3d& p) const {
  return p.cwiseMax(lower_).cwiseMin(upper_);
}

long DistanceField::index_clamped(const Eigen::Vector3d& p) const {
  long idx = 0;
  for (int k = 0; k < 3; ++k) {
    int c = static_cast<int>(std::floor((p[k] - lower_[k]) / resolution_));
    c = std::clamp(c, 0, size_[k] - 1);
    idx = idx * size_[k] + c;
  }
  return idx;
}

double DistanceField::lower_bound(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = clamp_to_box(p);
  const double L = dist_[index_clamped(q)] - 2.0 * quantization_bound() - kSlack;
  const double out2 = (p - q).squaredNorm();
  if (out2 == 0.0) return L;
  return std::sqrt(std::max(L, 0.0) * std::max(L, 0.0) + out2);
}

double DistanceField::refined_lower_bound(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d q = clamp_to_box(p);
  const Eigen::Vector3d f = (q - origin_) / resolution_;
  int base[3];
  for (int k = 0; k < 3; ++k)
    base[k] = std::clamp(static_cast<int>(std::floor(f[k])), 0, std::max(0, size_[k] - 2));
  double best = -1e300;
  for (int dx = 0; dx < 2; ++dx) {
    const int x = std::min(base[0] + dx, size_.x() - 1);
    for (int dy = 0; dy < 2; ++dy) {
      const int y = std::min(base[1] + dy, size_.y() - 1);
      for (int dz = 0; dz < 2; ++dz) {
        const int z = std::min(base[2] + dz, size_.z() - 1);
        const Eigen::Vector3d c = origin_ + resolution_ * Eigen::Vector3d(x, y, z);
        const long i = (static_cast<long>(x) * size_.y() + y) * size_.z() + z;
        best = std::max(best, dist_[i] - (q - c).norm());
      }
    }
  }
  const double L = best - quantization_bound() - kSlack;
  const double out2 = (p - q).squaredNorm();
  if (out2 == 0.0) return L;
  return std::sqrt(std::max(L, 0.0) * std::max(L, 0.0) + out2);
}

bool DistanceField::closest_voxel(const Eigen::Vector3d& p, Eigen::Vector3d& centre, int& obstacle) const {
  const long i = index_clamped(clamp_to_box(p));
  const long c = closest_[i];
  if (c < 0) return false;
  const Eigen::Vector3d cell(static_cast<double>(c / (size_.y() * size_.z())),
                             static_cast<double>((c / size_.z()) % size_.y()),
                             static_cast<double>(c % size_.z()));
  centre = origin_ + resolution_ * cell;
  obstacle = grid_.owner(c);
  return true;
}

double DistanceField::voxel_distance(const ConvexShape& shape, double limit, int& obstacle,
                                     Eigen::Vector3d* p_shape, Eigen::Vector3d* p_voxel) const {
  return grid_.voxel_distance(shape, limit, obstacle, p_shape, p_voxel, dist_.data());
}

}  // namespace nullspace
