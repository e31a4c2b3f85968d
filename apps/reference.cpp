#include "apps/reference.hpp"

#include <algorithm>
#include <cmath>

#include "nullspace/models/kinematics.hpp"

namespace nullspace::apps {

namespace {
constexpr double kDifferenceStep = 5e-4;  // s, half-width of the central differences
}

void TaskReference::acceleration(double t, Vector6d& A_WD) {
  const double t0 = std::max(0.0, t - kDifferenceStep);
  const double t1 = std::min(duration(), t + kDifferenceStep);
  if (!(t1 > t0)) {
    A_WD.setZero();
    return;
  }
  Transform X;
  Vector6d V0, V1;
  at(t0, X, V0);
  at(t1, X, V1);
  A_WD = (V1 - V0) / (t1 - t0);
}

LineReference::LineReference(const Transform& X_start, const Transform& X_goal, double max_speed,
                             double max_angular_speed, double min_duration)
    : X0_(X_start), X1_(X_goal) {
  const Eigen::AngleAxisd aa(X_goal.R * X_start.R.transpose());
  angle_ = aa.angle();
  if (angle_ > 1e-12) axis_ = aa.axis();
  constexpr double kPeakOverMean = 1.875;
  const double distance = (X_goal.p - X_start.p).norm();
  T_ = std::max({min_duration, kPeakOverMean * distance / max_speed, kPeakOverMean * angle_ / max_angular_speed});
}

void LineReference::at(double t, Transform& X_WD, Vector6d& V_WD) {
  const double tau = std::clamp(t / T_, 0.0, 1.0);
  const double s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
  const double sd = (t < 0.0 || t > T_) ? 0.0 : 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / T_;
  X_WD.p = X0_.p + s * (X1_.p - X0_.p);
  X_WD.R = Eigen::AngleAxisd(s * angle_, axis_).toRotationMatrix() * X0_.R;
  V_WD.head<3>() = sd * (X1_.p - X0_.p);
  V_WD.tail<3>() = (sd * angle_) * axis_;
}

void LineReference::acceleration(double t, Vector6d& A_WD) {
  if (t < 0.0 || t > T_) {
    A_WD.setZero();
    return;
  }
  const double tau = t / T_;
  const double sdd = (60.0 * tau - 180.0 * tau * tau + 120.0 * tau * tau * tau) / (T_ * T_);
  A_WD.head<3>() = sdd * (X1_.p - X0_.p);
  A_WD.tail<3>() = (sdd * angle_) * axis_;
}

PlanReference::PlanReference(const RobotModel& model, const JointTrajectory& trajectory, int frame,
                             const Eigen::Vector3d& p_F)
    : model_(model),
      trajectory_(trajectory),
      frame_(frame),
      p_F_(p_F),
      data_(model),
      q_(model.dof()),
      qd_(model.dof()),
      q2_(model.dof()),
      qd2_(model.dof()),
      J_(6, model.dof()) {}

void PlanReference::joint_acceleration_at(double t, Eigen::Ref<Eigen::VectorXd> qdd) {
  const double t0 = std::max(0.0, t - kDifferenceStep);
  const double t1 = std::min(duration(), t + kDifferenceStep);
  if (!(t1 > t0)) {
    qdd.setZero();
    return;
  }
  trajectory_.sample(t0, q2_, qd_);
  trajectory_.sample(t1, q2_, qd2_);
  qdd = (qd2_ - qd_) / (t1 - t0);
}

void PlanReference::at(double t, Transform& X_WD, Vector6d& V_WD) {
  trajectory_.sample(t, q_, qd_);
  forward_kinematics(model_, data_, q_);
  const Transform X_WF = frame_pose(model_, data_, frame_);
  X_WD = Transform(X_WF.R, X_WF * p_F_);
  frame_jacobian(model_, data_, frame_, J_, p_F_);
  V_WD.noalias() = J_ * qd_;
}

}  // namespace nullspace::apps
