#include "nullspace/world/voxel_grid.hpp"

#include <octomap/OcTree.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace nullspace {
namespace {

constexpr int kKeyCentre = 32768;  // OctoMap's tree_max_val at depth 16

// Whether a shape and the axis-aligned cube (centre c, half edge h) share interior points;
// eps (m) keeps faces that only touch from counting.
bool interiors_overlap(const ConvexShape& s, const Eigen::Vector3d& c, double h, double eps) {
  switch (s.type) {
    case ConvexShape::Type::Sphere:
      return geometry::point_box(s.X_WS.p - c, Eigen::Vector3d::Constant(h)) < s.radius - eps;
    case ConvexShape::Type::Capsule: {
      const Eigen::Vector3d z = s.X_WS.R.col(2) * s.half_length;
      double t = 0.0;
      return geometry::segment_box(s.X_WS.p - z - c, s.X_WS.p + z - c, Eigen::Vector3d::Constant(h), t) <
             s.radius - eps;
    }
    case ConvexShape::Type::Box: {
      // Separating axes: the cube's axes, the box's axes, and their cross products.
      const Eigen::Matrix3d& R = s.X_WS.R;
      const Eigen::Vector3d d = s.X_WS.p - c;
      auto separated = [&](const Eigen::Vector3d& u) {
        const double n = u.norm();
        if (n < 1e-9) return false;
        const Eigen::Vector3d v = u / n;
        double ra = 0.0;
        for (int i = 0; i < 3; ++i) ra += s.half_extents[i] * std::abs(v.dot(R.col(i)));
        const double rc = h * v.cwiseAbs().sum();
        return std::abs(v.dot(d)) >= ra + rc - eps;
      };
      for (int i = 0; i < 3; ++i) {
        if (separated(Eigen::Vector3d::Unit(i)) || separated(R.col(i))) return false;
      }
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          if (separated(Eigen::Vector3d::Unit(i).cross(R.col(j)))) return false;
        }
      }
      return true;
    }
    case ConvexShape::Type::Cylinder:
    case ConvexShape::Type::Hull:
      return shape_distance(
                 s, ConvexShape::box(Transform(Eigen::Matrix3d::Identity(), c), Eigen::Vector3d::Constant(h)))
                 .distance < -eps;
  }
  return false;
}

}  // namespace

int VoxelGrid::coord_to_key(double x, double resolution) {
  return static_cast<int>(std::floor((1.0 / resolution) * x)) + kKeyCentre;
}

double VoxelGrid::key_to_coord(int key, double resolution) {
  return (static_cast<double>(key - kKeyCentre) + 0.5) * resolution;
}

VoxelGrid::VoxelGrid(const Eigen::Vector3d& min, const Eigen::Vector3d& max, double resolution)
    : resolution_(resolution) {
  long cells = 1;
  for (int k = 0; k < 3; ++k) {
    key_min_[k] = coord_to_key(min[k], resolution);
    size_[k] = coord_to_key(max[k], resolution) - key_min_[k] + 1;
    cells *= size_[k];
  }
  if (cells > kMaxCells || cells <= 0) {
    throw std::length_error("voxel grid of " + std::to_string(cells) + " cells is too large");
  }
  owner_.assign(static_cast<std::size_t>(cells), 0);
  for (int k = 0; k < 3; ++k) blocks_[k] = (size_[k] + kBlock - 1) / kBlock;
  block_count_.assign(static_cast<std::size_t>(blocks_.x()) * blocks_.y() * blocks_.z(), 0);
}

Eigen::Vector3d VoxelGrid::lower_corner() const {
  return Eigen::Vector3d(key_to_coord(key_min_.x(), resolution_), key_to_coord(key_min_.y(), resolution_),
                         key_to_coord(key_min_.z(), resolution_)) -
         Eigen::Vector3d::Constant(0.5 * resolution_);
}

Eigen::Vector3d VoxelGrid::upper_corner() const {
  return lower_corner() + resolution_ * size_.cast<double>();
}

Eigen::Vector3d VoxelGrid::centre(const Eigen::Vector3i& c) const {
  return {key_to_coord(c.x() + key_min_.x(), resolution_), key_to_coord(c.y() + key_min_.y(), resolution_),
          key_to_coord(c.z() + key_min_.z(), resolution_)};
}

bool VoxelGrid::cell_of(const Eigen::Vector3d& p, Eigen::Vector3i& c) const {
  for (int k = 0; k < 3; ++k) {
    c[k] = coord_to_key(p[k], resolution_) - key_min_[k];
    if (c[k] < 0 || c[k] >= size_[k]) return false;
  }
  return true;
}

Eigen::Vector3i VoxelGrid::cell(long i) const {
  const int z = static_cast<int>(i % size_.z());
  i /= size_.z();
  const int y = static_cast<int>(i % size_.y());
  return {static_cast<int>(i / size_.y()), y, z};
}

