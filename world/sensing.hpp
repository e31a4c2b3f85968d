// How the online controller perceives the world in the simulation (the optional `sensing:`
// section of a scene, docs/simulation.md).
//
// - exact: the simulation's closest points to every obstacle (a perfect proximity sensor).
// - octomap: a virtual depth sensor at a fixed pose ray-casts the simulated obstacles at a set
//   rate into an online OctoMap; the proximity pairs come from the distance field of what it
//   perceived.
#pragma once

#include <Eigen/Core>
#include <string_view>

#include "nullspace/models/spatial.hpp"

namespace nullspace {

struct Scene;

enum class SensingMode {
  Exact,    ///< Bullet's closest points to every obstacle within the influence distance
  Octomap,  ///< a depth sensor's perception: online OctoMap and its distance field
};

std::string_view to_string(SensingMode mode);

struct SensingSettings {
  SensingMode mode = SensingMode::Exact;
  /// Pose of the sensor frame in the world. The sensor looks along its +x axis; the image's
  /// columns run along −y (left to right) and its rows along −z (top to bottom).
  Transform X_WS;
  double fov_h_deg = 60.0;  // horizontal field of view, degrees, in (0, 170]
  double fov_v_deg = 45.0;  // vertical field of view, degrees, in (0, 170]
  int width_px = 80;        // rays per image row
  int height_px = 60;       // image rows
  double range = 2.0;       // m: longest ray; nothing farther is perceived
  double rate_hz = 20.0;    // scans per second of simulated time
  double voxel = 0.02;      // m: OctoMap voxel edge and distance-field cell
  /// The box the perceived map and its distance field cover (a scene: its world bounds); what
  /// the sensor sees outside is dropped.
  Eigen::Vector3d bounds_min = Eigen::Vector3d(-1.0, -1.0, -0.05);
  Eigen::Vector3d bounds_max = Eigen::Vector3d(1.0, 1.0, 1.5);

  /// √3·voxel: how much closer than the true obstacle surface a perceived voxel can be (the
  /// diagonal of a voxel that contains a sensed surface point).
  double quantization_bound() const { return 1.7320508075688772 * voxel; }
};

/// The scene's `sensing:` section (defaults where it is absent; the voxel edge defaults to the
/// world's resolution and the distance-field box is the world's bounds). Throws InputError
/// "FILE:LINE:COL: sensing...: what is wrong (expected ...)" on unknown keys, wrong types or
/// values out of range. Keys: mode (exact | octomap), sensor {xyz, rpy} (required for
/// octomap), fov_deg [h, v], resolution_px [w, h], range_m, rate_hz, voxel_m.
SensingSettings sensing_from_scene(const Scene& scene);

}  // namespace nullspace
