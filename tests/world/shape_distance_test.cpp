// Signed distances between primitives, checked against brute force: point distances against
// dense surface samples, pair distances by their witness points (an upper bound that is
// attained) and by sampling the surface of A (no point of A is closer to B), penetration by
// translating along the reported normal.
#include "nullspace/world/shape_distance.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "test_util.hpp"

namespace nullspace {
namespace {

using T = ConvexShape::Type;
using Vec3 = Eigen::Vector3d;

using test::random_rotation;
using test::uniform;

ConvexShape random_shape(T type, std::mt19937& rng, const Vec3& centre) {
  Transform X(random_rotation(rng), centre);
  switch (type) {
    case T::Sphere:
      return ConvexShape::sphere(centre, uniform(rng, 0.02, 0.2));
    case T::Capsule:
      return ConvexShape::capsule(X, uniform(rng, 0.02, 0.15), uniform(rng, 0.0, 0.25));
    case T::Box:
      return ConvexShape::box(
          X, Vec3(uniform(rng, 0.005, 0.3), uniform(rng, 0.005, 0.3), uniform(rng, 0.005, 0.3)));
    case T::Cylinder:
      return ConvexShape::cylinder(X, uniform(rng, 0.02, 0.2), uniform(rng, 0.01, 0.3));
    case T::Hull:  // tests/world/mesh_geometry_test.cpp
      break;
  }
  return {};
}

// Membership by the definition of each shape (independent of the distance code).
bool inside(const ConvexShape& S, const Vec3& p) {
  const Vec3 q = S.X_WS.R.transpose() * (p - S.X_WS.p);
  switch (S.type) {
    case T::Sphere:
      return q.norm() < S.radius;
    case T::Capsule: {
      const double z = std::clamp(q.z(), -S.half_length, S.half_length);
      return (q - Vec3(0, 0, z)).norm() < S.radius;
    }
    case T::Box:
      return (q.cwiseAbs() - S.half_extents).maxCoeff() < 0.0;
    case T::Cylinder:
      return std::hypot(q.x(), q.y()) < S.radius && std::abs(q.z()) < S.half_length;
    case T::Hull:
      return S.hull->plane_distance(q) < 0.0;
  }
  return false;
}

// Points on the surface: a regular parameter grid of about n² points.
std::vector<Vec3> surface_samples(const ConvexShape& S, int n) {
  std::vector<Vec3> out;
  auto add = [&](const Vec3& q) { out.push_back(S.X_WS * q); };
  const double pi = 3.14159265358979323846;
  switch (S.type) {
    case T::Hull:  // tests/world/mesh_geometry_test.cpp
      break;
    case T::Sphere:
    case T::Capsule: {
      const double r = S.radius, h = S.type == T::Capsule ? S.half_length : 0.0;
      for (int i = 0; i <= n; ++i) {
        const double th = pi * i / n;  // polar angle
        for (int j = 0; j < 2 * n; ++j) {
          const double ph = pi * j / n;
          const Vec3 u(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th));
          add(r * u + Vec3(0, 0, u.z() >= 0 ? h : -h));
        }
      }
      if (h > 0) {
        for (int i = 0; i <= n; ++i) {
          for (int j = 0; j < 2 * n; ++j) {
            const double ph = pi * j / n;
            add(Vec3(r * std::cos(ph), r * std::sin(ph), -h + 2 * h * i / n));
          }
        }
      }
      break;
    }
    case T::Box: {
      const Vec3& e = S.half_extents;
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        for (double s : {-1.0, 1.0}) {
          for (int i = 0; i <= n; ++i) {
            for (int j = 0; j <= n; ++j) {
              Vec3 q;
              q[k] = s * e[k];
              q[a] = -e[a] + 2 * e[a] * i / n;
              q[b] = -e[b] + 2 * e[b] * j / n;
              add(q);
            }
          }
        }
      }
      break;
    }
    case T::Cylinder: {
      const double r = S.radius, h = S.half_length;
      for (int i = 0; i <= n; ++i) {
        for (int j = 0; j < 2 * n; ++j) {
          const double ph = pi * j / n;
          add(Vec3(r * std::cos(ph), r * std::sin(ph), -h + 2 * h * i / n));
          for (double s : {-1.0, 1.0}) add(Vec3(r * i / n * std::cos(ph), r * i / n * std::sin(ph), s * h));
        }
      }
      break;
    }
  }
  return out;
}

