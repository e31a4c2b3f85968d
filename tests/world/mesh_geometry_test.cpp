// Mesh collision geometry in the world: a box, a cylinder and a sphere written as STL meshes
// give the distances of the primitives they stand for, against every obstacle shape; on the
// real Panda URDF a ball placed 10 mm from a link's collision mesh is reported at 10 mm.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <fstream>
#include <random>

#include "../mesh_util.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/shape_distance.hpp"
#include "nullspace/world/simulation.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;
using T = ConvexShape::Type;
using Vec3 = Eigen::Vector3d;

using test::random_rotation;
using test::uniform;

ConvexHull hull_of(const std::vector<test::Triangle>& mesh, const std::string& name) {
  const fs::path path = fs::temp_directory_path() / ("nullspace_mesh_geometry_" + name + ".stl");
  test::write_stl(path.string(), mesh);
  const MeshPoints points = load_mesh_points(path.string(), Vec3::Ones(), name);
  Eigen::Vector3d centre;
  ConvexHull hull = convex_hull(points.points, name, centre);
  EXPECT_LT(centre.norm(), 1e-6) << name;  // the meshes are centred: the hull frame is the primitive's
  cover_with_spheres(hull, 8);
  fs::remove(path);
  return hull;
}

ConvexShape obstacle(int kind, std::mt19937& rng, const Vec3& centre) {
  const Transform X(random_rotation(rng), centre);
  switch (kind) {
    case 0:
      return ConvexShape::sphere(centre, uniform(rng, 0.02, 0.15));
    case 1:
      return ConvexShape::capsule(X, uniform(rng, 0.02, 0.1), uniform(rng, 0.0, 0.2));
    case 2:
      return ConvexShape::box(
          X, Vec3(uniform(rng, 0.01, 0.2), uniform(rng, 0.01, 0.2), uniform(rng, 0.01, 0.2)));
    default:
      return ConvexShape::cylinder(X, uniform(rng, 0.02, 0.15), uniform(rng, 0.01, 0.2));
  }
}

// Mesh files hold single-precision coordinates (assimp reads them as float).
constexpr double kFloat = 1e-7;  // m

struct Case {
  std::string name;
  ConvexHull hull;
  ConvexShape primitive;  // in the hull's frame at the identity
  double below, above;    // the hull's distances lie in [d − below, d + above] of the primitive's
};

std::vector<Case> cases() {
  std::vector<Case> out;
  const Vec3 h(0.08, 0.05, 0.12);
  out.push_back({"box", hull_of(test::box_mesh(h), "box"), ConvexShape::box(Transform{}, h), kFloat, kFloat});
  // Circumscribed prism: it contains the cylinder and exceeds it by at most r (1/cos(π/n) − 1).
  const double r = 0.06, hz = 0.1;
  const int sides = 64;
  out.push_back({"cylinder", hull_of(test::cylinder_mesh(r, hz, sides), "cylinder"),
                 ConvexShape::cylinder(Transform{}, r, hz), r * (1.0 / std::cos(M_PI / sides) - 1.0) + kFloat,
                 kFloat});
  // Inscribed UV sphere: between the ball of radius R and the ball of its smallest face offset.
  const double R = 0.07;
  ConvexHull s = hull_of(test::sphere_mesh(R, 32, 64), "sphere");
  const double inner = *std::min_element(s.offsets.begin(), s.offsets.end());
  out.push_back({"sphere", std::move(s), ConvexShape::sphere(Vec3::Zero(), R), kFloat, R - inner + kFloat});
  return out;
}

