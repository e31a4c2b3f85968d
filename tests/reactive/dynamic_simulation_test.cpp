// The dynamic-level controller in closed loop with the Bullet simulation, torque mode, fixed
// seeds (the lecture's dynamic examples):
//  - exact model, no obstacle: the task error follows ë + K_v ė + K_p e = 0; the gains fitted to
//    the simulated response by least squares match the chosen ones;
//  - planar 4R (axes x, z) point-to-point with the inertia-weighted inverse and manipulability
//    in the null space: the same end point and a higher final manipulability than without;
//  - LWR with an obstacle closing in on the elbow: virtual forces keep the links away while the
//    end-effector error stays small; impedance keeps the links away by yielding, end-effector
//    included; without avoidance the protective stop latches and the arm comes to rest;
//  - a 10 % inertia error (RobotModel::with_scaled_inertia) and the task still converges;
//  - the same inputs give the same run bit for bit.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cstdio>

#include "dynamic_closed_loop.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/dynamic_controller.hpp"
#include "nullspace/world/simulation.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

SimulationOptions torque_mode() {
  SimulationOptions o;
  o.mode = CommandMode::Torque;
  o.dt = 1e-3;
  return o;
}

Transform tip_pose(const RobotModel& model, const Eigen::VectorXd& q, int frame) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  return frame_pose(model, data, frame);
}

// ---------------------------------------------------------------------------------------------
// The closed-loop response matches the gains.

struct Fit {
  double kp = 0.0, kv = 0.0;
};

/// Least squares of ë = −k_p e − k_v ė over the samples.
Fit fit_gains(const std::vector<double>& e, const std::vector<double>& ed, const std::vector<double>& edd) {
  Eigen::MatrixXd A(e.size(), 2);
  Eigen::VectorXd b(e.size());
  for (size_t i = 0; i < e.size(); ++i) {
    A(static_cast<Eigen::Index>(i), 0) = -e[i];
    A(static_cast<Eigen::Index>(i), 1) = -ed[i];
    b[static_cast<Eigen::Index>(i)] = edd[i];
  }
  const Eigen::Vector2d k = A.colPivHouseholderQr().solve(b);
  return {k[0], k[1]};
}

TEST(DynamicClosedLoop, TaskErrorFollowsTheChosenSecondOrderDynamics) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  const int n = model.dof();
  const int tip = model.default_tip_frame();
  Eigen::VectorXd q0(7);
  q0 << 0.3, 0.7, -0.2, -1.3, 0.4, 0.8, 0.1;
  DynamicControllerOptions o;
  o.pose.frame = tip;
  o.kp_position = 64.0;  // ω = 8 rad/s, ζ = 0.5 and 0.7: the fit sees an oscillating response
  o.kv_position = 8.0;
  o.kp_orientation = 49.0;
  o.kv_orientation = 9.8;
  o.avoidance = DynamicAvoidance::None;
  DynamicController controller(model, o);
  Simulation sim(model, {}, torque_mode());
  sim.reset(q0, Eigen::VectorXd::Zero(n));
  const Transform X0 = tip_pose(model, q0, tip);
  test::DynamicReference ref;
  ref.pose.X_WD.p = X0.p + Eigen::Vector3d(0.04, -0.03, 0.05);
  ref.pose.X_WD.R = Eigen::AngleAxisd(0.06, Eigen::Vector3d(1, 2, -1).normalized()).toRotationMatrix() * X0.R;

  // Samples of e and ė from the TRUE model at the simulated states; ë by forward differences
  // (the simulator holds the torque over the step, so this is the acceleration of that step).
  RobotData data(model);
  Matrix6Xd J(6, n);
  std::vector<Vector6d> e, ed;
  auto record = [&](int, const DynamicOutput& out) {
    ASSERT_EQ(out.status, DynamicStatus::Ok);
    const RobotState& s = sim.state();
    forward_kinematics(model, data, s.q);
    const Transform X = frame_pose(model, data, tip);
    frame_jacobian(model, data, tip, J);
    Vector6d ek;
    ek.head<3>() = ref.pose.X_WD.p - X.p;
    ek.tail<3>() = rotation_error(ref.pose.X_WD.R, X.R);
    e.push_back(ek);
    ed.push_back(-J * s.qd);
  };
  test::run_dynamic(
      sim, model, controller, 2.0, [&](double) { return ref; }, false, record);
  for (int axis = 0; axis < 6; ++axis) {
    std::vector<double> ea, eda, edda;
    for (size_t k = 0; k + 1 < e.size(); ++k) {
      ea.push_back(e[k][axis]);
      eda.push_back(ed[k][axis]);
      edda.push_back((ed[k + 1][axis] - ed[k][axis]) / 1e-3);
    }
    const Fit f = fit_gains(ea, eda, edda);
    const double kp = axis < 3 ? o.kp_position : o.kp_orientation;
    const double kv = axis < 3 ? o.kv_position : o.kv_orientation;
    std::printf("axis %d: fitted K_p = %.3f (chosen %.1f), K_v = %.3f (chosen %.1f)\n", axis, f.kp, kp, f.kv,
                kv);
    EXPECT_NEAR(f.kp, kp, 0.02 * kp) << "axis " << axis;
    EXPECT_NEAR(f.kv, kv, 0.02 * kv) << "axis " << axis;
  }
  // And it converged.
  EXPECT_LT(e.back().head<3>().norm(), 1e-4);
  EXPECT_LT(e.back().tail<3>().norm(), 1e-3);
}