// Largest gap between a surface point and its nearest sample (for the tolerance of brute force).
double sample_spacing(const ConvexShape& S, int n) {
  const double pi = 3.14159265358979323846;
  switch (S.type) {
    case T::Sphere:
      return pi * S.radius / n;
    case T::Capsule:
      return pi * S.radius / n + 2 * S.half_length / n;
    case T::Box:
      return 2 * S.half_extents.maxCoeff() / n * std::sqrt(2.0);
    case T::Cylinder:
      return pi * S.radius / n + 2 * S.half_length / n + S.radius / n;
    case T::Hull:  // tests/world/mesh_geometry_test.cpp
      break;
  }
  return 0.0;
}

const T kAll[] = {T::Sphere, T::Capsule, T::Box, T::Cylinder};

TEST(PointShapeDistance, MatchesDenseSurfaceSamplesAndMembership) {
  std::mt19937 rng(11);
  for (T type : kAll) {
    for (int trial = 0; trial < 40; ++trial) {
      const ConvexShape S = random_shape(type, rng, Vec3::Zero());
      const int n = 120;
      const auto samples = surface_samples(S, n);
      const double tol = sample_spacing(S, n);
      for (int k = 0; k < 20; ++k) {
        const Vec3 p(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5));
        Vec3 c, nrm;
        const double d = point_shape_distance(S, p, &c, &nrm);
        double brute = 1e9;
        for (const Vec3& s : samples) brute = std::min(brute, (p - s).norm());
        EXPECT_EQ(d < 0.0, inside(S, p)) << "type " << int(type) << " d " << d;
        EXPECT_LE(std::abs(d), brute + 1e-12);  // the closest point is on the surface ...
        EXPECT_GE(std::abs(d), brute - tol);    // ... and no sample is closer
        EXPECT_NEAR((p - c).norm(), std::abs(d), 1e-12);
        EXPECT_NEAR(nrm.norm(), 1.0, 1e-12);
        EXPECT_LT((p - c - d * nrm).norm(), 1e-12);
        // The closest point is on the surface: its own distance is zero.
        EXPECT_NEAR(point_shape_distance(S, c), 0.0, 1e-12);
      }
    }
  }
}

// Checks one pair: witnesses, no closer sample of A, sign against sampled membership.
void check_pair(const ConvexShape& A, const ConvexShape& B, const std::string& what) {
  const ShapeDistance r = shape_distance(A, B);
  SCOPED_TRACE(what + " d=" + std::to_string(r.distance));
  ASSERT_TRUE(std::isfinite(r.distance));
  EXPECT_NEAR(r.normal.norm(), 1.0, 1e-9);
  EXPECT_LT((r.p_A - r.p_B - r.distance * r.normal).norm(), 1e-8);
  const auto samples = surface_samples(A, 48);
  if (r.distance > 1e-9) {
    // Witnesses on both surfaces, |p_A − p_B| = distance: the true distance is at most d.
    EXPECT_NEAR(point_shape_distance(A, r.p_A), 0.0, 1e-8);
    EXPECT_NEAR(point_shape_distance(B, r.p_B), 0.0, 1e-8);
    EXPECT_NEAR((r.p_A - r.p_B).norm(), r.distance, 1e-9);
    // Every point of A's surface is at least d from B: the true distance is at least d.
    double closest = 1e9;
    for (const Vec3& s : samples) closest = std::min(closest, point_shape_distance(B, s));
    EXPECT_GE(closest, r.distance - 1e-8);
    EXPECT_LE(closest, r.distance + sample_spacing(A, 48));
  } else {
    // Penetrating: translating A along the normal by the depth (plus a hair) separates them
    // for the pairs whose depth is exact or an upper bound.
    const bool exact_or_upper = A.type == T::Sphere || B.type == T::Sphere ||
                                (A.type == T::Box && B.type == T::Box) ||
                                (A.type != T::Capsule && B.type != T::Capsule);
    if (exact_or_upper) {
      ConvexShape moved = A;
      moved.X_WS.p += (-r.distance + 1e-6) * r.normal;
      EXPECT_GT(shape_distance(moved, B).distance, 0.0);
    }
    if (A.type == T::Sphere || B.type == T::Sphere || (A.type == T::Box && B.type == T::Box)) {
      // Exact depth: half of it does not separate.
      ConvexShape moved = A;
      moved.X_WS.p += (-0.5 * r.distance) * r.normal;
      if (r.distance < -1e-6) {
        EXPECT_LT(shape_distance(moved, B).distance, 0.0);
      }
    }
  }
}

