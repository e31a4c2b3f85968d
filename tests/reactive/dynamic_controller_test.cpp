// Properties of the dynamic-level controller at single states (no closed loop needed), checked
// against models/ and the Bullet simulation independently:
//  - null-space torques N̄ᵀτ produce no task acceleration: J H⁻¹ N̄ᵀ τ = 0, in the model to
//    numerical precision and in Bullet to its accuracy; the virtual-force torque is one of them;
//  - without limits, the command realises the task acceleration: J q̈ + J̇q̇ = ẍ_c in Bullet;
//  - the force shapings: zero beyond d_o, C¹ and monotone, the impedance's apparent mass;
//  - torque limits are respected by scaling and every scaling or clipping is reported;
//  - non-finite or malformed inputs give InvalidInput with finite torques within the limits;
//  - no heap allocation inside a tick (a counting operator new), for every avoidance method.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <limits>
#include <random>

#include "allocation_counter.hpp"
#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/dynamic_controller.hpp"
#include "nullspace/reactive/virtual_forces.hpp"
#include "nullspace/world/simulation.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

struct Arm {
  std::string urdf;
  AxesMask axes;
};

std::vector<Arm> arms() {
  return {{test::source_path("models/urdf/planar4r.urdf"), {true, false, true, false, false, false}},
          {test::source_path("models/urdf/lwr4.urdf"), kAllAxes},
          {test::source_path("models/urdf/panda.urdf"), kAllAxes},
          {test::source_path("models/urdf/panda.urdf"), {true, true, true, false, false, false}}};
}

std::string arm_name(const ::testing::TestParamInfo<Arm>& info) {
  std::string s = info.param.urdf.substr(info.param.urdf.find_last_of('/') + 1);
  s = s.substr(0, s.find('.'));
  int m = 0;
  for (bool a : info.param.axes) m += a ? 1 : 0;
  return s + "_" + std::to_string(m) + "axes";
}

/// A reference near the operational point's pose at q (offsets of a few cm and a few degrees).
PoseReference reference_near(const RobotModel& model, const Eigen::VectorXd& q, int frame,
                             std::mt19937& rng) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  const Transform X = frame_pose(model, data, frame);
  PoseReference ref;
  ref.X_WD.p = X.p + test::random_vector(3, rng, 0.03);
  const Eigen::Vector3d r = test::random_vector(3, rng, 0.05);
  ref.X_WD.R = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() * X.R;
  ref.V_WD = test::random_vector(6, rng, 0.1);
  return ref;
}

/// q̈ within a_max and the velocity one period ahead within vmax, on every joint.
void expect_within_joint_limits(const DynamicOutput& out, const RobotState& state,
                                const DynamicControllerOptions& options, const Eigen::VectorXd& vmax,
                                int trial) {
  for (int i = 0; i < static_cast<int>(out.qdd.size()); ++i) {
    EXPECT_LE(std::abs(out.qdd[i]), options.max_acceleration[i] * (1 + 1e-9))
        << "trial " << trial << " joint " << i;
    const double v_next = state.qd[i] + options.dt * out.qdd[i];
    EXPECT_LE(std::abs(v_next), vmax[i] * (1 + 1e-9) + 1e-12) << "trial " << trial << " joint " << i;
  }
}

/// Proximity pairs at random points of the robot's bodies, with random normals and distances
/// within the influence distance.
std::vector<ProximityPair> random_pairs(const RobotModel& model, const Eigen::VectorXd& q, int count,
                                        std::mt19937& rng, double d_lo = 0.03, double d_hi = 0.14) {
  RobotData data(model);
  forward_kinematics(model, data, q);
  std::vector<ProximityPair> pairs;
  for (int k = 0; k < count; ++k) {
    ProximityPair p;
    p.body = 1 + static_cast<int>(rng() % static_cast<unsigned>(model.num_bodies() - 1));
    p.obstacle = k;
    p.p_robot = data.X_WB[p.body].p + test::random_vector(3, rng, 0.05);
    p.normal = test::random_vector(3, rng, 1.0).normalized();
    p.distance = std::uniform_real_distribution<double>(d_lo, d_hi)(rng);
    p.p_obstacle = p.p_robot - p.distance * p.normal;
    pairs.push_back(p);
  }
  return pairs;
}

/// Bullet in torque mode without joint limits: one step shows the acceleration of a command.
SimulationOptions single_step_options() {
  SimulationOptions so;
  so.mode = CommandMode::Torque;
  so.joint_limits = false;
  return so;
}

class DynamicArm : public ::testing::TestWithParam<Arm> {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(RobotModel::from_urdf_file(GetParam().urdf));
    options_.pose.axes = GetParam().axes;
    options_.pose.frame = test::tip_frame_of(*model_);
    options_.safety_distance = -1.0;  // these tests look at single ticks, not at the stop
    options_.null_space.posture = 1.0;
  }
  std::unique_ptr<RobotModel> model_;
  DynamicControllerOptions options_;
};

TEST_P(DynamicArm, NullSpaceTorquesProduceNoTaskAcceleration) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  DynamicController controller(model, options_);
  RobotData data(model);
  std::mt19937 rng(11);
  double worst = 0.0;
  for (int trial = 0; trial < 20; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.8);
    state.qd = test::random_vector(n, rng, 0.5);
    controller.update(state, reference_near(model, state.q, options_.pose.frame, rng));
    const Eigen::MatrixXd J = controller.pose_task().jacobian();
    const Eigen::MatrixXd H = mass_matrix(model, data, state.q);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
    for (int k = 0; k < 5; ++k) {
      const Eigen::VectorXd tau = test::random_vector(n, rng, 20.0);
      Eigen::VectorXd y(n);
      controller.project_null_torque(tau, y);
      const double scale = std::max(1.0, (J * ldlt.solve(tau)).norm());
      worst = std::max(worst, (J * ldlt.solve(y)).norm() / scale);
      // N̄ᵀ is a projector: N̄ᵀ N̄ᵀ τ = N̄ᵀ τ.
      Eigen::VectorXd yy(n);
      controller.project_null_torque(y, yy);
      EXPECT_LT((yy - y).norm(), 1e-9 * (1.0 + y.norm()));
    }
  }
  EXPECT_LT(worst, 1e-10) << "‖J H⁻¹ N̄ᵀτ‖ relative to ‖J H⁻¹ τ‖";
}

