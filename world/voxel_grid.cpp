#include "nullspace/world/voxel_grid.hpp"

#include <octomap/OcTree.h>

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
  }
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
