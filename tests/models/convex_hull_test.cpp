// Mesh collision geometry in the model: meshes read, hulls built, sphere covers that contain
// the hull, package:// and relative paths resolved, a missing mesh one clear error.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include "../mesh_util.hpp"
#include "../temp_dir.hpp"
#include "../test_util.hpp"
#include "nullspace/models/convex_hull.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/models/robot_model.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;

fs::path scratch(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("nullspace_hull_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Random points inside the hull (rejection sampling in its bounding box).
std::vector<Eigen::Vector3d> interior_points(const ConvexHull& hull, int count, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-hull.radius, hull.radius);
  std::vector<Eigen::Vector3d> out;
  while (static_cast<int>(out.size()) < count) {
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    if (hull.plane_distance(p) <= 0.0) out.push_back(p);
  }
  return out;
}

// The largest distance by which a point is outside every sphere of the cover (<= 0: covered).
double uncovered(const ConvexHull& hull, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector4d& s : hull.spheres) best = std::min(best, (p - s.head<3>()).norm() - s[3]);
  return best;
}

void expect_cover_contains_hull(const ConvexHull& hull, const std::string& what) {
  ASSERT_FALSE(hull.spheres.empty()) << what;
  double worst = -1.0;
  for (const Eigen::Vector3d& v : hull.vertices) worst = std::max(worst, uncovered(hull, v));
  // Points on the hull's edges, where two cells' parts meet, and inside.
  for (const auto& e : hull.edges) {
    for (int k = 0; k <= 20; ++k) {
      const double t = k / 20.0;
      worst = std::max(worst, uncovered(hull, (1 - t) * hull.vertices[e[0]] + t * hull.vertices[e[1]]));
    }
  }
  std::mt19937 rng(7);
  for (const Eigen::Vector3d& p : interior_points(hull, 2000, rng))
    worst = std::max(worst, uncovered(hull, p));
  EXPECT_LE(worst, 1e-9) << what << ": a hull point outside the sphere cover";
}

TEST(ConvexHull, ABoxMeshIsItsEightCornersSixFacesAndItsVolume) {
  const fs::path dir = scratch("box");
  const Eigen::Vector3d h(0.1, 0.05, 0.2);
  test::write_stl((dir / "box.stl").string(), test::box_mesh(h));
  const MeshPoints points =
      load_mesh_points((dir / "box.stl").string(), Eigen::Vector3d::Ones(), "test mesh");
  EXPECT_EQ(points.triangles, 12);
  // Shifted, so that the hull's re-centring shows.
  std::vector<Eigen::Vector3d> shifted;
  for (const auto& p : points.points) shifted.push_back(p + Eigen::Vector3d(1, 2, 3));
  Eigen::Vector3d centre;
  const ConvexHull hull = convex_hull(shifted, "test mesh", centre);
  EXPECT_EQ(hull.vertices.size(), 8u);
  // Triangles: two per side, on six distinct planes; 12 box edges and 6 diagonals.
  EXPECT_EQ(hull.normals.size(), 12u);
  EXPECT_EQ(hull.edges.size(), 18u);
  int distinct = 0;
  for (std::size_t i = 0; i < hull.normals.size(); ++i) {
    bool seen = false;
    for (std::size_t j = 0; j < i; ++j) seen = seen || hull.normals[i].dot(hull.normals[j]) > 1.0 - 1e-9;
    distinct += !seen;
  }
  EXPECT_EQ(distinct, 6);
  // Mesh files hold single-precision coordinates (assimp reads them as float): 1e-7 m.
  EXPECT_NEAR((centre - Eigen::Vector3d(1, 2, 3)).norm(), 0.0, 1e-6);
  EXPECT_NEAR(hull.volume, 8.0 * h.prod(), 1e-9);
  EXPECT_NEAR(hull.radius, h.norm(), 1e-7);
  // The faces are the box's: the plane distance of a point is the box's signed distance inside.
  EXPECT_NEAR(hull.plane_distance(Eigen::Vector3d(0.0, 0.0, 0.15)), -0.05, 1e-7);
  EXPECT_NEAR(hull.plane_distance(Eigen::Vector3d(0.0, 0.08, 0.0)), 0.03, 1e-7);
}

