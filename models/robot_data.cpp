#include "nullspace/models/robot_data.hpp"

namespace nullspace {

RobotData::RobotData(const RobotModel& model)
    : X_PB(model.num_bodies()),
      X_WB(model.num_bodies()),
      sin_q(Eigen::VectorXd::Zero(model.dof())),
      cos_q(Eigen::VectorXd::Ones(model.dof())),
      v(model.num_bodies(), Vector6d::Zero()),
      a(model.num_bodies(), Vector6d::Zero()),
      f(model.num_bodies(), Vector6d::Zero()),
      Ic(model.num_bodies()),
      S_W(Matrix6Xd::Zero(6, model.dof())),
      subtree_mass(model.num_bodies(), 0.0),
      subtree_moment(model.num_bodies(), Eigen::Vector3d::Zero()),
      w_W(model.num_bodies(), Eigen::Vector3d::Zero()),
      v_W(model.num_bodies(), Eigen::Vector3d::Zero()),
      alpha_W(model.num_bodies(), Eigen::Vector3d::Zero()),
      acc_W(model.num_bodies(), Eigen::Vector3d::Zero()),
      H(Eigen::MatrixXd::Zero(model.dof(), model.dof())),
      tau(Eigen::VectorXd::Zero(model.dof())),
      g(Eigen::VectorXd::Zero(model.dof())),
      h(Eigen::VectorXd::Zero(model.dof())) {
  X_WB[0] = model.root_pose();
}

}  // namespace nullspace
