// Every analytic derivative of reactive/measures against central finite differences, on random
// states of every shipped robot (and a robot with prismatic joints): ∂J/∂q_k, the O(n)
// gradient contraction, manipulability, condition number, ∂g/∂q and the gravity-torque norm,
// the joint-limit measure and the posture distance.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/measures.hpp"
#include "nullspace/reactive/objective.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

constexpr double kStep = 1e-6;

Eigen::Matrix3d random_rotation(std::mt19937& rng) {
  Eigen::Quaterniond qr(Eigen::Vector4d(test::random_vector(4, rng)));
  return qr.normalized().toRotationMatrix();
}

// Row maps T (m × 6) to test with: the robot's axis selection, and the same in a rotated task frame.
std::vector<Eigen::MatrixXd> row_maps(const RobotModel& model, std::mt19937& rng) {
  const auto rows = test::task_rows_of(model);
  Eigen::MatrixXd S = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(rows.size()), 6);
  for (size_t i = 0; i < rows.size(); ++i) S(static_cast<Eigen::Index>(i), rows[i]) = 1.0;
  // The planar arm moves in the x–z plane: its task frames rotate about y only.
  const bool planar = model.name() == "planar4r";
  const Eigen::Matrix3d R =
      planar ? axis_angle_rotation(Eigen::Vector3d::UnitY(), test::random_vector(1, rng, 3.0)[0])
             : random_rotation(rng);
  Eigen::Matrix<double, 6, 6> Rt = Eigen::Matrix<double, 6, 6>::Zero();
  Rt.topLeftCorner<3, 3>() = R.transpose();
  Rt.bottomRightCorner<3, 3>() = R.transpose();
  // Position only, in the rotated frame (x and z of it for the planar arm).
  Eigen::MatrixXd S_pos = Eigen::MatrixXd::Zero(planar ? 2 : 3, 6);
  if (planar) {
    S_pos.row(0).head<3>() = R.col(0).transpose();
    S_pos.row(1).head<3>() = R.col(2).transpose();
  } else {
    S_pos.leftCols<3>() = R.transpose();
  }
  return {S, S * Rt, S_pos};
}

class MeasuresTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(RobotModel::from_urdf_file(GetParam()));
    data_ = std::make_unique<RobotData>(*model_);
    tip_ = test::tip_frame_of(*model_);
  }
  Matrix6Xd tip_jacobian(const Eigen::VectorXd& q) {
    forward_kinematics(*model_, *data_, q);
    Matrix6Xd J(6, model_->dof());
    frame_jacobian(*model_, *data_, tip_, J);
    return J;
  }
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<RobotData> data_;
  int tip_ = -1;
};

TEST_P(MeasuresTest, JacobianDerivativeMatchesFiniteDifferences) {
  const int n = model_->dof();
  std::mt19937 rng(31);
  Matrix6Xd J(6, n), dJ(6, n), Jp(6, n), Jm(6, n);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    for (int b = 1; b < model_->num_bodies(); ++b) {
      const Eigen::Vector3d offset(0.1, -0.05, 0.2);  // a point fixed on body b
      forward_kinematics(*model_, *data_, q);
      point_jacobian(*model_, *data_, b, data_->X_WB[b] * offset, J);
      for (int k = 0; k < n; ++k) {
        jacobian_derivative(J, k, dJ);
        Eigen::VectorXd qp = q, qm = q;
        qp[k] += kStep;
        qm[k] -= kStep;
        forward_kinematics(*model_, *data_, qp);
        point_jacobian(*model_, *data_, b, data_->X_WB[b] * offset, Jp);
        forward_kinematics(*model_, *data_, qm);
        point_jacobian(*model_, *data_, b, data_->X_WB[b] * offset, Jm);
        const Matrix6Xd fd = (Jp - Jm) / (2 * kStep);
        ASSERT_LT(test::rel_error(dJ, fd), 1e-7) << "body " << b << " k " << k << "\n"
                                                 << dJ << "\nfd\n"
                                                 << fd;
      }
    }
  }
}