// N̄ᵀ against its definition, so that a zero or rank-deficient projector cannot pass, and the
// self-motion dynamics: a torque N̄ᵀH x gives exactly the acceleration N̄ x (H⁻¹N̄ᵀH = N̄), the
// self-motion inertia N̄ᵀHN̄ equals H N̄ = N̄ᵀH, and the controller's τ_null accelerates null(J) only.
TEST_P(DynamicArm, NullSpaceProjectorAndSelfMotionDynamicsMatchTheirDefinitions) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  DynamicController controller(model, options_);
  RobotData data(model);
  std::mt19937 rng(14);
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  for (int trial = 0; trial < 20; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.8);
    state.qd = test::random_vector(n, rng, 0.5);
    const DynamicOutput& out =
        controller.update(state, reference_near(model, state.q, options_.pose.frame, rng));
    const Eigen::MatrixXd J = controller.pose_task().jacobian();
    const Eigen::MatrixXd H = mass_matrix(model, data, state.q);
    const Eigen::MatrixXd Hinv = H.inverse();
    Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J * Hinv * J.transpose());
    cod.setThreshold(1e-10);
    const Eigen::MatrixXd Nbar = I - Hinv * J.transpose() * cod.pseudoInverse() * J;  // I − J̄J
    // project_null_torque is N̄ᵀ, column by column.
    Eigen::MatrixXd NbarT(n, n);
    Eigen::VectorXd col(n);
    for (int j = 0; j < n; ++j) {
      controller.project_null_torque(Eigen::VectorXd::Unit(n, j), col);
      NbarT.col(j) = col;
    }
    EXPECT_LT((NbarT - Nbar.transpose()).cwiseAbs().maxCoeff(), 1e-8) << "trial " << trial;
    Eigen::JacobiSVD<Eigen::MatrixXd> svdJ(J), svdN(NbarT);
    const int rank_J = static_cast<int>((svdJ.singularValues().array() > 1e-9).count());
    const int rank_N = static_cast<int>((svdN.singularValues().array() > 1e-6).count());
    EXPECT_EQ(rank_N, n - rank_J) << "rank(N̄) = n − rank(J)";
    // Self-motion dynamics.
    EXPECT_LT((Nbar.transpose() * H * Nbar - H * Nbar).cwiseAbs().maxCoeff(), 1e-8 * H.norm());
    EXPECT_LT((H * Nbar - Nbar.transpose() * H).cwiseAbs().maxCoeff(), 1e-8 * H.norm());
    for (int k = 0; k < 3; ++k) {
      const Eigen::VectorXd x = test::random_vector(n, rng, 2.0);
      Eigen::VectorXd y(n);
      controller.project_null_torque(H * x, y);
      EXPECT_LT((Hinv * y - Nbar * x).norm(), 1e-8 * (1.0 + x.norm())) << "H⁻¹N̄ᵀH x = N̄ x";
    }
    const Eigen::VectorXd qdd_null = Hinv * out.tau_null;
    EXPECT_LT((Nbar * qdd_null - qdd_null).norm(), 1e-8 * (1.0 + qdd_null.norm())) << "τ_null leaves null(J)";
    EXPECT_LT((J * qdd_null).norm(), 1e-8 * (1.0 + qdd_null.norm()));
  }
}

TEST_P(DynamicArm, NullSpaceAndVirtualForceTorquesDoNotAccelerateTheTaskInBullet) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.avoidance = DynamicAvoidance::VirtualForce;
  DynamicController controller(model, options_);
  const SimulationOptions so = single_step_options();
  Simulation sim(model, {}, so);
  std::mt19937 rng(12);
  for (int trial = 0; trial < 10; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.7);
    state.qd = test::random_vector(n, rng, 0.3);
    const auto pairs = random_pairs(model, state.q, 6, rng);
    const DynamicOutput& out =
        controller.update(state, reference_near(model, state.q, options_.pose.frame, rng), pairs);
    const Eigen::MatrixXd J = controller.pose_task().jacobian();
    const Eigen::VectorXd tau_a = out.tau_bias + out.tau_task;  // the task alone
    const Eigen::VectorXd extra = test::random_vector(n, rng, 20.0);
    Eigen::VectorXd null_extra(n);
    controller.project_null_torque(extra, null_extra);
    auto task_acceleration = [&](const Eigen::VectorXd& tau) {
      sim.reset(state.q, state.qd);
      sim.set_command(tau);
      sim.step();
      return Eigen::VectorXd(J * (sim.state().qd - state.qd) / so.dt);
    };
    const Eigen::VectorXd xa = task_acceleration(tau_a);
    const Eigen::VectorXd xb = task_acceleration(tau_a + null_extra);
    const Eigen::VectorXd xc = task_acceleration(tau_a + out.tau_avoid);
    const Eigen::VectorXd xe = task_acceleration(tau_a + extra);  // unprojected, for scale
    const double scale = std::max(1.0, (xe - xa).norm());
    EXPECT_LT((xb - xa).norm() / scale, 1e-5) << "null-space torque changed the task acceleration";
    EXPECT_LT((xc - xa).norm() / scale, 1e-5) << "virtual-force torque changed the task acceleration";
    EXPECT_GT((xe - xa).norm(), 1e-2) << "the unprojected torque must be felt (the check can fail)";
  }
}

TEST_P(DynamicArm, TheCommandRealisesTheTaskAccelerationInBullet) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.torque_scale = 1e6;  // no limit active: the command is the whole law
  DynamicController controller(model, options_);
  const SimulationOptions so = single_step_options();
  Simulation sim(model, {}, so);
  RobotData data(model);
  std::mt19937 rng(13);
  for (int trial = 0; trial < 10; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.7);
    state.qd = test::random_vector(n, rng, 0.3);
    const PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
    Vector6d A = test::random_vector(6, rng, 0.5);
    const DynamicOutput& out = controller.update(state, ref, A);
    ASSERT_EQ(out.status, DynamicStatus::Ok);
    sim.reset(state.q, state.qd);
    sim.set_command(out.tau);
    sim.step();
    const Eigen::VectorXd qdd = (sim.state().qd - state.qd) / so.dt;
    // J q̈ + J̇q̇ from models/, with the same row map.
    forward_kinematics(model, data, state.q);
    const Transform X_WF = frame_pose(model, data, options_.pose.frame);
    const Vector6d Jdqd =
        point_jdot_qdot(model, data, state.qd, model.frames()[options_.pose.frame].body, X_WF.p);
    Matrix6Xd J6(6, n);
    frame_jacobian(model, data, options_.pose.frame, J6);
    const Eigen::MatrixXd& T = controller.pose_task().row_map();
    const Eigen::VectorXd xdd = T * (J6 * qdd + Jdqd);
    EXPECT_LT(test::rel_error(xdd, out.xdd_c), 1e-5)
        << "ẍ " << xdd.transpose() << "\nẍ_c " << out.xdd_c.transpose();
    // ẍ_c itself: ẍ_d + K_v ė + K_p e from an independent evaluation.
    Vector6d e;
    e.head<3>() = ref.X_WD.p - X_WF.p;
    e.tail<3>() = rotation_error(ref.X_WD.R, X_WF.R);
    const Vector6d ed = ref.V_WD - J6 * state.qd;
    Vector6d xc;
    xc.head<3>() = A.head<3>() + options_.kv_position * ed.head<3>() + options_.kp_position * e.head<3>();
    xc.tail<3>() =
        A.tail<3>() + options_.kv_orientation * ed.tail<3>() + options_.kp_orientation * e.tail<3>();
    EXPECT_LT(test::rel_error(Eigen::VectorXd(T * xc), out.xdd_c), 1e-12);
  }
}

