// The lecture's planar 4R examples as closed-loop tests: the kinematic controller integrated
// with q ← q + dt q̇ (no simulator), the task the tip position in the arm's x–z plane.
//  - point-to-point motion with manipulability maximised in the null space: the same end point
//    and a higher final manipulability than without;
//  - obstacles near the links: the exact and the redefined velocity strategies keep every link
//    farther than the unity-gain distance while the tip error stays as small as without the
//    obstacles; the approximate solution's coupling (the avoidance velocity it fails to deliver
//    and the clearance it loses) is measured and reported.
#include <gtest/gtest.h>

#include <cstdio>

#include "closed_loop.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

class Planar4R : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(
        RobotModel::from_urdf_file(test::source_path("models/urdf/planar4r.urdf")));
    tip_ = model_->default_tip_frame();
    RobotData data(*model_);
    q0_ = Eigen::Vector4d(0.5, 1.2, -0.8, 1.0);
    forward_kinematics(*model_, data, q0_);
    p0_ = frame_pose(*model_, data, tip_).p;
    p1_ = p0_ + Eigen::Vector3d(0.55, 0.0, -0.75);
  }

  KinematicControllerOptions options() const {
    KinematicControllerOptions o;
    o.pose.frame = tip_;
    o.pose.axes = {true, false, true, false, false, false};  // x and z: the arm's plane
    o.pose.kp_position = 10.0;
    o.avoidance.method = AvoidanceMethod::None;
    o.dt = 1e-3;
    return o;
  }
  std::function<PoseReference(double)> reference() const {
    const Eigen::Vector3d p0 = p0_, p1 = p1_;
    return
        [p0, p1](double t) { return test::straight_line(p0, p1, Eigen::Matrix3d::Identity(), kMotion, t); };
  }

  static constexpr double kMotion = 3.0;  // s
  static constexpr double kHold = 1.0;    // s
  std::unique_ptr<RobotModel> model_;
  int tip_ = -1;
  Eigen::VectorXd q0_;
  Eigen::Vector3d p0_, p1_;
};

TEST_F(Planar4R, ManipulabilityInTheNullSpaceEndsHigherAtTheSameEndPoint) {
  KinematicControllerOptions plain = options();
  KinematicControllerOptions optimised = options();
  optimised.objective.manipulability = 1.0;
  optimised.objective.gain = 4.0;
  KinematicController c_plain(*model_, plain), c_opt(*model_, optimised);
  const test::Run a = test::simulate(*model_, c_plain, q0_, kMotion + kHold, reference());
  const test::Run b = test::simulate(*model_, c_opt, q0_, kMotion + kHold, reference());
  std::printf(
      "[ planar4r ] manipulability start %.4f, end without %.4f, with null-space optimisation %.4f; "
      "end-point error %.2e / %.2e m\n",
      a.manipulability.front(), a.manipulability.back(), b.manipulability.back(), (a.p_final - p1_).norm(),
      (b.p_final - p1_).norm());
  EXPECT_LT((a.p_final - p1_).norm(), 1e-4);
  EXPECT_LT((b.p_final - p1_).norm(), 1e-4);
  EXPECT_LT((a.p_final - b.p_final).norm(), 2e-4);
  EXPECT_GT(b.manipulability.back(), a.manipulability.back() * 1.05);
  // Both track the path: the null-space motion does not disturb the tip.
  EXPECT_LT(b.max_position_error(), a.max_position_error() + 1e-4);
  EXPECT_EQ(a.protective_stops() + b.protective_stops(), 0);
}

