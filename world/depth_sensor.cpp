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

DepthSensor::DepthSensor(const SensingSettings& settings, double max_distance, int num_obstacles,
                         int filter_group, int filter_mask, bool shortcuts)
    : settings_(settings),
      shortcuts_(shortcuts),
      max_distance_(max_distance),
      filter_group_(filter_group),
      filter_mask_(filter_mask),
      tree_(settings.voxel),
      grid_shape_(settings.bounds_min, settings.bounds_max, settings.voxel),
      occupied_(grid_shape_),
      counts_(static_cast<std::size_t>(num_obstacles), 0) {
  tree_.setProbHit(kProbHit);
  tree_.setProbMiss(kProbMiss);
  tree_.setClampingThresMin(kClampMin);
  tree_.setClampingThresMax(kClampMax);
  hit_log_ = tree_.getProbHitLog();
  miss_log_ = tree_.getProbMissLog();
  clamp_min_log_ = tree_.getClampingThresMinLog();
  clamp_max_log_ = tree_.getClampingThresMaxLog();
  occupied_log_ = tree_.getOccupancyThresLog();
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
  ray_hits_.resize(rays_S_.size());
  previous_ends_.assign(rays_S_.size(), Eigen::Vector3d::Constant(std::nan("")));
  settled_.assign(rays_S_.size(), 0);
  // Tiles of kTile × kTile pixels: the mean direction and the widest angle from it.
  for (int row0 = 0; row0 < settings.height_px; row0 += kTile) {
    for (int col0 = 0; col0 < settings.width_px; col0 += kTile) {
      RayTile tile;
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      for (int row = row0; row < std::min(settings.height_px, row0 + kTile); ++row)
        for (int col = col0; col < std::min(settings.width_px, col0 + kTile); ++col) {
          tile.rays.push_back(row * settings.width_px + col);
          sum += rays_S_[static_cast<std::size_t>(tile.rays.back())];
        }
      tile.axis = sum.normalized();
      for (const int r : tile.rays)
        tile.half_angle =
            std::max(tile.half_angle,
                     std::acos(std::clamp(tile.axis.dot(rays_S_[static_cast<std::size_t>(r)]), -1.0, 1.0)));
      tile.half_angle += 1e-9;
      tiles_.push_back(std::move(tile));
    }
  }
  hit_owner_.assign(static_cast<std::size_t>(grid_shape_.num_cells()), 0);
  occupied_stamp_.assign(hit_owner_.size(), 0);
  free_stamp_.assign(hit_owner_.size(), 0);
  logodds_.assign(hit_owner_.size(), 0.0f);
  known_.assign(hit_owner_.size(), 0);
  tree_pending_flag_.assign(hit_owner_.size(), 0);
  field_pending_flag_.assign(hit_owner_.size(), 0);
}

