// The distance field: exact centre distances (DynamicEDT3D against brute force), and bounds
// that are never optimistic against the analytic distance of the primitive that was
// rasterized, and stay within the documented gap.
#include "nullspace/world/distance_field.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

namespace nullspace {
namespace {

using T = ConvexShape::Type;

double uniform(std::mt19937& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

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

ConvexShape random_primitive(T type, std::mt19937& rng) {
  const Eigen::Quaterniond q(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1),
                             uniform(rng, -1, 1));
  const Transform X(
      q.normalized().toRotationMatrix(),
      Eigen::Vector3d(uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1)));
  switch (type) {
    case T::Sphere:
      return ConvexShape::sphere(X.p, uniform(rng, 0.03, 0.2));
    case T::Capsule:
      return ConvexShape::capsule(X, uniform(rng, 0.02, 0.1), uniform(rng, 0.0, 0.2));
    case T::Box:
      return ConvexShape::box(
          X, Eigen::Vector3d(uniform(rng, 0.01, 0.2), uniform(rng, 0.01, 0.2), uniform(rng, 0.01, 0.2)));
    case T::Cylinder:
      return ConvexShape::cylinder(X, uniform(rng, 0.02, 0.15), uniform(rng, 0.01, 0.2));
    case T::Hull:  // robot geometry only, not an obstacle shape
      break;
  }
  return {};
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

}  // namespace
}  // namespace nullspace
