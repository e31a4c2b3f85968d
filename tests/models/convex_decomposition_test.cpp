// Concave meshes as several hulls: a closed U (three convex boxes' worth of solid) splits into
// parts whose hulls contain every point of the solid, stay close to its volume and leave the
// notch free; convex meshes stay one hull without a search; the loader makes one collision shape
// per part, each with a cover that contains it.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <random>

#include "../mesh_util.hpp"
#include "../temp_dir.hpp"
#include "nullspace/models/convex_decomposition.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/models/robot_model.hpp"

namespace nullspace {
namespace {

using Vec3 = Eigen::Vector3d;

// The U of test::u_mesh with a = 0.1, b = 0.08, t = 0.03, hz = 0.02 (metres).
constexpr double kA = 0.1, kB = 0.08, kT = 0.03, kHz = 0.02;

bool in_u(const Vec3& p) {
  if (std::abs(p.z()) > kHz || std::abs(p.x()) > kA || std::abs(p.y()) > kB) return false;
  return p.y() <= -kB + kT || p.x() <= -kA + kT || p.x() >= kA - kT;
}

MeshPoints load_u(const test::TempDir& dir) {
  const std::string path = dir.file("u.stl");
  test::write_stl(path, test::u_mesh(kA, kB, kT, kHz));
  return load_mesh_points(path, Vec3::Ones(), "u");
}

// Signed distance from p to the union of the parts' hulls (negative inside one).
double union_distance(const std::vector<ConvexHull>& hulls, const std::vector<Vec3>& centres, const Vec3& p) {
  double d = 1e9;
  for (std::size_t k = 0; k < hulls.size(); ++k) d = std::min(d, hulls[k].plane_distance(p - centres[k]));
  return d;
}

// The parts' hulls and where their frames are (convex_hull re-centres each).
void hull_parts(const ConvexDecomposition& dec, std::vector<ConvexHull>& hulls, std::vector<Vec3>& centres) {
  for (const auto& points : dec.parts) {
    Vec3 c;
    hulls.push_back(convex_hull(points, "part", c));
    centres.push_back(c);
  }
}

TEST(ConvexDecomposition, AClosedUSplitsIntoPartsThatCoverItAndLeaveTheNotchFree) {
  test::TempDir dir;
  const MeshPoints mesh = load_u(dir);
  const ConvexDecomposition dec = decompose_convex(mesh, 8, 0.1, "u");
  EXPECT_TRUE(dec.closed);
  const double volume = 2 * kHz * (2 * kA * kT + 4 * kB * kT - 2 * kT * kT);
  EXPECT_NEAR(dec.mesh_volume, volume, 1e-6 * volume);
  EXPECT_NEAR(dec.hull_volume, 2 * kA * 2 * kB * 2 * kHz, 1e-6 * volume);  // the hull fills the notch
  ASSERT_GE(dec.parts.size(), 3u);
  EXPECT_LE(dec.parts.size(), 8u);
  EXPECT_LT(dec.parts_volume, 1.25 * volume) << dec.parts.size() << " parts";

  std::vector<ConvexHull> hulls;
  std::vector<Vec3> centres;
  hull_parts(dec, hulls, centres);
  // Every vertex of the mesh and every sampled point of the solid lies in some part's hull.
  for (const Vec3& v : mesh.points) EXPECT_LE(union_distance(hulls, centres, v), 1e-9) << v.transpose();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(-kA, kA), uy(-kB, kB), uz(-kHz, kHz);
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Vec3 p(ux(rng), uy(rng), uz(rng));
    if (!in_u(p)) continue;
    ++inside;
    ASSERT_LE(union_distance(hulls, centres, p), 1e-9) << p.transpose();
  }
  EXPECT_GT(inside, 5000);
  // The notch stays free: its middle, 4 cm from the inner walls, is outside every part's hull.
  EXPECT_GT(union_distance(hulls, centres, Vec3(0.0, 0.02, 0.0)), 0.01);
  // Same input, same parts.
  const ConvexDecomposition again = decompose_convex(mesh, 8, 0.1, "u");
  EXPECT_EQ(again.parts, dec.parts);
}

// A jack (a cube with an arm of two cubes on each of its six faces): its parts come from cuts that
// nest three deep, where three planes meet inside the solid. Every sampled point of the solid is
// still in some part's hull (each cut's cap goes to both halves).
TEST(ConvexDecomposition, NestedCutsOfAJackStillCoverItsSolid) {
  std::vector<std::array<int, 3>> cells = {{0, 0, 0}};
  for (int axis = 0; axis < 3; ++axis) {
    for (int side : {-1, 1}) {
      for (int k = 1; k <= 2; ++k) {
        std::array<int, 3> c = {0, 0, 0};
        c[axis] = side * k;
        cells.push_back(c);
      }
    }
  }
  const double size = 0.02;
  test::TempDir dir;
  test::write_stl(dir.file("jack.stl"), test::voxel_mesh(cells, size));
  const MeshPoints mesh = load_mesh_points(dir.file("jack.stl"), Vec3::Ones(), "jack");
  const ConvexDecomposition dec = decompose_convex(mesh, 8, 0.1, "jack");
  ASSERT_TRUE(dec.closed);
  EXPECT_NEAR(dec.mesh_volume, 13 * std::pow(size, 3), 1e-6 * 13 * std::pow(size, 3));  // float STL
  ASSERT_GE(dec.parts.size(), 4u);
  std::vector<ConvexHull> hulls;
  std::vector<Vec3> centres;
  hull_parts(dec, hulls, centres);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0.0, size);
  for (const auto& c : cells) {
    for (int i = 0; i < 400; ++i) {
      const Vec3 p(c[0] * size + u(rng), c[1] * size + u(rng), c[2] * size + u(rng));
      ASSERT_LE(union_distance(hulls, centres, p), 1e-9)
          << p.transpose() << " in cell " << c[0] << " " << c[1] << " " << c[2];
    }
  }
  EXPECT_LT(dec.parts_volume, 0.5 * dec.hull_volume);  // far tighter than the one hull
}

