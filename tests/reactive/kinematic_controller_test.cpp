// The kinematic controller on the 7-DOF arms: tracking, joint velocity limits (task part scaled
// first, null-space part fitted in what is left), joint position limits never commanded past,
// rejection of non-finite input, the latched protective stop, avoidance above tracking, every
// scheme inside the controller, and functional redundancy in a rotating task frame (the
// lecture's hoop).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "closed_loop.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

class KinematicControllerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    model_ =
        std::make_unique<RobotModel>(RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf")));
    data_ = std::make_unique<RobotData>(*model_);
    q0_.resize(7);
    q0_ << 0.0, -0.4, 0.0, -2.0, 0.0, 1.6, 0.785;
    tip_ = model_->default_tip_frame();
  }
  Transform tip_pose(const Eigen::VectorXd& q) {
    forward_kinematics(*model_, *data_, q);
    return frame_pose(*model_, *data_, tip_);
  }
  /// A proximity pair at body's origin at q0_, its obstacle `distance` away along −y.
  ProximityPair pair_on(int body, double distance) {
    forward_kinematics(*model_, *data_, q0_);
    ProximityPair p;
    p.body = body;
    p.p_robot = data_->X_WB[body].p;
    p.normal = Eigen::Vector3d::UnitY();
    p.distance = distance;
    p.p_obstacle = p.p_robot - distance * p.normal;
    return p;
  }
  RobotState state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd = Eigen::VectorXd()) const {
    RobotState s;
    s.q = q;
    s.qd = qd.size() ? qd : Eigen::VectorXd::Zero(q.size());
    return s;
  }
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<RobotData> data_;
  Eigen::VectorXd q0_;
  int tip_ = -1;
};

TEST_F(KinematicControllerTest, ConvergesToAReachablePose) {
  KinematicControllerOptions o;
  o.objective.joint_limits = 1.0;
  KinematicController c(*model_, o);
  Eigen::VectorXd q1 = q0_;
  q1 << 0.3, -0.2, 0.2, -1.8, 0.1, 1.7, 0.5;
  PoseReference ref;
  ref.X_WD = tip_pose(q1);
  const test::Run run = test::simulate(*model_, c, q0_, 4.0, [&](double) { return ref; });
  const Transform X = tip_pose(run.q_final);
  EXPECT_LT((X.p - ref.X_WD.p).norm(), 1e-5);
  EXPECT_LT(rotation_error(ref.X_WD.R, X.R).norm(), 1e-5);
  EXPECT_EQ(run.status.back(), ControlStatus::Ok);
}

TEST_F(KinematicControllerTest, VelocityLimitsScaleTheTaskPartFirstThenFitTheNullSpacePart) {
  KinematicControllerOptions o;
  o.objective.posture = 1.0;
  o.objective.gain = 50.0;  // a strong null-space motion
  o.objective.max_speed = 10.0;
  KinematicController c(*model_, o);
  std::mt19937 rng(61);
  const Eigen::VectorXd& vmax = model_->velocity_limits();
  int scaled_task = 0, scaled_null = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(*model_, rng, 0.8);
    PoseReference ref;
    ref.X_WD = tip_pose(q);
    ref.V_WD = Vector6d(test::random_vector(6, rng, trial % 2 ? 5.0 : 0.05));  // too fast, or slow
    const ControlOutput& out = c.update(state(q), ref);
    ASSERT_NE(out.status, ControlStatus::InvalidInput);
    EXPECT_TRUE((out.qd.cwiseAbs().array() <= vmax.array() * (1 + 1e-12)).all()) << out.qd.transpose();
    const Eigen::MatrixXd& J = c.pose_task().jacobian();
    const Eigen::VectorXd& xc = c.pose_task().velocity();
    // The task velocity keeps its direction, scaled by s; the null-space part changes none of it.
    EXPECT_LT((J * out.qd - out.task_scale * (J * out.qd_task)).cwiseAbs().maxCoeff(), 1e-9);
    if (c.pose_task().jacobian().rows() == 6 && out.solve.max_damping == 0.0) {
      EXPECT_LT((J * out.qd_task - xc).cwiseAbs().maxCoeff(), 1e-8);
    }
    // Some joint sits exactly on a bound ([lo, hi]: velocity and position limits) when scaled.
    double slack = INFINITY;
    for (int i = 0; i < 7; ++i) {
      slack = std::min(
          {slack, std::abs(out.qd[i] - c.upper_bound()[i]), std::abs(out.qd[i] - c.lower_bound()[i])});
    }
    if (out.task_scale < 1.0) {
      // The scaled task part touches a bound at some joint.
      double task_slack = INFINITY;
      for (int i = 0; i < 7; ++i) {
        const double v = out.task_scale * out.qd_task[i];
        task_slack =
            std::min({task_slack, std::abs(v - c.upper_bound()[i]), std::abs(v - c.lower_bound()[i])});
      }
      EXPECT_EQ(out.status, ControlStatus::Limited);
      EXPECT_LT(task_slack, 1e-9);
    } else if (out.null_scale < 1.0) {
      EXPECT_EQ(out.status, ControlStatus::Limited);
      EXPECT_LT(slack, 1e-9);
    } else {
      EXPECT_EQ(out.status, ControlStatus::Ok);
    }
    if (out.task_scale < 1.0) ++scaled_task;
    if (out.task_scale == 1.0 && out.null_scale < 1.0) ++scaled_null;
  }
  // Both cases occurred: the task part scaled, and only the null-space part scaled.
  EXPECT_GT(scaled_task, 0);
  EXPECT_GT(scaled_null, 0);
}

