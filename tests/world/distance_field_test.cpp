// The distance field: exact centre distances (DynamicEDT3D against brute force), bounds that
// are never optimistic against the analytic distance of the primitive that was rasterized and
// stay within the documented gap, and the incremental field equal, cell for cell, to the field
// built from scratch at every step of moving-obstacle traces.
#include "nullspace/world/distance_field.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cstdio>
#include <random>

#include "shape_util.hpp"

namespace nullspace {
namespace {

using T = ConvexShape::Type;

using test::random_primitive;
using test::uniform;

TEST(DistanceField, CentreDistancesAreExact) {
  std::mt19937 rng(6);
  const double res = 0.05;
  for (int trial = 0; trial < 6; ++trial) {
    VoxelGrid grid(Eigen::Vector3d::Constant(-0.5), Eigen::Vector3d::Constant(0.5), res);
    std::vector<Eigen::Vector3d> centres;
    const int n = trial % 2 == 0 ? 5 : 60;
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d p(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5));
      Eigen::Vector3i c;
      ASSERT_TRUE(grid.cell_of(p, c));
      grid.add_point(p, i);
      centres.push_back(grid.centre(c));
    }
    const DistanceField field(grid, 10.0);
    for (long i = 0; i < grid.num_cells(); ++i) {
      const Eigen::Vector3d c = grid.centre(grid.cell(i));
      double brute = 1e9;
      for (const auto& o : centres) brute = std::min(brute, (c - o).norm());
      ASSERT_LE(field.cell_distance(c), brute + 1e-12);  // never above the truth
      ASSERT_NEAR(field.cell_distance(c), brute, 1e-6);
      Eigen::Vector3d o;
      int owner = -1;
      ASSERT_TRUE(field.closest_voxel(c, o, owner));
      EXPECT_NEAR((c - o).norm(), brute, 1e-9);
      EXPECT_GE(owner, 0);
    }
  }
}

TEST(DistanceField, NeverOptimisticAgainstTheAnalyticDistance) {
  std::mt19937 rng(21);
  for (double res : {0.02, 0.01}) {
    const double bound = std::sqrt(3.0) * res / 2.0;  // the documented quantization bound
    double worst_gap = 0.0, sum_gap = 0.0, sum_refined = 0.0;
    long n = 0;
    for (T type : {T::Sphere, T::Capsule, T::Box, T::Cylinder}) {
      for (int trial = 0; trial < 4; ++trial) {
        VoxelGrid grid(Eigen::Vector3d::Constant(-0.6), Eigen::Vector3d::Constant(0.6), res);
        const ConvexShape s = random_primitive(type, rng);
        grid.add_shape(s, 0);
        const DistanceField field(grid, 0.3);
        EXPECT_DOUBLE_EQ(field.quantization_bound(), bound);
        for (int k = 0; k < 3000; ++k) {
          // Points around the shape, some outside the grid.
          const Eigen::Vector3d p(uniform(rng, -0.7, 0.7), uniform(rng, -0.7, 0.7), uniform(rng, -0.7, 0.7));
          const double truth = point_shape_distance(s, p);
          const double lb = field.lower_bound(p);
          const double refined = field.refined_lower_bound(p);
          ASSERT_LE(lb, std::max(truth, 0.0) + 1e-12) << "optimistic at " << p.transpose();
          ASSERT_LE(refined, std::max(truth, 0.0) + 1e-12) << "refined optimistic at " << p.transpose();
          ASSERT_GE(refined, lb - 1e-12);
          if (truth > 0.0 && truth < 0.25) {
            // Within four quantization bounds: the point to its cell centre, the voxel extent,
            // and the voxels a touching shape adds beyond itself.
            const bool inside_grid = (p.cwiseAbs().array() <= 0.6).all();
            if (inside_grid) {
              EXPECT_LE(truth - lb, 4.0 * bound + 1e-9);
              worst_gap = std::max(worst_gap, truth - lb);
              sum_gap += truth - lb;
              sum_refined += truth - refined;
              ++n;
            }
          }
        }
      }
    }
    std::printf(
        "resolution %.3f m: lower bound below the analytic distance by mean %.2f mm, worst %.2f mm; "
        "refined mean %.2f mm (%ld points)\n",
        res, 1000 * sum_gap / n, 1000 * worst_gap, 1000 * sum_refined / n, n);
  }
}

