// RobotData: every buffer the rigid-body algorithms need, sized once for one RobotModel
// (Pinocchio's Model/Data split). The algorithms never allocate when given a RobotData.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"

namespace nullspace {

struct RobotData {
  explicit RobotData(const RobotModel& model);

  // Filled by forward_kinematics (and by every algorithm that takes q).
  std::vector<Transform> X_PB;  // body frame in its parent body's frame (X_PJ · joint motion)
  std::vector<Transform> X_WB;  // body frame in the world
  Eigen::VectorXd sin_q, cos_q;  // sin and cos of every joint coordinate (dim dof)

  // Recursive Newton–Euler, in body frames: spatial velocity, acceleration, force.
  std::vector<Vector6d> v, a, f;
  // Composite rigid-body inertias (CRBA), body frames; joint motion subspaces in the world.
  std::vector<spatial::Inertia> Ic;
  Matrix6Xd S_W;  // column i: joint i
  // World-frame quantities: subtree mass and first moment (gravity, COM), and the classical
  // angular velocity, origin velocity, angular and origin acceleration at q̈ = 0 (J̇q̇).
  std::vector<double> subtree_mass;
  std::vector<Eigen::Vector3d> subtree_moment;
  std::vector<Eigen::Vector3d> w_W, v_W, alpha_W, acc_W;

  Eigen::MatrixXd H;    // mass matrix, dof × dof
  Eigen::VectorXd tau;  // inverse dynamics result
  Eigen::VectorXd g;    // gravity torque
  Eigen::VectorXd h;    // Coriolis and centrifugal torque
  Eigen::Vector3d com = Eigen::Vector3d::Zero();
};

}  // namespace nullspace
