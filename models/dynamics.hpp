// Rigid-body dynamics in the form τ = H(q) q̈ + h(q, q̇) + g(q): the mass matrix by the
// composite rigid-body algorithm, inverse dynamics by recursive Newton–Euler, both in body
// frames (Featherstone, "Rigid Body Dynamics Algorithms", Springer 2008, ch. 5–6), and the
// gravity torque from subtree centres of mass. Gravity is the model's (−9.81 z by default).
#pragma once

#include <Eigen/Core>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"

namespace nullspace {

/// Mass matrix H(q) (dof × dof, symmetric, both triangles filled) into data.H.
const Eigen::MatrixXd& mass_matrix(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q);

/// Inverse dynamics τ = H q̈ + h + g into data.tau.
const Eigen::VectorXd& rnea(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>& qdd);

/// Gravity torque g(q): the torques that hold the robot still, into data.g.
const Eigen::VectorXd& gravity_torque(const RobotModel& model, RobotData& data,
                                      const Eigen::Ref<const Eigen::VectorXd>& q);

/// Coriolis and centrifugal torque h(q, q̇) (no gravity), into data.h.
const Eigen::VectorXd& bias_torque(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const Eigen::Ref<const Eigen::VectorXd>& qd);

}  // namespace nullspace