TEST(DistanceField, FarPointsAreClampedConservatively) {
  VoxelGrid grid(Eigen::Vector3d::Constant(-1), Eigen::Vector3d::Constant(1), 0.05);
  grid.add_point(Eigen::Vector3d::Zero(), 0);
  const DistanceField field(grid, 0.2);
  EXPECT_LE(field.cell_distance(Eigen::Vector3d(0.9, 0.9, 0.9)), 0.2);
  EXPECT_LE(field.lower_bound(Eigen::Vector3d(0.9, 0.9, 0.9)), 0.9 * std::sqrt(3.0));
  EXPECT_GT(field.lower_bound(Eigen::Vector3d(0.9, 0.9, 0.9)), 0.1);
  // Outside the grid: bounded through the projection, still below the truth.
  const Eigen::Vector3d far(3, 0, 0);
  EXPECT_LE(field.lower_bound(far), far.norm());
  EXPECT_GE(field.lower_bound(far), 1.9);  // the grid reaches x = 1.05
  Eigen::Vector3d o;
  int owner = -1;
  EXPECT_FALSE(field.closest_voxel(Eigen::Vector3d(0.9, 0.9, 0.9), o, owner));
  EXPECT_TRUE(field.closest_voxel(Eigen::Vector3d(0.1, 0, 0), o, owner));
  EXPECT_EQ(owner, 0);
}

// One step of a trace: shapes rasterized with their owners (the first one wins, as in
// VoxelGrid), plus speckle cells; the changed cells are those whose owner differs from `before`.
VoxelGrid rasterize(const VoxelGrid& shape, const std::vector<ConvexShape>& shapes,
                    const std::vector<long>& speckle) {
  VoxelGrid grid = shape;
  for (std::size_t k = 0; k < shapes.size(); ++k) grid.add_shape(shapes[k], static_cast<int>(k));
  for (const long i : speckle)
    if (!grid.occupied(i)) grid.set_owner(i, 7);
  return grid;
}

std::vector<long> changed_cells(const VoxelGrid& before, const VoxelGrid& after) {
  std::vector<long> changed;
  for (long i = 0; i < after.num_cells(); ++i)
    if (before.owners()[i] != after.owners()[i]) changed.push_back(i);
  return changed;
}