TEST_F(KinematicControllerTest, JointPositionLimitsAreNeverCommandedPast) {
  // The null space pulls every joint beyond its upper limit while the tip holds still.
  KinematicControllerOptions o;
  o.pose.axes = {true, true, true, false, false, false};
  o.objective.posture = 1.0;
  o.objective.gain = 5.0;
  o.objective.preferred_posture = model_->upper_limits() + Eigen::VectorXd::Constant(7, 0.5);
  KinematicController c(*model_, o);
  Eigen::VectorXd q_start = q0_;
  for (int i : {0, 4, 6}) q_start[i] = model_->upper_limits()[i] - 0.05;  // a few joints near a limit
  PoseReference ref;
  ref.X_WD = tip_pose(q_start);
  RobotState s = state(q_start);
  // The controller brings a joint to rest kPositionLimitMargin short of its limit (docs/commands.md).
  const Eigen::VectorXd upper = model_->upper_limits().array() - kPositionLimitMargin;
  const Eigen::VectorXd lower = model_->lower_limits().array() + kPositionLimitMargin;
  int at_limit = 0;
  for (int k = 0; k < 3000; ++k) {
    const ControlOutput& out = c.update(s, ref);
    s.q += o.dt * out.qd;
    s.qd = out.qd;
    ASSERT_TRUE((s.q.array() <= upper.array() + 1e-12).all()) << "tick " << k;
    ASSERT_TRUE((s.q.array() >= lower.array() - 1e-12).all()) << "tick " << k;
    for (int i = 0; i < 7; ++i) {
      if (upper[i] - s.q[i] < 1e-9 || s.q[i] - lower[i] < 1e-9) ++at_limit;
    }
  }
  EXPECT_GT(at_limit, 0) << "the test must drive some joint onto a limit (less its margin)";
  // A joint already past a limit is not pushed further out.
  Eigen::VectorXd q = q0_;
  q[3] = model_->upper_limits()[3] + 0.01;
  const ControlOutput& out = c.update(state(q), ref);
  EXPECT_LE(out.qd[3], 0.0);
}