TEST_P(MeasuresTest, GradientContractionEqualsExplicitContraction) {
  const int n = model_->dof();
  std::mt19937 rng(32);
  Matrix6Xd dJ(6, n);
  Eigen::VectorXd grad(n);
  for (int trial = 0; trial < 10; ++trial) {
    const Matrix6Xd J = tip_jacobian(test::random_configuration(*model_, rng));
    const Matrix6Xd G = test::random_vector(6 * n, rng).reshaped(6, n);
    jacobian_gradient(J, G, grad);
    for (int k = 0; k < n; ++k) {
      jacobian_derivative(J, k, dJ);
      EXPECT_NEAR(grad[k], (G.array() * dJ.array()).sum(), 1e-12);
    }
  }
}

TEST_P(MeasuresTest, ManipulabilityGradientMatchesFiniteDifferences) {
  const int n = model_->dof();
  Measures measures(*model_, 6);
  std::mt19937 rng(33);
  Eigen::VectorXd grad(n), none(0);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    for (const Eigen::MatrixXd& T : row_maps(*model_, rng)) {
      const double w = measures.manipulability(tip_jacobian(q), T, grad);
      // The Cholesky form gives the same value and gradient.
      Eigen::VectorXd grad_c(n);
      EXPECT_NEAR(measures.manipulability_cholesky(tip_jacobian(q), T, grad_c), w, 1e-10 * std::max(1.0, w));
      EXPECT_LT(test::rel_error(grad_c, grad), 1e-8);
      // Independent value: √det(J Jᵀ).
      const Eigen::MatrixXd Jt = T * tip_jacobian(q);
      EXPECT_NEAR(w, std::sqrt(std::max(0.0, (Jt * Jt.transpose()).determinant())), 1e-9);
      Eigen::VectorXd fd(n);
      for (int k = 0; k < n; ++k) {
        Eigen::VectorXd qp = q, qm = q;
        qp[k] += kStep;
        qm[k] -= kStep;
        fd[k] = (measures.manipulability(tip_jacobian(qp), T, none) -
                 measures.manipulability(tip_jacobian(qm), T, none)) /
                (2 * kStep);
      }
      EXPECT_LT(test::rel_error(grad, fd), 1e-6) << grad.transpose() << "\nfd " << fd.transpose();
    }
  }
}

TEST_P(MeasuresTest, ConditionNumberGradientMatchesFiniteDifferences) {
  const int n = model_->dof();
  Measures measures(*model_, 6);
  std::mt19937 rng(34);
  Eigen::VectorXd grad(n), none(0);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    for (const Eigen::MatrixXd& T : row_maps(*model_, rng)) {
      const double kappa = measures.condition_number(tip_jacobian(q), T, grad);
      const Eigen::MatrixXd Jt = T * tip_jacobian(q);
      Eigen::JacobiSVD<Eigen::MatrixXd> ref(Jt);
      const auto s = ref.singularValues();
      EXPECT_NEAR(kappa, s[0] / s[s.size() - 1], 1e-8 * kappa);
      if (kappa > 1e4) continue;  // too close to a singularity for finite differences
      Eigen::VectorXd fd(n);
      for (int k = 0; k < n; ++k) {
        Eigen::VectorXd qp = q, qm = q;
        qp[k] += kStep;
        qm[k] -= kStep;
        fd[k] = (measures.condition_number(tip_jacobian(qp), T, none) -
                 measures.condition_number(tip_jacobian(qm), T, none)) /
                (2 * kStep);
      }
      EXPECT_LT((grad - fd).cwiseAbs().maxCoeff() / std::max(1.0, fd.cwiseAbs().maxCoeff()), 1e-5)
          << grad.transpose() << "\nfd " << fd.transpose();
    }
  }
}

