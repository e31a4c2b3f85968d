#include "nullspace/world/depth_sensor.hpp"

#include <algorithm>
#include <cmath>

namespace nullspace::detail {
namespace {

// The sensor is noise-free: a hit makes a voxel occupied at once (logodds(0.7) > 0), and a
// voxel that has been occupied for a long time is cleared by two scans whose rays pass
// through it (occupancy clamped at 0.8; 2·logodds(0.3) < −logodds(0.8)).
constexpr double kProbHit = 0.7;
constexpr double kProbMiss = 0.3;
constexpr double kClampMin = 0.12;
constexpr double kClampMax = 0.8;

}  // namespace

DepthSensor::DepthSensor(const SensingSettings& settings, double max_distance, int num_obstacles, int filter_group,
                         int filter_mask)
    : settings_(settings),
      max_distance_(max_distance),
      filter_group_(filter_group),
      filter_mask_(filter_mask),
      tree_(settings.voxel),
      grid_shape_(settings.bounds_min, settings.bounds_max, settings.voxel),
      counts_(static_cast<std::size_t>(num_obstacles), 0) {
  tree_.setProbHit(kProbHit);
  tree_.setProbMiss(kProbMiss);
  tree_.setClampingThresMin(kClampMin);
  tree_.setClampingThresMax(kClampMax);
  // A pinhole camera: pixel centres uniform on the image plane x = 1 of the sensor frame.
  const double th = std::tan(0.5 * settings.fov_h_deg * M_PI / 180.0);
  const double tv = std::tan(0.5 * settings.fov_v_deg * M_PI / 180.0);
  rays_S_.reserve(static_cast<std::size_t>(settings.width_px) * settings.height_px);
  for (int row = 0; row < settings.height_px; ++row) {
    const double v = 1.0 - 2.0 * (row + 0.5) / settings.height_px;
    for (int col = 0; col < settings.width_px; ++col) {
      const double u = 1.0 - 2.0 * (col + 0.5) / settings.width_px;
      rays_S_.push_back(Eigen::Vector3d(1.0, u * th, v * tv).normalized());
    }
  }
  ends_.resize(rays_S_.size());
  hit_owner_.assign(static_cast<std::size_t>(grid_shape_.num_cells()), 0);
  occupied_stamp_.assign(hit_owner_.size(), 0);
  free_stamp_.assign(hit_owner_.size(), 0);
}

void DepthSensor::clear() {
  tree_.clear();
  std::fill(hit_owner_.begin(), hit_owner_.end(), 0);
  std::fill(counts_.begin(), counts_.end(), 0);
  field_.reset();
  field_owners_.clear();
  scans_ = 0;
  hits_ = 0;
}

void DepthSensor::scan(const btCollisionWorld& world) {
  const Eigen::Matrix3d& R = settings_.X_WS.R;
  const Eigen::Vector3d& o = settings_.X_WS.p;
  const btVector3 from(o.x(), o.y(), o.z());
  hits_ = 0;
  if (++stamp_ == 0) {  // wrapped: forget the old stamps
    std::fill(occupied_stamp_.begin(), occupied_stamp_.end(), 0);
    std::fill(free_stamp_.begin(), free_stamp_.end(), 0);
    stamp_ = 1;
  }
  const Eigen::Vector3i& kmin = grid_shape_.key_min();
  auto key_of = [&](const Eigen::Vector3i& c) {
    return octomap::OcTreeKey(static_cast<octomap::key_type>(c.x() + kmin.x()),
                              static_cast<octomap::key_type>(c.y() + kmin.y()),
                              static_cast<octomap::key_type>(c.z() + kmin.z()));
  };
  // Pass 1: the rays; each hit occupies its voxel (once per scan).
  occupied_keys_.clear();
  free_keys_.clear();
  Eigen::Vector3i cell;
  for (std::size_t r = 0; r < rays_S_.size(); ++r) {
    const Eigen::Vector3d d = R * rays_S_[r];
    Eigen::Vector3d end = o + settings_.range * d;
    const btVector3 to(end.x(), end.y(), end.z());
    btCollisionWorld::ClosestRayResultCallback hit(from, to);
    hit.m_collisionFilterGroup = filter_group_;
    hit.m_collisionFilterMask = filter_mask_;
    world.rayTest(from, to, hit);
    if (hit.hasHit() && hit.m_collisionObject != nullptr) {
      end = Eigen::Vector3d(hit.m_hitPointWorld.x(), hit.m_hitPointWorld.y(), hit.m_hitPointWorld.z());
      ++hits_;
      const int obstacle = hit.m_collisionObject->getUserIndex();
      if (obstacle >= 0 && grid_shape_.cell_of(end, cell)) {
        const long index = grid_shape_.index(cell);
        hit_owner_[index] = static_cast<std::uint16_t>(obstacle + 1);
        if (occupied_stamp_[index] != stamp_) {
          occupied_stamp_[index] = stamp_;
          occupied_keys_.push_back(key_of(cell));
        }
      }
    }
    ends_[r] = end;
  }
  // Pass 2: free space along every ray up to its end (a hit's voxel excluded), inside the
  // bounds, where no ray of this scan ended on an obstacle (OctoMap's insertPointCloud rule).
  const Eigen::Vector3d lower = grid_shape_.lower_corner(), upper = grid_shape_.upper_corner();
  for (const Eigen::Vector3d& end : ends_) {
    // Only the part of the ray inside the bounds is traversed (slab clipping), widened by a
    // voxel at each clipped side so that the boundary voxels are reached; the cells outside
    // are skipped below. An unclipped end stays where it is: the hit voxel is not free.
    const Eigen::Vector3d delta = end - o;
    double t0 = 0.0, t1 = 1.0;
    for (int a = 0; a < 3 && t0 <= t1; ++a) {
      if (std::abs(delta[a]) < 1e-15) {
        if (o[a] < lower[a] || o[a] > upper[a]) t1 = -1.0;
        continue;
      }
      double ta = (lower[a] - o[a]) / delta[a], tb = (upper[a] - o[a]) / delta[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t0 > t1) continue;  // the ray never enters the bounds
    const double widen = settings_.voxel / std::max(delta.norm(), 1e-12);
    if (t0 > 0.0) t0 = std::max(0.0, t0 - widen);
    if (t1 < 1.0) t1 = std::min(1.0, t1 + widen);
    const Eigen::Vector3d a = o + t0 * delta, b = o + t1 * delta;
    const octomap::point3d pa(static_cast<float>(a.x()), static_cast<float>(a.y()), static_cast<float>(a.z()));
    const octomap::point3d pb(static_cast<float>(b.x()), static_cast<float>(b.y()), static_cast<float>(b.z()));
    if (!tree_.computeRayKeys(pa, pb, key_ray_)) continue;
    for (const octomap::OcTreeKey& k : key_ray_) {
      for (int axis = 0; axis < 3; ++axis) cell[axis] = static_cast<int>(k[axis]) - kmin[axis];
      if ((cell.array() < 0).any() || (cell.array() >= grid_shape_.size().array()).any()) continue;
      const long index = grid_shape_.index(cell);
      if (occupied_stamp_[index] == stamp_ || free_stamp_[index] == stamp_) continue;
      free_stamp_[index] = stamp_;
      free_keys_.push_back(k);
    }
  }
  for (const octomap::OcTreeKey& k : free_keys_) tree_.updateNode(k, false, /*lazy_eval=*/true);
  for (const octomap::OcTreeKey& k : occupied_keys_) tree_.updateNode(k, true, /*lazy_eval=*/true);
  tree_.updateInnerOccupancy();
  ++scans_;

  // The occupied voxels inside the bounds, each attributed to the obstacle last hit in it.
  VoxelGrid grid(settings_.bounds_min, settings_.bounds_max, settings_.voxel);
  std::fill(counts_.begin(), counts_.end(), 0);
  const Eigen::Vector3i& size = grid.size();
  const octomap::OcTreeKey lo(static_cast<octomap::key_type>(kmin.x()), static_cast<octomap::key_type>(kmin.y()),
                              static_cast<octomap::key_type>(kmin.z()));
  const octomap::OcTreeKey hi(static_cast<octomap::key_type>(kmin.x() + size.x() - 1),
                              static_cast<octomap::key_type>(kmin.y() + size.y() - 1),
                              static_cast<octomap::key_type>(kmin.z() + size.z() - 1));
  const int depth = static_cast<int>(tree_.getTreeDepth());
  for (auto it = tree_.begin_leafs_bbx(lo, hi), end = tree_.end_leafs_bbx(); it != end; ++it) {
    if (!tree_.isNodeOccupied(*it)) continue;
    const octomap::OcTreeKey base = it.getIndexKey();
    const int n = 1 << (depth - static_cast<int>(it.getDepth()));
    for (int i = 0; i < n; ++i) {
      cell.x() = base[0] + i - kmin.x();
      if (cell.x() < 0 || cell.x() >= size.x()) continue;
      for (int j = 0; j < n; ++j) {
        cell.y() = base[1] + j - kmin.y();
        if (cell.y() < 0 || cell.y() >= size.y()) continue;
        for (int k = 0; k < n; ++k) {
          cell.z() = base[2] + k - kmin.z();
          if (cell.z() < 0 || cell.z() >= size.z()) continue;
          const long index = grid.index(cell);
          // Every occupied voxel was hit at least once (OctoMap marks only endpoints).
          const int obstacle = std::max(0, static_cast<int>(hit_owner_[index]) - 1);
          if (grid.occupied(index)) continue;
          grid.add_point(grid.centre(cell), obstacle);
          if (obstacle < static_cast<int>(counts_.size())) ++counts_[obstacle];
        }
      }
    }
  }
  // The field is rebuilt only when the occupied voxels (or their owners) changed: a static
  // scene, once seen, costs no more distance transforms.
  if (field_ == nullptr || grid.owners() != field_owners_) {
    field_ = std::make_unique<DistanceField>(grid, max_distance_);
    field_owners_ = grid.owners();
    ++field_builds_;
  }
}

}  // namespace nullspace::detail