TEST_F(KinematicControllerTest, NonFiniteInputIsRejectedWithAStatus) {
  KinematicControllerOptions o;
  KinematicController c(*model_, o);
  PoseReference ref;
  ref.X_WD = tip_pose(q0_);
  ref.V_WD << 0.1, 0, 0, 0, 0, 0;
  const Eigen::VectorXd v = Eigen::VectorXd::Constant(7, 0.5);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  ProximityPair good;
  good.body = 3;
  good.p_robot = Eigen::Vector3d(0.3, 0, 0.5);
  good.normal = Eigen::Vector3d::UnitX();
  good.distance = 0.5;
  struct Case {
    const char* what;
    RobotState s;
    PoseReference r;
    std::vector<ProximityPair> pairs;
  };
  std::vector<Case> cases;
  auto add = [&](const char* what, auto&& mutate) {
    Case k{what, state(q0_, v), ref, {good}};
    mutate(k);
    cases.push_back(k);
  };
  add("NaN in q", [&](Case& k) { k.s.q[2] = nan; });
  add("Inf in qd", [&](Case& k) { k.s.qd[1] = inf; });
  add("q of the wrong size", [&](Case& k) { k.s.q = Eigen::VectorXd::Zero(6); });
  add("NaN in the reference pose", [&](Case& k) { k.r.X_WD.p.x() = nan; });
  add("Inf in the reference velocity", [&](Case& k) { k.r.V_WD[4] = inf; });
  add("NaN in the task frame", [&](Case& k) { k.r.R_WT(1, 1) = nan; });
  add("NaN distance", [&](Case& k) { k.pairs[0].distance = nan; });
  add("NaN point", [&](Case& k) { k.pairs[0].p_robot.y() = nan; });
  add("non-unit normal", [&](Case& k) { k.pairs[0].normal = Eigen::Vector3d(0, 0, 2); });
  add("body out of range", [&](Case& k) { k.pairs[0].body = 99; });
  for (const Case& k : cases) {
    const ControlOutput& out = c.update(k.s, k.r, k.pairs);
    EXPECT_EQ(out.status, ControlStatus::InvalidInput) << k.what;
    EXPECT_TRUE(out.qd.allFinite()) << k.what;
    // Decelerating from the measured (or last) velocity, within the limit.
    const Eigen::VectorXd& from = k.s.qd.size() == 7 && k.s.qd.allFinite() ? k.s.qd : out.qd;
    EXPECT_LE((out.qd.cwiseAbs() - from.cwiseAbs()).maxCoeff(), 1e-12) << k.what;
    EXPECT_LE((out.qd - from).cwiseAbs().maxCoeff(), o.max_deceleration * o.dt + 1e-12) << k.what;
    EXPECT_FALSE(c.protective_stop_latched()) << k.what;
  }
  // Valid input again: back to normal.
  EXPECT_NE(c.update(state(q0_), ref, std::vector<ProximityPair>{good}).status, ControlStatus::InvalidInput);
}

TEST_F(KinematicControllerTest, ProtectiveStopLatchesAndDeceleratesToRest) {
  KinematicControllerOptions o;
  o.safety_distance = 0.02;
  o.max_deceleration = 4.0;
  KinematicController c(*model_, o);
  PoseReference ref;
  ref.X_WD = tip_pose(q0_);
  Eigen::VectorXd v(7);
  v << 0.8, -0.5, 0.3, 0.6, -0.9, 0.4, 1.0;
  RobotState s = state(q0_, v);
  const ProximityPair close = pair_on(4, 0.015);  // inside the safety distance
  const ProximityPair clear = pair_on(2, 0.4);
  EXPECT_EQ(c.protective_stop_pair(), -1);
  const ControlOutput& first = c.update(s, ref, std::vector<ProximityPair>{clear, close});
  EXPECT_EQ(first.status, ControlStatus::ProtectiveStop);
  EXPECT_TRUE(c.protective_stop_latched());
  EXPECT_EQ(c.protective_stop_pair(), 1) << "the pair that latched it, as an index into that tick's pairs";
  Eigen::VectorXd prev = v;
  const int needed = static_cast<int>(std::ceil(v.cwiseAbs().maxCoeff() / (o.max_deceleration * o.dt)));
  int ticks = 0;
  for (; ticks < 2 * needed; ++ticks) {
    // Latched: even with the obstacle gone the controller keeps stopping.
    const ControlOutput& out = c.update(s, ref);
    EXPECT_EQ(out.status, ControlStatus::ProtectiveStop);
    EXPECT_LE((out.qd - s.qd).cwiseAbs().maxCoeff(), o.max_deceleration * o.dt + 1e-12);
    EXPECT_TRUE((out.qd.array() * s.qd.array() >= 0.0).all()) << "no reversal";
    s.q += o.dt * out.qd;
    s.qd = out.qd;
    if (out.qd.norm() == 0.0) break;
  }
  EXPECT_LE(ticks, needed + 1);
  EXPECT_EQ(s.qd.norm(), 0.0);
  EXPECT_EQ(c.protective_stop_pair(), 1) << "kept while latched";
  c.reset();
  EXPECT_EQ(c.protective_stop_pair(), -1);
  EXPECT_NE(c.update(s, ref).status, ControlStatus::ProtectiveStop);
}