class Planar4RObstacle : public Planar4R {
 protected:
  void SetUp() override {
    Planar4R::SetUp();
    // Two small spheres in the arm's plane, in the way of links 2 and 3 when nothing avoids
    // them (the premise check below), but avoidable with the two redundant degrees of freedom.
    obstacles_ = {{Eigen::Vector3d(0.5, 0.0, 0.0), 0.03}, {Eigen::Vector3d(0.8, 0.0, 0.2), 0.03}};
  }
  KinematicControllerOptions avoiding(AvoidanceMethod m) const {
    KinematicControllerOptions o = options();
    o.avoidance.method = m;
    o.avoidance.activation.influence_distance = 0.15;
    o.avoidance.activation.unity_gain_distance = 0.08;
    o.avoidance.activation.nominal_speed = 0.2;
    o.avoidance.activation.max_speed = 1.0;
    o.safety_distance = -1.0;  // measure, never stop
    return o;
  }
  test::Run run(AvoidanceMethod m, bool with_obstacles = true) {
    KinematicController c(*model_, avoiding(m));
    const auto obs = obstacles_;
    const int tip = tip_;
    const RobotModel& model = *model_;
    return test::simulate(
        model, c, q0_, kMotion + kHold, reference(),
        [&model, tip, obs, with_obstacles](const RobotData& data, std::vector<ProximityPair>& prs) {
          if (with_obstacles) test::link_proximity(model, data, tip, 0.04, obs, prs);
        });
  }
  std::vector<test::SphereObstacle> obstacles_;
};

TEST_F(Planar4RObstacle, ExactAndRedefinedKeepTheUnityGainDistanceWithoutTrackingLoss) {
  const double dm = avoiding(AvoidanceMethod::Exact).avoidance.activation.unity_gain_distance;
  // Premise: without avoidance the links pass closer than d_m.
  const test::Run none = run(AvoidanceMethod::None);
  ASSERT_LT(none.min_clearance(), 0.0) << "the obstacles must be in the way of the unavoided motion";
  ASSERT_GT(none.min_distance.front(),
            avoiding(AvoidanceMethod::Exact).avoidance.activation.influence_distance)
      << "and out of reach at the start";
  const test::Run free = run(AvoidanceMethod::None, false);  // no obstacle at all
  const test::Run exact = run(AvoidanceMethod::Exact);
  const test::Run redefined = run(AvoidanceMethod::Redefined);
  const test::Run approx = run(AvoidanceMethod::Approximate);
  auto rms = [](const std::vector<double>& v) {
    double s = 0.0;
    int k = 0;
    for (double x : v) {
      if (x > 0.0) {
        s += x * x;
        ++k;
      }
    }
    return k ? std::sqrt(s / k) : 0.0;
  };
  auto report = [&](const char* name, const test::Run& r) {
    std::printf(
        "[ planar4r ] %-12s min clearance %.4f m (d_m %.3f), max tip error %.2e m, end error %.2e m, "
        "avoidance velocity error rms %.2e max %.2e m/s\n",
        name, r.min_clearance(), dm, r.max_position_error(), (r.p_final - p1_).norm(), rms(r.avoidance_error),
        *std::max_element(r.avoidance_error.begin(), r.avoidance_error.end()));
  };
  report("no obstacle", free);
  report("none", none);
  report("exact", exact);
  report("redefined", redefined);
  report("approximate", approx);
  for (const test::Run* r : {&exact, &redefined}) {
    EXPECT_GE(r->min_clearance(), dm - 2e-3);
    EXPECT_LT(r->max_position_error(), free.max_position_error() + 1e-4);
    EXPECT_LT((r->p_final - p1_).norm(), 1e-4);
  }
  // The approximate solution does not compensate the tracking motion: it loses clearance (below
  // d_m), the tip stays on track.
  EXPECT_LT(approx.min_clearance(), dm - 0.01);
  EXPECT_LT(approx.max_position_error(), free.max_position_error() + 1e-4);
  EXPECT_GT(rms(approx.avoidance_error), 1e-2);
  ::testing::Test::RecordProperty("approximate_min_clearance_m", std::to_string(approx.min_clearance()));
  ::testing::Test::RecordProperty("approximate_avoidance_velocity_error_rms",
                                  std::to_string(rms(approx.avoidance_error)));
}

}  // namespace
}  // namespace nullspace::reactive

