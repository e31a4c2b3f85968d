// The multi-task controller (reactive/multi_task_controller.hpp) on its own: every proximity pair
// up to its capacity counts (no fixed 16), the joint velocity commands keep the model's limits
// whether they lie below or above 1 rad/s (no fixed 1 rad/s anywhere), extra tasks follow their
// priorities, and bad options are refused. Its agreement with KinematicController is in
// conformance_test.cpp, its allocation-free tick in no_malloc_test.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <random>
#include <regex>
#include <stdexcept>
#include <string>
#include <vector>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/multi_task_controller.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

RobotState state_of(const Eigen::VectorXd& q) {
  RobotState s;
  s.q = q;
  s.qd = Eigen::VectorXd::Zero(q.size());
  return s;
}

class MultiTaskControllerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ =
        std::make_unique<RobotModel>(RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf")));
    data_ = std::make_unique<RobotData>(*model_);
    q0_.resize(7);
    q0_ << 0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.785;
    tip_ = model_->default_tip_frame();
  }
  PoseReference held(const Eigen::VectorXd& q) {
    forward_kinematics(*model_, *data_, q);
    PoseReference r;
    r.X_WD = frame_pose(*model_, *data_, tip_);
    return r;
  }
  // `count` pairs on the arm's bodies, the i-th at 0.03 + 0.005 i m: all within the influence
  // distance (0.15 m), the last the farthest.
  std::vector<ProximityPair> pairs(int count, const Eigen::VectorXd& q) {
    forward_kinematics(*model_, *data_, q);
    std::mt19937 rng(5);
    std::vector<ProximityPair> out;
    for (int i = 0; i < count; ++i) {
      ProximityPair pr;
      pr.body = 2 + i % (model_->num_bodies() - 2);
      pr.p_robot = data_->X_WB[pr.body] * Eigen::Vector3d(0.0, 0.01 * (i % 3), 0.02);
      pr.normal = Eigen::Vector3d(test::random_vector(3, rng)).normalized();
      pr.distance = 0.03 + 0.005 * i;
      out.push_back(pr);
    }
    return out;
  }
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<RobotData> data_;
  Eigen::VectorXd q0_;
  int tip_ = -1;
};

// With room for 24 pairs, the 17th (the farthest of 17, the one a capacity of 16 drops) changes
// the command; with room for 16 it is dropped and changes nothing.
TEST_F(MultiTaskControllerTest, EveryPairUpToTheCapacityCounts) {
  const std::vector<ProximityPair> all = pairs(17, q0_);
  const std::vector<ProximityPair> first16(all.begin(), all.begin() + 16);
  const PoseReference ref = held(q0_);
  auto command = [&](int capacity, const std::vector<ProximityPair>& in, int* active = nullptr,
                     int* dropped = nullptr) {
    MultiTaskControllerOptions o;
    o.max_pairs = capacity;
    o.safety_distance = 0.001;
    TaskSpec posture;  // an extra task, so that the stack has more than the tracking task
    posture.kind = TaskSpec::Kind::Posture;
    posture.priority = 3;
    o.tasks.push_back(posture);
    MultiTaskController c(*model_, o);
    const ControlOutput& out = c.update(state_of(q0_), ref, in);
    EXPECT_NE(out.status, ControlStatus::ProtectiveStop);
    EXPECT_NE(out.status, ControlStatus::InvalidInput);
    if (active) *active = out.active_pairs;
    if (dropped) *dropped = out.dropped_pairs;
    return Eigen::VectorXd(out.qd);
  };
  int active = 0, dropped = 0;
  const Eigen::VectorXd qd17 = command(24, all, &active, &dropped);
  EXPECT_EQ(active, 17);
  EXPECT_EQ(dropped, 0);
  const Eigen::VectorXd qd16 = command(24, first16);
  EXPECT_GT(test::max_abs(qd17 - qd16), 1e-6) << "the 17th pair changes nothing";
  // The contrast: a capacity of 16 keeps the 16 closest, i.e. drops the 17th.
  const Eigen::VectorXd capped = command(16, all, &active, &dropped);
  EXPECT_EQ(active, 16);
  EXPECT_EQ(dropped, 1);
  EXPECT_LT(test::max_abs(capped - qd16), 1e-12);
}

