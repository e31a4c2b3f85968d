// The local strategy's references (episode/reference.hpp) against their definitions: the velocity
// V_WD is the time derivative of X_WD (central differences of the position and of the
// orientation), both ends are met at rest, and the arc's task frame is orthonormal, right-handed,
// with y along the direction of travel and x pointing away from the axis.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "nullspace/episode/reference.hpp"
#include "nullspace/models/spatial.hpp"

namespace nullspace::episode {
namespace {

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  std::normal_distribution<double> n;
  return Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
}

Eigen::Vector3d random_vector(std::mt19937& rng, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return {u(rng), u(rng), u(rng)};
}

/// V_WD against central differences of X_WD over the whole reference, and rest at both ends.
void expect_consistent(TaskReference& ref, const Transform& X_start, const Transform& X_goal) {
  constexpr double h = 1e-6;
  const double T = ref.duration();
  Transform X, Xp, Xm;
  Vector6d V, Vp;
  for (int k = 1; k < 50; ++k) {
    const double t = T * k / 50.0;
    ref.at(t, X, V);
    ref.at(t + h, Xp, Vp);
    ref.at(t - h, Xm, Vp);
    const Eigen::Vector3d v = (Xp.p - Xm.p) / (2 * h);
    const Eigen::Vector3d w = rotation_error(Xp.R, Xm.R) / (2 * h);  // ω from R(t+h) R(t−h)ᵀ
    EXPECT_LT((v - V.head<3>()).norm(), 1e-6 * (1.0 + v.norm())) << "t = " << t;
    EXPECT_LT((w - V.tail<3>()).norm(), 1e-6 * (1.0 + w.norm())) << "t = " << t;
  }
  ref.at(0.0, X, V);
  EXPECT_LT((X.p - X_start.p).norm(), 1e-12);
  EXPECT_LT(rotation_error(X_start.R, X.R).norm(), 1e-12);
  EXPECT_LT(V.norm(), 1e-12);
  ref.at(T, X, V);
  EXPECT_LT((X.p - X_goal.p).norm(), 1e-9);
  EXPECT_LT(rotation_error(X_goal.R, X.R).norm(), 1e-9);
  EXPECT_LT(V.norm(), 1e-12);
}

TEST(References, LineVelocityIsTheDerivativeOfThePose) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 10; ++trial) {
    const Transform X0(random_rotation(rng), random_vector(rng, 0.5));
    const Transform X1(random_rotation(rng), random_vector(rng, 0.5));
    LineReference ref(X0, X1, 0.25, 0.6);
    expect_consistent(ref, X0, X1);
  }
}

TEST(References, ArcFollowsTheCircleWithAFrameThatTravelsAlong) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::Vector3d c = random_vector(rng, 0.5);
    const Eigen::Vector3d a = random_vector(rng, 1.0).normalized();
    const Eigen::Vector3d u = a.unitOrthogonal();
    const double radius = 0.1 + 0.3 * std::uniform_real_distribution<double>(0, 1)(rng);
    const double height = std::uniform_real_distribution<double>(-0.2, 0.2)(rng);
    const double theta = std::uniform_real_distribution<double>(-3.0, 3.0)(rng);
    const Eigen::Vector3d r0 = radius * u + height * a;
    const Transform X0(random_rotation(rng), c + r0);
    // On the start's circle (trial even) or off it (odd: another radius and height at the goal).
    Eigen::Vector3d p1 = c + Eigen::AngleAxisd(theta, a) * r0;
    if (trial % 2) p1 += 0.03 * (Eigen::AngleAxisd(theta, a) * u) + 0.02 * a;
    const Transform X1(random_rotation(rng), p1);
    ArcReference ref(X0, X1, c, a, 0.2, 0.6);
    EXPECT_NEAR(ref.angle(), theta, 1e-9);
    expect_consistent(ref, X0, X1);
    Transform X;
    Vector6d V;
    for (int k = 1; k < 20; ++k) {
      const double t = ref.duration() * k / 20.0;
      ref.at(t, X, V);
      const Eigen::Matrix3d R = ref.task_frame(t);
      EXPECT_LT((R.transpose() * R - Eigen::Matrix3d::Identity()).norm(), 1e-12);
      EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
      const Eigen::Vector3d r = X.p - c;
      EXPECT_GT(R.col(0).dot(r - a * a.dot(r)), 0.0) << "x points away from the axis";
      EXPECT_NEAR(std::abs(R.col(2).dot(a)), 1.0, 1e-12) << "z along the axis";
      if (trial % 2 == 0) {
        // On the circle: the point stays on it, and moves along the frame's y.
        EXPECT_NEAR((r - a * a.dot(r)).norm(), radius, 1e-9);
        EXPECT_NEAR(a.dot(r), height, 1e-9);
        EXPECT_GT(V.head<3>().dot(R.col(1)), 0.999 * V.head<3>().norm());
      }
    }
  }
}

TEST(References, ArcRefusesAZeroAxisAndAStartOnTheAxis) {
  const Transform X0(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.5, 0, 0.3));
  const Transform X1(Eigen::Matrix3d::Identity(), Eigen::Vector3d(0, 0.5, 0.3));
  EXPECT_THROW(ArcReference(X0, X1, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0.2, 0.6),
               std::invalid_argument);
  EXPECT_THROW(ArcReference(X0, X1, Eigen::Vector3d(0.5, 0, 0), Eigen::Vector3d::UnitZ(), 0.2, 0.6),
               std::invalid_argument);
}

}  // namespace
}  // namespace nullspace::episode