// The evasive stop: latched by a critical point, the stop keeps avoiding while the obstacle it
// faces approaches — the command turns into a retreat along the normal that outruns the
// obstacle's approach, within the velocity and acceleration limits, status still ProtectiveStop —
// and decelerates to rest once nothing approaches. With options.evade false it only decelerates.
TEST_F(KinematicControllerTest, AStopLatchedByAnApproachingObstacleEvadesItThenComesToRest) {
  for (bool evade : {true, false}) {
    SCOPED_TRACE(evade ? "evade" : "stop only");
    KinematicControllerOptions o;
    o.safety_distance = 0.02;
    o.max_deceleration = 4.0;
    o.max_acceleration = Eigen::VectorXd::Constant(7, 20.0);
    o.evade = evade;
    KinematicController c(*model_, o);
    PoseReference ref;
    ref.X_WD = tip_pose(q0_);
    const ProximityPair close = pair_on(4, 0.015);  // inside the safety distance
    RobotState s = state(q0_);
    ASSERT_EQ(c.update(s, ref, std::vector<ProximityPair>{close}).status, ControlStatus::ProtectiveStop);
    ProximityPair moving = close;
    moving.v_obstacle = 0.1 * close.normal;  // towards the robot at 0.1 m/s
    const Eigen::VectorXd& vmax = model_->velocity_limits();
    double rate = 0.0;
    for (int tick = 0; tick < 300; ++tick) {
      const ControlOutput& out = c.update(s, ref, std::vector<ProximityPair>{moving});
      ASSERT_EQ(out.status, ControlStatus::ProtectiveStop);
      EXPECT_LE((out.qd - s.qd).cwiseAbs().maxCoeff(), 20.0 * o.dt * (1 + 1e-9));
      EXPECT_TRUE((out.qd.cwiseAbs().array() <= vmax.array() * (1 + 1e-12)).all());
      rate = c.obstacles().normal_jacobian(0).dot(out.qd);  // n_oᵀ J_o q̇: the point's speed away
      s.qd = out.qd;
    }
    if (evade) {
      EXPECT_GT(rate, 0.1) << "the critical point outruns the obstacle's approach";
    } else {
      EXPECT_EQ(s.qd.norm(), 0.0);
    }
    // Nothing approaches any more: to rest within the deceleration limit, no reversal.
    for (int tick = 0; tick < 2000 && s.qd.norm() > 0.0; ++tick) {
      const ControlOutput& out = c.update(s, ref, std::vector<ProximityPair>{close});
      ASSERT_EQ(out.status, ControlStatus::ProtectiveStop);
      EXPECT_LE((out.qd - s.qd).cwiseAbs().maxCoeff(), o.max_deceleration * o.dt + 1e-12);
      EXPECT_TRUE((out.qd.array() * s.qd.array() >= 0.0).all());
      s.qd = out.qd;
    }
    EXPECT_EQ(s.qd.norm(), 0.0);
  }
}

// With avoidance above tracking, an obstacle pushing against the task wins: the critical point
// keeps the unity-gain distance while the tip gives way; below tracking the opposite.
TEST_F(KinematicControllerTest, AvoidanceAboveTrackingKeepsTheDistanceWhenTheyConflict) {
  for (AvoidancePriority priority : {AvoidancePriority::Higher, AvoidancePriority::Lower}) {
    KinematicControllerOptions o;
    o.avoidance.method = AvoidanceMethod::Redefined;
    o.avoidance.priority = priority;
    o.safety_distance = -1.0;
    KinematicController c(*model_, o);
    // A plane obstacle just in front of the tip, the reference behind it.
    const Transform X0 = tip_pose(q0_);
    const double plane_x = X0.p.x() + 0.1;
    PoseReference ref;
    ref.X_WD = X0;
    ref.X_WD.p.x() += 0.2;  // reachable, but behind the plane
    const int tip_body = model_->frames()[tip_].body;
    double dmin = INFINITY, emin = INFINITY;
    const test::Run run = test::simulate(
        *model_, c, q0_, 3.0, [&](double) { return ref; },
        [&](const RobotData& d, std::vector<ProximityPair>& prs) {
          const Eigen::Vector3d p = frame_pose(*model_, d, tip_).p;
          ProximityPair pr;
          pr.body = tip_body;
          pr.p_robot = p;
          pr.normal = -Eigen::Vector3d::UnitX();
          pr.distance = plane_x - p.x();
          prs.push_back(pr);
          dmin = std::min(dmin, pr.distance);
        });
    emin = run.position_error.back();
    const double dm = o.avoidance.activation.unity_gain_distance;
    if (priority == AvoidancePriority::Higher) {
      EXPECT_GE(dmin, dm - 2e-3);
      EXPECT_GT(emin, 0.1) << "the tip cannot reach a reference behind the obstacle";
    } else {
      EXPECT_LT(dmin, 0.0) << "tracking wins: the tip goes through the plane";
      EXPECT_LT(emin, 1e-3);
    }
  }
}

