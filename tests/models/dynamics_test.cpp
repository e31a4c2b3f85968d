// Dynamics identities: RNEA against gravity, bias and the mass matrix; H symmetric positive
// definite; the power of τ equals the rate of change of energy; g = ∂V/∂q.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

double potential_energy(const RobotModel& model, RobotData& data, const Eigen::VectorXd& q) {
  forward_kinematics(model, data, q);
  const Eigen::Vector3d c = center_of_mass(model, data);
  return -model.total_mass() * model.gravity().dot(c);
}

double energy(const RobotModel& model, RobotData& data, const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  const Eigen::MatrixXd& H = mass_matrix(model, data, q);
  return 0.5 * qd.dot(H * qd) + potential_energy(model, data, q);
}

class DynamicsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(DynamicsTest, RneaIdentities) {
  const RobotModel model = test::load_robot(GetParam());
  RobotData data(model);
  const int n = model.dof();
  std::mt19937 rng(23);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng);
    const Eigen::VectorXd qd = test::random_vector(n, rng, 2.0);
    const Eigen::VectorXd qdd = test::random_vector(n, rng, 3.0);
    const Eigen::VectorXd g = gravity_torque(model, data, q);
    const Eigen::VectorXd h = bias_torque(model, data, q, qd);
    const Eigen::MatrixXd H = mass_matrix(model, data, q);
    EXPECT_LT(test::rel_error(Eigen::VectorXd(rnea(model, data, q, zero, zero)), g), 1e-10);
    EXPECT_LT(test::rel_error(Eigen::VectorXd(rnea(model, data, q, qd, zero)), Eigen::VectorXd(h + g)), 1e-10);
    EXPECT_LT(test::rel_error(Eigen::VectorXd(rnea(model, data, q, qd, qdd)), Eigen::VectorXd(H * qdd + h + g)), 1e-10);
    for (int i = 0; i < n; ++i) {
      const Eigen::VectorXd col = rnea(model, data, q, zero, Eigen::VectorXd::Unit(n, i)) - g;
      EXPECT_LT(test::rel_error(col, Eigen::VectorXd(H.col(i))), 1e-10) << "column " << i;
    }
  }
}

TEST_P(DynamicsTest, MassMatrixSymmetricPositiveDefinite) {
  const RobotModel model = test::load_robot(GetParam());
  RobotData data(model);
  std::mt19937 rng(29);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::MatrixXd H = mass_matrix(model, data, test::random_configuration(model, rng));
    EXPECT_LT((H - H.transpose()).cwiseAbs().maxCoeff(), 1e-14);
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(H);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0) << "H =\n" << H;
  }
}

TEST_P(DynamicsTest, PowerEqualsRateOfEnergy) {
  const RobotModel model = test::load_robot(GetParam());
  RobotData data(model);
  const int n = model.dof();
  std::mt19937 rng(31);
  constexpr double dt = 1e-5;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.9);
    const Eigen::VectorXd qd = test::random_vector(n, rng, 1.0);
    const Eigen::VectorXd qdd = test::random_vector(n, rng, 1.0);
    const double power = rnea(model, data, q, qd, qdd).dot(qd);
    auto at = [&](double t) { return energy(model, data, q + t * qd + 0.5 * t * t * qdd, qd + t * qdd); };
    const double rate = (at(dt) - at(-dt)) / (2 * dt);
    EXPECT_NEAR(power, rate, 1e-5 * std::max(1.0, std::abs(power)));
  }
}

TEST_P(DynamicsTest, GravityIsTheGradientOfPotentialEnergy) {
  const RobotModel model = test::load_robot(GetParam());
  RobotData data(model);
  const int n = model.dof();
  std::mt19937 rng(37);
  constexpr double h = 1e-6;
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.9);
    const Eigen::VectorXd g = gravity_torque(model, data, q);
    Eigen::VectorXd fd(n);
    for (int i = 0; i < n; ++i) {
      const Eigen::VectorXd e = Eigen::VectorXd::Unit(n, i) * h;
      fd[i] = (potential_energy(model, data, q + e) - potential_energy(model, data, q - e)) / (2 * h);
    }
    EXPECT_LT(test::rel_error(g, fd), 1e-6);
  }
}

TEST(Dynamics, ScaledInertiaScalesMassMatrixAndGravity) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
  const RobotModel heavy = model.with_scaled_inertia(1.1);
  RobotData a(model), b(heavy);
  std::mt19937 rng(41);
  const Eigen::VectorXd q = test::random_configuration(model, rng);
  EXPECT_LT(test::rel_error(mass_matrix(heavy, b, q), Eigen::MatrixXd(1.1 * mass_matrix(model, a, q))), 1e-12);
  EXPECT_LT(test::rel_error(gravity_torque(heavy, b, q), Eigen::VectorXd(1.1 * gravity_torque(model, a, q))), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(AllRobots, DynamicsTest, ::testing::ValuesIn(test::all_robots()), test::robot_test_name<::testing::TestParamInfo<std::string>>);

}  // namespace
}  // namespace nullspace