TEST(ConvexHull, TheSphereCoverContainsEveryHullPointWithinItsBudget) {
  const fs::path dir = scratch("cover");
  test::write_stl((dir / "cyl.stl").string(), test::cylinder_mesh(0.05, 0.2, 24));
  test::write_stl((dir / "box.stl").string(), test::box_mesh({0.3, 0.02, 0.1}));
  for (const char* name : {"cyl.stl", "box.stl"}) {
    const MeshPoints points = load_mesh_points((dir / name).string(), Eigen::Vector3d::Ones(), name);
    Eigen::Vector3d centre;
    ConvexHull hull = convex_hull(points.points, name, centre);
    double previous = std::numeric_limits<double>::infinity();
    for (int budget : {1, 4, 8, 16}) {
      cover_with_spheres(hull, budget);
      EXPECT_LE(static_cast<int>(hull.spheres.size()), budget) << name;
      expect_cover_contains_hull(hull, std::string(name) + " budget " + std::to_string(budget));
      // A larger budget never makes the largest sphere larger.
      double largest = 0.0;
      for (const auto& s : hull.spheres) largest = std::max(largest, s[3]);
      EXPECT_LE(largest, previous * (1 + 1e-9)) << name << " budget " << budget;
      previous = largest;
    }
  }
}

TEST(ConvexHull, AFlatMeshIsAnErrorThatNamesIt) {
  std::vector<Eigen::Vector3d> flat{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}};
  Eigen::Vector3d centre;
  try {
    convex_hull(flat, "link 'l': collision mesh 'flat.stl'", centre);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'l': collision mesh 'flat.stl'"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("no volume"), std::string::npos) << e.what();
  }
}

