// Self-motion of a redundant arm: joint velocities projected into the null space of the tip
// Jacobian, q̇ = (I − J⁺J) q̇₀, move the joints while the tip stays where it is.
//
//   null_space_motion URDF [TIP_LINK]
//
// Integrates one second of self-motion at 1 kHz that pulls every joint towards the middle of its
// range, and prints how far the joints and the tip moved.
#include <nullspace/models/kinematics.hpp>
#include <nullspace/models/robot_data.hpp>
#include <nullspace/models/robot_model.hpp>
#include <nullspace/reactive/generalized_inverse.hpp>

#include <cmath>
#include <cstdio>
#include <exception>

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::fprintf(stderr, "usage: null_space_motion URDF [TIP_LINK]\n");
    return 2;
  }
  try {
    const nullspace::RobotModel model = nullspace::RobotModel::from_urdf_file(argv[1]);
    const int tip = argc == 3 ? model.frame_index(argv[2]) : model.default_tip_frame();
    if (tip < 0) {
      std::fprintf(stderr, "error: %s: no link named '%s'\n", argv[1], argv[2]);
      return 2;
    }
    const int n = model.dof();
    // Mid-range (0 for a joint without limits); the start is a quarter of the way from there
    // towards the upper limits, away from the singular stretched-out pose.
    Eigen::VectorXd middle = Eigen::VectorXd::Zero(n), q = Eigen::VectorXd::Constant(n, 0.3);
    for (int i = 0; i < n; ++i) {
      const double lo = model.lower_limits()[i], hi = model.upper_limits()[i];
      if (!std::isfinite(lo) || !std::isfinite(hi)) continue;
      middle[i] = 0.5 * (lo + hi);
      q[i] = middle[i] + 0.25 * (hi - middle[i]);
    }

    nullspace::RobotData data(model);
    nullspace::Matrix6Xd J(6, n);
    nullspace::reactive::GeneralizedInverse inverse(6, n);
    Eigen::VectorXd qd0(n), qd(n);

    nullspace::forward_kinematics(model, data, q);
    const Eigen::Vector3d tip_start = nullspace::frame_pose(model, data, tip).p;
    const Eigen::VectorXd q_start = q;
    const double dt = 1e-3;
    for (int step = 0; step < 1000; ++step) {
      nullspace::forward_kinematics(model, data, q);
      nullspace::frame_jacobian(model, data, tip, J);
      inverse.compute(J);
      qd0 = 3.0 * (middle - q);         // the secondary objective: joints towards mid-range
      inverse.project_null(qd0, qd);    // q̇ = (I − J⁺J) q̇₀: no tip velocity
      q += dt * qd;
    }
    nullspace::forward_kinematics(model, data, q);
    const Eigen::Vector3d tip_end = nullspace::frame_pose(model, data, tip).p;
    std::printf("robot %s: %d joints, %d of them redundant for the 6-D tip task\n", model.name().c_str(), n,
                n - inverse.rank());
    std::printf("self-motion of 1 s: joints moved %.4f rad, tip moved %.3g m\n", (q - q_start).norm(),
                (tip_end - tip_start).norm());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