// ---------------------------------------------------------------------------------------------
// The lecture's planar 4R example.

class Planar4RDynamic : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(
        RobotModel::from_urdf_file(test::source_path("models/urdf/planar4r.urdf")));
    tip_ = model_->default_tip_frame();
    q0_ = Eigen::Vector4d(0.2, 0.7, 0.6, 0.5);
    p0_ = tip_pose(*model_, q0_, tip_).p;
    p1_ = p0_ + Eigen::Vector3d(0.55, 0.0, -0.75);
  }
  DynamicControllerOptions options() const {
    DynamicControllerOptions o;
    o.pose.frame = tip_;
    o.pose.axes = {true, false, true, false, false, false};  // x and z: the arm's plane
    o.avoidance = DynamicAvoidance::None;
    return o;
  }
  test::DynamicRun run(const DynamicControllerOptions& o, const RobotModel* controller_model = nullptr) {
    DynamicController c(controller_model ? *controller_model : *model_, o);
    Simulation sim(*model_, {}, torque_mode());
    sim.reset(q0_, Eigen::VectorXd::Zero(4));
    const Eigen::Vector3d p0 = p0_, p1 = p1_;
    return test::run_dynamic(
        sim, *model_, c, kMotion + kHold,
        [p0, p1](double t) { return test::min_jerk_line(p0, p1, Eigen::Matrix3d::Identity(), kMotion, t); },
        false);
  }
  static constexpr double kMotion = 3.0;  // s
  static constexpr double kHold = 3.0;    // s
  std::unique_ptr<RobotModel> model_;
  int tip_ = -1;
  Eigen::VectorXd q0_;
  Eigen::Vector3d p0_, p1_;
};

TEST_F(Planar4RDynamic, ManipulabilityInTheNullSpaceEndsHigherAtTheSameEndPoint) {
  DynamicControllerOptions optimised = options();
  optimised.null_space.manipulability = 1.0;
  optimised.null_space.gain = 10.0;
  const test::DynamicRun a = run(options());
  const test::DynamicRun b = run(optimised);
  const double wa = a.manipulability.back(), wb = b.manipulability.back();
  std::printf(
      "planar 4R: final manipulability %.4f without, %.4f with the null-space objective (start %.4f)\n", wa,
      wb, a.manipulability.front());
  std::printf("planar 4R: max tracking error %.2e / %.2e m, final %.2e / %.2e m, end points %.2e m apart\n",
              a.max_of(a.position_error), b.max_of(b.position_error), a.position_error.back(),
              b.position_error.back(), (a.p_final - b.p_final).norm());
  EXPECT_GT(wb, wa * 1.05) << "the null-space objective must raise the manipulability";
  EXPECT_LT(a.position_error.back(), 1e-4);
  EXPECT_LT(b.position_error.back(), 1e-4);
  EXPECT_LT((a.p_final - b.p_final).head<1>().norm() + std::abs(a.p_final.z() - b.p_final.z()), 2e-4);
  EXPECT_LT(a.max_of(a.position_error), 5e-3);
  EXPECT_LT(b.max_of(b.position_error), 5e-3);
  EXPECT_EQ(a.count(DynamicStatus::ProtectiveStop) + b.count(DynamicStatus::ProtectiveStop), 0);
  EXPECT_LE(b.max_of(b.max_torque_ratio), 1.0 + 1e-12);
  // The self-motion settles: manipulability ends near a maximum (its growth has stalled).
  const size_t i = b.index_at(kMotion + kHold - 0.5);
  EXPECT_LT(std::abs(b.manipulability.back() - b.manipulability[i]), 0.02 * wb);
}

