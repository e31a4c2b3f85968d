// References for the operational point during a run: a straight, smooth task-space motion
// (the `local` strategy) or the task-space image of a planned joint trajectory (`hybrid`).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"

namespace nullspace::episode {

/// X_WD(t) and V_WD(t) = [ṗ; ω] (world) of the operational point.
class TaskReference {
 public:
  virtual ~TaskReference() = default;
  virtual double duration() const = 0;
  /// Never allocates.
  virtual void at(double t, Transform& X_WD, Vector6d& V_WD) = 0;
  /// A_WD(t) = [p̈; ω̇] (world), the feed-forward of the dynamic-level controller. The default is
  /// the central difference of V_WD over ±0.5 ms (clamped to [0, duration]). Never allocates.
  virtual void acceleration(double t, Vector6d& A_WD);
  /// R_WT(t): the task frame whose axes the goal's axes name (world by default).
  virtual Eigen::Matrix3d task_frame(double t) const;
};

/// The goal's position and orientation errors over its axes, taken in the task frame R_WT:
/// e_p = R_WTᵀ (p_goal − p), e_o = R_WTᵀ rot(R_goal Rᵀ) (angle-axis vector), norms over the axes.
void pose_errors(const Transform& X_goal, const Transform& X, const std::vector<int>& axes,
                 const Eigen::Matrix3d& R_WT, double& position, double& orientation);
inline void pose_errors(const Transform& X_goal, const Transform& X, const std::vector<int>& axes,
                        double& position, double& orientation) {
  pose_errors(X_goal, X, axes, Eigen::Matrix3d::Identity(), position, orientation);
}

/// Straight line in position and a constant-axis rotation (slerp) in orientation, with the
/// quintic time scaling s(t) = 10τ³ − 15τ⁴ + 6τ⁵ (τ = t/T): rest to rest, zero acceleration
/// at both ends. T is the longer of distance/v and angle/ω (at least min_duration), where the
/// quintic's peak speed is 1.875 times its mean.
class LineReference : public TaskReference {
 public:
  LineReference(const Transform& X_start, const Transform& X_goal, double max_speed, double max_angular_speed,
                double min_duration = 1.0);
  double duration() const override { return T_; }
  void at(double t, Transform& X_WD, Vector6d& V_WD) override;
  void acceleration(double t, Vector6d& A_WD) override;  // exact: s̈ (p1 − p0), s̈ θ axis

 private:
  Transform X0_, X1_;
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitZ();
  double angle_ = 0.0;
  double T_ = 1.0;
};

/// A circular arc about an axis (the lecture's hoop): the position turns about the line through
/// `center` along `axis` from the start to the goal's angle, p(s) = c + Rot(a, sθ)(p₀ − c) + sΔ
/// (Δ, zero when the goal lies on the start's circle, takes up what does not), and the
/// orientation turns with it, R(s) = Rot(a, sθ) exp(s[φ]×) R₀ with exp([φ]×) = Rot(a, θ)ᵀ R_goal R₀ᵀ
/// (so R(1) = R_goal), ω = ṡ (θa + Rot(a, sθ) φ). The time scaling s(t) is LineReference's
/// quintic, its duration from the arc length and the angle turned. The task frame travels with
/// the point: x radial (away from the axis), y the tangent (the direction of travel), z = x × y
/// (±a).
class ArcReference : public TaskReference {
 public:
  /// θ is the signed angle about a from p₀ − c to p_goal − c, in (−π, π]. Throws
  /// std::invalid_argument when the axis is zero or the start lies on it.
  ArcReference(const Transform& X_start, const Transform& X_goal, const Eigen::Vector3d& center,
               const Eigen::Vector3d& axis, double max_speed, double max_angular_speed,
               double min_duration = 1.0);
  double duration() const override { return T_; }
  void at(double t, Transform& X_WD, Vector6d& V_WD) override;
  Eigen::Matrix3d task_frame(double t) const override;
  double angle() const { return theta_; }

 private:
  double progress(double t, double* rate) const;  // s(t) and ṡ(t)
  Transform X0_;
  Eigen::Vector3d c_, a_, r0_, delta_, phi_;
  double theta_ = 0.0, T_ = 1.0;
};

/// The operational point along a joint trajectory: X(t) = FK(q(t)), V(t) = J(q(t)) q̇(t).
class PlanReference : public TaskReference {
 public:
  PlanReference(const RobotModel& model, const JointTrajectory& trajectory, int frame,
                const Eigen::Vector3d& p_F);
  double duration() const override { return trajectory_.duration(); }
  void at(double t, Transform& X_WD, Vector6d& V_WD) override;
  /// Joint position and velocity of the plan at t (the null-space guide).
  void joints_at(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd) const {
    trajectory_.sample(t, q, qd);
  }
  const JointTrajectory& trajectory() const { return trajectory_; }
  /// q̈ of the plan at t: the central difference of q̇ over ±0.5 ms (clamped to [0, duration]).
  void joint_acceleration_at(double t, Eigen::Ref<Eigen::VectorXd> qdd);

 private:
  const RobotModel& model_;
  const JointTrajectory& trajectory_;
  int frame_;
  Eigen::Vector3d p_F_;
  RobotData data_;
  Eigen::VectorXd q_, qd_, q2_, qd2_;
  Matrix6Xd J_;
};

}  // namespace nullspace::episode
