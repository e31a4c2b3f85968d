// Tasks and the task stack: the activation function and avoidance speed, the pose task in a
// rotating task frame (against finite differences of forward kinematics), the COM and
// posture tasks, the obstacle tasks (closest-pair selection, Jacobians, rows), stack limits.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/activation.hpp"
#include "nullspace/reactive/task_stack.hpp"
#include "nullspace/reactive/tasks.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

TEST(Activation, SmoothBetweenUnityGainAndInfluenceDistance) {
  ActivationParams p;
  p.influence_distance = 0.2;
  p.unity_gain_distance = 0.1;
  EXPECT_EQ(activation(0.05, p), 1.0);
  EXPECT_EQ(activation(0.1, p), 1.0);
  EXPECT_EQ(activation(0.2, p), 0.0);
  EXPECT_EQ(activation(0.5, p), 0.0);
  EXPECT_NEAR(activation(0.15, p), 0.5, 1e-12);
  EXPECT_EQ(activation(std::nan(""), p), 1.0);  // unknown distance: the safe side
  // Monotone, and C¹: the slope vanishes at both ends.
  double prev = 1.0;
  for (double d = 0.1; d <= 0.2; d += 1e-3) {
    const double l = activation(d, p);
    EXPECT_LE(l, prev + 1e-15);
    prev = l;
  }
  const double h = 1e-7;
  EXPECT_NEAR((activation(0.1 + h, p) - activation(0.1, p)) / h, 0.0, 1e-4);
  EXPECT_NEAR((activation(0.2, p) - activation(0.2 - h, p)) / h, 0.0, 1e-4);
}

TEST(Activation, AvoidanceSpeedGrowsBelowTheUnityGainDistance) {
  ActivationParams p;
  p.unity_gain_distance = 0.1;
  p.nominal_speed = 0.2;
  p.max_speed = 1.5;
  EXPECT_EQ(avoidance_speed(0.1, p), 0.0);
  EXPECT_EQ(avoidance_speed(0.3, p), 0.0);
  EXPECT_NEAR(avoidance_speed(0.05, p), 0.2 * (4.0 - 1.0), 1e-12);
  EXPECT_EQ(avoidance_speed(0.001, p), 1.5);  // capped
  EXPECT_EQ(avoidance_speed(-0.01, p), 1.5);  // penetrating
  double prev = 0.0;
  for (double d = 0.1; d > 0.02; d -= 1e-3) {
    EXPECT_GE(avoidance_speed(d, p), prev);
    prev = avoidance_speed(d, p);
  }
}

TEST(TaskStack, RefusesOverflowAndDecreasingLevels) {
  TaskStack stack(7, 3, 10);
  EXPECT_EQ(stack.add(TaskKind::Pose, 6, 0), 0);
  EXPECT_EQ(stack.add(TaskKind::Obstacle, 1, 0), 1);
  EXPECT_EQ(stack.add(TaskKind::Obstacle, 5, 1), -1);  // rows
  EXPECT_EQ(stack.add(TaskKind::Posture, 1, 2), 2);
  EXPECT_EQ(stack.add(TaskKind::Posture, 1, 2), -1);  // tasks
  EXPECT_EQ(stack.rows(), 8);
  TaskStack s2(7, 3, 10);
  s2.add(TaskKind::Pose, 1, 1);
  EXPECT_EQ(s2.add(TaskKind::Pose, 1, 0), -1);                            // levels must not decrease
  EXPECT_EQ(s2.info(s2.add(TaskKind::Pose, 1, 1, 3.0)).activation, 1.0);  // clamped to [0, 1]
}

class TasksTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(RobotModel::from_urdf_file(GetParam()));
    data_ = std::make_unique<RobotData>(*model_);
  }
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<RobotData> data_;
};

// The rows of the pose task are the task-frame components of the operational point's
// velocity: d/dt (R_WTᵀ p) and R_WTᵀ ω, checked by finite differences of forward kinematics.
TEST_P(TasksTest, PoseTaskRowsAreTaskFrameVelocities) {
  const int n = model_->dof();
  std::mt19937 rng(51);
  PoseTaskOptions po;
  po.frame = test::tip_frame_of(*model_);
  po.p_F = Eigen::Vector3d(0.02, -0.01, 0.1);
  po.axes = {true, false, true, true, true, false};
  PoseTask task(*model_, po);
  ASSERT_EQ(task.rows(), 4);
  RobotData probe(*model_);
  for (int trial = 0; trial < 5; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    forward_kinematics(*model_, *data_, q);
    PoseReference ref;
    ref.R_WT = axis_angle_rotation(test::random_vector(3, rng).normalized(), 0.7);
    ref.X_WD = frame_pose(*model_, *data_, po.frame);
    ref.X_WD.p = ref.X_WD * po.p_F;
    task.update(*model_, *data_, ref);
    EXPECT_LT(task.velocity().norm(), 1e-12);  // at the reference, at rest: no command
    const Eigen::VectorXd qd = test::random_vector(n, rng);
    const double h = 1e-6;
    forward_kinematics(*model_, probe, q + h * qd);
    const Transform Xp = frame_pose(*model_, probe, po.frame);
    forward_kinematics(*model_, probe, q - h * qd);
    const Transform Xm = frame_pose(*model_, probe, po.frame);
    const Eigen::Vector3d v = (Xp * po.p_F - Xm * po.p_F) / (2 * h);
    const Eigen::Vector3d w = rotation_error(Xp.R, Xm.R) / (2 * h);
    const Eigen::Vector3d vT = ref.R_WT.transpose() * v;
    const Eigen::Vector3d wT = ref.R_WT.transpose() * w;
    const Eigen::Vector4d expected(vT.x(), vT.z(), wT.x(), wT.y());
    EXPECT_LT((task.jacobian() * qd - expected).cwiseAbs().maxCoeff(), 1e-7);
    // The command reduces a small error: ẋ_c = K_p e for a displaced reference.
    PoseReference ref2 = ref;
    ref2.X_WD.p += ref.R_WT * Eigen::Vector3d(0.01, 0.02, -0.01);
    task.update(*model_, *data_, ref2);
    EXPECT_NEAR(task.velocity()[0], po.kp_position * 0.01, 1e-12);
    EXPECT_NEAR(task.velocity()[1], -po.kp_position * 0.01, 1e-12);
    EXPECT_NEAR(task.error()[0], 0.01, 1e-12);
  }
}