// With avoidance above tracking and a tracking task no joint can afford (a 3 m/s, 3 rad/s reference), the
// avoidance keeps its whole speed: what it asks for by itself is fitted before the rest of the
// task part, which alone gives way (a uniform scale would slow the escape as much as the task).
TEST_F(KinematicControllerTest, AvoidanceAboveTrackingKeepsItsSpeedWhenTheTaskCannotBeAfforded) {
  for (AvoidanceMethod method : {AvoidanceMethod::Exact, AvoidanceMethod::Redefined}) {
    SCOPED_TRACE(to_string(method));
    KinematicControllerOptions o;
    o.avoidance.method = method;
    o.avoidance.priority = AvoidancePriority::Higher;
    o.avoidance.activation.nominal_speed = 0.02;  // v(0.03 m) = 0.12 m/s
    o.safety_distance = -1.0;
    KinematicController c(*model_, o);
    PoseReference ref;
    ref.X_WD = tip_pose(q0_);
    ref.V_WD << 3.0, -3.0, 3.0, 3.0, 3.0, 3.0;
    const ProximityPair pair = pair_on(4, 0.03);  // inside d_m: λ = 1
    const ControlOutput& out = c.update(state(q0_), ref, std::vector<ProximityPair>{pair});
    ASSERT_EQ(c.obstacles().size(), 1);
    const ObstaclePoint& pt = c.obstacles().point(0);
    ASSERT_EQ(pt.activation, 1.0);
    ASSERT_GT(pt.speed, 0.1);
    EXPECT_LT(out.task_scale, 0.5) << "the tracking task does not fit";
    EXPECT_EQ(out.first_scale, 1.0) << "the avoidance alone does";
    const Eigen::RowVectorXd jn = c.obstacles().normal_jacobian(0);
    const double asked = jn.dot(out.qd_first);  // the avoidance's own solution (damped for exact)
    const double achieved = jn.dot(out.qd);
    if (method == AvoidanceMethod::Redefined) {
      EXPECT_NEAR(asked, pt.speed, 1e-6);
    }
    EXPECT_GT(asked, 0.8 * pt.speed);
    EXPECT_NEAR(achieved, asked, 1e-9) << "the tracking given up takes nothing from the avoidance";
    // The uniform scale the two parts would have had slows the escape with the task.
    JointVelocityLimits uniform(*model_, o.velocity_scale, o.dt, o.max_deceleration);
    uniform.set_bounds(q0_);
    Eigen::VectorXd qd_uniform(7);
    const double s_uniform = uniform.fit(out.qd_task, out.qd_null, qd_uniform).task_scale;
    EXPECT_LT(jn.dot(qd_uniform), 0.5 * achieved);
    EXPECT_LT(s_uniform, 0.5);
    for (int i = 0; i < 7; ++i) {
      EXPECT_LE(out.qd[i], c.upper_bound()[i] + 1e-12);
      EXPECT_GE(out.qd[i], c.lower_bound()[i] - 1e-12);
    }
  }
}

// Every scheme and avoidance method inside the controller tracks a pose with obstacles around.
TEST_F(KinematicControllerTest, EverySchemeAndMethodTracksWithObstacles) {
  const std::vector<std::optional<Scheme>> schemes = {
      std::nullopt,        Scheme::Successive,          Scheme::Augmented, Scheme::Extended,
      Scheme::DlsExtended, Scheme::ExtendedPriorityDls, Scheme::Blended};
  const std::vector<AvoidanceMethod> methods = {AvoidanceMethod::Exact, AvoidanceMethod::Redefined,
                                                AvoidanceMethod::Approximate};
  Eigen::VectorXd q1(7);
  q1 << 0.3, -0.2, 0.2, -1.8, 0.1, 1.7, 0.5;
  PoseReference ref;
  ref.X_WD = tip_pose(q1);
  forward_kinematics(*model_, *data_, q0_);
  const std::vector<test::SphereObstacle> obstacles = {
      {data_->X_WB[3].p + Eigen::Vector3d(0.15, 0.1, 0.0), 0.03}};
  for (const auto& scheme : schemes) {
    for (AvoidanceMethod m : methods) {
      KinematicControllerOptions o;
      o.scheme = scheme;
      o.avoidance.method = m;
      o.objective.manipulability = 1.0;
      o.safety_distance = -1.0;
      KinematicController c(*model_, o);
      const test::Run run = test::simulate(
          *model_, c, q0_, 3.0, [&](double) { return ref; },
          [&](const RobotData& d, std::vector<ProximityPair>& prs) {
            test::link_proximity(*model_, d, tip_, 0.05, obstacles, prs);
          });
      const std::string name = std::string(scheme ? to_string(*scheme) : "default") + "/" + to_string(m);
      EXPECT_LT(run.position_error.back(), 5e-3) << name;
      EXPECT_GT(run.min_clearance(), 0.0) << name;
      for (ControlStatus st : run.status) ASSERT_NE(st, ControlStatus::InvalidInput) << name;
    }
  }
}