void DepthSensor::clear() {
  tree_.clear();
  inner_dirty_ = false;
  std::fill(hit_owner_.begin(), hit_owner_.end(), 0);
  std::fill(logodds_.begin(), logodds_.end(), 0.0f);
  std::fill(known_.begin(), known_.end(), 0);
  std::fill(settled_.begin(), settled_.end(), 0);
  std::fill(tree_pending_flag_.begin(), tree_pending_flag_.end(), 0);
  std::fill(field_pending_flag_.begin(), field_pending_flag_.end(), 0);
  tree_pending_.clear();
  field_pending_.clear();
  occupied_.clear();
  std::fill(counts_.begin(), counts_.end(), 0);
  field_.reset();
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
  cast_ = 0;
  const bool retest_all = !shortcuts_ || !collect_moved_obstacles(world);
  for (std::size_t r = 0; r < rays_S_.size(); ++r) {
    const Eigen::Vector3d d = R * rays_S_[r];
    // A ray that meets the box of no obstacle that moved (where it was or is now) would hit
    // what it hit last scan: its result is kept.
    if (retest_all || crosses_moved_obstacle(o, settings_.range * d)) {
      ++cast_;
      Eigen::Vector3d end = o + settings_.range * d;
      const btVector3 to(end.x(), end.y(), end.z());
      btCollisionWorld::ClosestRayResultCallback hit(from, to);
      hit.m_collisionFilterGroup = filter_group_;
      hit.m_collisionFilterMask = filter_mask_;
      world.rayTest(from, to, hit);
      RayHit& h = ray_hits_[r];
      h = RayHit{};
      if (hit.hasHit() && hit.m_collisionObject != nullptr) {
        end = Eigen::Vector3d(hit.m_hitPointWorld.x(), hit.m_hitPointWorld.y(), hit.m_hitPointWorld.z());
        h.hit = true;
        const int obstacle = hit.m_collisionObject->getUserIndex();
        if (obstacle >= 0 && grid_shape_.cell_of(end, cell)) {
          h.cell = grid_shape_.index(cell);
          h.obstacle = obstacle;
        }
      }
      ends_[r] = end;
    }
    const RayHit& h = ray_hits_[r];
    if (h.hit) ++hits_;
    if (h.cell >= 0) {
      hit_owner_[h.cell] = static_cast<std::uint16_t>(h.obstacle + 1);
      if (occupied_stamp_[h.cell] != stamp_) {
        occupied_stamp_[h.cell] = stamp_;
        occupied_keys_.push_back(key_of(grid_shape_.cell(h.cell)));
      }
    }
  }
  // Pass 2: free space along every ray up to its end (a hit's voxel excluded), inside the
  // bounds, where no ray of this scan ended on an obstacle (OctoMap's insertPointCloud rule).
  const Eigen::Vector3d lower = grid_shape_.lower_corner(), upper = grid_shape_.upper_corner();
  traversed_ = 0;
  if (shortcuts_) unsettle_rays_near_new_hits();
  for (std::size_t r = 0; r < ends_.size(); ++r) {
    const Eigen::Vector3d& end = ends_[r];
    // A settled ray that ends where it ended last scan would only repeat free updates that
    // change nothing (see unsettle_rays_near_new_hits).
    if (shortcuts_ && settled_[r] != 0 && end == previous_ends_[r]) continue;
    previous_ends_[r] = end;
    settled_[r] = 1;
    ++traversed_;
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
    if (t0 > t1) continue;  // the ray never enters the bounds: nothing to update, ever
    const double widen = settings_.voxel / std::max(delta.norm(), 1e-12);
    if (t0 > 0.0) t0 = std::max(0.0, t0 - widen);
    if (t1 < 1.0) t1 = std::min(1.0, t1 + widen);
    const Eigen::Vector3d a = o + t0 * delta, b = o + t1 * delta;
    const octomap::point3d pa(static_cast<float>(a.x()), static_cast<float>(a.y()),
                              static_cast<float>(a.z()));
    const octomap::point3d pb(static_cast<float>(b.x()), static_cast<float>(b.y()),
                              static_cast<float>(b.z()));
    if (!tree_.computeRayKeys(pa, pb, key_ray_)) continue;
    for (const octomap::OcTreeKey& k : key_ray_) {
      for (int axis = 0; axis < 3; ++axis) cell[axis] = static_cast<int>(k[axis]) - kmin[axis];
      if ((cell.array() < 0).any() || (cell.array() >= grid_shape_.size().array()).any()) continue;
      const long index = grid_shape_.index(cell);
      if (occupied_stamp_[index] == stamp_) {
        settled_[r] = 0;  // hit this scan: next scan it may need the free update
        continue;
      }
      // Settled: after this scan's free update the voxel is at the free clamp.
      if (known_[index] == 0 || std::max(logodds_[index] + miss_log_, clamp_min_log_) != clamp_min_log_)
        settled_[r] = 0;
      if (free_stamp_[index] == stamp_) continue;
      free_stamp_[index] = stamp_;
      free_keys_.push_back(k);
    }
  }
  // Each voxel's update, mirrored in the dense log-odds grid with OctoMap's own float
  // arithmetic (add, then clamp). The mirror is the map the scan works on; the tree receives,
  // when it is read, the final value of each voxel whose value changed (the same leaves as
  // updating it at every scan), and the distance field the voxels whose occupancy or owner
  // changed, also when it is read. Without shortcuts both happen at once, update by update.
  auto apply = [&](const octomap::OcTreeKey& k, bool hit) {
    for (int axis = 0; axis < 3; ++axis) cell[axis] = static_cast<int>(k[axis]) - kmin[axis];
    const long index = grid_shape_.index(cell);
    const float before = logodds_[index];
    const bool known = known_[index] != 0;
    const float after =
        std::clamp((known ? before : 0.0f) + (hit ? hit_log_ : miss_log_), clamp_min_log_, clamp_max_log_);
    if (!shortcuts_) {
      tree_.updateNode(k, hit, /*lazy_eval=*/true);
      inner_dirty_ = true;
    } else if ((!known || after != before) && tree_pending_flag_[index] == 0) {
      tree_pending_flag_[index] = 1;
      tree_pending_.push_back(index);
    }
    logodds_[index] = after;
    known_[index] = 1;
    const bool occupied = after >= occupied_log_;
    // Every occupied voxel was hit at least once (OctoMap marks only endpoints).
    const int owner = occupied ? std::max(0, static_cast<int>(hit_owner_[index]) - 1) : -1;
    const int previous = occupied_.owner(index);
    if (owner == previous) return;
    if (previous >= 0 && previous < static_cast<int>(counts_.size())) --counts_[previous];
    if (owner >= 0 && owner < static_cast<int>(counts_.size())) ++counts_[owner];
    occupied_.set_owner(index, owner);
    if (field_pending_flag_[index] == 0) {
      field_pending_flag_[index] = 1;
      field_pending_.push_back(index);
    }
  };
  for (const octomap::OcTreeKey& k : free_keys_) apply(k, false);
  for (const octomap::OcTreeKey& k : occupied_keys_) apply(k, true);
  ++scans_;
  if (!shortcuts_) sync_field();
}