// Found by fuzzing (tests/fuzz/regressions/mesh/): one character changed in a COLLADA file's index
// list, or an attribute repeated, made Assimp allocate gigabytes for a 1 kB file. Such a file is
// refused before Assimp reads it, with the element and its line.
TEST(ConvexHull, ACorruptedColladaFileIsRefusedBeforeAssimpReadsIt) {
  const test::TempDir dir;
  auto collada = [](const std::string& positions, const std::string& indices, const std::string& count) {
    return R"(<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_geometries><geometry id="g"><mesh>
    <source id="s"><float_array id="a" count=")" +
           count + R"(">)" + positions + R"(</float_array>
      <technique_common><accessor source="#a" count="4" stride="3"><param name="X" type="float"/>
        <param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#s"/></vertices>
    <triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/><p>)" +
           indices + R"(</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="vs"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
  </library_visual_scenes><scene><instance_visual_scene url="#vs"/></scene>
</COLLADA>
)";
  };
  const std::string positions = "0 0 0 1 0 0 0 1 0 0 0 1", indices = "0 2 1 0 1 3 0 3 2 1 2 3";
  auto load = [&](const std::string& text) {
    std::ofstream(dir.path() + "/m.dae") << text;
    return load_mesh_points(dir.path() + "/m.dae", Eigen::Vector3d::Ones(), "test mesh");
  };
  EXPECT_EQ(load(collada(positions, indices, "12")).triangles, 4);  // the well-formed tetrahedron
  EXPECT_EQ(load("\xEF\xBB\xBF" + collada(positions, indices, "12")).triangles, 4);  // with a byte order mark
  auto expect_refused = [&](const std::string& text, const std::string& fragment) {
    try {
      load(text);
      FAIL() << "no error; expected " << fragment;
    } catch (const ModelError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_refused(collada(positions, "0 2 1 0 1\"3 0 3 2 1 2 3", "12"), "<p>: '1\"3' is not a whole number");
  expect_refused(collada(positions, indices, "1000000000"), "count=\"1000000000\"");
  expect_refused(collada(positions, indices, "11"), "count=\"11\" but 12 numbers");
  expect_refused(collada("0 0 0 1 0 0 0 1 0 0 0 x", indices, "12"), "'x' is not a number");
  std::string repeated = collada(positions, indices, "12");
  repeated.insert(repeated.find("version=\"1.4.1\""), "version=\"1\" ");
  expect_refused(repeated, "malformed XML");
}

std::string mesh_urdf(const std::string& filename, const std::string& scale = "") {
  return "<robot name=\"m\">\n"
         "  <link name=\"base\"/>\n"
         "  <link name=\"arm\">\n"
         "    <collision>\n"
         "      <origin xyz=\"0 0 0.5\"/>\n"
         "      <geometry><mesh filename=\"" +
         filename + "\"" + (scale.empty() ? "" : " scale=\"" + scale + "\"") +
         "/></geometry>\n"
         "    </collision>\n"
         "  </link>\n"
         "  <joint name=\"j\" type=\"revolute\"><parent link=\"base\"/><child link=\"arm\"/><axis xyz=\"0 0 "
         "1\"/>\n"
         "    <limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n"
         "</robot>\n";
}

const CollisionShape& only_hull(const RobotModel& m) {
  EXPECT_EQ(m.collision_shapes().size(), 1u);
  return m.collision_shapes().front();
}

TEST(UrdfMeshes, ARelativeMeshIsReadBesideTheUrdfWithItsScaleAndOrigin) {
  const fs::path dir = scratch("relative");
  fs::create_directories(dir / "meshes");
  test::write_stl((dir / "meshes" / "b.stl").string(), test::box_mesh({0.1, 0.1, 0.1}));
  std::ofstream(dir / "robot.urdf") << mesh_urdf("meshes/b.stl", "2 1 0.5");
  const RobotModel m = RobotModel::from_urdf_file((dir / "robot.urdf").string());
  const CollisionShape& s = only_hull(m);
  ASSERT_EQ(s.type, CollisionShape::Type::Hull);
  ASSERT_TRUE(s.hull);
  EXPECT_FALSE(s.generated);
  EXPECT_NEAR(s.hull->volume, 0.4 * 0.2 * 0.1, 1e-9);
  EXPECT_NEAR((s.X_BS.p - Eigen::Vector3d(0, 0, 0.5)).norm(), 0.0, 1e-7);
  EXPECT_EQ(s.hull->mesh_triangles, 12);
}

TEST(UrdfMeshes, PackageUrisResolveFromTheOptionsThenThePackagePathThenRosPackagePath) {
  const fs::path dir = scratch("package");
  fs::create_directories(dir / "ws" / "my_robot" / "meshes");
  test::write_stl((dir / "ws" / "my_robot" / "meshes" / "b.stl").string(), test::box_mesh({0.1, 0.2, 0.3}));
  const std::string xml = mesh_urdf("package://my_robot/meshes/b.stl");
  {
    ModelOptions o;
    o.packages["my_robot"] = (dir / "ws" / "my_robot").string();
    EXPECT_NEAR(only_hull(RobotModel::from_urdf_string(xml, "m.urdf", o)).hull->volume, 0.048, 1e-8);
  }
  {
    ModelOptions o;
    o.package_path = {(dir / "elsewhere").string(), (dir / "ws").string()};
    EXPECT_NEAR(only_hull(RobotModel::from_urdf_string(xml, "m.urdf", o)).hull->volume, 0.048, 1e-8);
  }
  {
    const char* old = std::getenv("ROS_PACKAGE_PATH");
    const std::string saved = old ? old : "";
    ::setenv("ROS_PACKAGE_PATH", ("/nonexistent:" + (dir / "ws" / "my_robot").string()).c_str(), 1);
    EXPECT_NEAR(only_hull(RobotModel::from_urdf_string(xml, "m.urdf")).hull->volume, 0.048, 1e-8);
    if (old) {
      ::setenv("ROS_PACKAGE_PATH", saved.c_str(), 1);
    } else {
      ::unsetenv("ROS_PACKAGE_PATH");
    }
  }
}

TEST(UrdfMeshes, AMissingMeshIsOneErrorNamingTheLinkThePathAndTheLine) {
  const fs::path dir = scratch("missing");
  std::ofstream(dir / "robot.urdf") << mesh_urdf("package://nowhere/meshes/gone.stl");
  const std::string urdf = (dir / "robot.urdf").string();
  try {
    RobotModel::from_urdf_file(urdf);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
    EXPECT_EQ(what.rfind(urdf + ":6:", 0), 0u) << what;  // the <mesh> element's line
    EXPECT_NE(what.find("link 'arm'"), std::string::npos) << what;
    EXPECT_NE(what.find("package://nowhere/meshes/gone.stl"), std::string::npos) << what;
    EXPECT_NE(what.find("ROS_PACKAGE_PATH"), std::string::npos) << what;
  }
  // The fallback, when asked for: the skeleton, with a warning.
  ModelOptions o;
  o.missing_meshes_as_skeleton = true;
  const RobotModel m = RobotModel::from_urdf_file(urdf, o);
  ASSERT_FALSE(m.collision_shapes().empty());
  EXPECT_TRUE(m.collision_shapes().front().generated);
  bool warned = false;
  for (const auto& w : m.warnings()) warned = warned || w.find("gone.stl") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(UrdfMeshes, AFileThatIsNotAMeshIsAnError) {
  const fs::path dir = scratch("notmesh");
  std::ofstream(dir / "junk.stl") << "this is not a mesh\n";
  std::ofstream(dir / "robot.urdf") << mesh_urdf("junk.stl");
  try {
    RobotModel::from_urdf_file((dir / "robot.urdf").string());
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("link 'arm'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("junk.stl"), std::string::npos) << e.what();
  }
}

TEST(UrdfMeshes, TheRealPandaHullsContainTheirMeshesAndTheCoversContainTheHulls) {
  const std::string urdf = test::real_robot_path("panda_arm.urdf");
  const RobotModel m = RobotModel::from_urdf_file(urdf);
  // Each mesh's hulls (its parts, for a concave mesh), in the link frame.
  std::map<std::string, std::vector<const CollisionShape*>> by_mesh;
  for (const CollisionShape& s : m.collision_shapes()) {
    ASSERT_EQ(s.type, CollisionShape::Type::Hull) << m.frames()[s.frame].name;
    const ConvexHull& h = *s.hull;
    EXPECT_GT(h.mesh_triangles, 100);
    EXPECT_LE(static_cast<int>(h.spheres.size()), ModelOptions{}.sphere_budget);
    expect_cover_contains_hull(h, h.source);
    by_mesh[h.source].push_back(&s);
  }
  ASSERT_EQ(by_mesh.size(), 8u);  // link0 … link7
  for (const auto& [source, shapes] : by_mesh) {
    EXPECT_EQ(static_cast<int>(shapes.size()), shapes[0]->hull->parts) << source;
    // Every mesh vertex inside one of the mesh's hulls (the Panda's collision origins are the
    // link frames).
    const MeshPoints points = load_mesh_points(source, Eigen::Vector3d::Ones(), "panda mesh");
    double worst = -1.0;
    for (const Eigen::Vector3d& p : points.points) {
      double d = 1e9;
      for (const CollisionShape* s : shapes) {
        const Transform X_LS = m.frames()[s->frame].X_BF.inverse() * s->X_BS;  // hull frame in the link frame
        d = std::min(d, s->hull->plane_distance(X_LS.inverse() * p));
      }
      worst = std::max(worst, d);
    }
    EXPECT_LE(worst, 1e-9) << source;
  }
  // The base is concave (its mesh holds 55 % of its hull's volume): two convex parts that hold
  // the mesh's volume to 0.1 %; every other link is one hull.
  const auto& base = by_mesh.at(test::real_robot_path("meshes/collision/link0.stl"));
  ASSERT_EQ(base.size(), 2u);
  EXPECT_NEAR(base[0]->hull->volume + base[1]->hull->volume, 2.9965e-3, 3e-6);
}

TEST(UrdfMeshes, SkeletonModeKeepsTheCapsulesOfBefore) {
  ModelOptions o;
  o.meshes = ModelOptions::Meshes::Skeleton;
  const RobotModel m = RobotModel::from_urdf_file(test::real_robot_path("panda_arm.urdf"), o);
  for (const CollisionShape& s : m.collision_shapes()) {
    EXPECT_TRUE(s.generated);
    EXPECT_NE(s.type, CollisionShape::Type::Hull);
  }
}

}  // namespace
}  // namespace nullspace