TEST_F(Planar4RDynamic, TenPercentModelErrorStillConverges) {
  DynamicControllerOptions o = options();
  o.null_space.manipulability = 1.0;
  o.null_space.gain = 10.0;
  const test::DynamicRun exact = run(o);
  for (double factor : {1.1, 0.9}) {
    const RobotModel wrong = model_->with_scaled_inertia(factor);
    // Without integral action a wrong gravity model leaves a steady error K_p e_ss = the task-space
    // acceleration error; with it the error goes to zero.
    for (double ki : {0.0, 300.0}) {
      o.ki_position = ki;
      const test::DynamicRun r = run(o, &wrong);
      std::printf(
          "planar 4R, inertia x %.1f, K_i %3.0f: max tracking error %.2e m, final error %.2e m, final |qd| "
          "%.2e, "
          "final manipulability %.4f (exact model %.4f)\n",
          factor, ki, r.max_of(r.position_error), r.position_error.back(), r.qd_final.norm(),
          r.manipulability.back(), exact.manipulability.back());
      EXPECT_EQ(r.count(DynamicStatus::Ok), static_cast<int>(r.status.size()));
      EXPECT_LT(r.max_of(r.position_error), 0.03);
      EXPECT_LT(r.position_error.back(), ki > 0.0 ? 1e-4 : 0.02) << "factor " << factor;
      // The self-motion comes to rest at the rate of the gradient ascent near the optimum.
      EXPECT_LT(r.speed.back(), 0.1);
      EXPECT_LT(r.speed.back(), 0.5 * r.speed[r.index_at(kMotion + kHold - 1.0)]) << "it must come to rest";
      // Converged: the error no longer changes over the last half second ...
      const size_t i = r.index_at(kMotion + kHold - 0.5);
      EXPECT_LT(std::abs(r.position_error.back() - r.position_error[i]), 5e-4);
      // ... and the self-motion found the same optimum as with the exact model.
      EXPECT_NEAR(r.manipulability.back(), exact.manipulability.back(), 0.01 * exact.manipulability.back());
    }
  }
}

// ---------------------------------------------------------------------------------------------
// LWR with an obstacle closing in on the elbow.

class LwrObstacle : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ =
        std::make_unique<RobotModel>(RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf")));
    tip_ = model_->default_tip_frame();
    q0_.resize(7);
    q0_ << 0.3, 0.7, -0.2, -1.3, 0.4, 0.8, 0.1;
    X0_ = tip_pose(*model_, q0_, tip_);
    // The elbow (body of joint 4) can move on a circle about the shoulder–wrist line; the ball
    // comes in along that circle's tangent, the direction self-motion can escape along.
    RobotData data(*model_);
    forward_kinematics(*model_, data, q0_);
    const Eigen::Vector3d shoulder = data.X_WB[2].p, elbow = data.X_WB[4].p, wrist = data.X_WB[6].p;
    const Eigen::Vector3d axis = (wrist - shoulder).normalized();
    const Eigen::Vector3d radial = (elbow - shoulder) - axis * axis.dot(elbow - shoulder);
    tangent_ = axis.cross(radial).normalized();
    elbow_ = elbow;
  }
  DynamicControllerOptions options(DynamicAvoidance avoidance) const {
    DynamicControllerOptions o;
    o.pose.frame = tip_;
    o.avoidance = avoidance;
    o.null_space.posture = 1.0;  // the self-motion returns to its start when the ball is gone
    o.null_space.preferred_posture = q0_;
    o.safety_distance = 0.01;
    return o;
  }
  /// The ball (radius 5 cm) starts 0.35 m from the elbow along the tangent, reaches `closest`
  /// (elbow-centre distance) at t = 1.5 s and stays there.
  std::vector<Obstacle> ball(double closest) const {
    const Eigen::Vector3d start = elbow_ + 0.45 * tangent_;
    const Eigen::Vector3d end = elbow_ + closest * tangent_;
    return {test::sphere_obstacle(start, 0.05, {{0.0, start}, {0.3, start}, {1.5, end}})};
  }
  /// The same ball, which then leaves along the tangent: back at 0.45 m by t = 2.5 s, 0.8 m
  /// (beyond any influence distance) by t = 3 s.
  std::vector<Obstacle> passing_ball(double closest) const {
    const Eigen::Vector3d start = elbow_ + 0.45 * tangent_;
    const Eigen::Vector3d end = elbow_ + closest * tangent_;
    const Eigen::Vector3d gone = elbow_ + 0.8 * tangent_;
    return {test::sphere_obstacle(
        start, 0.05, {{0.0, start}, {0.3, start}, {1.5, end}, {2.0, end}, {2.5, start}, {3.0, gone}})};
  }
  test::DynamicRun run(const DynamicControllerOptions& o, double closest, double T,
                       const RobotModel* controller_model = nullptr, bool passing = false) {
    DynamicController c(controller_model ? *controller_model : *model_, o);
    Simulation sim(*model_, passing ? passing_ball(closest) : ball(closest), torque_mode());
    sim.reset(q0_, Eigen::VectorXd::Zero(7));
    test::DynamicReference ref;
    ref.pose.X_WD = X0_;
    return test::run_dynamic(
        sim, *model_, c, T, [ref](double) { return ref; }, true);
  }
  std::unique_ptr<RobotModel> model_;
  int tip_ = -1;
  Eigen::VectorXd q0_;
  Transform X0_;
  Eigen::Vector3d tangent_, elbow_;
};

