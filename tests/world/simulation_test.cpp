// The simulation agrees with models/, sees contacts on the step they happen, moves obstacles
// exactly, senses true distances, and is deterministic.
#include "nullspace/world/simulation.hpp"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::vector<std::string> sim_robots() {
  return {test::source_path("models/urdf/planar4r.urdf"), test::source_path("models/urdf/lwr4.urdf"),
          test::source_path("models/urdf/panda.urdf"), test::source_path("models/urdf/dual_arm.urdf"),
          test::real_robot_path("iiwa14.urdf")};
}

class SimulationDynamicsTest : public ::testing::TestWithParam<std::string> {};

TEST_P(SimulationDynamicsTest, AccelerationsMatchTheModel) {
  const RobotModel model = test::load_robot(GetParam());
  SimulationOptions opt;
  opt.mode = CommandMode::Torque;
  opt.joint_limits = false;
  Simulation sim(model, {}, opt);
  RobotData data(model);
  std::mt19937 rng(3);
  const int n = model.dof();
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.8);
    const Eigen::VectorXd qd = test::random_vector(n, rng, 1.0);
    const Eigen::VectorXd tau = test::random_vector(n, rng, 5.0);
    sim.reset(q, qd);
    sim.set_command(tau);
    sim.step();
    const Eigen::VectorXd qdd_sim = (sim.state().qd - qd) / opt.dt;
    const Eigen::MatrixXd H = mass_matrix(model, data, q);
    Eigen::VectorXd rhs = tau - bias_torque(model, data, q, qd) - gravity_torque(model, data, q);
    for (int i = 0; i < n; ++i) rhs[i] -= model.joints()[i].damping * qd[i];
    const Eigen::VectorXd qdd_model = H.ldlt().solve(rhs);
    EXPECT_LT(test::rel_error(qdd_sim, qdd_model), 1e-6)
        << "sim   " << qdd_sim.transpose() << "\nmodel " << qdd_model.transpose();
  }
}

TEST_P(SimulationDynamicsTest, GravityTorqueHoldsTheArmStill) {
  const RobotModel model = test::load_robot(GetParam());
  SimulationOptions opt;
  opt.mode = CommandMode::Torque;
  opt.joint_limits = false;
  Simulation sim(model, {}, opt);
  RobotData data(model);
  std::mt19937 rng(5);
  const Eigen::VectorXd q0 = test::random_configuration(model, rng, 0.8);
  sim.reset(q0, Eigen::VectorXd::Zero(model.dof()));
  for (int k = 0; k < 1000; ++k) {
    sim.set_command(gravity_torque(model, data, sim.state().q));
    sim.step();
  }
  EXPECT_LT((sim.state().q - q0).cwiseAbs().maxCoeff(), 1e-4);
}

TEST_P(SimulationDynamicsTest, KineticEnergyIsConservedWithoutGravityOrDamping) {
  const RobotModel model = test::load_robot(GetParam());
  bool damped = false;
  for (const auto& j : model.joints()) damped |= j.damping > 0.0;
  if (damped) GTEST_SKIP() << "the URDF asks for joint damping";
  SimulationOptions opt;
  opt.mode = CommandMode::Torque;
  opt.joint_limits = false;
  opt.gravity = false;
  Simulation sim(model, {}, opt);
  RobotData data(model);
  std::mt19937 rng(7);
  const Eigen::VectorXd q0 = test::random_configuration(model, rng, 0.5);
  const Eigen::VectorXd qd0 = test::random_vector(model.dof(), rng, 0.5);
  auto kinetic = [&](const RobotState& s) { return 0.5 * s.qd.dot(mass_matrix(model, data, s.q) * s.qd); };
  sim.reset(q0, qd0);
  const double e0 = kinetic(sim.state());
  double worst = 0.0;
  for (int k = 0; k < 1000; ++k) {
    sim.step();
    worst = std::max(worst, std::abs(kinetic(sim.state()) - e0) / e0);
  }
  EXPECT_LT(worst, 1e-2) << "relative kinetic energy drift over 1 s";
}