TEST(MeshGeometry, HullsOfPrimitiveMeshesGiveThePrimitivesDistancesAgainstEveryObstacleShape) {
  std::mt19937 rng(3);
  int separated = 0, overlapping = 0;
  for (const Case& c : cases()) {
    for (int trial = 0; trial < 400; ++trial) {
      const Transform X(random_rotation(rng), Vec3(uniform(rng, -0.1, 0.1), uniform(rng, -0.1, 0.1), 0.0));
      const ConvexShape hull = ConvexShape::convex_hull(X, &c.hull);
      ConvexShape prim = c.primitive;
      prim.X_WS = X * c.primitive.X_WS;
      const int kind = trial % 4;
      const ConvexShape o = obstacle(
          kind, rng, Vec3(uniform(rng, -0.35, 0.35), uniform(rng, -0.35, 0.35), uniform(rng, -0.35, 0.35)));
      const double d_prim = shape_distance(prim, o).distance;
      for (bool hull_first : {true, false}) {
        const ShapeDistance d = hull_first ? shape_distance(hull, o) : shape_distance(o, hull);
        if (d_prim > c.above) {
          ++separated;
          EXPECT_GE(d.distance, d_prim - c.below) << c.name << " kind " << kind << " trial " << trial;
          EXPECT_LE(d.distance, d_prim + c.above) << c.name << " kind " << kind << " trial " << trial;
          // The witness points are a pair at that distance, on the two shapes.
          EXPECT_NEAR((d.p_A - d.p_B).norm(), d.distance, 1e-7) << c.name;
          const Vec3 on_hull = hull_first ? d.p_A : d.p_B;
          EXPECT_LE(point_shape_distance(hull, on_hull), 1e-7) << c.name;
        } else if (d_prim < -c.below - 1e-6) {
          ++overlapping;
          EXPECT_LT(d.distance, 0.0) << c.name << " kind " << kind << " trial " << trial;
        }
      }
    }
  }
  EXPECT_GT(separated, 1000);
  EXPECT_GT(overlapping, 200);
}

TEST(MeshGeometry, PointDistancesToAHullMatchTheBoxInsideAndOut) {
  const Vec3 h(0.08, 0.05, 0.12);
  const ConvexHull hull = hull_of(test::box_mesh(h), "box_points");
  std::mt19937 rng(5);
  for (int trial = 0; trial < 2000; ++trial) {
    const Transform X(random_rotation(rng),
                      Vec3(uniform(rng, -1, 1), uniform(rng, -1, 1), uniform(rng, -1, 1)));
    const Vec3 p = X * Vec3(uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2), uniform(rng, -0.2, 0.2));
    Vec3 c_hull, n_hull, c_box, n_box;
    const double d_hull = point_shape_distance(ConvexShape::convex_hull(X, &hull), p, &c_hull, &n_hull);
    const double d_box = point_shape_distance(ConvexShape::box(X, h), p, &c_box, &n_box);
    EXPECT_NEAR(d_hull, d_box, kFloat) << trial;
    if (std::abs(d_box) > 1e-5) {
      EXPECT_NEAR((c_hull - c_box).norm(), 0.0, 1e-6) << trial;
    }
  }
}

TEST(MeshGeometry, TwoHullsGiveTheBoxBoxDistance) {
  const Vec3 ha(0.08, 0.05, 0.12), hb(0.03, 0.1, 0.06);
  const ConvexHull a = hull_of(test::box_mesh(ha), "box_a"), b = hull_of(test::box_mesh(hb), "box_b");
  std::mt19937 rng(9);
  for (int trial = 0; trial < 1000; ++trial) {
    const Transform Xa(random_rotation(rng), Vec3::Zero());
    const Transform Xb(random_rotation(rng),
                       Vec3(uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3), uniform(rng, -0.3, 0.3)));
    const double d_box = shape_distance(ConvexShape::box(Xa, ha), ConvexShape::box(Xb, hb)).distance;
    const double d_hull =
        shape_distance(ConvexShape::convex_hull(Xa, &a), ConvexShape::convex_hull(Xb, &b)).distance;
    if (d_box > kFloat) {
      EXPECT_NEAR(d_hull, d_box, kFloat) << trial;
    } else if (d_box < -kFloat) {
      EXPECT_LT(d_hull, 0.0) << trial;
      EXPECT_GE(-d_hull, -d_box - kFloat) << trial;  // the overlap along the candidate axes bounds the depth
    }
  }
}