void DepthSensor::sync_field() const {
  if (field_ == nullptr) {
    field_ = std::make_unique<IncrementalDistanceField>(occupied_, max_distance_);
    ++field_builds_;
  } else if (!field_pending_.empty()) {
    field_->update(occupied_, field_pending_);
    ++field_builds_;
  }
  for (const long i : field_pending_) field_pending_flag_[static_cast<std::size_t>(i)] = 0;
  field_pending_.clear();
}

const DistanceField* DepthSensor::field() const {
  if (scans_ == 0) return nullptr;
  sync_field();
  return &field_->field();
}

// A settled ray (every voxel it crossed last scan left at the free clamp, none of them hit)
// stays settled while its end does not move, unless a voxel on its way is hit: only a hit
// changes such a voxel, and a voxel at the free clamp that is hit now is a new hit. For each
// new hit, every ray that can pass through its voxel is unsettled: a ray crosses the cube only
// if its direction is within asin(ρ / |c|) of the direction to the centre c, ρ the cube's
// circumradius, here widened by a voxel for the rounding of OctoMap's float traversal. Tiles of
// pixels, each with a cone that holds its rays, make the search a few dozen dot products.
void DepthSensor::unsettle_rays_near_new_hits() {
  const Eigen::Matrix3d& R = settings_.X_WS.R;
  const Eigen::Vector3d& o = settings_.X_WS.p;
  const Eigen::Vector3i& kmin = grid_shape_.key_min();
  const double rho = (0.8660254037844386 + 1.0) * settings_.voxel;
  Eigen::Vector3i cell;
  for (const octomap::OcTreeKey& k : occupied_keys_) {
    for (int axis = 0; axis < 3; ++axis) cell[axis] = static_cast<int>(k[axis]) - kmin[axis];
    const long index = grid_shape_.index(cell);
    if (known_[index] == 0 || logodds_[index] != clamp_min_log_) continue;  // no settled ray crosses it
    const Eigen::Vector3d w = R.transpose() * (grid_shape_.centre(cell) - o);
    const double dist = w.norm();
    if (dist <= rho) {  // at the sensor: every ray may cross it
      std::fill(settled_.begin(), settled_.end(), 0);
      return;
    }
    const Eigen::Vector3d u = w / dist;
    const double alpha = std::asin(rho / dist);
    for (const RayTile& tile : tiles_) {
      if (std::acos(std::clamp(tile.axis.dot(u), -1.0, 1.0)) > alpha + tile.half_angle) continue;
      const double cos_alpha = std::cos(alpha);
      for (const int r : tile.rays)
        if (rays_S_[static_cast<std::size_t>(r)].dot(u) >= cos_alpha)
          settled_[static_cast<std::size_t>(r)] = 0;
    }
  }
}