// The velocity saturation of the correction (Khatib 1987): with a reference far from the
// operational point the correction K_v⁻¹K_p e is capped at max_correction_speed (position rows)
// and max_correction_angular_speed (orientation rows) and time_scale is the smaller factor; with
// one within the caps the law is the plain ẍ_d + K_v ė + K_p e and time_scale is 1. ẍ_c is
// rebuilt here from the state, independently of the controller.
TEST_P(DynamicArm, TheCorrectionIsCappedAtItsSpeedAndTheReferenceSlowedByAsMuch) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.torque_scale = 1e6;
  options_.max_correction_speed = 0.25;
  options_.max_correction_angular_speed = 0.6;
  DynamicController controller(model, options_);
  RobotData data(model);
  std::mt19937 rng(29);
  int capped = 0;
  for (int trial = 0; trial < 20; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.7);
    state.qd = test::random_vector(n, rng, 0.3);
    PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
    const bool far = trial % 2 == 0;
    forward_kinematics(model, data, state.q);
    const Transform X_WF = frame_pose(model, data, options_.pose.frame);
    if (far) {  // 0.2–0.6 m and up to 1 rad away
      ref.X_WD.p = X_WF.p + test::random_vector(3, rng, 1.0).normalized() *
                                std::uniform_real_distribution<double>(0.2, 0.6)(rng);
      const Eigen::Vector3d r = test::random_vector(3, rng, 1.0);
      ref.X_WD.R = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() * X_WF.R;
    } else {  // within 2 mm and 0.01 rad: below both caps (5 mm·5/s, 0.01 rad·5/s)
      ref.X_WD.p = X_WF.p + test::random_vector(3, rng, 0.001);
      const Eigen::Vector3d r = test::random_vector(3, rng, 0.005);
      ref.X_WD.R = Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix() * X_WF.R;
    }
    const Vector6d A = test::random_vector(6, rng, 0.5);
    const DynamicOutput& out = controller.update(state, ref, A);
    ASSERT_NE(out.status, DynamicStatus::InvalidInput);
    Matrix6Xd J6(6, n);
    frame_jacobian(model, data, options_.pose.frame, J6);
    Vector6d e;
    e.head<3>() = ref.X_WD.p - X_WF.p;
    e.tail<3>() = rotation_error(ref.X_WD.R, X_WF.R);
    const Vector6d ed = ref.V_WD - J6 * state.qd;
    const double kl = options_.kp_position / options_.kv_position;
    const double ka = options_.kp_orientation / options_.kv_orientation;
    // The rows the axes select, position rows first.
    double lin2 = 0.0, ang2 = 0.0;
    for (int a = 0; a < 6; ++a) {
      if (!GetParam().axes[a]) continue;
      const double v = (a < 3 ? kl : ka) * e[a];
      (a < 3 ? lin2 : ang2) += v * v;
    }
    const double nu_lin = std::min(1.0, options_.max_correction_speed / std::sqrt(lin2));
    const double nu_ang =
        ang2 > 0.0 ? std::min(1.0, options_.max_correction_angular_speed / std::sqrt(ang2)) : 1.0;
    Vector6d xc;
    xc.head<3>() = A.head<3>() + options_.kv_position * (ed.head<3>() + nu_lin * kl * e.head<3>());
    xc.tail<3>() = A.tail<3>() + options_.kv_orientation * (ed.tail<3>() + nu_ang * ka * e.tail<3>());
    const Eigen::MatrixXd& T = controller.pose_task().row_map();
    EXPECT_LT(test::rel_error(Eigen::VectorXd(T * xc), out.xdd_c), 1e-12) << "trial " << trial;
    EXPECT_NEAR(out.time_scale, std::min(nu_lin, nu_ang), 1e-12);
    if (far) {
      EXPECT_LT(out.time_scale, 1.0);
      ++capped;
    } else {
      EXPECT_EQ(out.time_scale, 1.0);
      Vector6d plain;
      plain.head<3>() =
          A.head<3>() + options_.kv_position * ed.head<3>() + options_.kp_position * e.head<3>();
      plain.tail<3>() =
          A.tail<3>() + options_.kv_orientation * ed.tail<3>() + options_.kp_orientation * e.tail<3>();
      EXPECT_LT(test::rel_error(Eigen::VectorXd(T * plain), out.xdd_c), 1e-12);
    }
  }
  EXPECT_EQ(capped, 10);
}

// The lecture's operational-space dynamics under impedance avoidance, at single states: with the
// whole command applied in Bullet, the task error obeys ë + K_v ė + K_p e = −J H⁻¹ J_oᵀ F_o, where
// e, ė, ë come from models/ at the simulated state and acceleration, and F_o is rebuilt from the
// impedance law at each critical point (apparent mass times the desired acceleration along the
// normal), not taken from the controller.
TEST_P(DynamicArm, ImpedanceGivesTheLecturesTaskSpaceDynamics) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.torque_scale = 1e6;  // no limit active: the command is the whole law
  options_.avoidance = DynamicAvoidance::Impedance;
  DynamicController controller(model, options_);
  const SimulationOptions so = single_step_options();
  Simulation sim(model, {}, so);
  RobotData data(model);
  Matrix6Xd J6(6, n), Jp(6, n);
  std::mt19937 rng(17);
  int felt = 0, stopped = 0;
  for (int trial = 0; trial < 12; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.7);
    state.qd = test::random_vector(n, rng, 0.3);
    const PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
    const Vector6d A = test::random_vector(6, rng, 0.5);
    const auto pairs = random_pairs(model, state.q, 4, rng, 0.02, 0.14);
    controller.reset();
    const DynamicOutput& out = controller.update(state, ref, A, pairs);
    // Without torque limits a pair whose normal the arm can hardly move along (a planar arm and an
    // off-plane normal: a huge apparent mass) may ask for an acceleration that the one-period look
    // ahead refuses; such a state stops protectively, as it should, and is not a sample here.
    if (out.status == DynamicStatus::ProtectiveStop) {
      ++stopped;
      continue;
    }
    ASSERT_EQ(out.status, DynamicStatus::Ok) << "trial " << trial;
    sim.reset(state.q, state.qd);
    sim.set_command(out.tau);
    sim.step();
    const Eigen::VectorXd qdd = (sim.state().qd - state.qd) / so.dt;

    forward_kinematics(model, data, state.q);
    const Eigen::MatrixXd H = mass_matrix(model, data, state.q);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(H);
    // τ_o = Σ J_o,iᵀ F_o,i, F_o,i = m_d,i a_i n_i, from the pairs themselves.
    Eigen::VectorXd tau_o = Eigen::VectorXd::Zero(n);
    for (const ProximityPair& p : pairs) {
      point_jacobian(model, data, p.body, p.p_robot, Jp);
      const Eigen::RowVectorXd Jd = p.normal.transpose() * Jp.topRows<3>();
      const double inv_mass = Jd * ldlt.solve(Jd.transpose());
      if (inv_mass < 1e-12) continue;  // a point the joints cannot move along n gets no force
      const double a =
          impedance_acceleration(p.distance, Jd.dot(state.qd), options_.activation, options_.impedance);
      tau_o += (a / inv_mass) * Jd.transpose();
    }
    EXPECT_LT((tau_o - out.tau_avoid).norm(), 1e-8 * (1.0 + tau_o.norm())) << "τ_o = Σ J_oᵀ F_o";

    const Transform X_WF = frame_pose(model, data, options_.pose.frame);
    frame_jacobian(model, data, options_.pose.frame, J6);
    const Vector6d Jdqd =
        point_jdot_qdot(model, data, state.qd, model.frames()[options_.pose.frame].body, X_WF.p);
    const Eigen::MatrixXd& T = controller.pose_task().row_map();
    Vector6d e, ed;
    e.head<3>() = ref.X_WD.p - X_WF.p;
    e.tail<3>() = rotation_error(ref.X_WD.R, X_WF.R);
    ed = ref.V_WD - J6 * state.qd;
    const Vector6d edd = A - (J6 * qdd + Jdqd);  // ë = ẍ_d − ẍ
    Vector6d lhs;
    lhs.head<3>() = edd.head<3>() + options_.kv_position * ed.head<3>() + options_.kp_position * e.head<3>();
    lhs.tail<3>() =
        edd.tail<3>() + options_.kv_orientation * ed.tail<3>() + options_.kp_orientation * e.tail<3>();
    const Eigen::VectorXd left = T * lhs;
    const Eigen::VectorXd right = -T * J6 * ldlt.solve(tau_o);
    const double scale = 1.0 + out.xdd_c.norm() + right.norm();
    EXPECT_LT((left - right).norm() / scale, 1e-5)
        << "ë + K_v ė + K_p e " << left.transpose() << "\n−J H⁻¹ J_oᵀ F_o " << right.transpose();
    if (right.norm() > 0.05 * scale) ++felt;
  }
  EXPECT_LE(stopped, 3);
  EXPECT_GE(felt, 6) << "the avoidance forces must reach the task in most trials (the check can fail)";
}