TEST_F(LwrObstacle, VirtualForcesKeepTheLinksAwayWhileTheEndEffectorStaysOnTask) {
  const test::DynamicRun none = run(options(DynamicAvoidance::None), 0.06, 3.0);
  const test::DynamicRun vf = run(options(DynamicAvoidance::VirtualForce), 0.06, 3.0);
  std::printf("LWR, ball at the elbow: without avoidance min clearance %.4f m, contact %d, stops %d\n",
              none.min_clearance(), none.contact, none.count(DynamicStatus::ProtectiveStop));
  std::printf(
      "LWR, virtual forces: min clearance %.4f m, max EE error %.2e m / %.2e rad, contact %d, stops %d\n",
      vf.min_clearance(), vf.max_of(vf.position_error), vf.max_of(vf.orientation_error), vf.contact,
      vf.count(DynamicStatus::ProtectiveStop));
  EXPECT_GT(none.count(DynamicStatus::ProtectiveStop), 0)
      << "without avoidance the ball must threaten the arm";
  EXPECT_FALSE(vf.contact);
  EXPECT_EQ(vf.count(DynamicStatus::ProtectiveStop), 0);
  EXPECT_GT(vf.min_clearance(), 0.03);
  EXPECT_LT(vf.max_of(vf.position_error), 2e-3);
  EXPECT_LT(vf.max_of(vf.orientation_error), 5e-3);
}

TEST_F(LwrObstacle, VirtualForcesWithATenPercentModelError) {
  for (double factor : {1.1, 0.9}) {
    const RobotModel wrong = model_->with_scaled_inertia(factor);
    DynamicControllerOptions o = options(DynamicAvoidance::VirtualForce);
    o.ki_position = 300.0;
    o.ki_orientation = 300.0;
    const test::DynamicRun r = run(o, 0.06, 4.0, &wrong);
    std::printf(
        "LWR, virtual forces, inertia x %.1f: min clearance %.4f m, max EE error %.2e m / %.2e rad, "
        "final %.2e m / %.2e rad, contact %d, stops %d\n",
        factor, r.min_clearance(), r.max_of(r.position_error), r.max_of(r.orientation_error),
        r.position_error.back(), r.orientation_error.back(), r.contact,
        r.count(DynamicStatus::ProtectiveStop));
    EXPECT_FALSE(r.contact);
    EXPECT_EQ(r.count(DynamicStatus::ProtectiveStop), 0);
    EXPECT_GT(r.min_clearance(), 0.03);
    EXPECT_LT(r.max_of(r.position_error), 0.02);  // the start transient, before the integral builds up
    EXPECT_LT(r.position_error.back(), 5e-4) << "the task converges";
    EXPECT_LT(r.orientation_error.back(), 5e-3);
  }
}

