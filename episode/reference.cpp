#include "nullspace/episode/reference.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

#include "nullspace/models/kinematics.hpp"

namespace nullspace::episode {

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

Eigen::Matrix3d TaskReference::task_frame(double) const {
  return Eigen::Matrix3d::Identity();
}

void pose_errors(const Transform& X_goal, const Transform& X, const std::vector<int>& axes,
                 const Eigen::Matrix3d& R_WT, double& position, double& orientation) {
  const Eigen::Vector3d ep = R_WT.transpose() * (X_goal.p - X.p);
  const Eigen::Vector3d eo = R_WT.transpose() * rotation_error(X_goal.R, X.R);
  double p2 = 0.0, o2 = 0.0;
  for (int a : axes) (a < 3 ? p2 : o2) += a < 3 ? ep[a] * ep[a] : eo[a - 3] * eo[a - 3];
  position = std::sqrt(p2);
  orientation = std::sqrt(o2);
}

namespace {
constexpr double kPeakOverMean = 1.875;  // the quintic's peak speed over its mean

/// s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on [0, T] and its rate.
double quintic(double t, double T, double* rate) {
  const double tau = std::clamp(t / T, 0.0, 1.0);
  if (rate) *rate = (t < 0.0 || t > T) ? 0.0 : 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / T;
  return tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
}
}  // namespace

ArcReference::ArcReference(const Transform& X_start, const Transform& X_goal, const Eigen::Vector3d& center,
                           const Eigen::Vector3d& axis, double max_speed, double max_angular_speed,
                           double min_duration)
    : X0_(X_start), c_(center) {
  if (!(axis.norm() > 1e-12)) throw std::invalid_argument("arc: the axis is zero");
  a_ = axis.normalized();
  r0_ = X_start.p - center;
  const Eigen::Vector3d radial0 = r0_ - a_ * a_.dot(r0_);
  if (!(radial0.norm() > 1e-6)) throw std::invalid_argument("arc: the start lies on the axis");
  const Eigen::Vector3d g = X_goal.p - center;
  const Eigen::Vector3d radial1 = g - a_ * a_.dot(g);
  theta_ = radial1.norm() > 1e-9 ? std::atan2(a_.dot(radial0.cross(radial1)), radial0.dot(radial1)) : 0.0;
  const Eigen::Matrix3d R_theta = Eigen::AngleAxisd(theta_, a_).toRotationMatrix();
  delta_ = X_goal.p - (center + R_theta * r0_);
  const Eigen::AngleAxisd rest(R_theta.transpose() * X_goal.R * X_start.R.transpose());
  phi_ = rest.angle() * rest.axis();
  const double length = std::abs(theta_) * radial0.norm() + delta_.norm();
  const double turned = std::abs(theta_) + phi_.norm();
  T_ = std::max(
      {min_duration, kPeakOverMean * length / max_speed, kPeakOverMean * turned / max_angular_speed});
}

double ArcReference::progress(double t, double* rate) const {
  return quintic(t, T_, rate);
}

void ArcReference::at(double t, Transform& X_WD, Vector6d& V_WD) {
  double sd = 0.0;
  const double s = progress(t, &sd);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(s * theta_, a_).toRotationMatrix();
  const Eigen::Vector3d r = R * r0_;
  X_WD.p = c_ + r + s * delta_;
  const double phi = phi_.norm();
  const Eigen::Matrix3d E =
      phi > 1e-12 ? Eigen::AngleAxisd(s * phi, phi_ / phi).toRotationMatrix() : Eigen::Matrix3d::Identity();
  X_WD.R = R * E * X0_.R;
  V_WD.head<3>() = sd * (theta_ * a_.cross(r) + delta_);
  V_WD.tail<3>() = sd * (theta_ * a_ + R * phi_);
}

Eigen::Matrix3d ArcReference::task_frame(double t) const {
  const double s = progress(t, nullptr);
  const Eigen::Vector3d r = Eigen::AngleAxisd(s * theta_, a_).toRotationMatrix() * r0_;
  const Eigen::Vector3d x = (r - a_ * a_.dot(r)).normalized();
  const Eigen::Vector3d y = (theta_ < 0.0 ? -1.0 : 1.0) * a_.cross(x);
  Eigen::Matrix3d R_WT;
  R_WT << x, y, x.cross(y);
  return R_WT;
}

LineReference::LineReference(const Transform& X_start, const Transform& X_goal, double max_speed,
                             double max_angular_speed, double min_duration)
    : X0_(X_start), X1_(X_goal) {
  const Eigen::AngleAxisd aa(X_goal.R * X_start.R.transpose());
  angle_ = aa.angle();
  if (angle_ > 1e-12) axis_ = aa.axis();
  const double distance = (X_goal.p - X_start.p).norm();
  T_ = std::max(
      {min_duration, kPeakOverMean * distance / max_speed, kPeakOverMean * angle_ / max_angular_speed});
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

}  // namespace nullspace::episode