TEST_P(DynamicArm, TorqueLimitsAreRespectedByScalingAndReported) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  std::mt19937 rng(14);
  int limited = 0, saturated = 0;
  for (double scale : {1.0, 0.3, 0.05}) {
    options_.torque_scale = scale;
    options_.avoidance = DynamicAvoidance::Impedance;
    DynamicController controller(model, options_);
    for (int trial = 0; trial < 30; ++trial) {
      RobotState state;
      state.q = test::random_configuration(model, rng, 0.8);
      state.qd = test::random_vector(n, rng, 1.5);
      PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
      ref.X_WD.p += test::random_vector(3, rng, 0.3);  // large errors: large task torques
      const auto pairs = random_pairs(model, state.q, 4, rng);
      const DynamicOutput& out = controller.update(state, ref, pairs);
      ASSERT_TRUE(out.tau.allFinite());
      // τ = b + α τ_avoid + s τ_task + β τ_null, clipped only where even that is over.
      const Eigen::VectorXd rebuilt = out.tau_bias + out.avoidance_scale * out.tau_avoid +
                                      out.task_scale * out.tau_task + out.null_scale * out.tau_null;
      bool bias_over = false, over = false;
      for (int i = 0; i < n; ++i) {
        const double lim = controller.torque_limits()[i];
        EXPECT_LE(std::abs(out.tau[i]), lim * (1 + 1e-12));
        bias_over |= std::abs(out.tau_bias[i]) > lim;
        over |= std::abs(rebuilt[i]) > lim * (1 + 1e-12);
      }
      EXPECT_EQ(over, out.status == DynamicStatus::Saturated) << "a clipped torque must be reported";
      if (out.status == DynamicStatus::Ok) {
        EXPECT_LT(test::rel_error(
                      out.tau, Eigen::VectorXd(out.tau_bias + out.tau_avoid + out.tau_task + out.tau_null)),
                  1e-12);
      } else if (out.status == DynamicStatus::Limited) {
        ++limited;
        EXPECT_LT(test::rel_error(out.tau, rebuilt), 1e-12);
        EXPECT_TRUE(out.avoidance_scale < 1.0 || out.task_scale < 1.0 || out.null_scale < 1.0);
      } else {
        ASSERT_EQ(out.status, DynamicStatus::Saturated);
        ++saturated;
        EXPECT_TRUE(bias_over) << "clipped although the bias fits";
        EXPECT_GT(out.saturated_joints, 0);
        for (int i = 0; i < n; ++i) {
          // Clipped joints sit at their limit, the others carry the scaled law.
          const double lim = controller.torque_limits()[i];
          if (std::abs(rebuilt[i]) > lim) {
            EXPECT_NEAR(std::abs(out.tau[i]), lim, 1e-12 * lim);
          } else {
            EXPECT_NEAR(out.tau[i], rebuilt[i], 1e-9 * (1.0 + lim));
          }
        }
      }
    }
  }
  EXPECT_GT(limited, 0) << "the test must exercise the scaling";
  if (model.name() != "planar4r") {
    EXPECT_GT(saturated, 0) << "the test must exercise the clipping";
  }
}

// Step 5 of reactive/dynamic_controller.hpp: with a_max set, the q̈ the controller expects of its
// command stays within a_max, and the velocity after one period within the velocity limit, on
// every joint, wherever the torque limits leave room (no joint saturated); the same large task
// errors without a_max do need more, so the limit is exercised. A null-space acceleration set with
// set_null_acceleration is kept within them too.
TEST_P(DynamicArm, JointAccelerationAndVelocityLimitsAreKept) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.torque_scale = 1e6;  // torque room everywhere: the joint limits alone shape q̈
  options_.avoidance = DynamicAvoidance::Impedance;
  DynamicController free_controller(model, options_);
  options_.max_acceleration = Eigen::VectorXd::LinSpaced(n, 5.0, 12.0);
  options_.velocity_scale = 0.8;
  DynamicController controller(model, options_);
  const Eigen::VectorXd vmax = 0.8 * model.velocity_limits();
  std::mt19937 rng(23);
  int beyond_without = 0;
  for (int trial = 0; trial < 40; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.8);
    state.qd = test::random_vector(n, rng, 0.6).cwiseMin(0.9 * vmax).cwiseMax(-0.9 * vmax);
    PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
    ref.X_WD.p += test::random_vector(3, rng, 0.3);
    const auto pairs = random_pairs(model, state.q, 3, rng);
    const Eigen::VectorXd extra = test::random_vector(n, rng, 20.0);
    free_controller.set_null_acceleration(extra);
    controller.set_null_acceleration(extra);
    const DynamicOutput& free_out = free_controller.update(state, ref, pairs);
    for (int i = 0; i < n; ++i)
      beyond_without += std::abs(free_out.qdd[i]) > options_.max_acceleration[i] * 1.01;
    const DynamicOutput& out = controller.update(state, ref, pairs);
    ASSERT_TRUE(out.tau.allFinite());
    ASSERT_EQ(out.saturated_joints, 0);
    expect_within_joint_limits(out, state, options_, vmax, trial);
  }
  EXPECT_GT(beyond_without, 10) << "without a_max the same ticks must need more";
}

