#include "nullspace/models/dynamics.hpp"

#include "nullspace/models/joint_motion.hpp"
#include "nullspace/models/kinematics.hpp"

namespace nullspace {
namespace {

// Recursive Newton–Euler in body frames; gravity enters as a fictitious base acceleration.
// Written on 3-vectors: a joint's motion is one scaled axis (S = [axis; 0] for a revolute
// joint, [0; axis] for a prismatic one), so S q̇, v × S q̇ and S · f are a few products each.
void rnea_impl(const RobotModel& model, RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
               const Eigen::Ref<const Eigen::VectorXd>& qd, const Eigen::Ref<const Eigen::VectorXd>* qdd,
               bool with_gravity, Eigen::VectorXd& out) {
  forward_kinematics(model, data, q);
  const Body* bodies = model.bodies().data();
  const Joint* joints = model.joints().data();
  const Transform* X_PB = data.X_PB.data();
  const int nb = model.num_bodies();
  data.v[0].setZero();
  data.a[0].setZero();
  if (with_gravity) data.a[0].tail<3>().noalias() = -(model.root_pose().R.transpose() * model.gravity());
  for (int i = 1; i < nb; ++i) {
    const Body& b = bodies[i];
    const Transform& X = X_PB[i];
    const Vector6d& vp = data.v[b.parent];
    const Vector6d& ap = data.a[b.parent];
    // Parent velocity and acceleration carried to this body's frame.
    const Eigen::Vector3d wp = vp.head<3>(), awp = ap.head<3>();
    Eigen::Vector3d w, l, aw, al;
    w.noalias() = X.R.transpose() * wp;
    l.noalias() = X.R.transpose() * (vp.tail<3>() + wp.cross(X.p));
    aw.noalias() = X.R.transpose() * awp;
    al.noalias() = X.R.transpose() * (ap.tail<3>() + awp.cross(X.p));
    // The joint's own motion: axis · q̇ (and · q̈), and the velocity-product term v × S q̇.
    const Eigen::Vector3d& axis = b.axis;
    const double qdi = qd[i - 1];
    const double qddi = qdd != nullptr ? (*qdd)[i - 1] : 0.0;
    if (joints[i - 1].type == JointType::Prismatic) {
      l += qdi * axis;
      al += w.cross(qdi * axis) + qddi * axis;
    } else {
      w += qdi * axis;
      const Eigen::Vector3d wJ = qdi * axis;
      aw += w.cross(wJ) + qddi * axis;
      al += l.cross(wJ);
    }
    // f = I a + v ×* (I v).
    const spatial::Inertia& I = b.inertia;
    const Eigen::Vector3d nv = I.I * w + I.h.cross(l);
    const Eigen::Vector3d fv = I.m * l - I.h.cross(w);
    Vector6d& f = data.f[i];
    f.head<3>() = I.I * aw + I.h.cross(al) + w.cross(nv) + l.cross(fv);
    f.tail<3>() = I.m * al - I.h.cross(aw) + w.cross(fv);
    data.v[i] << w, l;
    data.a[i] << aw, al;
  }
  for (int i = nb - 1; i > 0; --i) {
    const Body& b = bodies[i];
    const Vector6d& f = data.f[i];
    out[i - 1] = detail::joint_component(b, joints[i - 1].type, f.head<3>(), f.tail<3>());
    if (b.parent > 0) {
      const Transform& X = X_PB[i];
      const Eigen::Vector3d fP = X.R * f.tail<3>();
      Vector6d& fp = data.f[b.parent];
      fp.head<3>() += X.R * f.head<3>() + X.p.cross(fP);
      fp.tail<3>() += fP;
    }
  }
}

}  // namespace

const Eigen::MatrixXd& mass_matrix(const RobotModel& model, RobotData& data,
                                   const Eigen::Ref<const Eigen::VectorXd>& q) {
  forward_kinematics(model, data, q);
  const Body* bodies = model.bodies().data();
  const Joint* joints = model.joints().data();
  const int nb = model.num_bodies();
  const Transform* X_PB = data.X_PB.data();
  const Transform* X_WB = data.X_WB.data();
  spatial::Inertia* Ic = data.Ic.data();
  Matrix6Xd& S_W = data.S_W;
  Eigen::MatrixXd& H = data.H;
  // Composite inertias accumulate in body frames (local transforms); each column's force
  // F_i = Ic_i S_i then goes to the world once, where H(i, j) = S_j · F_i is a dot product
  // with the world-frame motion subspace of every supporting joint j.
  for (int i = 0; i < nb; ++i) Ic[i] = bodies[i].inertia;
  for (int i = 1; i < nb; ++i)
    S_W.col(i - 1) = detail::world_motion_subspace(bodies[i], joints[i - 1].type, X_WB[i]);
  H.setZero();
  for (int i = nb - 1; i > 0; --i) {
    const Body& b = bodies[i];
    Eigen::Vector3d n, f;
    detail::inertia_times_joint(b, joints[i - 1].type, Ic[i], n, f);
    const Transform& X = X_WB[i];
    const Eigen::Vector3d f_W = X.R * f;
    const Eigen::Vector3d n_W = X.R * n + X.p.cross(f_W);
    for (int j = i; j > 0; j = bodies[j].parent) {
      H(j - 1, i - 1) = S_W.col(j - 1).head<3>().dot(n_W) + S_W.col(j - 1).tail<3>().dot(f_W);
    }
    if (b.parent > 0) {
      detail::accumulate_inertia(b, joints[i - 1].type, data.sin_q[i - 1], data.cos_q[i - 1], X_PB[i], Ic[i],
                                 Ic[b.parent]);
    }
  }
  H.triangularView<Eigen::StrictlyLower>() = H.transpose();
  return H;
}

const Eigen::VectorXd& rnea(const RobotModel& model, RobotData& data,
                            const Eigen::Ref<const Eigen::VectorXd>& q,
                            const Eigen::Ref<const Eigen::VectorXd>& qd,
                            const Eigen::Ref<const Eigen::VectorXd>& qdd) {
  rnea_impl(model, data, q, qd, &qdd, true, data.tau);
  return data.tau;
}

const Eigen::VectorXd& bias_torque(const RobotModel& model, RobotData& data,
                                   const Eigen::Ref<const Eigen::VectorXd>& q,
                                   const Eigen::Ref<const Eigen::VectorXd>& qd) {
  rnea_impl(model, data, q, qd, nullptr, false, data.h);
  return data.h;
}

const Eigen::VectorXd& gravity_torque(const RobotModel& model, RobotData& data,
                                      const Eigen::Ref<const Eigen::VectorXd>& q) {
  forward_kinematics(model, data, q);
  detail::subtree_moments(model, data);
  const auto& bodies = model.bodies();
  const Eigen::Vector3d& gravity = model.gravity();
  for (int i = 1; i < model.num_bodies(); ++i) {
    const Transform& X = data.X_WB[i];
    const Body& b = bodies[i];
    const Eigen::Vector3d z = b.axis_index >= 0 ? Eigen::Vector3d(X.R.col(b.axis_index) * b.axis_sign)
                                                : Eigen::Vector3d(X.R * b.axis);
    if (model.joints()[i - 1].type == JointType::Prismatic) {
      data.g[i - 1] = -data.subtree_mass[i] * z.dot(gravity);
    } else {
      const Eigen::Vector3d moment = data.subtree_moment[i] - data.subtree_mass[i] * X.p;
      data.g[i - 1] = -z.dot(moment.cross(gravity));
    }
  }
  return data.g;
}

}  // namespace nullspace
