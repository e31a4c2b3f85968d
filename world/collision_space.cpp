#include "nullspace/world/collision_space.hpp"

#include <fmt/format.h>
#include <octomap/OcTree.h>

#include <chrono>
#include <cmath>
#include <stdexcept>

#include "nullspace/models/error.hpp"

namespace nullspace {
namespace {

ConvexShape primitive_shape(const Obstacle& o, const Transform& X_WO) {
  switch (o.shape) {
    case ObstacleShape::Box:
      return ConvexShape::box(X_WO, 0.5 * o.size);
    case ObstacleShape::Sphere:
      return ConvexShape::sphere(X_WO.p, o.radius);
    case ObstacleShape::Cylinder:
      return ConvexShape::cylinder(X_WO, o.radius, 0.5 * o.length);
    case ObstacleShape::Capsule:
      return ConvexShape::capsule(X_WO, o.radius, 0.5 * o.length);
    default:
      break;
  }
  return {};
}

bool inside_bounds(const ConvexShape& s, const SceneWorld& w) {
  for (int k = 0; k < 3; ++k) {
    if (s.support(-Eigen::Vector3d::Unit(k))[k] < w.bounds_min[k] ||
        s.support(Eigen::Vector3d::Unit(k))[k] > w.bounds_max[k]) {
      return false;
    }
  }
  return true;
}

// What a space over the world allocates: how many voxel grids, and whether a distance field.
struct GridNeeds {
  int grids = 0;
  bool field = false;
};

GridNeeds grid_needs(const SceneWorld& world, const CollisionSpace::Options& options) {
  const bool octomap_mode = options.mode == CollisionMode::Octomap;
  bool any_known = false, has_voxel_sources = false;
  for (const Obstacle& o : world.obstacles) {
    if (!o.known) continue;
    any_known = true;
    has_voxel_sources = has_voxel_sources || !o.primitive();
  }
  GridNeeds n;
  n.grids = (octomap_mode || options.build_map ? 1 : 0) + (!octomap_mode && has_voxel_sources ? 1 : 0);
  n.field = octomap_mode ? any_known : has_voxel_sources;
  return n;
}

// The cells of a grid over the bounds, as VoxelGrid counts them (OctoMap-aligned voxels).
double grid_cells(const SceneWorld& world, double resolution) {
  double cells = 1.0;
  for (int k = 0; k < 3; ++k) {
    cells *= VoxelGrid::coord_to_key(world.bounds_max[k], resolution) -
             VoxelGrid::coord_to_key(world.bounds_min[k], resolution) + 1.0;
  }
  return cells;
}

std::string bytes_text(double bytes) {
  return bytes >= 1024.0 * 1024 * 1024 ? fmt::format("{:.3g} GiB", bytes / (1024.0 * 1024 * 1024))
                                       : fmt::format("{:.3g} MiB", bytes / (1024.0 * 1024));
}

}  // namespace

double CollisionSpace::estimated_bytes(const SceneWorld& world, const Options& options) {
  const GridNeeds n = grid_needs(world, options);
  const double per_cell = n.grids * kVoxelGridBytesPerCell + (n.field ? kDistanceFieldBytesPerCell : 0.0);
  return per_cell * grid_cells(world, world.resolution);
}

CollisionSpace::CollisionSpace(const SceneWorld& world, const Options& options,
                               const SourceMark& resolution_mark, const std::string& file)
    : options_(options), world_(std::make_shared<const SceneWorld>(world)) {
  const bool octomap_mode = options_.mode == CollisionMode::Octomap;
  const bool need_map = octomap_mode || options_.build_map;
  bool has_voxel_sources = false;
  for (const Obstacle& o : world.obstacles) {
    if (!o.known) continue;
    ++known_;
    has_voxel_sources = has_voxel_sources || !o.primitive();
  }
  // Refuse, before allocating, grids beyond the memory bound or the grid's index range.
  const double bytes = estimated_bytes(world, options_);
  const double cells = grid_cells(world, world.resolution);
  if (bytes > kMaxGridBytes || (bytes > 0.0 && cells > VoxelGrid::kMaxCells)) {
    // The finest resolution that fits: cells scale as 1/r³; step up until the exact count fits.
    SceneWorld coarser = world;
    coarser.resolution =
        world.resolution * std::cbrt(std::max(bytes / kMaxGridBytes, cells / VoxelGrid::kMaxCells));
    coarser.resolution = std::ceil(coarser.resolution * 1e4) / 1e4;
    while (estimated_bytes(coarser, options_) > kMaxGridBytes ||
           grid_cells(coarser, coarser.resolution) > VoxelGrid::kMaxCells) {
      coarser.resolution += 1e-4;
    }
    const std::string where = resolution_mark.line > 0 ? fmt::format("{}:{}:{}: ", file, resolution_mark.line,
                                                                     resolution_mark.column)
                                                       : (file.empty() ? std::string() : file + ": ");
    throw InputError(fmt::format(
        "{}world.resolution: {} m over the bounds makes {:.3g} voxels, an estimated {} for the {} collision "
        "space's grids{}, more than the {} allowed (expected a resolution of at least {:.4g} m for these "
        "bounds, or smaller bounds)",
        where, world.resolution, cells, bytes_text(bytes), to_string(options_.mode),
        grid_needs(world, options_).field ? " and distance field" : "", bytes_text(kMaxGridBytes),
        coarser.resolution));
  }
  auto make_grid = [&]() {
    return std::make_unique<VoxelGrid>(world.bounds_min, world.bounds_max, world.resolution);
  };
  std::unique_ptr<VoxelGrid> sources;  // voxel sources only (exact mode)
  if (need_map) map_ = make_grid();
  if (!octomap_mode && has_voxel_sources) sources = make_grid();

  for (int i = 0; i < static_cast<int>(world.obstacles.size()); ++i) {
    const Obstacle& o = world.obstacles[i];
    if (!o.known) continue;
    const Transform X = o.pose_at(options_.time);
    if (o.primitive()) {
      const ConvexShape s = primitive_shape(o, X);
      (octomap_mode ? rasterized_ : primitives_).push_back(PrimitiveObstacle{i, s});
      if (map_) {
        map_->add_shape(s, i);
        if (!inside_bounds(s, world)) {
          warnings_.push_back(
              fmt::format("obstacle '{}' reaches beyond the world bounds; the voxel map keeps only the "
                          "part inside",
                          o.name));
        }
      }
    } else {
      if (map_) rasterize(o, i, *map_, true);
      if (sources) rasterize(o, i, *sources, !map_);
    }
  }
  if (has_voxel_sources) rasterized_.clear();
  const VoxelGrid* field_grid = octomap_mode ? map_.get() : sources.get();
  if (field_grid && field_grid->count() > 0) {
    const auto t0 = std::chrono::steady_clock::now();
    field_ = std::make_unique<DistanceField>(*field_grid, options_.max_distance);
    field_seconds_ = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
}

void CollisionSpace::rasterize(const Obstacle& o, int index, VoxelGrid& grid, bool warn) {
  const Transform X = o.pose_at(options_.time);
  long outside = 0, total = 0;
  if (o.shape == ObstacleShape::Points && o.points) {
    for (const Eigen::Vector3d& p : *o.points) {
      ++total;
      if (!grid.add_point(X * p, index)) ++outside;
    }
    if (warn && outside > 0) {
      warnings_.push_back(fmt::format(
          "obstacle '{}': {} of {} points lie outside the world bounds (left out)", o.name, outside, total));
    }
  } else if (o.shape == ObstacleShape::Octomap && o.octree) {
    const octomap::OcTree& tree = *o.octree;
    const double res = tree.getResolution();
    const int depth = static_cast<int>(tree.getTreeDepth());
    bool clipped = false;
    for (auto it = tree.begin_leafs(), end = tree.end_leafs(); it != end; ++it) {
      if (!tree.isNodeOccupied(*it)) continue;
      const double size = res * static_cast<double>(1 << (depth - static_cast<int>(it.getDepth())));
      const octomap::OcTreeKey k = it.getIndexKey();
      Eigen::Vector3d c_F;
      for (int a = 0; a < 3; ++a) c_F[a] = (static_cast<double>(k[a]) - 32768.0) * res + 0.5 * size;
      const Transform X_leaf = X * Transform(Eigen::Matrix3d::Identity(), c_F);
      const ConvexShape cube = ConvexShape::box(X_leaf, Eigen::Vector3d::Constant(0.5 * size));
      if (grid.add_shape(cube, index) == 0 || !inside_bounds(cube, *world_)) clipped = true;
    }
    if (warn && clipped) {
      warnings_.push_back(
          fmt::format("obstacle '{}': part of the map lies outside the world bounds (left out)", o.name));
    }
  }
}

CollisionSpace CollisionSpace::build(const Scene& scene, Options options) {
  // The field must reach past the largest robot element plus the margin and its own bounds,
  // or far states could not be certified free.
  double largest = 0.0;
  for (const CollisionShape& s : scene.model.collision_shapes()) {
    largest = std::max(largest, bounding_radius(s));
  }
  const double needed = largest + scene.collision.margin + 4.0 * scene.world.resolution;
  options.max_distance = std::max(options.max_distance, needed);
  return CollisionSpace(scene.world, options, scene.marks.resolution, scene.path);
}

CollisionSpace CollisionSpace::build(const Scene& scene) {
  Options options;
  options.mode = scene.collision.mode;
  return build(scene, options);
}

std::unique_ptr<octomap::OcTree> CollisionSpace::make_octree() const {
  if (!map_)
    throw std::logic_error("CollisionSpace::make_octree: the map was not built (Options::build_map)");
  return map_->to_octree();
}

}  // namespace nullspace