// A null-space acceleration (set_null_acceleration: the episode's pull towards the plan) goes
// through the joint limits with the rest of the command: one that cancels what the avoidance
// asks of the self-motion leaves nothing to clip, although the avoidance's q̈ alone lies beyond
// a_max — kept apart and added after the limits, the avoidance's part would have been clipped
// and the task with it. At rest on the reference, so that the avoidance is all of q̈.
TEST_P(DynamicArm, ANullSpaceAccelerationIsLimitedWithTheRestOfTheCommand) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.torque_scale = 1e6;
  options_.null_space.posture = 0.0;
  options_.yield = false;
  std::mt19937 rng(43);
  RobotData data(model);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.7);
    state.qd = Eigen::VectorXd::Zero(n);
    forward_kinematics(model, data, state.q);
    PoseReference ref;
    ref.X_WD = frame_pose(model, data, options_.pose.frame);
    const auto pairs = random_pairs(model, state.q, 2, rng, 0.02, 0.05);
    DynamicControllerOptions o = options_;
    DynamicController probe(model, o);
    const Eigen::VectorXd avoid = probe.update(state, ref, pairs).qdd;  // the avoidance's, in null(J)
    const double largest = avoid.cwiseAbs().maxCoeff();
    if (largest < 1.0) continue;
    o.max_acceleration = Eigen::VectorXd::Constant(n, 0.5 * largest);
    DynamicController c(model, o);
    EXPECT_GT(c.update(state, ref, pairs).limited_joints, 0) << "alone, the avoidance is clipped";
    DynamicController d(model, o);
    d.set_null_acceleration(-avoid);
    const DynamicOutput& out = d.update(state, ref, pairs);
    EXPECT_EQ(out.limited_joints, 0) << "trial " << trial;
    EXPECT_LT(out.qdd.cwiseAbs().maxCoeff(), 1e-6 * largest) << "trial " << trial;
    ++checked;
  }
  EXPECT_GE(checked, 5);
}

// Step 5, saturation in the null space: where a self-motion is driven past a joint's velocity or
// acceleration bound, that joint is clipped and the joints with room take up the task, so the
// task's acceleration J q̈ stays what it is without that self-motion. On the reference (ė = 0,
// e = 0), where the task's own q̈ is small and fits; a large set_null_acceleration then pushes
// joints beyond their bounds. Clipping those joints alone moved the operational point (the
// generated planar 4R scene where an arm at its velocity limits left its path by 0.3 m and ran
// into a ball: tests/apps/property_test.cpp, planar 4R crossing the middle at 2–10 cm/s, seed 8).
TEST_P(DynamicArm, AJointBoundSlowsTheSelfMotionNotTheTask) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.torque_scale = 1e6;  // the joint limits alone shape q̈
  options_.avoidance = DynamicAvoidance::None;
  options_.yield = false;
  options_.max_acceleration = Eigen::VectorXd::Constant(n, 10.0);
  options_.velocity_scale = 0.8;
  const Eigen::VectorXd vmax = 0.8 * model.velocity_limits();
  RobotData data(model);
  Matrix6Xd J(6, n);
  std::mt19937 rng(47);
  int limited = 0;
  for (int trial = 0; trial < 80; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.7);
    state.qd = test::random_vector(n, rng, 0.3);
    forward_kinematics(model, data, state.q);
    PoseReference ref;
    ref.X_WD = frame_pose(model, data, options_.pose.frame);
    frame_jacobian(model, data, options_.pose.frame, J);
    ref.V_WD = J * state.qd;
    DynamicController plain(model, options_), pushed(model, options_);
    const Eigen::VectorXd a_plain = plain.update(state, ref).qdd;
    if (plain.output().limited_joints > 0) continue;  // the task's own q̈ must fit
    pushed.set_null_acceleration(test::random_vector(n, rng, 200.0));
    const DynamicOutput& out = pushed.update(state, ref);
    ASSERT_TRUE(out.qdd.allFinite());
    if (out.limited_joints == 0) continue;
    ++limited;
    const Eigen::MatrixXd& Jt = pushed.pose_task().jacobian();
    const Eigen::VectorXd task_plain = Jt * a_plain, task_pushed = Jt * out.qdd;
    EXPECT_LE((task_pushed - task_plain).norm(), 1e-8 * (1.0 + task_plain.norm())) << "trial " << trial;
    expect_within_joint_limits(out, state, options_, vmax, trial);
  }
  EXPECT_GE(limited, 20) << "the pushed self-motion must meet the bounds";
}

// Step 5 with little torque: where the acceleration the joint bounds leave needs more torque
// than the drives have, the acceleration torque H q̈ is scaled (τ = b + γ H q̈), so q̈ keeps
// within a_max and the velocity limit. Clipping τ instead moved a light distal joint's
// q̈ = H⁻¹(τ − b) to hundreds of rad/s² (planar 4R crossing near the tip, seed 16, of the
// property suite). Only the bias alone beyond a limit may saturate.
TEST_P(DynamicArm, TheTorqueLimitsScaleTheJointBoundedAcceleration) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.torque_scale = 0.15;
  options_.max_acceleration = Eigen::VectorXd::Constant(n, 10.0);
  options_.velocity_scale = 0.8;
  const Eigen::VectorXd vmax = 0.8 * model.velocity_limits();
  std::mt19937 rng(53);
  int scaled = 0;
  for (int trial = 0; trial < 200; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.8);
    state.qd = test::random_vector(n, rng, 1.0).cwiseMin(0.95 * vmax).cwiseMax(-0.95 * vmax);
    PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
    ref.X_WD.p += test::random_vector(3, rng, 0.3);
    const auto pairs = random_pairs(model, state.q, 3, rng);
    DynamicController c(model, options_);
    c.set_null_acceleration(test::random_vector(n, rng, 50.0));
    const DynamicOutput& out = c.update(state, ref, pairs);
    ASSERT_TRUE(out.tau.allFinite());
    if (out.saturated_joints > 0 || out.limited_joints == 0) continue;
    bool at_torque_limit = false;
    for (int i = 0; i < n; ++i) at_torque_limit |= std::abs(out.tau[i]) > c.torque_limits()[i] * (1 - 1e-9);
    scaled += at_torque_limit;
    for (int i = 0; i < n; ++i)
      EXPECT_LE(std::abs(out.tau[i]), c.torque_limits()[i] * (1 + 1e-9)) << "joint " << i;
    expect_within_joint_limits(out, state, options_, vmax, trial);
  }
  EXPECT_GE(scaled, 10) << "the torque limits must bind on joint-bounded ticks";
}

// The protective stop looks one period and half a stop ahead (t_stop = ‖q̇‖∞ / max_deceleration):
// a critical point approaching its obstacle head-on latches the stop while it is still farther
// than one period's travel from the safety distance, and not while the whole look-ahead is clear.
TEST_P(DynamicArm, TheProtectiveStopLooksHalfAStopAhead) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.safety_distance = 0.01;
  options_.yield = false;
  RobotData data(model);
  std::mt19937 rng(31);
  Matrix6Xd J(6, n);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.8);
    state.qd = test::random_vector(n, rng, 0.5);
    forward_kinematics(model, data, state.q);
    const int body = model.num_bodies() - 1;
    const Eigen::Vector3d p = data.X_WB[body].p;
    point_jacobian(model, data, body, p, J);
    const Eigen::Vector3d v = J.topRows<3>() * state.qd;  // the point's velocity
    if (v.norm() < 0.1) continue;
    const double dt = options_.dt;
    const double half_stop = 0.5 * state.qd.cwiseAbs().maxCoeff() / options_.max_deceleration;
    const PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
    for (bool inside : {true, false}) {
      ProximityPair pr;
      pr.body = body;
      pr.p_robot = p;
      pr.normal = -v.normalized();  // the point heads straight for the obstacle
      // Inside: beyond one period's travel, within half a stop's; outside: beyond both.
      pr.distance =
          options_.safety_distance + v.norm() * (inside ? dt + 0.5 * half_stop : 1.5 * (dt + half_stop));
      pr.p_obstacle = p - pr.distance * pr.normal;
      DynamicController c(model, options_);
      const DynamicOutput& out = c.update(state, ref, std::vector<ProximityPair>{pr});
      EXPECT_EQ(out.status == DynamicStatus::ProtectiveStop, inside) << "trial " << trial;
      EXPECT_TRUE(out.tau.allFinite());
    }
    ++checked;
  }
  EXPECT_GE(checked, 10);
}