// The case: the real Panda at q = [0, −0.3, 0, −2.2, 0, 2.0, 0.8], a ball placed 10 mm
// from link 4's collision mesh.
TEST(MeshGeometry, TheRealPandaReportsABallTenMillimetresFromLinkFourAtTenMillimetres) {
  const RobotModel model = RobotModel::from_urdf_file(test::real_robot_path("panda_arm.urdf"));
  Eigen::VectorXd q(7);
  q << 0, -0.3, 0, -2.2, 0, 2.0, 0.8;
  RobotData data(model);
  forward_kinematics(model, data, q);
  const int link4 = model.frame_index("panda_link4");
  ASSERT_GE(link4, 0);
  const CollisionShape* mesh = nullptr;
  for (const CollisionShape& s : model.collision_shapes()) {
    if (s.frame == link4) mesh = &s;
  }
  ASSERT_NE(mesh, nullptr);
  ASSERT_EQ(mesh->type, CollisionShape::Type::Hull);
  const ConvexShape hull = ConvexShape::convex_hull(data.X_WB[mesh->body] * mesh->X_BS, mesh->hull.get());
  // Outward from the elbow: the hull's support point in direction u has u in its normal cone,
  // so the ball centre at s + (r + 10 mm) u is exactly 10 mm + r from the hull.
  const Vec3 u = Vec3(-1.0, 0.0, 0.6).normalized();
  const double r = 0.03;
  const Vec3 centre = hull.support(u) + (r + 0.010) * u;
  EXPECT_NEAR(point_shape_distance(hull, centre) - r, 0.010, 1e-6);

  SceneWorld world;
  world.bounds_min = Vec3(-1.5, -1.5, -0.5);
  world.bounds_max = Vec3(1.5, 1.5, 1.5);
  Obstacle ball;
  ball.name = "ball";
  ball.shape = ObstacleShape::Sphere;
  ball.radius = r;
  ball.X_WO = Transform(Eigen::Matrix3d::Identity(), centre);
  world.obstacles.push_back(ball);
  const CollisionSpace space(world, CollisionSpace::Options{});
  CollisionChecker checker(model, space);
  const StateCheck c = checker.check(q);
  EXPECT_NEAR(c.world_clearance, 0.010, 1e-6);
  EXPECT_EQ(model.frames()[model.collision_shapes()[c.shape].frame].name, "panda_link4");
  // The skeleton capsules of before said otherwise.
  ModelOptions skeleton;
  skeleton.meshes = ModelOptions::Meshes::Skeleton;
  const RobotModel thin = RobotModel::from_urdf_file(test::real_robot_path("panda_arm.urdf"), skeleton);
  CollisionChecker thin_checker(thin, space);
  EXPECT_GT(std::abs(thin_checker.check(q).world_clearance - 0.010), 0.005);
}

// A concave link: a ball in the notch of a U-shaped mesh is reported at nearly its true distance
// when the mesh is split into convex parts, and as a contact by the single hull that fills the notch.
TEST(MeshGeometry, ABallInTheNotchOfAConcaveLinkIsClearOfItsParts) {
  const fs::path dir = fs::temp_directory_path() / "nullspace_mesh_geometry_u";
  fs::create_directories(dir);
  const double a = 0.1, b = 0.08, t = 0.03, hz = 0.02;
  test::write_stl((dir / "u.stl").string(), test::u_mesh(a, b, t, hz));
  std::ofstream(dir / "r.urdf")
      << "<robot name=\"r\"><link name=\"base\"/><link name=\"jaw\"><collision>"
         "<geometry><mesh filename=\"u.stl\"/></geometry></collision></link>"
         "<joint name=\"j\" type=\"prismatic\"><parent link=\"base\"/><child link=\"jaw\"/>"
         "<axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint></robot>";
  // The ball: radius 1 cm at (0, 0.02, 0), in the notch x in [−0.07, 0.07], y >= −0.05: the
  // inner walls are 7 cm (sides) and 7 cm (bar) from its centre, so it is 6 cm clear.
  const double r = 0.01;
  SceneWorld world;
  world.bounds_min = Vec3(-1, -1, -1);
  world.bounds_max = Vec3(1, 1, 1);
  Obstacle ball;
  ball.name = "ball";
  ball.shape = ObstacleShape::Sphere;
  ball.radius = r;
  ball.X_WO = Transform(Eigen::Matrix3d::Identity(), Vec3(0.0, 0.02, 0.0));
  world.obstacles.push_back(ball);
  const CollisionSpace space(world, CollisionSpace::Options{});
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(1);
  const RobotModel parts = RobotModel::from_urdf_file((dir / "r.urdf").string());
  CollisionChecker checker(parts, space);
  // Never more than the truth (the parts cover the U); within a millimetre of it (the greedy
  // cuts and their caps may leave a part's hull a little into the notch: 0.12 mm here).
  const double clearance = checker.check(q).world_clearance;
  EXPECT_LE(clearance, a - t - r + 1e-9);
  EXPECT_GT(clearance, a - t - r - 1e-3);
  ModelOptions one;
  one.convex_parts = 1;
  const RobotModel hull = RobotModel::from_urdf_file((dir / "r.urdf").string(), one);
  CollisionChecker hull_checker(hull, space);
  EXPECT_LT(hull_checker.check(q).world_clearance, 0.0);
  fs::remove_all(dir);
}

