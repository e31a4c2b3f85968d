#include "nullspace/world/distance_field.hpp"

#include <dynamicEDT3D/dynamicEDT3D.h>

#include <algorithm>
#include <cmath>
#include <memory>

namespace nullspace {
namespace {
constexpr double kSlack = 1e-9;  // m, covers rounding in the cell lookup
}

DistanceField::DistanceField(const VoxelGrid& grid, double max_distance)
    : resolution_(grid.resolution()),
      max_distance_(max_distance),
      size_(grid.size()),
      lower_(grid.lower_corner()),
      upper_(grid.upper_corner()),
      occupied_(grid.count()),
      owners_(grid.owners()) {
  origin_ = lower_ + Eigen::Vector3d::Constant(0.5 * resolution_);
  const long n = grid.num_cells();
  float cap = static_cast<float>(max_distance_);
  if (static_cast<double>(cap) > max_distance_) cap = std::nextafter(cap, 0.0f);  // never round a bound up
  dist_.assign(static_cast<std::size_t>(n), cap);
  closest_.assign(static_cast<std::size_t>(n), -1);
  if (occupied_ == 0) return;
  const int max_cells = static_cast<int>(std::ceil(max_distance_ / resolution_)) + 1;
  auto edt = std::make_unique<DynamicEDT3D>(max_cells * max_cells);
  try {
    edt->initializeEmpty(size_.x(), size_.y(), size_.z(), true);
  } catch (...) {
    // Out of memory part way: DynamicEDT3D's destructor would free every row of its grid, the
    // ones never allocated too, and crash. Leave the rows it did allocate and report the error.
    static_cast<void>(edt.release());
    throw;
  }
  for (long i = 0; i < n; ++i) {
    if (!grid.occupied(i)) continue;
    const Eigen::Vector3i c = grid.cell(i);
    edt->occupyCell(c.x(), c.y(), c.z());
  }
  edt->update(true);
  long i = 0;
  for (int x = 0; x < size_.x(); ++x) {
    for (int y = 0; y < size_.y(); ++y) {
      for (int z = 0; z < size_.z(); ++z, ++i) {
        const INTPOINT3D o = edt->getClosestObstacle(x, y, z);
        if (o.x < 0 || o.x >= size_.x() || o.y < 0 || o.y >= size_.y() || o.z < 0 || o.z >= size_.z())
          continue;
        const double d = resolution_ * edt->getDistance(x, y, z);
        if (d >= max_distance_) continue;
        dist_[i] = static_cast<float>(d);
        closest_[i] = static_cast<std::int32_t>((static_cast<long>(o.x) * size_.y() + o.y) * size_.z() + o.z);
      }
    }
  }
  // float storage rounds; never round up past the true centre distance.
  for (long k = 0; k < n; ++k) {
    if (closest_[k] < 0) continue;
    const long c = closest_[k];
    const Eigen::Vector3d a(static_cast<double>(k / (size_.y() * size_.z())),
                            static_cast<double>((k / size_.z()) % size_.y()),
                            static_cast<double>(k % size_.z()));
    const Eigen::Vector3d b(static_cast<double>(c / (size_.y() * size_.z())),
                            static_cast<double>((c / size_.z()) % size_.y()),
                            static_cast<double>(c % size_.z()));
    const double exact = resolution_ * (a - b).norm();
    float f = static_cast<float>(exact);
    if (static_cast<double>(f) > exact) f = std::nextafter(f, 0.0f);
    dist_[k] = f;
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
  obstacle = static_cast<int>(owners_[c]) - 1;
  return true;
}

double DistanceField::voxel_distance(const ConvexShape& shape, double limit, int& obstacle,
                                     Eigen::Vector3d* p_shape, Eigen::Vector3d* p_voxel) const {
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
  double best = limit;
  double best_t = 0.0;
  long best_cell = -1;
  for (int x = lo[0]; x <= hi[0]; ++x) {
    for (int y = lo[1]; y <= hi[1]; ++y) {
      const long row = (static_cast<long>(x) * size_.y() + y) * size_.z();
      for (int z = lo[2]; z <= hi[2]; ++z) {
        if (owners_[row + z] == 0) continue;
        const Eigen::Vector3d c = origin_ + resolution_ * Eigen::Vector3d(x, y, z);
        double t = 0.0;
        const double d = (shape.type == ConvexShape::Type::Capsule ? geometry::segment_box(a - c, b - c, h, t)
                                                                   : geometry::point_box(a - c, h)) -
                         shape.radius;
        if (d < best) {
          best = d;
          best_t = t;
          best_cell = row + z;
        }
      }
    }
  }
  if (best_cell >= 0) {
    obstacle = static_cast<int>(owners_[best_cell]) - 1;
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

}  // namespace nullspace