TEST_F(LwrObstacle, ImpedanceKeepsTheLinksAwayByYielding) {
  const test::DynamicRun imp = run(options(DynamicAvoidance::Impedance), 0.06, 3.0);
  const test::DynamicRun vf = run(options(DynamicAvoidance::VirtualForce), 0.06, 3.0);
  std::printf(
      "LWR, impedance: min clearance %.4f m, max EE error %.2e m / %.2e rad, final %.2e m, contact %d, stops "
      "%d\n",
      imp.min_clearance(), imp.max_of(imp.position_error), imp.max_of(imp.orientation_error),
      imp.position_error.back(), imp.contact, imp.count(DynamicStatus::ProtectiveStop));
  EXPECT_FALSE(imp.contact);
  EXPECT_EQ(imp.count(DynamicStatus::ProtectiveStop), 0);
  EXPECT_GT(imp.min_clearance(), 0.03);
  EXPECT_LT(imp.max_of(imp.position_error), 0.05);
  // The unprojected forces reach the task: the end-effector yields, unlike with virtual forces.
  EXPECT_GT(imp.max_of(imp.position_error), 5.0 * vf.max_of(vf.position_error));
}

// Once nothing is within the influence distance, the impedance lets go: the end-effector, pushed
// off its goal while the ball was near, returns to it, and the self-motion to its posture.
TEST_F(LwrObstacle, ImpedanceReturnsToTheGoalOnceTheObstacleHasGone) {
  // 5 s after the ball has gone: the self-motion returns with the posture objective's time
  // constant of 1 s (w_p = 1), the task at once.
  const test::DynamicRun r = run(options(DynamicAvoidance::Impedance), 0.06, 8.0, nullptr, true);
  const size_t gone = r.index_at(3.0);
  std::printf(
      "LWR, impedance, passing ball: min clearance %.4f m, max EE error %.2e m while near, "
      "%.2e m / %.2e rad at the end, final |qd| %.2e rad/s, contact %d, stops %d\n",
      r.min_clearance(), r.max_of(r.position_error), r.position_error.back(), r.orientation_error.back(),
      r.qd_final.norm(), r.contact, r.count(DynamicStatus::ProtectiveStop));
  EXPECT_FALSE(r.contact);
  EXPECT_EQ(r.count(DynamicStatus::ProtectiveStop), 0);
  EXPECT_GT(r.max_of(r.position_error), 2e-3)
      << "the ball must have pushed the end-effector (the check can fail)";
  EXPECT_GT(r.clearance[gone], 0.2) << "the ball must be out of reach by then";
  EXPECT_LT(r.position_error.back(), 1e-4) << "back on the goal";
  EXPECT_LT(r.orientation_error.back(), 1e-3);
  EXPECT_LT((r.q_final - q0_).norm(), 2e-2) << "and the posture back where it started";
  EXPECT_LT(r.qd_final.norm(), 2e-2) << "at rest";
}

TEST_F(LwrObstacle, ProtectiveStopBringsTheArmToRestWithinTheTorqueLimits) {
  DynamicControllerOptions o = options(DynamicAvoidance::None);
  o.safety_distance = 0.03;
  const test::DynamicRun r = run(o, 0.06, 3.0);
  const size_t first = static_cast<size_t>(
      std::find(r.status.begin(), r.status.end(), DynamicStatus::ProtectiveStop) - r.status.begin());
  ASSERT_LT(first, r.status.size()) << "the stop must trigger";
  std::printf("LWR, protective stop at t = %.3f s: final |qd| %.2e rad/s, max torque ratio %.3f\n",
              r.t[first], r.qd_final.norm(), r.max_of(r.max_torque_ratio));
  for (size_t k = first; k < r.status.size(); ++k)
    ASSERT_EQ(r.status[k], DynamicStatus::ProtectiveStop) << "latched";
  EXPECT_LT(r.qd_final.norm(), 1e-3);
  EXPECT_LE(r.max_of(r.max_torque_ratio), 1.0 + 1e-12);
}

TEST_F(LwrObstacle, SameInputsGiveTheSameRun) {
  const test::DynamicRun a = run(options(DynamicAvoidance::VirtualForce), 0.06, 1.0);
  const test::DynamicRun b = run(options(DynamicAvoidance::VirtualForce), 0.06, 1.0);
  EXPECT_EQ(a.q_final, b.q_final);
  EXPECT_EQ(a.clearance, b.clearance);
}

}  // namespace
}  // namespace nullspace::reactive