void VoxelGrid::mark(long i, int obstacle) {
  if (owner_[i] == 0) {
    owner_[i] = static_cast<std::uint16_t>(obstacle + 1);
    ++count_;
    ++block_count_[static_cast<std::size_t>(block_of(cell(i)))];
  }
}

void VoxelGrid::clear() {
  std::fill(owner_.begin(), owner_.end(), 0);
  std::fill(block_count_.begin(), block_count_.end(), 0);
  count_ = 0;
}

void VoxelGrid::set_owner(long i, int obstacle) {
  const std::uint16_t value = static_cast<std::uint16_t>(obstacle + 1);
  const int delta = (value != 0) - (owner_[i] != 0);
  count_ += delta;
  if (delta != 0) block_count_[static_cast<std::size_t>(block_of(cell(i)))] += delta;
  owner_[i] = value;
}

double VoxelGrid::voxel_distance(const ConvexShape& shape, double limit, int& obstacle,
                                 Eigen::Vector3d* p_shape, Eigen::Vector3d* p_voxel,
                                 const float* free_distance, const int* exclude, int n_exclude) const {
  const Eigen::Vector3d lower_ = lower_corner();
  const Eigen::Vector3d origin_ = lower_ + Eigen::Vector3d::Constant(0.5 * resolution_);
  obstacle = -1;
  Eigen::Vector3d a = shape.X_WS.p, b = shape.X_WS.p;
  if (shape.type == ConvexShape::Type::Capsule) {
    const Eigen::Vector3d z = shape.X_WS.R.col(2) * shape.half_length;
    a -= z;
    b += z;
  }
  const double reach = shape.radius + std::max(limit, 0.0);
  int lo[3], hi[3];
  for (int k = 0; k < 3; ++k) {
    lo[k] =
        std::max(0, static_cast<int>(std::floor((std::min(a[k], b[k]) - reach - lower_[k]) / resolution_)));
    hi[k] = std::min(size_[k] - 1,
                     static_cast<int>(std::floor((std::max(a[k], b[k]) + reach - lower_[k]) / resolution_)));
    if (lo[k] > hi[k]) return limit;
  }
  const Eigen::Vector3d h = Eigen::Vector3d::Constant(0.5 * resolution_);
  const double inv_res = 1.0 / resolution_;
  double best = limit;
  double best_t = 0.0;
  long best_cell = -1;
  // The occupied blocks in the box, nearest first by the distance from the shape to the
  // block's box (a lower bound for every voxel in it); a block no nearer than the best voxel
  // found so far cannot hold a better one. A fixed buffer: no allocation (the control tick).
  constexpr int kMaxSorted = 256;
  std::array<std::pair<double, long>, kMaxSorted> order;
  int n_order = 0;
  const Eigen::Vector3d hb = Eigen::Vector3d::Constant(0.5 * kBlock * resolution_);
  auto block_bound = [&](int bx, int by, int bz) {
    const Eigen::Vector3d c = lower_ + resolution_ * kBlock * Eigen::Vector3d(bx + 0.5, by + 0.5, bz + 0.5);
    double t = 0.0;
    return (shape.type == ConvexShape::Type::Capsule ? geometry::segment_box(a - c, b - c, hb, t)
                                                     : geometry::point_box(a - c, hb)) -
           shape.radius - 1e-9;
  };
  auto scan_block = [&](long block) {
    const int bx = static_cast<int>(block / (static_cast<long>(blocks_.y()) * blocks_.z()));
    const int by = static_cast<int>((block / blocks_.z()) % blocks_.y());
    const int bz = static_cast<int>(block % blocks_.z());
    const int x0 = std::max(lo[0], bx * kBlock), x1 = std::min(hi[0], bx * kBlock + kBlock - 1);
    const int y0 = std::max(lo[1], by * kBlock), y1 = std::min(hi[1], by * kBlock + kBlock - 1);
    const int z0 = std::max(lo[2], bz * kBlock), z1 = std::min(hi[2], bz * kBlock + kBlock - 1);
    for (int x = x0; x <= x1; ++x) {
      for (int y = y0; y <= y1; ++y) {
        const long row = (static_cast<long>(x) * size_.y() + y) * size_.z();
        for (int z = z0; z <= z1;) {
          const long i = row + z;
          if (owner_[static_cast<std::size_t>(i)] == 0) {
            // No occupied voxel centre is nearer to this cell's centre than free_distance: the
            // next floor(free_distance / r) − 1 cells along the row are free.
            z += free_distance == nullptr ? 1 : std::max(1, static_cast<int>(free_distance[i] * inv_res));
            continue;
          }
          if (n_exclude > 0) {
            const int owner = static_cast<int>(owner_[static_cast<std::size_t>(i)]) - 1;
            if (std::find(exclude, exclude + n_exclude, owner) != exclude + n_exclude) {
              ++z;
              continue;
            }
          }
          const Eigen::Vector3d c = origin_ + resolution_ * Eigen::Vector3d(x, y, z);
          double t = 0.0;
          const double d =
              (shape.type == ConvexShape::Type::Capsule ? geometry::segment_box(a - c, b - c, h, t)
                                                        : geometry::point_box(a - c, h)) -
              shape.radius;
          if (d < best || (d == best && best_cell >= 0 && i < best_cell)) {
            best = d;
            best_t = t;
            best_cell = i;
          }
          ++z;
        }
      }
    }
  };
  for (int bx = lo[0] / kBlock; bx <= hi[0] / kBlock; ++bx) {
    for (int by = lo[1] / kBlock; by <= hi[1] / kBlock; ++by) {
      for (int bz = lo[2] / kBlock; bz <= hi[2] / kBlock; ++bz) {
        const long block = (static_cast<long>(bx) * blocks_.y() + by) * blocks_.z() + bz;
        if (block_count_[static_cast<std::size_t>(block)] == 0) continue;
        const double bound = block_bound(bx, by, bz);
        if (bound > best) continue;
        if (n_order < kMaxSorted) {
          order[static_cast<std::size_t>(n_order++)] = {bound, block};
        } else if (bound <= best) {
          scan_block(block);  // beyond the buffer: in grid order, still pruned
        }
      }
    }
  }
  std::sort(order.begin(), order.begin() + n_order);
  for (int k = 0; k < n_order; ++k) {
    if (order[static_cast<std::size_t>(k)].first > best) break;
    scan_block(order[static_cast<std::size_t>(k)].second);
  }
  if (best_cell >= 0) {
    obstacle = static_cast<int>(owner_[static_cast<std::size_t>(best_cell)]) - 1;
    if (p_shape || p_voxel) {
      const Eigen::Vector3i cell(static_cast<int>(best_cell / (size_.y() * size_.z())),
                                 static_cast<int>((best_cell / size_.z()) % size_.y()),
                                 static_cast<int>(best_cell % size_.z()));
      const Eigen::Vector3d c = origin_ + resolution_ * cell.cast<double>();
      const Eigen::Vector3d s = a + best_t * (b - a);
      Eigen::Vector3d q, n;
      geometry::point_box(s - c, h, &q, &n);
      if (p_voxel) *p_voxel = c + q;
      if (p_shape) *p_shape = s - shape.radius * n;
    }
  }
  return best;
}