namespace nullspace::reactive {
namespace {

// The coupling of the approximate solution, measured at the same states: along the approximate
// run, every pair inside d_m (λ = 1) asks for the normal velocity v(d); the exact strategies
// deliver it where the null space allows, the approximate one misses it by
// J_do J⁺ẋ_c + (J_do N J_do⁺ − 1) v (for one pair).
TEST_F(Planar4RObstacle, ApproximateSolutionCouplingAtTheSameStates) {
  KinematicController approx(*model_, avoiding(AvoidanceMethod::Approximate));
  KinematicController exact(*model_, avoiding(AvoidanceMethod::Exact));
  KinematicController redefined(*model_, avoiding(AvoidanceMethod::Redefined));
  RobotData data(*model_);
  RobotState state;
  state.q = q0_;
  state.qd = Eigen::VectorXd::Zero(4);
  std::vector<ProximityPair> prs;
  double sum_a = 0.0, sum_e = 0.0, sum_r = 0.0, max_a = 0.0;
  int samples = 0;
  for (int k = 0; k <= 4000; ++k) {
    forward_kinematics(*model_, data, state.q);
    test::link_proximity(*model_, data, tip_, 0.04, obstacles_, prs);
    const PoseReference ref = test::straight_line(p0_, p1_, Eigen::Matrix3d::Identity(), kMotion, k * 1e-3);
    const ControlOutput& a = approx.update(state, ref, prs);
    const double ea = a.avoidance_velocity_error;
    const Eigen::VectorXd qd = a.qd;
    const double ee = exact.update(state, ref, prs).avoidance_velocity_error;
    const double er = redefined.update(state, ref, prs).avoidance_velocity_error;
    if (ea > 0.0 || ee > 0.0 || er > 0.0) {
      sum_a += ea * ea;
      sum_e += ee * ee;
      sum_r += er * er;
      max_a = std::max(max_a, ea);
      ++samples;
    }
    state.qd = qd;
    state.q += 1e-3 * qd;
  }
  ASSERT_GT(samples, 50) << "the approximate run must come inside d_m";
  const double rms_a = std::sqrt(sum_a / samples), rms_e = std::sqrt(sum_e / samples),
               rms_r = std::sqrt(sum_r / samples);
  std::printf(
      "[ planar4r ] coupling at %d states inside d_m: |n_o^T J_o qd - v| rms approximate %.3e (max %.3e), "
      "exact %.3e, redefined %.3e m/s\n",
      samples, rms_a, max_a, rms_e, rms_r);
  ::testing::Test::RecordProperty("coupling_rms_approximate", std::to_string(rms_a));
  // Not zero for the exact strategies either: several pairs compete for the two redundant degrees
  // of freedom at some states (a least-squares compromise), and the adaptive damping acts near
  // algorithmic singularities. The approximate solution's error is an order of magnitude larger.
  EXPECT_LT(rms_r, 0.1 * rms_a);
  EXPECT_LT(rms_e, 0.1 * rms_a);
  EXPECT_GT(rms_a, 1e-2);
}

// An obstacle the arm cannot pass while its tip follows the path: the avoidance below tracking
// is infeasible.
//  - Without the yield (the lecture's controller as it stands), the controller latches the
//    protective stop before contact and brings the arm to rest within its deceleration limit.
//  - With it (the default), the tracking task yields: the avoidance takes the higher priority,
//    blended in over the yield margin, so the arm keeps the safety distance without a stop and
//    the tip leaves the path instead; with the acceleration limit `run` sets, the command never
//    jumps.
class Planar4RBlocked : public Planar4RObstacle {
 protected:
  struct Outcome {
    int stop_tick = -1;
    double clearance = INFINITY;  // over the run
    double max_tip_error = 0.0;   // from the path, m
    double max_step = 0.0;        // max |Δq̇| per tick before any stop, rad/s
    double max_yield = 0.0;       // μ
    Eigen::VectorXd last_qd;
  };
  Outcome drive(KinematicController& c, const KinematicControllerOptions& o) {
    const auto obs = obstacles_;
    const RobotModel& model = *model_;
    RobotData data(model);
    RobotState state;
    state.q = q0_;
    state.qd = Eigen::VectorXd::Zero(4);
    std::vector<ProximityPair> prs;
    Outcome r;
    Eigen::VectorXd prev = state.qd;
    for (int k = 0; k < 4000; ++k) {
      forward_kinematics(model, data, state.q);
      test::link_proximity(model, data, tip_, 0.04, obs, prs);
      for (const auto& pr : prs) r.clearance = std::min(r.clearance, pr.distance);
      const PoseReference ref = test::straight_line(p0_, p1_, Eigen::Matrix3d::Identity(), kMotion, k * 1e-3);
      r.max_tip_error = std::max(r.max_tip_error, (frame_pose(model, data, tip_).p - ref.X_WD.p).norm());
      const ControlOutput& out = c.update(state, ref, prs);
      r.max_yield = std::max(r.max_yield, out.yield);
      if (out.status == ControlStatus::ProtectiveStop) {
        if (r.stop_tick < 0) r.stop_tick = k;
        // Decelerating within the limit, never speeding up, never past a joint limit.
        EXPECT_LE((out.qd - prev).cwiseAbs().maxCoeff(), o.max_deceleration * o.dt + 1e-12);
        EXPECT_LE(out.qd.cwiseAbs().maxCoeff(), prev.cwiseAbs().maxCoeff() + 1e-12);
      } else {
        EXPECT_LT(r.stop_tick, 0) << "the protective stop is latched";
        if (k > 0) r.max_step = std::max(r.max_step, (out.qd - prev).cwiseAbs().maxCoeff());
      }
      prev = out.qd;
      state.qd = out.qd;
      state.q += o.dt * out.qd;
      EXPECT_TRUE((state.q.array() <= model.upper_limits().array() + 1e-12).all());
    }
    r.last_qd = prev;
    return r;
  }
  KinematicControllerOptions blocked() {
    obstacles_ = {{Eigen::Vector3d(0.9, 0.0, 0.6), 0.03}};
    KinematicControllerOptions o = avoiding(AvoidanceMethod::Redefined);
    o.safety_distance = 0.02;
    o.max_deceleration = 20.0;
    return o;
  }
};

TEST_F(Planar4RBlocked, WithoutTheYieldInfeasibleAvoidanceEndsInAProtectiveStop) {
  KinematicControllerOptions o = blocked();
  o.yield = false;
  KinematicController c(*model_, o);
  const Outcome r = drive(c, o);
  ASSERT_GE(r.stop_tick, 0) << "the infeasible avoidance must stop the robot";
  EXPECT_TRUE(c.protective_stop_latched());
  EXPECT_EQ(r.last_qd.norm(), 0.0) << "at rest";
  EXPECT_GT(r.clearance, 0.0) << "stopped before contact";
  EXPECT_EQ(r.max_yield, 0.0);
  std::printf("[ planar4r ] infeasible avoidance: protective stop at t = %.3f s, min clearance %.4f m\n",
              r.stop_tick * 1e-3, r.clearance);
  c.reset();
  EXPECT_FALSE(c.protective_stop_latched());
}

TEST_F(Planar4RBlocked, TheTrackingTaskYieldsInsteadAndTheArmKeepsTheSafetyDistance) {
  KinematicControllerOptions o = blocked();
  ASSERT_TRUE(o.yield) << "the default";
  o.max_acceleration = Eigen::VectorXd::Constant(4, 25.0);  // as `run` sets it
  KinematicController c(*model_, o);
  const Outcome r = drive(c, o);
  // The same motion without the yield, for its step sizes before the stop.
  KinematicControllerOptions plain = o;
  plain.yield = false;
  KinematicController p(*model_, plain);
  const Outcome q = drive(p, plain);
  std::printf(
      "[ planar4r ] yield: min clearance %.4f m (safety %.3f), max tip error %.4f m, max mu %.2f, max "
      "|dqd| per tick %.4f rad/s (without the yield, before its stop: %.4f)\n",
      r.clearance, o.safety_distance, r.max_tip_error, r.max_yield, r.max_step, q.max_step);
  EXPECT_LT(r.stop_tick, 0) << "no protective stop";
  EXPECT_GE(r.clearance, o.safety_distance);
  EXPECT_GT(r.max_yield, 0.5) << "the task yielded";
  EXPECT_GT(r.max_tip_error, 0.01) << "the tip left the path (it cannot pass the obstacle on it)";
  // No jump: every change within the acceleration limit.
  EXPECT_LE(r.max_step, 25.0 * o.dt + 1e-12);
}

}  // namespace
}  // namespace nullspace::reactive