TEST_P(TasksTest, ComAndPostureTasks) {
  const int n = model_->dof();
  std::mt19937 rng(52);
  ComTask com(*model_, {true, true, false}, 3.0);
  PostureTask posture(*model_, 2.0);
  TaskStack stack(n, 4, 3 + n);
  Matrix3Xd Jc(3, n);
  for (int trial = 0; trial < 3; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng);
    forward_kinematics(*model_, *data_, q);
    const Eigen::Vector3d c = center_of_mass(*model_, *data_);
    com_jacobian(*model_, *data_, Jc);
    const Eigen::Vector3d cd(0.1, 0.2, 0.3);
    com.update(*model_, *data_, c + cd);
    stack.clear();
    const int i = com.add_to(stack, 0);
    ASSERT_EQ(stack.info(i).rows, 2);
    EXPECT_LT((stack.jacobian(i) - Jc.topRows<2>()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_NEAR(stack.velocity(i)[0], 0.3, 1e-12);
    EXPECT_NEAR(stack.velocity(i)[1], 0.6, 1e-12);
    const Eigen::VectorXd qdes = q + Eigen::VectorXd::Constant(n, 0.1);
    posture.update(q, qdes);
    const int j = posture.add_to(stack, 1);
    EXPECT_TRUE(stack.jacobian(j).isIdentity());
    EXPECT_LT((stack.velocity(j) - Eigen::VectorXd::Constant(n, 0.2)).norm(), 1e-12);
    // A moving posture: the velocity feed-forward adds to the correction.
    const Eigen::VectorXd qd_des = test::random_vector(n, rng);
    posture.update(q, qdes, qd_des);
    stack.clear();
    const int k = posture.add_to(stack, 0);
    EXPECT_LT((stack.velocity(k) - (qd_des + Eigen::VectorXd::Constant(n, 0.2))).norm(), 1e-12);
  }
}

TEST_P(TasksTest, MovingObstacleRaisesTheAvoidanceSpeedByItsApproach) {
  std::mt19937 rng(54);
  const Eigen::VectorXd q = test::random_configuration(*model_, rng);
  forward_kinematics(*model_, *data_, q);
  const int b = model_->num_bodies() - 1;
  ProximityPair pr;
  pr.body = b;
  pr.p_robot = data_->X_WB[b].p;
  pr.normal = Eigen::Vector3d(0, 0, 1);
  pr.distance = 0.05;
  ActivationParams ap;
  ObstacleTasks obstacles(*model_, 4);
  const std::vector<ProximityPair> still{pr};
  obstacles.update(*model_, *data_, still, ap);
  const double v_static = obstacles.point(0).speed;
  EXPECT_EQ(v_static, avoidance_speed(pr.distance, ap));
  EXPECT_EQ(obstacles.point(0).obstacle_rate, 0.0);
  // Coming at the robot along the normal at 0.4 m/s: the point must also move away at 0.4 m/s.
  pr.v_obstacle = Eigen::Vector3d(0.1, -0.2, 0.4);
  const std::vector<ProximityPair> toward{pr};
  obstacles.update(*model_, *data_, toward, ap);
  EXPECT_NEAR(obstacles.point(0).obstacle_rate, 0.4, 1e-15);
  EXPECT_NEAR(obstacles.point(0).speed, v_static + 0.4, 1e-15);
  // Moving away: no extra speed is asked for.
  pr.v_obstacle = Eigen::Vector3d(0, 0, -0.4);
  const std::vector<ProximityPair> away{pr};
  obstacles.update(*model_, *data_, away, ap);
  EXPECT_NEAR(obstacles.point(0).obstacle_rate, -0.4, 1e-15);
  EXPECT_EQ(obstacles.point(0).speed, v_static);
}

TEST_P(TasksTest, ObstacleTasksKeepTheClosestPairsAndBuildTheirRows) {
  const int n = model_->dof();
  std::mt19937 rng(53);
  const Eigen::VectorXd q = test::random_configuration(*model_, rng);
  forward_kinematics(*model_, *data_, q);
  std::vector<ProximityPair> pairs;
  for (int i = 0; i < 24; ++i) {
    ProximityPair pr;
    pr.body = i % model_->num_bodies();  // includes the fixed root (zero Jacobian)
    pr.p_robot = data_->X_WB[pr.body] * Eigen::Vector3d(0.01 * i, 0.02, -0.03);
    pr.normal = Eigen::Vector3d(test::random_vector(3, rng)).normalized();
    pr.distance = 0.01 + 0.013 * ((i * 7) % 24);  // shuffled distances
    pairs.push_back(pr);
  }
  ActivationParams ap;
  ObstacleTasks obstacles(*model_, 16);
  const int active = obstacles.update(*model_, *data_, pairs, ap);
  ASSERT_EQ(obstacles.size(), 16);
  EXPECT_EQ(obstacles.dropped(), 8);
  // The 16 smallest distances, in increasing order.
  std::vector<double> d;
  for (const auto& pr : pairs) d.push_back(pr.distance);
  std::sort(d.begin(), d.end());
  Matrix6Xd J6(6, n);
  int expected_active = 0;
  for (int i = 0; i < 16; ++i) {
    const ObstaclePoint& pt = obstacles.point(i);
    EXPECT_EQ(pt.distance, d[i]);
    EXPECT_EQ(pairs[pt.source].distance, pt.distance);
    EXPECT_EQ(pt.activation, activation(pt.distance, ap));
    EXPECT_EQ(pt.speed, avoidance_speed(pt.distance, ap));
    if (pt.activation > 0.0) ++expected_active;
    if (pt.body > 0) {
      point_jacobian(*model_, *data_, pt.body, pt.p_W, J6);
    } else {
      J6.setZero();
    }
    EXPECT_LT((obstacles.point_jacobian(i) - J6.topRows<3>()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((obstacles.normal_jacobian(i) - pt.normal.transpose() * J6.topRows<3>()).cwiseAbs().maxCoeff(),
              1e-15);
  }
  EXPECT_EQ(active, expected_active);
  EXPECT_EQ(obstacles.min_distance(), d[0]);
  TaskStack stack(n, 32, 64);
  EXPECT_EQ(obstacles.add_to(stack, ObstacleRows::Point, 0), active);
  EXPECT_EQ(stack.rows(), 3 * active);
  for (int t = 0; t < stack.size(); ++t) {
    const ObstaclePoint& pt = obstacles.point(stack.info(t).source);
    EXPECT_LT((stack.velocity(t) - pt.speed * pt.normal).norm(), 1e-15);
    EXPECT_EQ(stack.info(t).activation, pt.activation);
  }
  stack.clear();
  EXPECT_EQ(obstacles.add_to(stack, ObstacleRows::Normal, 0), active);
  EXPECT_EQ(stack.rows(), active);
}

// Per-obstacle activations (the hybrid strategy's known static obstacles): a pair whose obstacle
// has an entry takes λ and v from it, the others (and self-proximity, obstacle −1) the defaults.
TEST_P(TasksTest, PerObstacleActivationParameters) {
  std::mt19937 rng(8);
  forward_kinematics(*model_, *data_, test::random_configuration(*model_, rng));
  ActivationParams wide, planned;
  planned.influence_distance = 0.03;
  planned.unity_gain_distance = 0.02;
  const std::vector<ActivationParams> per_obstacle = {wide, planned};
  std::vector<ProximityPair> pairs;
  for (int i = 0; i < 12; ++i) {
    ProximityPair pr;
    pr.body = 1 + i % (model_->num_bodies() - 1);
    pr.obstacle = i % 4 - 1;  // −1 (self), 0, 1 and 2 (no entry)
    pr.p_robot = data_->X_WB[pr.body].p;
    pr.distance = 0.005 * (i + 1);
    pairs.push_back(pr);
  }
  ObstacleTasks obstacles(*model_, 16);
  obstacles.update(*model_, *data_, pairs, wide, per_obstacle);
  for (int i = 0; i < obstacles.size(); ++i) {
    const ObstaclePoint& pt = obstacles.point(i);
    const ActivationParams& ap = pairs[pt.source].obstacle == 1 ? planned : wide;
    EXPECT_EQ(pt.activation, activation(pt.distance, ap)) << "pair " << pt.source;
    EXPECT_EQ(pt.speed, avoidance_speed(pt.distance, ap)) << "pair " << pt.source;
  }
  // The planned obstacle's pairs ramp from 0 at its influence distance.
  EXPECT_EQ(activation(0.03, planned), 0.0);
  EXPECT_GT(activation(0.025, planned), 0.0);
  EXPECT_LT(activation(0.025, planned), 1.0);
}

INSTANTIATE_TEST_SUITE_P(Robots, TasksTest, ::testing::ValuesIn(test::shipped_robots()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

}  // namespace
}  // namespace nullspace::reactive