// The planar 4R with its URDF velocity limits replaced: every command stays within
// velocity_scale × the model's limit of each joint, and some joint reaches its limit, for limits
// below 1 rad/s, above it (all above 2 rad/s: a null-space part capped at 1 rad/s, ‖N q̇_n‖∞ ≤
// ‖q̇_n‖₂ ≤ 2 rad/s, could reach none) and mixed. The tracking task holds the tip (x only), so
// the motion comes from the null-space objective (max_speed 10 rad/s) alone, or from a fast
// extra posture task (gain 20) below the tracking task.
TEST(MultiTaskControllerLimits, CommandsKeepTheModelsVelocityLimitsBelowAndAbove1RadPerSecond) {
  std::ifstream f(test::source_path("models/urdf/planar4r.urdf"));
  const std::string urdf((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  for (const std::vector<double>& limits :
       std::vector<std::vector<double>>{{0.3, 0.5, 0.7, 0.9}, {3.0, 4.0, 5.0, 6.0}, {0.4, 3.0, 0.6, 2.0}}) {
    std::string xml = urdf;
    for (double v : limits) {  // the joints in file order
      xml =
          std::regex_replace(xml, std::regex("velocity=\"2\\.0\""), "velocity=\"" + std::to_string(v) + "\"",
                             std::regex_constants::format_first_only);
    }
    const RobotModel model = RobotModel::from_urdf_string(xml, "planar4r-limits");
    const int n = model.dof();
    ASSERT_EQ(n, 4);
    for (int i = 0; i < n; ++i) ASSERT_DOUBLE_EQ(model.velocity_limits()[i], limits[i]);
    RobotData data(model);
    for (bool extra_task : {false, true}) {
      SCOPED_TRACE(::testing::Message()
                   << "limits " << limits[0] << ".. " << (extra_task ? "posture task" : "objective"));
      MultiTaskControllerOptions o;
      o.pose.frame = test::tip_frame_of(model);
      o.pose.axes = {true, false, false, false, false, false};
      o.velocity_scale = 0.9;
      o.max_acceleration = Eigen::VectorXd::Constant(n, 1e3);  // reaches any limit within a few ticks
      o.objective.posture = 1.0;
      o.objective.gain = 50.0;
      o.objective.max_speed = 10.0;
      if (extra_task) {
        TaskSpec posture;
        posture.kind = TaskSpec::Kind::Posture;
        posture.priority = 2;
        posture.gain = 20.0;
        o.tasks.push_back(posture);
      }
      std::mt19937 rng(17);
      double reached = 0.0;  // max over ticks and joints of |q̇_i| / (scale · limit_i)
      for (int trial = 0; trial < 10; ++trial) {
        Eigen::VectorXd q = test::random_configuration(model, rng, 0.6);
        if (extra_task) o.tasks[0].q_target = test::random_configuration(model, rng, 0.6);
        MultiTaskController c(model, o);
        forward_kinematics(model, data, q);
        PoseReference ref;
        ref.X_WD = frame_pose(model, data, o.pose.frame);
        for (int k = 0; k < 100; ++k) {
          const ControlOutput& out = c.update(state_of(q), ref);
          ASSERT_NE(out.status, ControlStatus::InvalidInput);
          for (int i = 0; i < n; ++i) {
            const double bound = o.velocity_scale * limits[i];
            ASSERT_LE(std::abs(out.qd[i]), bound * (1 + 1e-12)) << "joint " << i << " tick " << k;
            reached = std::max(reached, std::abs(out.qd[i]) / bound);
          }
          q += o.dt * out.qd;
        }
      }
      EXPECT_GT(reached, 0.999) << "no joint reached its limit";
    }
  }
}

// Of two posture tasks that pull joint 0 apart, below the tracking task, the higher one takes
// the whole null space the tracking task leaves (a posture task has n rows): the command is
// what it alone commands; swapping the priorities swaps the direction.
TEST_F(MultiTaskControllerTest, TheHigherOfTwoConflictingTasksWins) {
  const PoseReference ref = held(q0_);
  Eigen::VectorXd a = q0_, b = q0_;
  a[0] += 0.3;
  b[0] -= 0.3;
  auto command = [&](int pa, int pb) {
    MultiTaskControllerOptions o;
    o.max_acceleration.resize(0);
    TaskSpec ta, tb;
    ta.kind = tb.kind = TaskSpec::Kind::Posture;
    ta.q_target = a, ta.priority = pa, ta.gain = 1.0;
    tb.q_target = b, tb.priority = pb, tb.gain = 1.0;
    o.tasks = {ta, tb};
    MultiTaskController c(*model_, o);
    return Eigen::VectorXd(c.update(state_of(q0_), ref).qd);
  };
  const Eigen::VectorXd first = command(2, 3), second = command(3, 2);
  // The tracking task holds the tip; in its null space joint 0 moves toward the winner's target.
  MultiTaskControllerOptions alone;
  alone.max_acceleration.resize(0);
  TaskSpec ta;
  ta.kind = TaskSpec::Kind::Posture;
  ta.q_target = a, ta.priority = 2, ta.gain = 1.0;
  alone.tasks = {ta};
  MultiTaskController ca(*model_, alone);
  const Eigen::VectorXd only_a = ca.update(state_of(q0_), ref).qd;
  EXPECT_LT(test::max_abs(first - only_a), 1e-9);  // b works in what a leaves: nothing (n rows)
  EXPECT_GT(only_a.dot(a - q0_), 0.0);
  EXPECT_LT(second.dot(a - q0_), 0.0);
}

TEST_F(MultiTaskControllerTest, RefusesBadOptions) {
  {
    MultiTaskControllerOptions o;
    o.max_pairs = 0;
    EXPECT_THROW(MultiTaskController(*model_, o), std::invalid_argument);
  }
  {
    MultiTaskControllerOptions o;
    o.com_task = true;
    EXPECT_THROW(MultiTaskController(*model_, o), std::invalid_argument);
  }
  {
    MultiTaskControllerOptions o;
    o.avoidance.priority = AvoidancePriority::Blended;
    EXPECT_THROW(MultiTaskController(*model_, o), std::invalid_argument);
  }
  {
    MultiTaskControllerOptions o;
    TaskSpec t;
    t.kind = TaskSpec::Kind::Posture;
    t.q_target = Eigen::VectorXd::Zero(3);
    o.tasks.push_back(t);
    EXPECT_THROW(MultiTaskController(*model_, o), std::invalid_argument);
  }
  {
    MultiTaskControllerOptions o;
    TaskSpec t;
    t.kind = TaskSpec::Kind::Pose;
    t.frame = 1000;
    o.tasks.push_back(t);
    EXPECT_THROW(MultiTaskController(*model_, o), std::invalid_argument);
  }
  {
    MultiTaskControllerOptions o;
    TaskSpec t;
    t.kind = TaskSpec::Kind::Com;
    o.tasks.push_back(t);
    MultiTaskController c(*model_, o);
    EXPECT_THROW(c.set_pose_reference(0, PoseReference{}), std::invalid_argument);
    EXPECT_THROW(c.set_pose_reference(1, PoseReference{}), std::out_of_range);
  }
}

}  // namespace
}  // namespace nullspace::reactive
