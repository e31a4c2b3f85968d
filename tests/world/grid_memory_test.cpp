// The collision space's memory bound: grids beyond CollisionSpace::kMaxGridBytes are refused
// before anything is allocated, with a resolution that fits; and the bytes-per-cell estimate
// behind the bound covers what building a distance field really takes (peak resident memory).
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <string>

#include "nullspace/models/error.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/voxel_grid.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

SceneWorld box_world(double resolution) {
  SceneWorld w;
  w.bounds_min = Eigen::Vector3d(-1, -1, -0.05);
  w.bounds_max = Eigen::Vector3d(1, 1, 1.5);
  w.resolution = resolution;
  Obstacle box;
  box.name = "box";
  box.shape = ObstacleShape::Box;
  box.size = Eigen::Vector3d(0.4, 0.4, 0.4);
  box.X_WO.p = Eigen::Vector3d(0.5, 0, 0.5);
  w.obstacles.push_back(box);
  return w;
}

double cells(const SceneWorld& w) {
  const VoxelGrid probe(w.bounds_min, w.bounds_max, w.resolution);
  return static_cast<double>(probe.num_cells());
}

TEST(GridMemory, RefusesBeyondTheBoundBeforeAllocatingAndSuggestsAResolutionThatFits) {
  CollisionSpace::Options octomap;
  octomap.mode = CollisionMode::Octomap;
  const SceneWorld fine = box_world(0.0025);
  EXPECT_GT(CollisionSpace::estimated_bytes(fine, octomap), CollisionSpace::kMaxGridBytes);
  std::string message;
  const auto t0 = std::chrono::steady_clock::now();
  try {
    CollisionSpace space(fine, octomap, SourceMark{7, 15}, "scene.yaml");
  } catch (const InputError& e) {
    message = e.what();
  }
  // Refused at once: the grids (about 16 GB) were never allocated.
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  ASSERT_EQ(message.rfind("scene.yaml:7:15: world.resolution: 0.0025 m", 0), 0u) << message;
  const std::size_t at = message.find("at least ");
  ASSERT_NE(at, std::string::npos) << message;
  SceneWorld suggested = fine;
  suggested.resolution = std::stod(message.substr(at + 9));
  EXPECT_LE(CollisionSpace::estimated_bytes(suggested, octomap), CollisionSpace::kMaxGridBytes) << message;
  suggested.resolution -= 2e-4;  // the finest that fits, to the printed precision
  EXPECT_GT(CollisionSpace::estimated_bytes(suggested, octomap), CollisionSpace::kMaxGridBytes) << message;

  // Exact mode with primitives only builds no grid at all: nothing to bound.
  CollisionSpace::Options exact;
  EXPECT_EQ(CollisionSpace::estimated_bytes(fine, exact), 0.0);
  EXPECT_NO_THROW(CollisionSpace(fine, exact));
  // A map in exact mode is one grid without a distance field.
  exact.build_map = true;
  EXPECT_DOUBLE_EQ(CollisionSpace::estimated_bytes(box_world(0.02), exact),
                   CollisionSpace::kVoxelGridBytesPerCell * cells(box_world(0.02)));
}

long status_kib(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) return std::stol(line.substr(key.size() + 1));
  }
  return -1;
}

TEST(GridMemory, EstimateCoversTheMeasuredPeak) {
  // The octomap mode's grid and distance field over 3.3 million cells; the peak resident memory
  // while they are built, over the cells, against the estimate's bytes per cell.
  // AddressSanitizer's redzones and quarantine add their own bytes to every allocation: the
  // uninstrumented build is the one whose memory the estimate describes.
  if (test::kSanitized) GTEST_SKIP() << "resident memory under AddressSanitizer is not the program's own";
  CollisionSpace::Options octomap;
  octomap.mode = CollisionMode::Octomap;
  const SceneWorld world = box_world(0.0125);
  const long before = status_kib("VmRSS");
  if (before < 0 || !std::ofstream("/proc/self/clear_refs").good()) GTEST_SKIP() << "no /proc/self/status";
  std::ofstream("/proc/self/clear_refs") << "5";  // VmHWM := VmRSS
  {
    const CollisionSpace space(world, octomap);
    ASSERT_NE(space.field(), nullptr);
  }
  const double measured = 1024.0 * static_cast<double>(status_kib("VmHWM") - before) / cells(world);
  const double estimated = CollisionSpace::estimated_bytes(world, octomap) / cells(world);
  RecordProperty("measured_bytes_per_cell", std::to_string(measured));
  EXPECT_LE(measured, estimated) << "measured " << measured << " bytes per cell";
  EXPECT_GE(measured, 0.6 * estimated) << "the estimate should stay close: measured " << measured;
}

}  // namespace
}  // namespace nullspace
