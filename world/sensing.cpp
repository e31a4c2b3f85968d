#include "nullspace/world/sensing.hpp"

#include <fmt/format.h>

#include <cmath>

#include "nullspace/world/scene.hpp"
#include "nullspace/world/voxel_grid.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace {

namespace {
constexpr long kMaxCells = 1L << 24;
}

std::string_view to_string(SensingMode mode) { return mode == SensingMode::Exact ? "exact" : "octomap"; }

SensingSettings sensing_from_scene(const Scene& scene) {
  SensingSettings s;
  s.voxel = scene.world.resolution;
  s.bounds_min = scene.world.bounds_min;
  s.bounds_max = scene.world.bounds_max;
  const auto it = scene.sections.find("sensing");
  if (it == scene.sections.end()) return s;
  const YamlReader r(scene.path);
  const YAML::Node& c = it->second;
  const std::string ctx = "sensing";
  r.expect_map(c, ctx, {"mode", "sensor", "fov_deg", "resolution_px", "range_m", "rate_hz", "voxel_m"});
  if (const YAML::Node n = YamlReader::optional(c, "mode")) {
    const std::string v = r.string(n, ctx + ".mode");
    if (v == "exact") {
      s.mode = SensingMode::Exact;
    } else if (v == "octomap") {
      s.mode = SensingMode::Octomap;
    } else {
      r.fail(n, ctx + ".mode", fmt::format("unknown value '{}' (expected one of: exact, octomap)", v));
    }
  }
  if (s.mode == SensingMode::Octomap) {
    s.X_WS = r.pose(r.required(c, "sensor", ctx), ctx + ".sensor");
  } else if (const YAML::Node n = YamlReader::optional(c, "sensor")) {
    s.X_WS = r.pose(n, ctx + ".sensor");
  }
  if (const YAML::Node n = YamlReader::optional(c, "fov_deg")) {
    const Eigen::VectorXd v = r.numbers(n, ctx + ".fov_deg", 2);
    for (int i = 0; i < 2; ++i) {
      if (!(v[i] > 0.0 && v[i] <= 170.0)) {
        r.fail(n[i], fmt::format("{}.fov_deg[{}]", ctx, i),
               fmt::format("field of view {} is out of range (expected degrees in (0, 170])", v[i]));
      }
    }
    s.fov_h_deg = v[0];
    s.fov_v_deg = v[1];
  }
  if (const YAML::Node n = YamlReader::optional(c, "resolution_px")) {
    const Eigen::VectorXd v = r.numbers(n, ctx + ".resolution_px", 2);
    for (int i = 0; i < 2; ++i) {
      if (!(v[i] >= 1.0 && v[i] <= 4096.0 && v[i] == std::floor(v[i]))) {
        r.fail(n[i], fmt::format("{}.resolution_px[{}]", ctx, i),
               fmt::format("{} is not a pixel count (expected a whole number from 1 to 4096)", v[i]));
      }
    }
    s.width_px = static_cast<int>(v[0]);
    s.height_px = static_cast<int>(v[1]);
  }
  if (const YAML::Node n = YamlReader::optional(c, "range_m")) s.range = r.positive(n, ctx + ".range_m");
  if (const YAML::Node n = YamlReader::optional(c, "rate_hz")) s.rate_hz = r.positive(n, ctx + ".rate_hz");
  const YAML::Node voxel_node = YamlReader::optional(c, "voxel_m");
  if (voxel_node) s.voxel = r.positive(voxel_node, ctx + ".voxel_m");
  if (s.mode == SensingMode::Octomap) {
    // The perceived map lives on dense grids over the world bounds (about 20 bytes a cell):
    // refuse one too large.
    double cells = 1.0;
    for (int k = 0; k < 3; ++k) {
      cells *= VoxelGrid::coord_to_key(s.bounds_max[k], s.voxel) - VoxelGrid::coord_to_key(s.bounds_min[k], s.voxel) + 1.0;
    }
    if (cells > kMaxCells) {
      const YAML::Node where = voxel_node ? voxel_node : YamlReader::optional(c, "mode");
      r.fail(where, voxel_node ? ctx + ".voxel_m" : ctx + ".mode",
             fmt::format("a voxel of {} m{} gives a perceived-map grid of {:.3g} cells over the world bounds "
                         "(expected at most {}: a coarser voxel_m)",
                         s.voxel, voxel_node ? "" : " (world.resolution)", cells, kMaxCells));
    }
  }
  return s;
}

}  // namespace nullspace