// Moving obstacles (a sphere sweeping through the grid, a box crossing it, a capsule that
// appears and leaves), speckle cells that blink, and an owner swap where sphere and box
// overlap: after every update the incremental field is equivalent to the one built from
// scratch (equal distances and owners cell for cell; equally near voxels may be named apart).
TEST(IncrementalDistanceField, EqualsTheFieldFromScratchOverMovingObstacleTraces) {
  std::mt19937 rng(11);
  for (const double res : {0.02, 0.05}) {
    const VoxelGrid empty(Eigen::Vector3d(-0.4, -0.4, 0.0), Eigen::Vector3d(0.4, 0.4, 0.5), res);
    const double max_distance = 0.17;
    IncrementalDistanceField inc(empty, max_distance);
    ASSERT_TRUE(inc.field().equivalent(DistanceField(empty, max_distance)));
    VoxelGrid before = empty;
    long refreshed = 0, updates = 0;
    for (int step = 0; step < 40; ++step) {
      const double s = step / 39.0;
      std::vector<ConvexShape> shapes;
      // The order flips halfway: where sphere and box overlap their cells change owner only.
      const ConvexShape ball = ConvexShape::sphere(Eigen::Vector3d(-0.35 + 0.7 * s, 0.05, 0.25), 0.08);
      Transform X;
      X.p = Eigen::Vector3d(0.1, -0.3 + 0.5 * s, 0.2);
      const ConvexShape brick = ConvexShape::box(X, Eigen::Vector3d(0.06, 0.1, 0.08));
      if (step < 20) {
        shapes = {ball, brick};
      } else {
        shapes = {brick, ball};
      }
      if (step >= 10 && step < 25) {
        Transform Y;
        Y.p = Eigen::Vector3d(-0.2, 0.25, 0.1 + 0.01 * step);
        shapes.push_back(ConvexShape::capsule(Y, 0.03, 0.1));
      }
      std::vector<long> speckle;
      for (int k = 0; k < 30; ++k)
        speckle.push_back(std::uniform_int_distribution<long>(0, empty.num_cells() - 1)(rng));
      const VoxelGrid grid = rasterize(empty, shapes, speckle);
      std::vector<long> changed = changed_cells(before, grid);
      std::shuffle(changed.begin(), changed.end(), rng);  // the order of the list does not matter
      inc.update(grid, changed);
      refreshed += inc.cells_refreshed();
      ++updates;
      ASSERT_TRUE(inc.field().equivalent(DistanceField(grid, max_distance)))
          << "resolution " << res << ", step " << step;
      before = grid;
    }
    // Everything leaves: the field is empty again.
    inc.update(empty, changed_cells(before, empty));
    EXPECT_TRUE(inc.field().equivalent(DistanceField(empty, max_distance)));
    EXPECT_EQ(inc.field().occupied_count(), 0);
    std::printf("resolution %.2f m: %.0f of %ld cells re-read per update on average\n", res,
                static_cast<double>(refreshed) / updates, empty.num_cells());
  }
}

// Equivalent fields answer every query alike.
TEST(IncrementalDistanceField, QueriesAgreeWithTheFieldFromScratch) {
  const VoxelGrid empty(Eigen::Vector3d::Constant(-0.3), Eigen::Vector3d::Constant(0.3), 0.03);
  IncrementalDistanceField inc(empty, 0.2);
  VoxelGrid before = empty;
  std::mt19937 rng(5);
  for (int step = 0; step < 10; ++step) {
    const VoxelGrid grid =
        rasterize(empty, {ConvexShape::sphere(Eigen::Vector3d(-0.2 + 0.04 * step, 0.0, 0.0), 0.07)}, {});
    inc.update(grid, changed_cells(before, grid));
    before = grid;
    const DistanceField scratch(grid, 0.2);
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3d p(uniform(rng, -0.4, 0.4), uniform(rng, -0.4, 0.4), uniform(rng, -0.4, 0.4));
      ASSERT_EQ(inc.field().lower_bound(p), scratch.lower_bound(p));
      ASSERT_EQ(inc.field().refined_lower_bound(p), scratch.refined_lower_bound(p));
      int oa = -1, ob = -1;
      const double da = inc.field().voxel_distance(ConvexShape::sphere(p, 0.02), 0.2, oa);
      const double db = scratch.voxel_distance(ConvexShape::sphere(p, 0.02), 0.2, ob);
      ASSERT_EQ(da, db);
      ASSERT_EQ(oa, ob);
    }
  }
}

TEST(VoxelGrid, SetOwnerKeepsTheCount) {
  VoxelGrid grid(Eigen::Vector3d::Zero(), Eigen::Vector3d::Constant(0.1), 0.05);
  grid.set_owner(0, 2);
  grid.set_owner(0, 3);  // a new owner: still one cell
  grid.set_owner(5, 0);
  EXPECT_EQ(grid.count(), 2);
  EXPECT_EQ(grid.owner(0), 3);
  grid.set_owner(0, -1);
  EXPECT_EQ(grid.count(), 1);
  EXPECT_FALSE(grid.occupied(0));
}

}  // namespace
}  // namespace nullspace