TEST(ConvexDecomposition, ConvexMeshesStayOneHull) {
  test::TempDir dir;
  for (const auto& [name, triangles] : {std::pair{"box", test::box_mesh(Vec3(0.1, 0.05, 0.02))},
                                        std::pair{"sphere", test::sphere_mesh(0.05, 12, 24)}}) {
    const std::string path = dir.file(std::string(name) + ".stl");
    test::write_stl(path, triangles);
    const MeshPoints mesh = load_mesh_points(path, Vec3::Ones(), name);
    const ConvexDecomposition dec = decompose_convex(mesh, 8, 0.1, name);
    EXPECT_TRUE(dec.closed) << name;
    EXPECT_EQ(dec.parts.size(), 1u) << name;
    EXPECT_NEAR(dec.parts_volume, dec.hull_volume, 1e-12) << name;
  }
  // An open surface (the U without one wall) has no inside to keep: one hull covers it.
  std::vector<test::Triangle> open = test::u_mesh(kA, kB, kT, kHz);
  open.pop_back();
  open.pop_back();
  test::write_stl(dir.file("open.stl"), open);
  const MeshPoints mesh = load_mesh_points(dir.file("open.stl"), Vec3::Ones(), "open");
  const ConvexDecomposition dec = decompose_convex(mesh, 8, 0.1, "open");
  EXPECT_FALSE(dec.closed);
  EXPECT_EQ(dec.parts.size(), 1u);
  // One part asked for: one part, however concave.
  EXPECT_EQ(decompose_convex(load_u(dir), 1, 0.1, "u").parts.size(), 1u);
}

TEST(ConvexDecomposition, TheLoaderMakesOneCoveredHullPerPart) {
  test::TempDir dir;
  test::write_stl(dir.file("u.stl"), test::u_mesh(kA, kB, kT, kHz));
  const std::string urdf = dir.write(
      "r.urdf",
      "<robot name=\"r\"><link name=\"base\"/><link name=\"jaw\"><collision><origin xyz=\"0.3 0 0\"/>"
      "<geometry><mesh filename=\"u.stl\"/></geometry></collision></link>"
      "<joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"jaw\"/><axis xyz=\"0 0 1\"/>"
      "<limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>");
  const RobotModel model = RobotModel::from_urdf_file(urdf);
  std::vector<const CollisionShape*> parts;
  for (const CollisionShape& s : model.collision_shapes()) {
    if (s.type == CollisionShape::Type::Hull) parts.push_back(&s);
  }
  ASSERT_GE(parts.size(), 3u);
  for (std::size_t k = 0; k < parts.size(); ++k) {
    const ConvexHull& h = *parts[k]->hull;
    EXPECT_EQ(h.part, static_cast<int>(k));
    EXPECT_EQ(h.parts, static_cast<int>(parts.size()));
    EXPECT_GE(h.spheres.size(), 1u);
    EXPECT_LE(h.spheres.size(), 8u);
    // The cover contains the hull's vertices.
    for (const Vec3& v : h.vertices) {
      double outside = 1e9;
      for (const Eigen::Vector4d& s : h.spheres) outside = std::min(outside, (v - s.head<3>()).norm() - s[3]);
      EXPECT_LE(outside, 1e-9);
    }
  }
  ModelOptions one;
  one.convex_parts = 1;
  const RobotModel single = RobotModel::from_urdf_file(urdf, one);
  int hulls = 0;
  for (const CollisionShape& s : single.collision_shapes()) hulls += s.type == CollisionShape::Type::Hull;
  EXPECT_EQ(hulls, 1);
}

}  // namespace
}  // namespace nullspace