// The lecture's hoop: a ring moved along a circular path may turn freely about the path tangent.
// The task frame's x axis follows the tangent and rx is left out of the task; the controlled
// components are tracked along the whole path, and the freed rotation changes the posture.
TEST_F(KinematicControllerTest, FunctionalRedundancyInARotatingTaskFrame) {
  const Transform X0 = tip_pose(q0_);
  const double radius = 0.12;
  const double T = 4.0;
  const Eigen::Vector3d centre = X0.p - Eigen::Vector3d(0.0, radius, 0.0);
  // The path: a circle in the horizontal plane; the ring frame turns with the path.
  auto reference = [&](double t) {
    double s = 0.0, ds = 0.0;
    test::min_jerk(t / T, s, ds);
    const double phi = 0.5 * M_PI * s;
    const double dphi = 0.5 * M_PI * ds / T;
    const Eigen::Matrix3d Rz = axis_angle_rotation(Eigen::Vector3d::UnitZ(), phi);
    PoseReference ref;
    ref.X_WD.p = centre + Rz * Eigen::Vector3d(0.0, radius, 0.0);
    ref.X_WD.R = Rz * X0.R;
    ref.V_WD.head<3>() = Rz * Eigen::Vector3d(-radius * dphi, 0.0, 0.0);
    ref.V_WD.tail<3>() = Eigen::Vector3d(0.0, 0.0, dphi);
    ref.R_WT = Rz;  // x: the tangent (−x of the start rotated with the path), z: up
    return ref;
  };
  KinematicControllerOptions free_rx;
  free_rx.pose.axes = {true, true, true, false, true, true};
  KinematicController c(*model_, free_rx);
  ASSERT_EQ(c.pose_task().rows(), 5);
  RobotState s = state(q0_);
  double worst = 0.0;
  Eigen::VectorXd qd_prev = Eigen::VectorXd::Zero(7);
  for (int k = 0; k <= static_cast<int>(T / free_rx.dt); ++k) {
    const PoseReference ref = reference(k * free_rx.dt);
    const ControlOutput& out = c.update(s, ref);
    worst = std::max(worst, c.pose_task().error().cwiseAbs().maxCoeff());
    s.q += free_rx.dt * out.qd;
    s.qd = out.qd;
  }
  EXPECT_LT(worst, 2e-3) << "controlled components of the rotating task frame";
  // Leaving the task frame fixed at the start (rx free about the world x axis) is not adequate
  // once the ring has moved along the hoop: the components that matter drift.
  KinematicController fixed(*model_, free_rx);
  s = state(q0_);
  double worst_fixed = 0.0;
  for (int k = 0; k <= static_cast<int>(T / free_rx.dt); ++k) {
    PoseReference ref = reference(k * free_rx.dt);
    const Eigen::Matrix3d R_path = ref.R_WT;
    ref.R_WT = Eigen::Matrix3d::Identity();
    const ControlOutput& out = fixed.update(s, ref);
    const Vector6d& e = fixed.pose_task().error_world();
    const Eigen::Vector3d ep = R_path.transpose() * e.head<3>();
    const Eigen::Vector3d eo = R_path.transpose() * e.tail<3>();
    worst_fixed = std::max({worst_fixed, ep.cwiseAbs().maxCoeff(), std::abs(eo.y()), std::abs(eo.z())});
    s.q += free_rx.dt * out.qd;
    s.qd = out.qd;
  }
  std::printf("[ hoop ] worst controlled error: rotating task frame %.2e, fixed task frame %.2e\n", worst,
              worst_fixed);
  EXPECT_GT(worst_fixed, 10.0 * worst);
  // Null space of a 5-row task on 7 joints: 2-D; the solver leaves it to the objective.
  EXPECT_EQ(c.strategy().stack().rows(), 5);
}

}  // namespace
}  // namespace nullspace::reactive
