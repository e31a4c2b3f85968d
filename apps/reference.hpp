// References for the operational point during a run: a straight, smooth task-space motion
// (the `local` strategy) or the task-space image of a planned joint trajectory (`hybrid`).
#pragma once

#include <Eigen/Core>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"

namespace nullspace::apps {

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
};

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

/// The operational point along a joint trajectory: X(t) = FK(q(t)), V(t) = J(q(t)) q̇(t).
class PlanReference : public TaskReference {
 public:
  PlanReference(const RobotModel& model, const JointTrajectory& trajectory, int frame, const Eigen::Vector3d& p_F);
  double duration() const override { return trajectory_.duration(); }
  void at(double t, Transform& X_WD, Vector6d& V_WD) override;
  /// Joint position and velocity of the plan at t (the null-space guide).
  void joints_at(double t, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> qd) const {
    trajectory_.sample(t, q, qd);
  }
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

}  // namespace nullspace::apps