// The evasive stop at the torque level: latched by a critical point that a ball approaches, the
// stop keeps avoiding — the point keeps clear of the ball, within the torque, velocity and
// acceleration limits, status still ProtectiveStop — and brakes to rest once the ball stands
// still. With options.evade false it only brakes, and the ball runs into the arm. Closed loop on
// the model (q̈ = H⁻¹(τ − b), the controller's own expectation, integrated).
TEST_P(DynamicArm, AStopLatchedByAnApproachingObstacleEvadesItThenComesToRest) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.safety_distance = 0.02;
  options_.max_acceleration = Eigen::VectorXd::Constant(n, 20.0);
  RobotData data(model);
  Matrix6Xd J(6, n);
  const Eigen::VectorXd& vmax = model.velocity_limits();
  const int body = model.num_bodies() / 2;
  for (bool evade : {true, false}) {
    SCOPED_TRACE(evade ? "evade" : "brake only");
    options_.evade = evade;
    DynamicController c(model, options_);
    std::mt19937 rng(41);
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.5);
    state.qd = Eigen::VectorXd::Zero(n);
    forward_kinematics(model, data, state.q);
    point_jacobian(model, data, body, data.X_WB[body].p, J);
    // The ball comes along a direction the point can move in, 15 mm from it (inside d_s).
    const Eigen::Vector3d towards = (J.topRows<3>() * test::random_vector(n, rng, 1.0)).normalized();
    const double radius = 0.05, speed = 0.1;
    Eigen::Vector3d centre = data.X_WB[body].p - (radius + 0.015) * towards;
    PoseReference ref;
    ref.X_WD = frame_pose(model, data, options_.pose.frame);
    auto pair_now = [&](bool moving) {
      forward_kinematics(model, data, state.q);
      ProximityPair pr;
      pr.body = body;
      pr.obstacle = 0;
      pr.p_robot = data.X_WB[body].p;
      pr.normal = (pr.p_robot - centre).normalized();
      pr.distance = (pr.p_robot - centre).norm() - radius;
      pr.p_obstacle = centre + radius * pr.normal;
      if (moving) pr.v_obstacle = speed * towards;
      return std::vector<ProximityPair>{pr};
    };
    const double dt = options_.dt;
    double closest = INFINITY;
    auto tick = [&](bool moving) {
      const std::vector<ProximityPair> pairs = pair_now(moving);
      closest = std::min(closest, pairs[0].distance);
      const DynamicOutput& out = c.update(state, ref, pairs);
      EXPECT_EQ(out.status, DynamicStatus::ProtectiveStop);
      EXPECT_TRUE(out.tau.allFinite());
      for (int i = 0; i < n; ++i) {
        EXPECT_LE(std::abs(out.tau[i]), c.torque_limits()[i] * (1 + 1e-9)) << "joint " << i;
        EXPECT_LE(std::abs(out.qdd[i]), options_.max_acceleration[i] * (1 + 1e-9)) << "joint " << i;
      }
      state.qd += dt * out.qdd;
      state.q += dt * state.qd;
      for (int i = 0; i < n; ++i) EXPECT_LE(std::abs(state.qd[i]), vmax[i] * (1 + 1e-6)) << "joint " << i;
      if (moving) centre += dt * speed * towards;
      return out.tau_avoid.squaredNorm() > 0.0;  // an evasive tick (braking sends no avoidance)
    };
    int evasive = 0;
    for (int k = 0; k < 1500; ++k) evasive += tick(true);  // 1.5 s: the ball travels 15 cm
    if (evade) {
      EXPECT_GT(closest, 0.0) << "the point keeps clear of the ball";
      EXPECT_GT(evasive, 100);
    } else {
      EXPECT_LT(closest, -0.04) << "braked to rest, the arm is run into";
      EXPECT_EQ(evasive, 0);
    }
    // The ball stands still: the stop brakes to rest and holds there.
    for (int k = 0; k < 3000; ++k) EXPECT_FALSE(tick(false)) << "tick " << k;
    EXPECT_LT(state.qd.cwiseAbs().maxCoeff(), 1e-3);
  }
}

// The evasive stop gives way to the obstacle that approaches, not into one that does not: where
// the evasive command would bring a critical point within the safety distance of a still
// obstacle (a floor under a link the impedance forces push down), the stop brakes instead, and
// keeps braking (no evasion) until reset(). On a generated Panda crossing problem the evasion ran
// link 7 into the floor at 0.45 m/s.
TEST_P(DynamicArm, AnEvasionThatWouldRunIntoAStillObstacleBrakesInstead) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  options_.safety_distance = 0.02;
  RobotData data(model);
  Matrix6Xd J(6, n);
  std::mt19937 rng(59);
  int checked = 0;
  for (int trial = 0; trial < 20; ++trial) {
    RobotState state;
    state.q = test::random_configuration(model, rng, 0.6);
    state.qd = test::random_vector(n, rng, 0.5);
    forward_kinematics(model, data, state.q);
    const PoseReference ref = reference_near(model, state.q, options_.pose.frame, rng);
    // The ball, at a middle body, 5 mm away and approaching at 0.1 m/s: it latches the stop.
    const int mid = model.num_bodies() / 2, tip = model.num_bodies() - 1;
    ProximityPair ball;
    ball.body = mid;
    ball.obstacle = 0;
    ball.p_robot = data.X_WB[mid].p;
    ball.normal = test::random_vector(3, rng, 1.0).normalized();
    ball.distance = 0.005;
    ball.p_obstacle = ball.p_robot - ball.distance * ball.normal;
    ball.v_obstacle = 0.1 * ball.normal;
    // A still obstacle straight ahead of the last body's point, within the look-ahead.
    point_jacobian(model, data, tip, data.X_WB[tip].p, J);
    const Eigen::Vector3d v = J.topRows<3>() * state.qd;
    if (v.norm() < 0.1) continue;
    ProximityPair wall;
    wall.body = tip;
    wall.obstacle = 1;
    wall.p_robot = data.X_WB[tip].p;
    wall.normal = -v.normalized();
    wall.distance = options_.safety_distance +
                    0.2 * v.norm() * (0.5 * state.qd.cwiseAbs().maxCoeff() / options_.max_deceleration);
    wall.p_obstacle = wall.p_robot - wall.distance * wall.normal;
    const std::vector<ProximityPair> ball_only{ball}, both{ball, wall};
    DynamicController alone(model, options_), walled(model, options_);
    ASSERT_EQ(alone.update(state, ref, ball_only).status, DynamicStatus::ProtectiveStop);
    ASSERT_EQ(walled.update(state, ref, ball_only).status, DynamicStatus::ProtectiveStop);
    const DynamicOutput& evading = alone.update(state, ref, ball_only);
    if (!(evading.tau_avoid.squaredNorm() > 0.0)) continue;  // the ball alone is evaded
    const DynamicOutput& out = walled.update(state, ref, both);
    EXPECT_EQ(out.status, DynamicStatus::ProtectiveStop);
    EXPECT_EQ(out.tau_avoid.squaredNorm(), 0.0) << "trial " << trial << ": braking, not evading";
    EXPECT_EQ(walled.update(state, ref, ball_only).tau_avoid.squaredNorm(), 0.0)
        << "trial " << trial << ": it keeps braking";
    walled.reset();
    walled.update(state, ref, ball_only);
    EXPECT_GT(walled.update(state, ref, ball_only).tau_avoid.squaredNorm(), 0.0) << "reset: it evades again";
    ++checked;
  }
  EXPECT_GE(checked, 8);
}

