// Closed-loop integration of the kinematic controller without a simulator: q ← q + dt q̇, with
// the measured velocity equal to the command (an ideal velocity-controlled robot), and the
// geometry of point or sphere obstacles against the links of a planar chain computed here.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <vector>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"

namespace nullspace::test {

/// A minimum-jerk blend s(τ) ∈ [0, 1] for τ ∈ [0, 1] and its derivative ds/dτ.
inline void min_jerk(double tau, double& s, double& ds) {
  tau = std::clamp(tau, 0.0, 1.0);
  s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau);
}

/// A straight, minimum-jerk motion of the operational point from p0 to p1 in T seconds,
/// keeping the orientation R.
inline reactive::PoseReference straight_line(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                                             const Eigen::Matrix3d& R, double T, double t) {
  double s = 0.0, ds = 0.0;
  min_jerk(t / T, s, ds);
  reactive::PoseReference ref;
  ref.X_WD.R = R;
  ref.X_WD.p = p0 + s * (p1 - p0);
  ref.V_WD.setZero();
  if (t < T) ref.V_WD.head<3>() = (ds / T) * (p1 - p0);
  return ref;
}

/// A sphere obstacle (a point obstacle for radius 0).
struct SphereObstacle {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  double radius = 0.0;
};

/// Proximity pairs of sphere obstacles against the links of a serial chain modelled as capsules
/// from each body's origin to the next body's origin (the last one to the tip frame), all of
/// radius link_radius: the closest point of each segment to each sphere.
inline void link_proximity(const RobotModel& model, const RobotData& data, int tip_frame, double link_radius,
                           const std::vector<SphereObstacle>& obstacles, std::vector<ProximityPair>& out) {
  out.clear();
  const int nb = model.num_bodies();
  for (int b = 1; b < nb; ++b) {
    const Eigen::Vector3d a = data.X_WB[b].p;
    const Eigen::Vector3d e = b + 1 < nb ? data.X_WB[b + 1].p : frame_pose(model, data, tip_frame).p;
    for (size_t k = 0; k < obstacles.size(); ++k) {
      const Eigen::Vector3d& c = obstacles[k].center;
      const Eigen::Vector3d ab = e - a;
      const double t = std::clamp((c - a).dot(ab) / std::max(1e-12, ab.squaredNorm()), 0.0, 1.0);
      const Eigen::Vector3d p_axis = a + t * ab;
      Eigen::Vector3d nrm = p_axis - c;
      const double dc = nrm.norm();
      nrm = dc > 1e-12 ? Eigen::Vector3d(nrm / dc) : Eigen::Vector3d::UnitZ();
      ProximityPair pr;
      pr.body = b;
      pr.obstacle = static_cast<int>(k);
      pr.normal = nrm;
      pr.p_robot = p_axis - link_radius * nrm;
      pr.p_obstacle = c + obstacles[k].radius * nrm;
      pr.distance = dc - link_radius - obstacles[k].radius;
      out.push_back(pr);
    }
  }
}

/// Records of one closed-loop run.
struct Run {
  std::vector<double> t, position_error, min_distance, avoidance_error, manipulability;
  std::vector<reactive::ControlStatus> status;
  Eigen::VectorXd q_final;
  Eigen::Vector3d p_final = Eigen::Vector3d::Zero();
  double max_position_error() const {
    return *std::max_element(position_error.begin(), position_error.end());
  }
  double min_clearance() const { return *std::min_element(min_distance.begin(), min_distance.end()); }
  int protective_stops() const {
    return static_cast<int>(
        std::count(status.begin(), status.end(), reactive::ControlStatus::ProtectiveStop));
  }
};

/// Integrates the controller for T seconds from q0. reference(t) gives the pose reference;
/// pairs(q, data) fills the proximity pairs (may leave them empty); the position error is the
/// norm of the controlled task-frame position components.
inline Run simulate(const RobotModel& model, reactive::KinematicController& controller,
                    const Eigen::VectorXd& q0, double T,
                    const std::function<reactive::PoseReference(double)>& reference,
                    const std::function<void(const RobotData&, std::vector<ProximityPair>&)>& pairs = {}) {
  RobotData data(model);
  RobotState state;
  state.q = q0;
  state.qd = Eigen::VectorXd::Zero(model.dof());
  const double dt = controller.options().dt;
  const int steps = static_cast<int>(std::lround(T / dt));
  std::vector<ProximityPair> prs;
  Run run;
  const auto& axes = controller.options().pose.axes;
  for (int k = 0; k <= steps; ++k) {
    state.t = k * dt;
    forward_kinematics(model, data, state.q);
    prs.clear();
    if (pairs) pairs(data, prs);
    const reactive::PoseReference ref = reference(state.t);
    const reactive::ControlOutput& out = controller.update(state, ref, prs);
    const Eigen::Vector3d e_T = ref.R_WT.transpose() * controller.pose_task().error_world().head<3>();
    double e2 = 0.0;
    for (int a = 0; a < 3; ++a) {
      if (axes[a]) e2 += e_T[a] * e_T[a];
    }
    run.t.push_back(state.t);
    run.position_error.push_back(std::sqrt(e2));
    double dmin = INFINITY;
    for (const auto& pr : prs) dmin = std::min(dmin, pr.distance);
    run.min_distance.push_back(dmin);
    run.avoidance_error.push_back(out.avoidance_velocity_error);
    run.status.push_back(out.status);
    const Eigen::MatrixXd& J = controller.pose_task().jacobian();
    run.manipulability.push_back(std::sqrt(std::max(0.0, (J * J.transpose()).determinant())));
    if (k == steps) break;
    state.qd = out.qd;
    state.q += dt * out.qd;
  }
  run.q_final = state.q;
  forward_kinematics(model, data, state.q);
  run.p_final = frame_pose(model, data, controller.pose_task().frame()).p;
  return run;
}

}  // namespace nullspace::test