INSTANTIATE_TEST_SUITE_P(Robots, SimulationDynamicsTest, ::testing::ValuesIn(sim_robots()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

// Distance between the planar arm's tip sphere... computed from models/ by a second route:
// the closest robot collision shape to a sphere obstacle (spheres and capsules only).
double analytic_distance(const RobotModel& model, const RobotData& data, const Eigen::Vector3d& centre,
                         double radius) {
  double best = 1e9;
  for (const CollisionShape& s : model.collision_shapes()) {
    const Transform X = data.X_WB[s.body] * s.X_BS;
    double d = 1e9;
    if (s.type == CollisionShape::Type::Sphere) {
      d = (X.p - centre).norm() - s.radius - radius;
    } else if (s.type == CollisionShape::Type::Capsule) {
      const Eigen::Vector3d a = X * Eigen::Vector3d(0, 0, -0.5 * s.length);
      const Eigen::Vector3d b = X * Eigen::Vector3d(0, 0, 0.5 * s.length);
      const double u = std::clamp((centre - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
      d = (a + u * (b - a) - centre).norm() - s.radius - radius;
    } else {
      continue;
    }
    best = std::min(best, d);
  }
  return best;
}

// The velocity drives within their efforts. A command beyond what the efforts allow is reached
// along its own direction (the joints stay coordinated): the velocity change of one step is
// parallel to the commanded one, and some joint works at its effort.
TEST_P(SimulationDynamicsTest, AVelocityCommandBeyondTheEffortsIsApproachedAlongItsDirection) {
  const RobotModel model = test::load_robot(GetParam());
  SimulationOptions opt;
  opt.mode = CommandMode::Velocity;
  opt.joint_limits = false;
  opt.gravity = false;  // gravity within every effort here: the scaling alone
  Simulation sim(model, {}, opt);
  std::mt19937 rng(9);
  const int n = model.dof();
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.8);
    const Eigen::VectorXd cmd = test::random_vector(n, rng, 2.0);  // from rest in one 1 ms step
    sim.reset(q, Eigen::VectorXd::Zero(n));
    sim.set_command(cmd);
    sim.step();
    const Eigen::VectorXd dv = sim.state().qd;
    ASSERT_GT(dv.norm(), 0.0);
    EXPECT_GT(dv.dot(cmd) / (dv.norm() * cmd.norm()), 1.0 - 1e-6)
        << "dv  " << dv.transpose() << "\ncmd " << cmd.transpose();
    EXPECT_LT(dv.norm(), cmd.norm()) << "beyond the efforts: not reached in one step";
  }
}

// A joint that cannot hold its load (the planar 4R stretched out with a 50 N·m drive at joint 1,
// which carries 51.5 N·m of gravity there) gives way alone; the others still hold their commanded
// (zero) velocity, so the arm sags about joint 1 as one rigid body: q̈_1 = (τ_max − g_1)/H_11.
TEST(Simulation, AJointThatCannotHoldGivesWayAloneTheOthersHold) {
  std::string urdf = test::read_file(test::source_path("models/urdf/planar4r.urdf"));
  const std::string strong = "effort=\"150\"";
  ASSERT_NE(urdf.find(strong), std::string::npos);
  urdf.replace(urdf.find(strong), strong.size(), "effort=\"50\"");  // joint 1, the first limit
  const RobotModel model = RobotModel::from_urdf_string(urdf, "planar4r-weak");
  SimulationOptions opt;
  opt.mode = CommandMode::Velocity;
  opt.joint_limits = false;
  Simulation sim(model, {}, opt);
  RobotData data(model);
  const Eigen::VectorXd q = Eigen::VectorXd::Zero(4);  // stretched out along +x, gravity along −z
  const Eigen::VectorXd g = gravity_torque(model, data, q);
  const double effort = model.joints()[0].effort;
  ASSERT_GT(std::abs(g[0]), effort) << "the premise: joint 1 cannot hold the arm";
  for (int i = 1; i < 4; ++i) ASSERT_LT(std::abs(g[i]), model.joints()[i].effort);
  sim.reset(q, Eigen::VectorXd::Zero(4));
  sim.set_command(Eigen::VectorXd::Zero(4));
  sim.step();
  const Eigen::VectorXd qd = sim.state().qd;
  const double H11 = mass_matrix(model, data, q)(0, 0);
  const double expected = opt.dt * (std::copysign(effort, g[0]) - g[0]) / H11;
  EXPECT_NEAR(qd[0], expected, 1e-3 * std::abs(expected)) << qd.transpose();
  EXPECT_LT(qd.tail(3).cwiseAbs().maxCoeff(), 1e-6 * std::abs(expected)) << qd.transpose();
}

TEST(Simulation, ContactIsReportedOnTheStepItTouches) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/planar4r.urdf"));
  Obstacle ball;
  ball.name = "ball";
  ball.shape = ObstacleShape::Sphere;
  ball.radius = 0.1;
  // In the arm's plane, below the outstretched arm.
  ball.X_WO.p = Eigen::Vector3d(1.6, 0.0, -0.45);
  SimulationOptions opt;
  opt.mode = CommandMode::Velocity;
  Simulation sim(model, {ball}, opt);
  RobotData data(model);
  const int n = model.dof();
  sim.reset(Eigen::VectorXd::Zero(n), Eigen::VectorXd::Zero(n));
  Eigen::VectorXd cmd = Eigen::VectorXd::Zero(n);
  cmd[0] = -0.5;  // joint 1 swings the arm down (axis −y: negative q lowers the tip)
  sim.set_command(cmd);
  int first_contact = -1;
  for (int k = 0; k < 2000 && first_contact < 0; ++k) {
    sim.step();
    forward_kinematics(model, data, sim.state().q);
    const double d = analytic_distance(model, data, ball.X_WO.p, ball.radius);
    const bool touching = !sim.ground_truth().contacts.empty();
    // Away from the tolerance band of GJK, the two routes agree at every step.
    if (d < -1e-6) {
      EXPECT_TRUE(touching) << "step " << k << " d " << d;
    }
    if (d > 1e-6) {
      EXPECT_FALSE(touching) << "step " << k << " d " << d;
    }
    EXPECT_NEAR(sim.ground_truth().min_distance, d, 1e-6) << "step " << k;
    if (touching) first_contact = k;
  }
  ASSERT_GE(first_contact, 0) << "the arm never reached the ball";
  EXPECT_EQ(sim.ground_truth().contacts.front().obstacle, 0);
}

TEST(Simulation, MovingObstacleFollowsItsWaypointsAtEveryStep) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  Obstacle ball;
  ball.name = "ball";
  ball.shape = ObstacleShape::Sphere;
  ball.radius = 0.06;
  ball.motion = {{0.0, {0.5, -0.6, 0.4}}, {0.3, {0.5, 0.6, 0.4}}, {0.5, {0.2, 0.6, 0.9}}};
  Simulation sim(model, {ball}, {});
  sim.reset(Eigen::VectorXd::Zero(7), Eigen::VectorXd::Zero(7));
  for (int k = 0; k < 700; ++k) {
    sim.step();
    const Eigen::Vector3d expected = ball.pose_at(sim.time()).p;
    ASSERT_LT((sim.obstacle_pose(0).p - expected).norm(), 1e-12) << "t " << sim.time();
  }
  EXPECT_LT((sim.obstacle_pose(0).p - Eigen::Vector3d(0.2, 0.6, 0.9)).norm(), 1e-12);
}