TEST_P(DynamicArm, MalformedInputIsRejectedWithAStatus) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  DynamicController controller(model, options_);
  std::mt19937 rng(15);
  RobotState good;
  good.q = test::random_configuration(model, rng, 0.5);
  good.qd = test::random_vector(n, rng, 0.2);
  const PoseReference ref = reference_near(model, good.q, options_.pose.frame, rng);
  ASSERT_NE(controller.update(good, ref).status, DynamicStatus::InvalidInput);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  auto expect_rejected = [&](const RobotState& s, const PoseReference& r, const Vector6d& A,
                             std::span<const ProximityPair> pairs, const char* what) {
    const DynamicOutput& out = controller.update(s, r, A, pairs);
    EXPECT_EQ(out.status, DynamicStatus::InvalidInput) << what;
    EXPECT_TRUE(out.tau.allFinite()) << what;
    for (int i = 0; i < n; ++i) EXPECT_LE(std::abs(out.tau[i]), controller.torque_limits()[i]) << what;
  };
  const Vector6d A0 = Vector6d::Zero();
  RobotState s = good;
  s.q[0] = nan;
  expect_rejected(s, ref, A0, {}, "NaN in q");
  s = good;
  s.qd[n - 1] = inf;
  expect_rejected(s, ref, A0, {}, "inf in qd");
  s = good;
  s.qd.resize(n - 1);
  expect_rejected(s, ref, A0, {}, "qd of the wrong size");
  s = good;
  s.q.resize(0);
  expect_rejected(s, ref, A0, {}, "empty q");
  PoseReference r = ref;
  r.X_WD.p.x() = nan;
  expect_rejected(good, r, A0, {}, "NaN in the reference position");
  r = ref;
  r.V_WD[4] = inf;
  expect_rejected(good, r, A0, {}, "inf in the reference velocity");
  Vector6d A = A0;
  A[2] = nan;
  expect_rejected(good, ref, A, {}, "NaN in the reference acceleration");
  auto pairs = random_pairs(model, good.q, 3, rng);
  pairs[1].distance = nan;
  expect_rejected(good, ref, A0, pairs, "NaN distance");
  pairs = random_pairs(model, good.q, 3, rng);
  pairs[2].normal *= 2.0;
  expect_rejected(good, ref, A0, pairs, "normal not unit");
  pairs = random_pairs(model, good.q, 3, rng);
  pairs[0].body = model.num_bodies();
  expect_rejected(good, ref, A0, pairs, "body out of range");
  // Good input afterwards is served again.
  EXPECT_NE(controller.update(good, ref).status, DynamicStatus::InvalidInput);
}