long VoxelGrid::add_shape(const ConvexShape& shape, int obstacle) {
  Eigen::Vector3i lo, hi;
  for (int k = 0; k < 3; ++k) {
    const double smin = shape.support(-Eigen::Vector3d::Unit(k))[k];
    const double smax = shape.support(Eigen::Vector3d::Unit(k))[k];
    lo[k] = std::max(0, coord_to_key(smin, resolution_) - key_min_[k]);
    hi[k] = std::min(size_[k] - 1, coord_to_key(smax, resolution_) - key_min_[k]);
    if (lo[k] > hi[k]) return 0;
  }
  const double h = 0.5 * resolution_;
  const double half_diagonal = std::sqrt(3.0) * h;
  const double eps = 1e-9 * resolution_;
  long touched = 0;
  Eigen::Vector3i c;
  for (c.x() = lo.x(); c.x() <= hi.x(); ++c.x()) {
    for (c.y() = lo.y(); c.y() <= hi.y(); ++c.y()) {
      for (c.z() = lo.z(); c.z() <= hi.z(); ++c.z()) {
        const Eigen::Vector3d p = centre(c);
        const double sd = point_shape_distance(shape, p);
        if (sd >= half_diagonal) continue;  // the cube lies in the ball of that radius about p
        if (sd > -half_diagonal && !interiors_overlap(shape, p, h, eps)) continue;
        mark(index(c), obstacle);
        ++touched;
      }
    }
  }
  return touched;
}

bool VoxelGrid::add_point(const Eigen::Vector3d& p, int obstacle) {
  Eigen::Vector3i c;
  if (!cell_of(p, c)) return false;
  mark(index(c), obstacle);
  return true;
}

void VoxelGrid::add_grid(const VoxelGrid& other) {
  for (long i = 0; i < other.num_cells(); ++i) {
    if (!other.occupied(i)) continue;
    const Eigen::Vector3i c = other.cell(i) + other.key_min_ - key_min_;
    if ((c.array() < 0).any() || (c.array() >= size_.array()).any()) continue;
    mark(index(c), other.owner(i));
  }
}

std::unique_ptr<octomap::OcTree> VoxelGrid::to_octree() const {
  auto tree = std::make_unique<octomap::OcTree>(resolution_);
  const float value = tree->getClampingThresMaxLog();
  for (long i = 0; i < num_cells(); ++i) {
    if (owner_[i] == 0) continue;
    const Eigen::Vector3i c = cell(i) + key_min_;
    tree->setNodeValue(
        octomap::OcTreeKey(static_cast<octomap::key_type>(c.x()), static_cast<octomap::key_type>(c.y()),
                           static_cast<octomap::key_type>(c.z())),
        value, true);
  }
  tree->updateInnerOccupancy();
  tree->prune();
  return tree;
}

}  // namespace nullspace