// The lecture's condition number ρ = √(σmax/σmin), its gradient (1/2ρ)(σmin∇σmax − σmax∇σmin)/σmin²
// against finite differences of ρ itself, and the named alternative κ through the same entry point.
TEST_P(MeasuresTest, LectureConditionNumberRhoAndItsGradient) {
  const int n = model_->dof();
  Measures measures(*model_, 6);
  std::mt19937 rng(35);
  Eigen::VectorXd grad(n), grad_k(n), none(0);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    for (const Eigen::MatrixXd& T : row_maps(*model_, rng)) {
      const Eigen::MatrixXd Jt = T * tip_jacobian(q);
      Eigen::JacobiSVD<Eigen::MatrixXd> ref(Jt);
      const auto s = ref.singularValues();
      const double rho = condition_measure(measures, ConditionMeasure::Rho, tip_jacobian(q), T, grad);
      EXPECT_NEAR(rho, std::sqrt(s[0] / s[s.size() - 1]), 1e-8 * rho);
      const double kappa = condition_measure(measures, ConditionMeasure::Kappa, tip_jacobian(q), T, grad_k);
      EXPECT_NEAR(kappa, s[0] / s[s.size() - 1], 1e-8 * kappa);
      if (kappa > 1e4) continue;  // too close to a singularity for finite differences
      Eigen::VectorXd fd(n);
      for (int k = 0; k < n; ++k) {
        Eigen::VectorXd qp = q, qm = q;
        qp[k] += kStep;
        qm[k] -= kStep;
        fd[k] = (condition_measure(measures, ConditionMeasure::Rho, tip_jacobian(qp), T, none) -
                 condition_measure(measures, ConditionMeasure::Rho, tip_jacobian(qm), T, none)) /
                (2 * kStep);
      }
      EXPECT_LT((grad - fd).cwiseAbs().maxCoeff() / std::max(1.0, fd.cwiseAbs().maxCoeff()), 1e-5)
          << grad.transpose() << "\nfd " << fd.transpose();
      // Same direction as ∇κ, shorter by 2ρ.
      EXPECT_LT((2.0 * rho * grad - grad_k).norm(), 1e-9 * (1.0 + grad_k.norm()));
    }
  }
}

void check_gravity_derivative(const RobotModel& model, int seed) {
  RobotData data(model), probe(model);
  const int n = model.dof();
  std::mt19937 rng(seed);
  Eigen::MatrixXd dg(n, n);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    gravity_torque(model, data, q);
    gravity_torque_derivative(model, data, dg);
    Eigen::MatrixXd fd(n, n);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += kStep;
      qm[k] -= kStep;
      const Eigen::VectorXd gp = gravity_torque(model, probe, qp);
      const Eigen::VectorXd gm = gravity_torque(model, probe, qm);
      fd.col(k) = (gp - gm) / (2 * kStep);
    }
    ASSERT_LT(test::rel_error(dg, fd), 1e-6) << model.name() << "\n" << dg << "\nfd\n" << fd;
    // The Hessian of the potential energy is symmetric.
    EXPECT_LT((dg - dg.transpose()).cwiseAbs().maxCoeff(), 1e-9 * std::max(1.0, dg.cwiseAbs().maxCoeff()));
  }
}

TEST_P(MeasuresTest, GravityTorqueDerivativeMatchesFiniteDifferences) {
  check_gravity_derivative(*model_, 35);
}

TEST_P(MeasuresTest, GravityTorqueNormGradientMatchesFiniteDifferences) {
  const int n = model_->dof();
  Measures measures(*model_, 6);
  std::mt19937 rng(36);
  const Eigen::MatrixXd A = test::random_vector(n * n, rng).reshaped(n, n);
  const Eigen::MatrixXd W =
      A * A.transpose() + Eigen::MatrixXd::Identity(n, n);  // symmetric positive definite
  Eigen::VectorXd grad(n), none(0);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    const double p = measures.gravity_torque_norm(*model_, *data_, q, W, grad);
    const Eigen::VectorXd g = gravity_torque(*model_, *data_, q);
    EXPECT_NEAR(p, g.dot(W * g), 1e-9 * std::max(1.0, p));
    Eigen::VectorXd fd(n);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += kStep;
      qm[k] -= kStep;
      fd[k] = (measures.gravity_torque_norm(*model_, *data_, qp, W, none) -
               measures.gravity_torque_norm(*model_, *data_, qm, W, none)) /
              (2 * kStep);
    }
    EXPECT_LT(test::rel_error(grad, fd), 1e-6 * std::max(1.0, p))
        << grad.transpose() << "\nfd " << fd.transpose();
  }
}