TEST_P(DynamicArm, NoHeapAllocationInsideATick) {
  const RobotModel& model = *model_;
  const int n = model.dof();
  std::mt19937 rng(16);
  for (DynamicAvoidance avoidance :
       {DynamicAvoidance::None, DynamicAvoidance::VirtualForce, DynamicAvoidance::Impedance}) {
    DynamicControllerOptions o = options_;
    o.avoidance = avoidance;
    o.null_space.manipulability = 1.0;
    o.null_space.joint_limits = 1.0;
    o.null_space.gravity_torque = 1.0;
    o.null_space.posture = 1.0;
    o.safety_distance = 0.01;
    o.torque_scale = 0.5;
    o.max_acceleration = Eigen::VectorXd::Constant(n, 5.0);  // the joint limits' path (restore_rows)
    DynamicController controller(model, o);
    std::vector<RobotState> states;
    std::vector<PoseReference> refs;
    std::vector<std::vector<ProximityPair>> pairs;
    for (int k = 0; k < 20; ++k) {
      RobotState s;
      s.q = test::random_configuration(model, rng, 0.8);
      s.qd = test::random_vector(n, rng, 1.0);
      if (k == 7) s.q[0] = std::numeric_limits<double>::quiet_NaN();  // the InvalidInput path
      states.push_back(s);
      refs.push_back(reference_near(model, test::random_configuration(model, rng, 0.8), o.pose.frame, rng));
      pairs.push_back(random_pairs(model, test::random_configuration(model, rng, 0.8), 20, rng, 0.0, 0.2));
      for (std::size_t i = 0; i < pairs.back().size(); i += 2)
        pairs.back()[i].v_obstacle = 0.05 * pairs.back()[i].normal;
    }
    const Vector6d A = Vector6d::Constant(0.1);
    controller.update(states[0], refs[0], A, pairs[0]);  // warm-up outside the count
    const long before = test::allocation_count();
    int stops = 0, evasive = 0, limited = 0;
    for (int k = 0; k < 20; ++k) {
      const DynamicOutput& out = controller.update(states[k], refs[k], A, pairs[k]);
      stops += out.status == DynamicStatus::ProtectiveStop;
      limited += out.limited_joints > 0;
      evasive += out.status == DynamicStatus::ProtectiveStop && out.tau_avoid.squaredNorm() > 0.0;
      if (k % 5 == 4) controller.reset();
    }
    const long after = test::allocation_count();
    EXPECT_EQ(after - before, 0) << to_string(avoidance);
    EXPECT_GT(stops, 0) << "the braking path must be exercised too";
    EXPECT_GT(limited, 0) << "and the joint limits";
    if (avoidance != DynamicAvoidance::None) {
      EXPECT_GT(evasive, 0) << "and the evasive stop";
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Arms, DynamicArm, ::testing::ValuesIn(arms()), arm_name);

TEST(VirtualForces, MagnitudeIsZeroBeyondTheInfluenceDistanceMonotoneAndSmooth) {
  ActivationParams a;
  a.influence_distance = 0.15;
  a.unity_gain_distance = 0.08;
  VirtualForceParams p;
  p.nominal_force = 30.0;
  p.max_force = 300.0;
  auto f = [&](double d) { return virtual_force_magnitude(d, a, p); };
  EXPECT_EQ(f(0.15), 0.0);
  EXPECT_EQ(f(0.5), 0.0);
  EXPECT_NEAR(f(0.08), 30.0, 1e-12);
  EXPECT_EQ(f(0.0), 300.0);
  EXPECT_EQ(f(-0.01), 300.0);
  EXPECT_EQ(f(1e-4), 300.0) << "capped";
  // In the transition zone it is the kinematic level's activation times f_nom.
  for (double d : {0.09, 0.11, 0.13, 0.149}) EXPECT_NEAR(f(d), 30.0 * activation(d, a), 1e-12);
  // Inside d_m it grows: f_nom (1 + (d_m/d − 1)²).
  EXPECT_NEAR(f(0.04), 30.0 * 2.0, 1e-9);
  double prev = f(0.2);
  for (double d = 0.2; d > 0.0; d -= 5e-4) {
    EXPECT_GE(f(d), prev - 1e-12) << "not monotone at d = " << d;
    prev = f(d);
  }
  // C¹ at the knots d_m and d_o: the slopes on both sides agree (both vanish).
  auto slope = [&](double d) { return (f(d + 1e-8) - f(d - 1e-8)) / 2e-8; };
  for (double knot : {0.08, 0.15}) {
    EXPECT_NEAR(slope(knot - 1e-6), 0.0, 0.1) << "left of " << knot;
    EXPECT_NEAR(slope(knot + 1e-6), 0.0, 0.1) << "right of " << knot;
  }
  EXPECT_LT(slope(0.05), -100.0) << "it must push harder as the distance shrinks";
}

// An obstacle with an activation of its own (DynamicControllerOptions::obstacle_activation: the
// hybrid strategy's known static obstacles, d_o = the plan's clearance): its pair's force and
// torque ramp from 0 at that d_o, continuously, where the default shaping would already push with
// nearly f_nom; another obstacle at the same distance keeps the default shaping.
TEST(VirtualForces, AnObstacleOfItsOwnActivationRampsFromZeroThere) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  DynamicControllerOptions o;
  o.pose.frame = test::tip_frame_of(model);
  o.safety_distance = 0.0;
  o.avoidance = DynamicAvoidance::VirtualForce;
  ActivationParams planned = o.activation;
  planned.influence_distance = 0.03;  // the plan's clearance
  planned.unity_gain_distance = 0.02;
  o.obstacle_activation = {planned, o.activation};  // obstacle 0 known and static, 1 not
  DynamicController controller(model, o);
  std::mt19937 rng(23);
  RobotState state;
  state.q = test::random_configuration(model, rng, 0.5);
  state.qd = Eigen::VectorXd::Zero(model.dof());
  auto pair = random_pairs(model, state.q, 1, rng);
  PoseReference ref;
  RobotData data(model);
  forward_kinematics(model, data, state.q);
  ref.X_WD = frame_pose(model, data, o.pose.frame);
  auto force_at = [&](double d, int obstacle) {
    ProximityPair p = pair[0];
    p.obstacle = obstacle;
    p.distance = d;
    p.p_obstacle = p.p_robot - d * p.normal;
    const std::vector<ProximityPair> pairs{p};
    controller.update(state, ref, pairs);
    return controller.forces().force(0);
  };
  EXPECT_EQ(force_at(0.0301, 0), 0.0) << "beyond its own d_o";
  EXPECT_GT(force_at(0.0301, 1), 0.9 * o.virtual_force.nominal_force) << "the default shaping pushes there";
  double previous = 0.0, worst_jump = 0.0;
  for (double d = 0.031; d > 0.021; d -= 1e-5) {
    const double f = force_at(d, 0);
    worst_jump = std::max(worst_jump, std::abs(f - previous));
    previous = f;
  }
  EXPECT_LT(worst_jump, 0.05) << "N per 10 µm: continuous";
  EXPECT_NEAR(force_at(0.02, 0), o.virtual_force.nominal_force, 1e-9) << "f_nom at its own d_m";
}

// The same set at run time (the replan strategy, once a new plan clears a perceived obstacle):
// set_obstacle_activation gives obstacle 3 its own shaping; the obstacles the table grows over
// (0 to 2) keep the default.
TEST(VirtualForces, AnActivationSetAtRunTimeAppliesToThatObstacleOnly) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  DynamicControllerOptions o;
  o.pose.frame = test::tip_frame_of(model);
  o.safety_distance = 0.0;
  o.avoidance = DynamicAvoidance::VirtualForce;
  DynamicController controller(model, o);
  ActivationParams planned = o.activation;
  planned.influence_distance = 0.03;
  planned.unity_gain_distance = 0.02;
  std::mt19937 rng(29);
  RobotState state;
  state.q = test::random_configuration(model, rng, 0.5);
  state.qd = Eigen::VectorXd::Zero(model.dof());
  const auto pair = random_pairs(model, state.q, 1, rng);
  PoseReference ref;
  RobotData data(model);
  forward_kinematics(model, data, state.q);
  ref.X_WD = frame_pose(model, data, o.pose.frame);
  auto force_at = [&](double d, int obstacle) {
    ProximityPair p = pair[0];
    p.obstacle = obstacle;
    p.distance = d;
    p.p_obstacle = p.p_robot - d * p.normal;
    const std::vector<ProximityPair> pairs{p};
    controller.update(state, ref, pairs);
    return controller.forces().force(0);
  };
  const double before = force_at(0.0301, 3);
  EXPECT_GT(before, 0.9 * o.virtual_force.nominal_force) << "the default shaping pushes there";
  controller.set_obstacle_activation(3, planned);
  EXPECT_EQ(force_at(0.0301, 3), 0.0) << "beyond its own d_o";
  EXPECT_NEAR(force_at(0.02, 3), o.virtual_force.nominal_force, 1e-9) << "f_nom at its own d_m";
  for (int other : {0, 1, 2, 4}) EXPECT_EQ(force_at(0.0301, other), before) << other;
}

TEST(VirtualForces, ImpedanceGivesTheApparentMassTimesTheDesiredAcceleration) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/lwr4.urdf"));
  const int n = model.dof();
  RobotData data(model);
  std::mt19937 rng(21);
  ActivationParams a;
  ImpedanceParams ip;
  ObstacleTasks points(model, 8);
  CriticalPointForces forces(n, 8);
  for (int trial = 0; trial < 10; ++trial) {
    const Eigen::VectorXd q = test::random_configuration(model, rng, 0.8);
    const Eigen::VectorXd qd = test::random_vector(n, rng, 0.5);
    const auto pairs = random_pairs(model, q, 5, rng, 0.02, 0.2);
    forward_kinematics(model, data, q);
    points.update(model, data, pairs, a);
    const Eigen::MatrixXd H = mass_matrix(model, data, q);
    Eigen::LLT<Eigen::MatrixXd> llt(H);
    forces.impedance(points, qd, llt, ip);
    Eigen::VectorXd tau = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < points.size(); ++i) {
      const Eigen::RowVectorXd Jd = points.normal_jacobian(i);
      const double rate = Jd.dot(qd);
      EXPECT_NEAR(forces.distance_rate(i), rate, 1e-12);
      const double acc = impedance_acceleration(points.point(i).distance, rate, a, ip);
      const double mass = 1.0 / (Jd * H.inverse() * Jd.transpose())(0, 0);
      EXPECT_NEAR(forces.force(i), mass * acc, 1e-9 * (1.0 + mass * acc));
      EXPECT_GE(forces.force(i), 0.0);
      // Alone, the force gives the point exactly the desired acceleration along n.
      if (forces.force(i) > 0.0) {
        const double achieved = (Jd * H.inverse() * Jd.transpose() * forces.force(i))(0, 0);
        EXPECT_NEAR(achieved, acc, 1e-9 * (1.0 + acc));
      }
      tau += forces.force(i) * Jd.transpose();
    }
    EXPECT_LT((tau - forces.torque()).norm(), 1e-9 * (1.0 + tau.norm()));
  }
  EXPECT_EQ(impedance_acceleration(0.2, -1.0, a, ip), 0.0) << "no force beyond d_o";
  EXPECT_EQ(impedance_acceleration(0.1, 5.0, a, ip), 0.0) << "never pulls towards the obstacle";
}

}  // namespace
}  // namespace nullspace::reactive