// The simulation's own hull shape (its warm-started support) and its cover bounds against the
// collision checker: over random states of the real Panda among random obstacles, the ground
// truth's exact minimum distance and each (body, obstacle) distance inside the influence distance
// equal the checker's (to Bullet's GJK tolerance); in penetration the signs agree and the checker's depth
// (separating axes: at least the true depth) is no smaller than Bullet's (EPA).
TEST(MeshGeometry, TheSimulationMeasuresTheRealPandaAsTheCheckerDoes) {
  const RobotModel model = RobotModel::from_urdf_file(test::real_robot_path("panda_arm.urdf"));
  std::mt19937 rng(12);
  SceneWorld world;
  world.bounds_min = Vec3(-1.5, -1.5, -0.5);
  world.bounds_max = Vec3(1.5, 1.5, 1.5);
  for (int i = 0; i < 6; ++i) {
    Obstacle o;
    o.name = "o" + std::to_string(i);
    o.shape = i % 2 == 0 ? ObstacleShape::Sphere : ObstacleShape::Box;
    o.radius = uniform(rng, 0.03, 0.08);
    o.size = Vec3(uniform(rng, 0.05, 0.2), uniform(rng, 0.05, 0.2), uniform(rng, 0.05, 0.2));
    o.X_WO = Transform(random_rotation(rng),
                       Vec3(uniform(rng, -0.6, 0.6), uniform(rng, -0.6, 0.6), uniform(rng, 0.1, 0.9)));
    world.obstacles.push_back(o);
  }
  SimulationOptions options;
  options.influence_distance = 0.2;
  Simulation sim(model, world.obstacles, options);
  const CollisionSpace space(world, CollisionSpace::Options{});
  CollisionCheckerOptions co;
  co.self_collision = false;
  CollisionChecker checker(model, space, co);
  const int nobs = static_cast<int>(world.obstacles.size());
  int compared = 0;
  for (int k = 0; k < 300; ++k) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    sim.reset(q, Eigen::VectorXd::Zero(model.dof()));
    const GroundTruth& truth = sim.ground_truth();
    const StateCheck c = checker.check(q);
    const auto expect_same = [&](double bullet, double ours, const std::string& what) {
      if (ours > 0.0 && bullet > 0.0) {
        // Bullet's GJK stops at a relative tolerance (30 µm at 10 cm seen here, the same with
        // btConvexHullShape); ours converges to 1e-9.
        EXPECT_NEAR(bullet, ours, 1e-6 + 5e-4 * ours) << what;
      } else {
        EXPECT_LE(ours, 0.0) << what << ": Bullet " << bullet;
        EXPECT_LE(bullet, 1e-9) << what << ": ours " << ours;
        EXPECT_LE(ours, bullet + 1e-6) << what;
      }
    };
    expect_same(truth.min_distance, c.world_clearance, "state " + std::to_string(k));
    RobotData data(model);
    forward_kinematics(model, data, q);
    std::vector<ProximityPair> pairs;
    ProximityOptions po;
    po.per_obstacle = true;
    checker.proximity(data, po, pairs);
    for (const ProximityPair& p : pairs) {
      const double d = truth.distance[static_cast<std::size_t>(p.body) * nobs + p.obstacle];
      if (p.distance < options.influence_distance - 1e-6) {
        expect_same(d, p.distance,
                    "state " + std::to_string(k) + ", body " + std::to_string(p.body) + ", obstacle " +
                        std::to_string(p.obstacle));
        ++compared;
      } else {
        EXPECT_GE(d, options.influence_distance - 1e-6) << "a lower bound beyond the influence distance";
      }
    }
  }
  EXPECT_GT(compared, 100);
}

}  // namespace
}  // namespace nullspace
