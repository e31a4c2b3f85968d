// Helpers shared by the reactive/ tests: the robots, their operational points, random states.
#pragma once

#include <Eigen/Core>
#include <random>
#include <string>
#include <vector>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_model.hpp"
#include "test_util.hpp"

namespace nullspace::test {

/// max |entry|, 0 for an empty matrix.
template <typename Derived>
double max_abs(const Eigen::MatrixBase<Derived>& m) {
  return m.size() == 0 ? 0.0 : m.cwiseAbs().maxCoeff();
}

/// The operational-point frame of a shipped robot: its default tip, or the left hand of a tree.
inline int tip_frame_of(const RobotModel& model) {
  const int tip = model.default_tip_frame();
  if (tip >= 0) return tip;
  return model.frame_index("left_tip");
}

/// Task rows that a robot can serve: all six for spatial arms, (x, z, ry) for the planar arm
/// that moves in the world x–z plane.
inline std::vector<int> task_rows_of(const RobotModel& model) {
  if (model.name() == "planar4r") return {0, 2, 4};
  return {0, 1, 2, 3, 4, 5};
}

/// The operational point's task Jacobian (selected rows of the 6 × n world-frame Jacobian).
inline Eigen::MatrixXd task_jacobian(const RobotModel& model, RobotData& data, const Eigen::VectorXd& q,
                                     const std::vector<int>& rows) {
  forward_kinematics(model, data, q);
  Matrix6Xd J6(6, model.dof());
  frame_jacobian(model, data, tip_frame_of(model), J6);
  Eigen::MatrixXd J(rows.size(), model.dof());
  for (size_t i = 0; i < rows.size(); ++i) J.row(static_cast<Eigen::Index>(i)) = J6.row(rows[i]);
  return J;
}

}  // namespace nullspace::test
