// Jacobians, J̇q̇ and the COM Jacobian against central finite differences of forward
// kinematics, on every shipped and real-world robot.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "nullspace/models/kinematics.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

constexpr double kStep = 1e-6;

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Points to test on a body: its origin and two fixed offsets in its frame.
std::vector<Eigen::Vector3d> body_offsets() { return {{0, 0, 0}, {0.1, -0.05, 0.2}, {-0.3, 0.2, 0.05}}; }

class KinematicsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(KinematicsTest, PointJacobianMatchesFiniteDifferences) {
  const RobotModel model = test::load_robot(GetParam());
  RobotData data(model), probe(model);
  std::mt19937 rng(7);
  const int n = model.dof();
  Matrix6Xd J(6, n), J_fd(6, n);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    forward_kinematics(model, data, q);
    for (int b = 0; b < model.num_bodies(); ++b) {
      for (const auto& offset : body_offsets()) {
        const Eigen::Vector3d p_W = data.X_WB[b] * offset;
        point_jacobian(model, data, b, p_W, J);
        for (int i = 0; i < n; ++i) {
          Eigen::VectorXd qp = q, qm = q;
          qp[i] += kStep;
          qm[i] -= kStep;
          forward_kinematics(model, probe, qp);
          const Transform Xp = probe.X_WB[b];
          forward_kinematics(model, probe, qm);
          const Transform Xm = probe.X_WB[b];
          J_fd.col(i).head<3>() = (Xp * offset - Xm * offset) / (2 * kStep);
          J_fd.col(i).tail<3>() = rotation_vector(Xp.R * Xm.R.transpose()) / (2 * kStep);
        }
        ASSERT_LT(test::rel_error(J, J_fd), 1e-7) << "body " << model.bodies()[b].name << " trial " << trial << "\nJ\n"
                                                  << J << "\nfd\n"
                                                  << J_fd;
      }
    }
  }
}

TEST_P(KinematicsTest, FrameJacobianReferencePointIsTheFrameOrigin) {
  const RobotModel model = test::load_robot(GetParam());
  RobotData data(model);
  std::mt19937 rng(11);
  const Eigen::VectorXd q = test::random_configuration(model, rng);
  forward_kinematics(model, data, q);
  Matrix6Xd J(6, model.dof()), Jp(6, model.dof());
  for (int f = 0; f < static_cast<int>(model.frames().size()); ++f) {
    frame_jacobian(model, data, f, J);
    point_jacobian(model, data, model.frames()[f].body, frame_pose(model, data, f).p, Jp);
    EXPECT_LT(test::rel_error(J, Jp), 1e-14);
  }
}

TEST_P(KinematicsTest, JdotQdotMatchesFiniteDifferences) {
  const RobotModel model = test::load_robot(GetParam());
  RobotData data(model), probe(model);
  std::mt19937 rng(13);
  const int n = model.dof();
  Matrix6Xd Jp(6, n), Jm(6, n);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.9);
    const Eigen::VectorXd qd = test::random_vector(n, rng, 1.5);
    for (int b = 1; b < model.num_bodies(); ++b) {
      for (const auto& offset : body_offsets()) {
        forward_kinematics(model, data, q);
        const Eigen::Vector3d p_W = data.X_WB[b] * offset;
        const Vector6d jdqd = point_jdot_qdot(model, data, qd, b, p_W);
        // d/dt (J(q(t)) q̇) along q(t) = q + t q̇, with the point moving with the body.
        forward_kinematics(model, probe, q + kStep * qd);
        point_jacobian(model, probe, b, probe.X_WB[b] * offset, Jp);
        forward_kinematics(model, probe, q - kStep * qd);
        point_jacobian(model, probe, b, probe.X_WB[b] * offset, Jm);
        const Vector6d fd = (Jp - Jm) * qd / (2 * kStep);
        ASSERT_LT(test::rel_error(jdqd, fd), 1e-6) << "body " << model.bodies()[b].name << "\n"
                                                   << jdqd.transpose() << "\n"
                                                   << fd.transpose();
      }
    }
  }
}

TEST_P(KinematicsTest, CenterOfMassAndItsJacobian) {
  const RobotModel model = test::load_robot(GetParam());
  if (model.total_mass() <= 0.0) GTEST_SKIP() << "massless robot";
  RobotData data(model), probe(model);
  std::mt19937 rng(17);
  const int n = model.dof();
  Matrix3Xd J(3, n), J_fd(3, n);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    forward_kinematics(model, data, q);
    const Eigen::Vector3d c = center_of_mass(model, data);
    // Second route: mass-weighted body COMs.
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (int b = 0; b < model.num_bodies(); ++b) {
      const auto& I = model.bodies()[b].inertia;
      if (I.m > 0) sum += I.m * (data.X_WB[b] * Eigen::Vector3d(I.h / I.m));
    }
    EXPECT_LT((c - sum / model.total_mass()).norm(), 1e-12);
    com_jacobian(model, data, J);
    for (int i = 0; i < n; ++i) {
      Eigen::VectorXd qp = q, qm = q;
      qp[i] += kStep;
      qm[i] -= kStep;
      forward_kinematics(model, probe, qp);
      const Eigen::Vector3d cp = center_of_mass(model, probe);
      forward_kinematics(model, probe, qm);
      const Eigen::Vector3d cm = center_of_mass(model, probe);
      J_fd.col(i) = (cp - cm) / (2 * kStep);
    }
    EXPECT_LT(test::rel_error(J, J_fd), 1e-7);
  }
}

TEST_P(KinematicsTest, RootPoseMovesEverything) {
  const RobotModel base = test::load_robot(GetParam());
  const Transform X_WR = Transform::from_xyz_rpy({0.3, -0.2, 0.5}, {0.1, -0.4, 1.2});
  const RobotModel moved = base.with_root_pose(X_WR);
  RobotData a(base), b(moved);
  std::mt19937 rng(19);
  const Eigen::VectorXd q = test::random_configuration(base, rng);
  forward_kinematics(base, a, q);
  forward_kinematics(moved, b, q);
  for (int i = 0; i < base.num_bodies(); ++i) {
    const Transform expected = X_WR * a.X_WB[i];
    EXPECT_LT((b.X_WB[i].R - expected.R).norm(), 1e-12);
    EXPECT_LT((b.X_WB[i].p - expected.p).norm(), 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(AllRobots, KinematicsTest, ::testing::ValuesIn(test::all_robots()), test::robot_test_name<::testing::TestParamInfo<std::string>>);

}  // namespace
}  // namespace nullspace
