#include "nullspace/models/kinematics.hpp"

#include <cmath>

#include "nullspace/models/joint_motion.hpp"
#include "nullspace/models/sincos.hpp"

namespace nullspace {

void forward_kinematics(const RobotModel& model, RobotData& data,
                        const Eigen::Ref<const Eigen::VectorXd>& q) {
  const Body* bodies = model.bodies().data();
  const Joint* joints = model.joints().data();
  const int nb = model.num_bodies();
  const double* qv = q.data();
  double* sq = data.sin_q.data();
  double* cq = data.cos_q.data();
  Transform* X_PB = data.X_PB.data();
  Transform* X_WB = data.X_WB.data();
  detail::sincos_batch(qv, sq, cq, model.dof());
  X_WB[0] = model.root_pose();
  for (int i = 1; i < nb; ++i) {
    const Body& b = bodies[i];
    detail::place_body(b, joints[i - 1].type, qv[i - 1], sq[i - 1], cq[i - 1], X_WB[b.parent], X_PB[i],
                       X_WB[i]);
  }
}

void point_jacobian(const RobotModel& model, const RobotData& data, int body, const Eigen::Vector3d& p_W,
                    Eigen::Ref<Matrix6Xd> J) {
  J.setZero();
  const auto& bodies = model.bodies();
  const auto& joints = model.joints();
  for (int k = body; k > 0; k = bodies[k].parent) {
    const Transform& X = data.X_WB[k];
    const Eigen::Vector3d z = bodies[k].axis_index >= 0
                                  ? Eigen::Vector3d(X.R.col(bodies[k].axis_index) * bodies[k].axis_sign)
                                  : Eigen::Vector3d(X.R * bodies[k].axis);
    if (joints[k - 1].type == JointType::Prismatic) {
      J.col(k - 1).head<3>() = z;
    } else {
      J.col(k - 1).head<3>() = z.cross(p_W - X.p);
      J.col(k - 1).tail<3>() = z;
    }
  }
}

void frame_jacobian(const RobotModel& model, const RobotData& data, int frame, Eigen::Ref<Matrix6Xd> J,
                    const Eigen::Vector3d& p_F) {
  const Transform X_WF = frame_pose(model, data, frame);
  point_jacobian(model, data, model.frames()[frame].body, X_WF * p_F, J);
}

Vector6d point_jdot_qdot(const RobotModel& model, RobotData& data,
                         const Eigen::Ref<const Eigen::VectorXd>& qd, int body, const Eigen::Vector3d& p_W) {
  const auto& bodies = model.bodies();
  const auto& joints = model.joints();
  data.w_W[0].setZero();
  data.v_W[0].setZero();
  data.alpha_W[0].setZero();
  data.acc_W[0].setZero();
  for (int i = 1; i < model.num_bodies(); ++i) {
    const int p = bodies[i].parent;
    const Transform& X = data.X_WB[i];
    const Eigen::Vector3d z = X.R * bodies[i].axis;
    const Eigen::Vector3d r = X.p - data.X_WB[p].p;
    const Eigen::Vector3d& wp = data.w_W[p];
    const Eigen::Vector3d wr = wp.cross(r);
    data.acc_W[i] = data.acc_W[p] + data.alpha_W[p].cross(r) + wp.cross(wr);
    data.v_W[i] = data.v_W[p] + wr;
    if (joints[i - 1].type == JointType::Prismatic) {
      data.w_W[i] = wp;
      data.alpha_W[i] = data.alpha_W[p];
      data.v_W[i] += z * qd[i - 1];
      data.acc_W[i] += 2.0 * wp.cross(z) * qd[i - 1];
    } else {
      data.w_W[i] = wp + z * qd[i - 1];
      data.alpha_W[i] = data.alpha_W[p] + wp.cross(z) * qd[i - 1];
    }
  }
  const Eigen::Vector3d r = p_W - data.X_WB[body].p;
  const Eigen::Vector3d& w = data.w_W[body];
  Vector6d out;
  out.head<3>() = data.acc_W[body] + data.alpha_W[body].cross(r) + w.cross(w.cross(r));
  out.tail<3>() = data.alpha_W[body];
  return out;
}

namespace detail {
// Subtree mass and first moment about the world origin, in world coordinates.
void subtree_moments(const RobotModel& model, RobotData& data) {
  const auto& bodies = model.bodies();
  const int nb = model.num_bodies();
  for (int i = 0; i < nb; ++i) {
    const spatial::Inertia& I = bodies[i].inertia;
    const Transform& X = data.X_WB[i];
    data.subtree_mass[i] = I.m;
    data.subtree_moment[i].noalias() = X.R * I.h;
    data.subtree_moment[i] += I.m * X.p;
  }
  for (int i = nb - 1; i > 0; --i) {
    data.subtree_mass[bodies[i].parent] += data.subtree_mass[i];
    data.subtree_moment[bodies[i].parent] += data.subtree_moment[i];
  }
}
}  // namespace detail

const Eigen::Vector3d& center_of_mass(const RobotModel& model, RobotData& data) {
  detail::subtree_moments(model, data);
  const double m = data.subtree_mass[0];
  data.com = m > 0.0 ? Eigen::Vector3d(data.subtree_moment[0] / m) : data.X_WB[0].p;
  return data.com;
}

void com_jacobian(const RobotModel& model, const RobotData& data, Eigen::Ref<Matrix3Xd> J) {
  const double M = data.subtree_mass[0];
  if (M <= 0.0) {
    J.setZero();
    return;
  }
  const auto& bodies = model.bodies();
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Transform& X = data.X_WB[i];
    const Eigen::Vector3d z = X.R * bodies[i].axis;
    if (model.joints()[i - 1].type == JointType::Prismatic) {
      J.col(i - 1) = z * (data.subtree_mass[i] / M);
    } else {
      J.col(i - 1) = z.cross(data.subtree_moment[i] - data.subtree_mass[i] * X.p) / M;
    }
  }
}

}  // namespace nullspace
