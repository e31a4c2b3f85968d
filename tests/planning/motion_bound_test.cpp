// MotionBound bounds how far collision geometry moves; wrapping joints take the short way.
#include "nullspace/planning/motion_bound.hpp"

#include <gtest/gtest.h>

#include <numbers>
#include <random>

#include "nullspace/models/kinematics.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

// Points on every collision shape (its centre and extreme points along its local axes), body frame.
std::vector<std::pair<int, Eigen::Vector3d>> shape_points(const RobotModel& model) {
  std::vector<std::pair<int, Eigen::Vector3d>> pts;
  for (const CollisionShape& s : model.collision_shapes()) {
    Eigen::Vector3d ext = Eigen::Vector3d::Zero();
    if (s.type == CollisionShape::Type::Hull) {
      for (const Eigen::Vector3d& v : s.hull->vertices) pts.emplace_back(s.body, s.X_BS * v);
    }
    switch (s.type) {
      case CollisionShape::Type::Hull:
        break;
      case CollisionShape::Type::Sphere:
        ext = Eigen::Vector3d::Constant(s.radius);
        break;
      case CollisionShape::Type::Capsule:
        ext = Eigen::Vector3d(s.radius, s.radius, s.radius + 0.5 * s.length);
        break;
      case CollisionShape::Type::Box:
        ext = s.half_extents;
        break;
    }
    pts.emplace_back(s.body, s.X_BS.p);
    for (int a = 0; a < 3; ++a) {
      for (double sign : {-1.0, 1.0}) {
        Eigen::Vector3d local = Eigen::Vector3d::Zero();
        local[a] = sign * ext[a];
        pts.emplace_back(s.body, s.X_BS * local);
      }
    }
  }
  return pts;
}

class MotionBoundTest : public ::testing::TestWithParam<std::string> {};

TEST_P(MotionBoundTest, NoShapePointTravelsFartherThanTheBound) {
  const RobotModel model = test::load_robot(GetParam());
  const MotionBound bound(model);
  RobotData data(model);
  const auto pts = shape_points(model);
  std::mt19937 rng(11);
  constexpr int kSteps = 64;
  double worst_ratio = 0.0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::VectorXd a = test::random_configuration(model, rng);
    const Eigen::VectorXd b = test::random_configuration(model, rng);
    const double d = bound.distance(a, b);
    // Path length of every point along the straight motion, by fine polyline.
    std::vector<double> travelled(pts.size(), 0.0);
    std::vector<Eigen::Vector3d> prev(pts.size());
    Eigen::VectorXd q(model.dof());
    for (int k = 0; k <= kSteps; ++k) {
      bound.interpolate(a, b, static_cast<double>(k) / kSteps, q);
      forward_kinematics(model, data, q);
      for (std::size_t i = 0; i < pts.size(); ++i) {
        const Eigen::Vector3d p = data.X_WB[pts[i].first] * pts[i].second;
        if (k > 0) travelled[i] += (p - prev[i]).norm();
        prev[i] = p;
      }
    }
    for (double t : travelled) {
      EXPECT_LE(t, d * (1.0 + 1e-9) + 1e-12);
      worst_ratio = std::max(worst_ratio, t / d);
    }
  }
  // Not absurdly loose: some point moves a fair fraction of the bound.
  EXPECT_GT(worst_ratio, 0.2);
}

INSTANTIATE_TEST_SUITE_P(Robots, MotionBoundTest, ::testing::ValuesIn(test::all_robots()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

TEST(MotionBound, SingleJointRadiusIsTheFarthestShapePointFromTheAxis) {
  // Planar 4R: the last joint moves only the last link, so its radius is that link's reach.
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/planar4r.urdf"));
  const MotionBound bound(model);
  RobotData data(model);
  const auto pts = shape_points(model);
  const int last = model.dof() - 1;
  double farthest = 0.0;
  forward_kinematics(model, data, Eigen::VectorXd::Zero(model.dof()));
  const Transform& X = data.X_WB[last + 1];
  const Eigen::Vector3d axis_W = X.R * model.bodies()[last + 1].axis;
  for (const auto& [body, p_B] : pts) {
    if (!model.is_ancestor(last + 1, body)) continue;
    const Eigen::Vector3d r = data.X_WB[body] * p_B - X.p;
    farthest = std::max(farthest, (r - r.dot(axis_W) * axis_W).norm());
  }
  EXPECT_GE(bound.radii()[last], farthest - 1e-12);
  EXPECT_LE(bound.radii()[last], farthest * 1.5);  // the cover only adds a shape's extent
}

TEST(MotionBound, ContinuousJointsWrap) {
  const std::string urdf = R"(<robot name="wheel">
    <link name="base"/><link name="arm"><collision><geometry><sphere radius="0.1"/></geometry>
      <origin xyz="0.5 0 0"/></collision></link>
    <joint name="spin" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 0 1"/></joint>
  </robot>)";
  const RobotModel model = RobotModel::from_urdf_string(urdf, "wheel.urdf");
  const MotionBound bound(model);
  ASSERT_TRUE(bound.wraps(0));
  EXPECT_NEAR(bound.radii()[0], 0.6, 1e-12);
  Eigen::VectorXd a(1), b(1), d(1), q(1);
  a << 3.0;
  b << -3.0;
  bound.difference(a, b, d);
  EXPECT_NEAR(d[0], 2.0 * std::numbers::pi - 6.0, 1e-12);
  EXPECT_NEAR(bound.distance(a, b), 0.6 * (2.0 * std::numbers::pi - 6.0), 1e-12);
  bound.interpolate(a, b, 0.5, q);
  EXPECT_NEAR(std::abs(q[0]), std::numbers::pi, 1e-9);  // through ±π, not through 0
  EXPECT_NEAR(wrap_angle(3.5), 3.5 - 2.0 * std::numbers::pi, 1e-12);
}

}  // namespace
}  // namespace nullspace
