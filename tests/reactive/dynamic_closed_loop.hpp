// The dynamic-level controller in closed loop with the Bullet simulation (torque mode): the
// controller sees the simulated state and the exact sensor's proximity pairs, the simulation
// applies its torques. Errors and clearances are measured independently of the controller: the
// pose error from the TRUE model's kinematics at the simulated state, the clearance from the
// simulation's ground truth.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/dynamic_controller.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace::test {

/// A reference with its acceleration feed-forward.
struct DynamicReference {
  reactive::PoseReference pose;
  Vector6d A_WD = Vector6d::Zero();
};

/// A straight minimum-jerk motion of the operational point from p0 to p1 in T seconds keeping the
/// orientation R: s(τ) = 10τ³ − 15τ⁴ + 6τ⁵, τ = t/T, with velocity and acceleration.
inline DynamicReference min_jerk_line(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                      const Eigen::Matrix3d& R, double T, double t) {
  const double tau = std::clamp(t / T, 0.0, 1.0);
  const double s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  const double ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
  const double dds = 60.0 * tau - 180.0 * tau * tau + 120.0 * tau * tau * tau;
  DynamicReference r;
  r.pose.X_WD.R = R;
  r.pose.X_WD.p = p0 + s * (p1 - p0);
  if (t < T) {
    r.pose.V_WD.head<3>() = (ds / T) * (p1 - p0);
    r.A_WD.head<3>() = (dds / (T * T)) * (p1 - p0);
  }
  return r;
}

/// A sphere obstacle, optionally moving along waypoints.
inline Obstacle sphere_obstacle(const Eigen::Vector3d& center, double radius,
                                const std::vector<MotionWaypoint>& motion = {}) {
  Obstacle o;
  o.name = "ball";
  o.shape = ObstacleShape::Sphere;
  o.radius = radius;
  o.X_WO.p = center;
  o.motion = motion;
  return o;
}

/// Records of one closed-loop run.
struct DynamicRun {
  std::vector<double> t, position_error, orientation_error, clearance, manipulability, max_torque_ratio,
      speed;
  std::vector<reactive::DynamicStatus> status;
  Eigen::VectorXd q_final, qd_final;
  Eigen::Vector3d p_final = Eigen::Vector3d::Zero();
  bool contact = false;

  double max_of(const std::vector<double>& v, size_t from = 0) const {
    double m = 0.0;
    for (size_t i = from; i < v.size(); ++i) m = std::max(m, v[i]);
    return m;
  }
  double min_clearance() const { return *std::min_element(clearance.begin(), clearance.end()); }
  int count(reactive::DynamicStatus s) const {
    return static_cast<int>(std::count(status.begin(), status.end(), s));
  }
  /// First index with t ≥ time.
  size_t index_at(double time) const {
    return static_cast<size_t>(std::lower_bound(t.begin(), t.end(), time - 1e-9) - t.begin());
  }
};

/// Runs the controller in the simulation for T seconds from the simulation's current state.
/// `truth` is the robot's true model (the simulation's); the position error is over the
/// controlled world axes (the tests use R_WT = I), the orientation error is the angle of R_d Rᵀ.
/// With `sense`, the exact sensor's pairs go to the controller. `each` (optional) is called after
/// every tick with the step index and the controller output, before the step.
inline DynamicRun run_dynamic(Simulation& sim, const RobotModel& truth,
                              reactive::DynamicController& controller, double T,
                              const std::function<DynamicReference(double)>& reference, bool sense,
                              const std::function<void(int, const reactive::DynamicOutput&)>& each = {}) {
  RobotData data(truth);
  Matrix6Xd J(6, truth.dof());
  std::vector<ProximityPair> pairs;
  pairs.reserve(64);
  const double dt = sim.options().dt;
  const int steps = static_cast<int>(std::lround(T / dt));
  const auto& axes = controller.options().pose.axes;
  const int frame = controller.pose_task().frame();
  const Eigen::Vector3d p_F = controller.options().pose.p_F;
  DynamicRun run;
  for (int k = 0; k <= steps; ++k) {
    const RobotState state = sim.state();
    pairs.clear();
    if (sense) sim.sense(pairs);
    const DynamicReference ref = reference(state.t);
    const reactive::DynamicOutput& out = controller.update(state, ref.pose, ref.A_WD, pairs);
    forward_kinematics(truth, data, state.q);
    const Transform X_WF = frame_pose(truth, data, frame);
    const Eigen::Vector3d e = ref.pose.X_WD.p - X_WF * p_F;
    double e2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      if (axes[a]) e2 += e[a] * e[a];
    }
    run.t.push_back(state.t);
    run.position_error.push_back(std::sqrt(e2));
    run.orientation_error.push_back(Eigen::AngleAxisd(ref.pose.X_WD.R * X_WF.R.transpose()).angle());
    run.clearance.push_back(sim.ground_truth().min_distance);
    run.contact = run.contact || !sim.ground_truth().contacts.empty();
    frame_jacobian(truth, data, frame, J, p_F);
    Eigen::MatrixXd Js(0, truth.dof());
    for (int a = 0; a < 6; ++a) {
      if (!axes[a]) continue;
      Js.conservativeResize(Js.rows() + 1, Eigen::NoChange);
      Js.row(Js.rows() - 1) = J.row(a);
    }
    run.manipulability.push_back(std::sqrt(std::max(0.0, (Js * Js.transpose()).determinant())));
    double ratio = 0.0;
    for (int i = 0; i < truth.dof(); ++i) {
      const double lim = truth.effort_limits()[i];
      if (std::isfinite(lim)) ratio = std::max(ratio, std::abs(out.tau[i]) / lim);
    }
    run.max_torque_ratio.push_back(ratio);
    run.status.push_back(out.status);
    run.speed.push_back(state.qd.norm());
    if (each) each(k, out);
    if (k == steps) break;
    sim.set_command(out.tau);
    sim.step();
  }
  run.q_final = sim.state().q;
  run.qd_final = sim.state().qd;
  forward_kinematics(truth, data, run.q_final);
  run.p_final = frame_pose(truth, data, frame) * p_F;
  return run;
}

}  // namespace nullspace::test