TEST(Simulation, ExactSensingAgreesWithAnalyticDistances) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  std::vector<Obstacle> balls;
  std::mt19937 rng(9);
  for (int i = 0; i < 6; ++i) {
    Obstacle b;
    b.name = "b" + std::to_string(i);
    b.shape = ObstacleShape::Sphere;
    b.radius = 0.05;
    b.X_WO.p = test::random_vector(3, rng, 0.6) + Eigen::Vector3d(0, 0, 0.6);
    balls.push_back(b);
  }
  SimulationOptions opt;
  opt.influence_distance = 0.3;
  Simulation sim(model, balls, opt);
  RobotData data(model);
  std::vector<ProximityPair> pairs;
  pairs.reserve(256);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.8);
    sim.reset(q, Eigen::VectorXd::Zero(7));
    sim.sense(pairs);
    forward_kinematics(model, data, q);
    for (const ProximityPair& p : pairs) {
      // Re-derive the pair's distance from models/ for that body only.
      double best = 1e9;
      for (const CollisionShape& s : model.collision_shapes()) {
        if (s.body != p.body) continue;
        const Transform X = data.X_WB[s.body] * s.X_BS;
        const Eigen::Vector3d c = balls[p.obstacle].X_WO.p;
        double d;
        if (s.type == CollisionShape::Type::Sphere) {
          d = (X.p - c).norm() - s.radius - 0.05;
        } else if (s.type == CollisionShape::Type::Box) {
          const Eigen::Vector3d local = X.R.transpose() * (c - X.p);
          const Eigen::Vector3d clamped = local.cwiseMax(-s.half_extents).cwiseMin(s.half_extents);
          d = (local - clamped).norm() - 0.05;  // the centres in these tests are outside the box
        } else {
          const Eigen::Vector3d a = X * Eigen::Vector3d(0, 0, -0.5 * s.length);
          const Eigen::Vector3d b = X * Eigen::Vector3d(0, 0, 0.5 * s.length);
          const double u = std::clamp((c - a).dot(b - a) / (b - a).squaredNorm(), 0.0, 1.0);
          d = (a + u * (b - a) - c).norm() - s.radius - 0.05;
        }
        best = std::min(best, d);
      }
      EXPECT_NEAR(p.distance, best, 1e-6);
      EXPECT_LT(p.distance, opt.influence_distance);
      EXPECT_NEAR(p.normal.norm(), 1.0, 1e-9);
      if (p.distance > 1e-3) {
        EXPECT_NEAR((p.p_robot - p.p_obstacle).norm(), p.distance, 1e-6);
        EXPECT_LT((p.p_robot - p.p_obstacle - p.distance * p.normal).norm(), 1e-6);
      }
    }
  }
}

TEST(Simulation, SameInputsSameTrajectoryBitForBit) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
  Obstacle box;
  box.name = "box";
  box.shape = ObstacleShape::Box;
  box.size = Eigen::Vector3d(0.2, 0.6, 0.04);
  box.X_WO.p = Eigen::Vector3d(0.5, 0.0, 0.3);
  auto run = [&] {
    Simulation sim(model, {box}, {});
    Eigen::VectorXd q(7);
    q << 0, -0.3, 0, -2.2, 0, 2.0, 0.8;
    sim.reset(q, Eigen::VectorXd::Zero(7));
    std::vector<double> trace;
    for (int k = 0; k < 500; ++k) {
      Eigen::VectorXd cmd = Eigen::VectorXd::Constant(7, 0.3 * std::sin(0.01 * k));
      sim.set_command(cmd);
      sim.step();
      for (int i = 0; i < 7; ++i) trace.push_back(sim.state().q[i]);
      trace.push_back(sim.ground_truth().min_distance);
    }
    return trace;
  };
  const auto a = run();
  const auto b = run();
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)), 0);
}

}  // namespace
}  // namespace nullspace
