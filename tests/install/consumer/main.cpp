// Loads a URDF given on the command line through the installed library; prints its DOF.
#include <cstdio>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/robot_model.hpp"

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const nullspace::RobotModel model = nullspace::RobotModel::from_urdf_file(argv[1]);
  nullspace::RobotData data(model);
  const Eigen::VectorXd g = nullspace::gravity_torque(model, data, Eigen::VectorXd::Zero(model.dof()));
  std::printf("dof %d gravity-norm %.6f\n", model.dof(), g.norm());
  return 0;
}