TEST_P(MeasuresTest, JointLimitAndPostureGradientsMatchFiniteDifferences) {
  const int n = model_->dof();
  std::mt19937 rng(37);
  Eigen::VectorXd grad(n), none(0);
  const Eigen::VectorXd q_pref = test::random_configuration(*model_, rng);
  const Eigen::VectorXd weights = test::random_vector(n, rng).cwiseAbs();
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    Eigen::VectorXd fd(n);
    joint_limit_measure(*model_, q, grad);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += kStep;
      qm[k] -= kStep;
      fd[k] = (joint_limit_measure(*model_, qp, none) - joint_limit_measure(*model_, qm, none)) / (2 * kStep);
    }
    EXPECT_LT((grad - fd).cwiseAbs().maxCoeff(), 1e-8);
    // The measure is smallest in the middle of the range.
    const Eigen::VectorXd mid = 0.5 * (model_->lower_limits() + model_->upper_limits());
    EXPECT_LE(joint_limit_measure(*model_, mid, none), joint_limit_measure(*model_, q, none));
    posture_distance(q, q_pref, weights, grad);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += kStep;
      qm[k] -= kStep;
      fd[k] = (posture_distance(qp, q_pref, weights, none) - posture_distance(qm, q_pref, weights, none)) /
              (2 * kStep);
    }
    EXPECT_LT((grad - fd).cwiseAbs().maxCoeff(), 1e-8);
  }
}

INSTANTIATE_TEST_SUITE_P(Robots, MeasuresTest, ::testing::ValuesIn(test::shipped_robots()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

// A made-up arm with prismatic joints between revolute ones, for the prismatic cases of ∂g/∂q
// and ∂J/∂q.
constexpr const char* kPrismaticArm = R"(<?xml version="1.0"?>
<robot name="prismatic_arm">
  <link name="base"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <link name="l1"><inertial><origin xyz="0.1 0 0.05"/><mass value="1.5"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0" rpy="0.3 0 0"/><axis xyz="0 1 0"/><limit lower="-0.5" upper="0.5" effort="10" velocity="1"/></joint>
  <link name="l2"><inertial><origin xyz="0 0.1 0.02"/><mass value="1.0"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.2 0" rpy="0 0.4 0"/><axis xyz="1 0 0"/><limit lower="-2" upper="2" effort="10" velocity="1"/></joint>
  <link name="l3"><inertial><origin xyz="0 0 0.15"/><mass value="0.8"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.005"/></inertial></link>
  <joint name="j4" type="prismatic"><parent link="l3"/><child link="l4"/>
    <origin xyz="0 0 0.3"/><axis xyz="0.6 0 0.8"/><limit lower="-0.3" upper="0.3" effort="10" velocity="1"/></joint>
  <link name="l4"><inertial><origin xyz="0.05 0 0.05"/><mass value="0.5"/>
    <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial></link>
</robot>)";

TEST(MeasuresPrismatic, GravityTorqueDerivativeMatchesFiniteDifferences) {
  const RobotModel model = RobotModel::from_urdf_string(kPrismaticArm, "prismatic_arm");
  ASSERT_EQ(model.dof(), 4);
  check_gravity_derivative(model, 38);
}

TEST(MeasuresPrismatic, JacobianDerivativeMatchesFiniteDifferences) {
  const RobotModel model = RobotModel::from_urdf_string(kPrismaticArm, "prismatic_arm");
  RobotData data(model);
  const int n = model.dof();
  std::mt19937 rng(39);
  Matrix6Xd J(6, n), dJ(6, n), Jp(6, n), Jm(6, n);
  const int b = model.num_bodies() - 1;
  const Eigen::Vector3d offset(0.05, 0.1, -0.02);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    forward_kinematics(model, data, q);
    point_jacobian(model, data, b, data.X_WB[b] * offset, J);
    for (int k = 0; k < n; ++k) {
      jacobian_derivative(J, k, dJ);
      Eigen::VectorXd qp = q, qm = q;
      qp[k] += kStep;
      qm[k] -= kStep;
      forward_kinematics(model, data, qp);
      point_jacobian(model, data, b, data.X_WB[b] * offset, Jp);
      forward_kinematics(model, data, qm);
      point_jacobian(model, data, b, data.X_WB[b] * offset, Jm);
      ASSERT_LT(test::rel_error(dJ, (Jp - Jm) / (2 * kStep)), 1e-7) << "k " << k;
    }
  }
}

}  // namespace
}  // namespace nullspace::reactive
