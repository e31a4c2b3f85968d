// Kinematics on a RobotModel: forward kinematics of every body, geometric Jacobians of any
// point on any body, J̇q̇, centre of mass and its Jacobian. World frame throughout; a 6-row
// Jacobian has the linear-velocity rows first, then the angular ones.
#pragma once

#include <Eigen/Core>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"

namespace nullspace {

/// Poses of every body for joint positions q (dim dof): fills data.X_PB and data.X_WB.
void forward_kinematics(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q);

/// World pose of a frame (URDF link). Requires forward_kinematics.
inline Transform frame_pose(const RobotModel& model, const RobotData& data, int frame) {
  const Frame& f = model.frames()[frame];
  return data.X_WB[f.body] * f.X_BF;
}

/// Geometric Jacobian (6 × dof, world frame) of the point p_W (world coordinates) rigidly
/// attached to body: [ṗ; ω] = J q̇. Requires forward_kinematics. Writes every entry of J.
void point_jacobian(const RobotModel& model, const RobotData& data, int body, const Eigen::Vector3d& p_W,
                    Eigen::Ref<Matrix6Xd> J);

/// Jacobian of the point at offset p_F (frame coordinates) on a frame; the reference point
/// is the frame origin when p_F is zero.
void frame_jacobian(const RobotModel& model, const RobotData& data, int frame, Eigen::Ref<Matrix6Xd> J,
                    const Eigen::Vector3d& p_F = Eigen::Vector3d::Zero());

/// Velocity-product acceleration J̇q̇ of the point p_W on body ([p̈; ω̇] at q̈ = 0). Requires
/// forward_kinematics at the same q; computes the velocity recursion for qd (dim dof).
Vector6d point_jdot_qdot(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& qd,
                         int body, const Eigen::Vector3d& p_W);

/// Centre of mass of the whole robot in the world (also stored in data.com). Requires
/// forward_kinematics. Massless robots give the root origin.
const Eigen::Vector3d& center_of_mass(const RobotModel& model, RobotData& data);

/// Jacobian of the centre of mass (3 × dof). Requires center_of_mass at the same q.
void com_jacobian(const RobotModel& model, const RobotData& data, Eigen::Ref<Matrix3Xd> J);

}  // namespace nullspace