bool DepthSensor::collect_moved_obstacles(const btCollisionWorld& world) {
  moved_boxes_.clear();
  const btCollisionObjectArray& objects = world.getCollisionObjectArray();
  bool known = scans_ > 0 && static_cast<int>(aabbs_.size()) == objects.size();
  aabbs_.resize(static_cast<std::size_t>(objects.size()));
  for (int i = 0; i < objects.size(); ++i) {
    // The same objects in the same slots as last scan, or every ray is cast.
    Box& slot = aabbs_[static_cast<std::size_t>(i)];
    if (slot.object != objects[i]) known = false;
    slot.object = objects[i];
    const btBroadphaseProxy* proxy = objects[i]->getBroadphaseHandle();
    // Only what the rays can hit (Bullet's filter rule) counts.
    if (proxy == nullptr || (proxy->m_collisionFilterGroup & filter_mask_) == 0 ||
        (filter_group_ & proxy->m_collisionFilterMask) == 0)
      continue;
    const Eigen::Vector3d lo(proxy->m_aabbMin.x(), proxy->m_aabbMin.y(), proxy->m_aabbMin.z());
    const Eigen::Vector3d hi(proxy->m_aabbMax.x(), proxy->m_aabbMax.y(), proxy->m_aabbMax.z());
    // Moved: a new box or a new pose (a turn can keep the box).
    const btTransform& X = objects[i]->getWorldTransform();
    Box& last = slot;
    const bool same_pose =
        last.pose.getOrigin() == X.getOrigin() && last.pose.getBasis()[0] == X.getBasis()[0] &&
        last.pose.getBasis()[1] == X.getBasis()[1] && last.pose.getBasis()[2] == X.getBasis()[2];
    if (known && (last.lo != lo || last.hi != hi || !same_pose))
      moved_boxes_.push_back({last.lo.cwiseMin(lo), last.hi.cwiseMax(hi), X, objects[i]});
    last = {lo, hi, X, objects[i]};
  }
  return known;
}

bool DepthSensor::crosses_moved_obstacle(const Eigen::Vector3d& o, const Eigen::Vector3d& delta) const {
  for (const Box& box : moved_boxes_) {
    double t0 = 0.0, t1 = 1.0;
    for (int a = 0; a < 3 && t0 <= t1; ++a) {
      if (std::abs(delta[a]) < 1e-15) {
        if (o[a] < box.lo[a] || o[a] > box.hi[a]) t1 = -1.0;
        continue;
      }
      double ta = (box.lo[a] - o[a]) / delta[a], tb = (box.hi[a] - o[a]) / delta[a];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    if (t0 <= t1) return true;
  }
  return false;
}

const octomap::OcTree& DepthSensor::octree() const {
  const Eigen::Vector3i& kmin = grid_shape_.key_min();
  for (const long i : tree_pending_) {
    const Eigen::Vector3i c = grid_shape_.cell(i) + kmin;
    tree_.setNodeValue(
        octomap::OcTreeKey(static_cast<octomap::key_type>(c.x()), static_cast<octomap::key_type>(c.y()),
                           static_cast<octomap::key_type>(c.z())),
        logodds_[static_cast<std::size_t>(i)], /*lazy_eval=*/true);
    tree_pending_flag_[static_cast<std::size_t>(i)] = 0;
    inner_dirty_ = true;
  }
  tree_pending_.clear();
  if (inner_dirty_) {  // inner nodes are brought up to date only when someone reads the tree
    tree_.updateInnerOccupancy();
    inner_dirty_ = false;
  }
  return tree_;
}

}  // namespace nullspace::detail