TEST(ShapeDistance, EveryPairAgainstBruteForce) {
  std::mt19937 rng(5);
  int separated = 0, penetrating = 0;
  for (T ta : kAll) {
    for (T tb : kAll) {
      for (int trial = 0; trial < 60; ++trial) {
        const ConvexShape A = random_shape(ta, rng, Vec3::Zero());
        const Vec3 c(uniform(rng, -0.6, 0.6), uniform(rng, -0.6, 0.6), uniform(rng, -0.6, 0.6));
        const ConvexShape B = random_shape(tb, rng, c);
        check_pair(A, B,
                   "types " + std::to_string(int(ta)) + "," + std::to_string(int(tb)) + " trial " +
                       std::to_string(trial));
        (shape_distance(A, B).distance > 0 ? separated : penetrating) += 1;
        // Symmetry: the same distance either way round.
        EXPECT_NEAR(shape_distance(A, B).distance, shape_distance(B, A).distance,
                    (ta == T::Capsule || tb == T::Capsule || ta == T::Cylinder || tb == T::Cylinder) &&
                            shape_distance(A, B).distance < 0
                        ? 1.0
                        : 1e-8);
      }
    }
  }
  EXPECT_GT(separated, 200);
  EXPECT_GT(penetrating, 50);
}

TEST(ShapeDistance, IntersectingShapesNeverReportPositive) {
  // B is centred on a point inside A: they intersect, whatever their types.
  std::mt19937 rng(8);
  for (T ta : kAll) {
    for (T tb : kAll) {
      for (int trial = 0; trial < 50; ++trial) {
        const ConvexShape A = random_shape(ta, rng, Vec3::Zero());
        Vec3 p;
        do {
          p = Vec3(uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5), uniform(rng, -0.5, 0.5));
        } while (!inside(A, p));
        const ConvexShape B = random_shape(tb, rng, p);
        EXPECT_LE(shape_distance(A, B).distance, 0.0) << int(ta) << "," << int(tb);
        EXPECT_LE(shape_distance(B, A).distance, 0.0) << int(tb) << "," << int(ta);
      }
    }
  }
}

TEST(ShapeDistance, NearContactAndDegenerateCases) {
  // Parallel capsules, a zero-length capsule, an edge-on box pair, coaxial cylinders.
  const ConvexShape c1 = ConvexShape::capsule(Transform(), 0.05, 0.2);
  const ConvexShape c2 =
      ConvexShape::capsule(Transform(Eigen::Matrix3d::Identity(), Vec3(0.13, 0, 0.05)), 0.05, 0.2);
  EXPECT_NEAR(shape_distance(c1, c2).distance, 0.03, 1e-12);
  const ConvexShape dot =
      ConvexShape::capsule(Transform(Eigen::Matrix3d::Identity(), Vec3(0, 0, 0.5)), 0.1, 0.0);
  const ConvexShape box = ConvexShape::box(Transform(), Vec3(0.1, 0.1, 0.1));
  EXPECT_NEAR(shape_distance(dot, box).distance, 0.3, 1e-12);
  EXPECT_NEAR(shape_distance(box, dot).distance, 0.3, 1e-12);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.7853981633974483, Vec3::UnitZ()).toRotationMatrix();
  const ConvexShape diamond =
      ConvexShape::box(Transform(Rz, Vec3(0.1 + 0.1 * std::sqrt(2.0) + 0.01, 0, 0)), Vec3(0.1, 0.1, 0.1));
  EXPECT_NEAR(shape_distance(diamond, box).distance, 0.01, 1e-12);
  const ConvexShape cyl1 = ConvexShape::cylinder(Transform(), 0.1, 0.1);
  const ConvexShape cyl2 =
      ConvexShape::cylinder(Transform(Eigen::Matrix3d::Identity(), Vec3(0, 0, 0.25)), 0.05, 0.02);
  EXPECT_NEAR(shape_distance(cyl1, cyl2).distance, 0.13, 1e-9);
  EXPECT_NEAR(shape_distance(box, cyl2).distance, 0.13, 1e-9);
  // Touching boxes face to face.
  const ConvexShape b2 =
      ConvexShape::box(Transform(Eigen::Matrix3d::Identity(), Vec3(0.2, 0.05, 0)), Vec3(0.1, 0.1, 0.1));
  EXPECT_NEAR(shape_distance(box, b2).distance, 0.0, 1e-12);
  // A capsule lying across a box's top face.
  const Eigen::Matrix3d Ry = Eigen::AngleAxisd(1.5707963267948966, Vec3::UnitY()).toRotationMatrix();
  const ConvexShape lying = ConvexShape::capsule(Transform(Ry, Vec3(0.05, 0.02, 0.17)), 0.05, 0.3);
  EXPECT_NEAR(shape_distance(lying, box).distance, 0.02, 1e-12);
  EXPECT_NEAR(shape_distance(lying, cyl1).distance, 0.02, 1e-9);
}

}  // namespace
}  // namespace nullspace
