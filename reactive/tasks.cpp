#include "nullspace/reactive/tasks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "nullspace/models/kinematics.hpp"

namespace nullspace::reactive {

PoseTask::PoseTask(const RobotModel& model, const PoseTaskOptions& options) : options_(options) {
  frame_ = options.frame >= 0 ? options.frame : model.default_tip_frame();
  if (frame_ < 0 || frame_ >= static_cast<int>(model.frames().size())) {
    throw std::invalid_argument("PoseTask: no operational-point frame (expected a frame index of " +
                                model.name() + ", the robot has no unique tip)");
  }
  for (int a = 0; a < 6; ++a) {
    if (options.axes[a]) axes_[m_++] = a;
  }
  if (m_ == 0)
    throw std::invalid_argument("PoseTask: no axis selected (expected at least one of x y z rx ry rz)");
  const int n = model.dof();
  J_W_ = Matrix6Xd::Zero(6, n);
  T_ = Eigen::MatrixXd::Zero(m_, 6);
  J_ = Eigen::MatrixXd::Zero(m_, n);
  xd_ = Eigen::VectorXd::Zero(m_);
  e_T_ = Eigen::VectorXd::Zero(m_);
}

void PoseTask::update(const RobotModel& model, const RobotData& data, const PoseReference& reference) {
  const Transform X_WF = frame_pose(model, data, frame_);
  X_WP_.R = X_WF.R;
  X_WP_.p = X_WF * options_.p_F;
  frame_jacobian(model, data, frame_, J_W_, options_.p_F);
  e_W_.head<3>() = reference.X_WD.p - X_WP_.p;
  e_W_.tail<3>() = rotation_error(reference.X_WD.R, X_WP_.R);
  Vector6d v;
  v.head<3>() = reference.V_WD.head<3>() + options_.kp_position * e_W_.head<3>();
  v.tail<3>() = reference.V_WD.tail<3>() + options_.kp_orientation * e_W_.tail<3>();
  // T = S R̃ᵀ: row i is the task-frame axis of component axes_[i], on the linear or angular block.
  T_.setZero();
  for (int i = 0; i < m_; ++i) {
    const int a = axes_[i];
    T_.row(i).segment<3>(a < 3 ? 0 : 3) = reference.R_WT.col(a % 3).transpose();
  }
  J_.noalias() = T_ * J_W_;
  xd_.noalias() = T_ * v;
  e_T_.noalias() = T_ * e_W_;
}

int PoseTask::add_to(TaskStack& stack, int level, double activation, double priority_weight,
                     double alpha) const {
  const int i = stack.add(TaskKind::Pose, m_, level, activation, priority_weight, alpha);
  if (i < 0) return -1;
  stack.jacobian(i) = J_;
  stack.velocity(i) = xd_;
  return i;
}

ComTask::ComTask(const RobotModel& model, std::array<bool, 3> axes, double gain) : gain_(gain) {
  for (int a = 0; a < 3; ++a) {
    if (axes[a]) axes_[m_++] = a;
  }
  Jc_ = Matrix3Xd::Zero(3, model.dof());
  J_ = Eigen::MatrixXd::Zero(m_, model.dof());
  xd_ = Eigen::VectorXd::Zero(m_);
}

void ComTask::update(const RobotModel& model, RobotData& data, const Eigen::Vector3d& c_desired,
                     const Eigen::Vector3d& cd_desired) {
  c_ = center_of_mass(model, data);
  com_jacobian(model, data, Jc_);
  for (int i = 0; i < m_; ++i) {
    const int a = axes_[i];
    J_.row(i) = Jc_.row(a);
    xd_[i] = cd_desired[a] + gain_ * (c_desired[a] - c_[a]);
  }
}

int ComTask::add_to(TaskStack& stack, int level, double activation, double priority_weight,
                    double alpha) const {
  const int i = stack.add(TaskKind::CenterOfMass, m_, level, activation, priority_weight, alpha);
  if (i < 0) return -1;
  stack.jacobian(i) = J_;
  stack.velocity(i) = xd_;
  return i;
}

PostureTask::PostureTask(const RobotModel& model, double gain)
    : gain_(gain), xd_(Eigen::VectorXd::Zero(model.dof())) {}

void PostureTask::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                         const Eigen::Ref<const Eigen::VectorXd>& q_desired) {
  xd_ = gain_ * (q_desired - q);
}

void PostureTask::update(const Eigen::Ref<const Eigen::VectorXd>& q,
                         const Eigen::Ref<const Eigen::VectorXd>& q_desired,
                         const Eigen::Ref<const Eigen::VectorXd>& qd_desired) {
  xd_ = qd_desired + gain_ * (q_desired - q);
}

int PostureTask::add_to(TaskStack& stack, int level, double activation, double priority_weight,
                        double alpha) const {
  const int n = static_cast<int>(xd_.size());
  const int i = stack.add(TaskKind::Posture, n, level, activation, priority_weight, alpha);
  if (i < 0) return -1;
  stack.jacobian(i).setIdentity();
  stack.velocity(i) = xd_;
  return i;
}

ObstacleTasks::ObstacleTasks(const RobotModel& model, int max_pairs)
    : points_(max_pairs),
      order_(max_pairs),
      Jo_(Eigen::MatrixXd::Zero(3 * max_pairs, model.dof())),
      Jd_(Eigen::MatrixXd::Zero(max_pairs, model.dof())),
      J6_(Matrix6Xd::Zero(6, model.dof())) {}

bool ObstacleTasks::obstacle_approaches() const {
  for (int i = 0; i < count_; ++i) {
    if (points_[i].activation > 0.0 && approaches(i)) return true;
  }
  return false;
}

int ObstacleTasks::update(const RobotModel& model, const RobotData& data,
                          std::span<const ProximityPair> pairs, const ActivationParams& params,
                          std::span<const ActivationParams> per_obstacle) {
  const int cap = max_pairs();
  // Keep the cap closest pairs: insertion into order_, sorted by distance (no allocation).
  count_ = 0;
  for (int s = 0; s < static_cast<int>(pairs.size()); ++s) {
    const double d = pairs[s].distance;
    if (count_ == cap && !(d < pairs[order_[count_ - 1]].distance)) continue;
    int i = count_ < cap ? count_++ : cap - 1;
    while (i > 0 && pairs[order_[i - 1]].distance > d) {
      order_[i] = order_[i - 1];
      --i;
    }
    order_[i] = s;
  }
  dropped_ = static_cast<int>(pairs.size()) - count_;
  active_ = 0;
  min_distance_ = std::numeric_limits<double>::infinity();
  for (int i = 0; i < count_; ++i) {
    const ProximityPair& pr = pairs[order_[i]];
    ObstaclePoint& pt = points_[i];
    pt.source = order_[i];
    pt.body = pr.body;
    pt.distance = pr.distance;
    pt.normal = pr.normal;
    pt.p_W = pr.p_robot;
    const ActivationParams& ap = pr.obstacle >= 0 && pr.obstacle < static_cast<int>(per_obstacle.size())
                                     ? per_obstacle[pr.obstacle]
                                     : params;
    pt.shape = ap;
    pt.activation = activation(pr.distance, ap);
    // A moving obstacle: the point must also outrun the obstacle's approach along the normal
    // (ḋ = n_oᵀ(J_o q̇ − v_obstacle)), so that the distance grows at v(d).
    pt.obstacle_rate = pr.normal.dot(pr.v_obstacle);
    if (!std::isfinite(pt.obstacle_rate)) pt.obstacle_rate = 0.0;
    pt.speed = avoidance_speed(pr.distance, ap) + std::max(0.0, pt.obstacle_rate);
    if (pt.activation > 0.0) ++active_;
    min_distance_ = std::min(min_distance_, pr.distance);
    if (pr.body > 0 && pr.body < model.num_bodies()) {
      nullspace::point_jacobian(model, data, pr.body, pr.p_robot, J6_);
      Jo_.middleRows(3 * i, 3) = J6_.topRows<3>();
    } else {
      Jo_.middleRows(3 * i, 3).setZero();
    }
    Jd_.row(i).noalias() = pr.normal.transpose() * Jo_.middleRows(3 * i, 3);
  }
  return active_;
}

int ObstacleTasks::add_to(TaskStack& stack, ObstacleRows rows, int level, double priority_weight,
                          double alpha) const {
  int added = 0;
  for (int i = 0; i < count_; ++i) {
    const ObstaclePoint& pt = points_[i];
    if (!(pt.activation > 0.0)) continue;
    const int m = rows == ObstacleRows::Point ? 3 : 1;
    const int t = stack.add(TaskKind::Obstacle, m, level, pt.activation, priority_weight, alpha, i);
    if (t < 0) break;
    if (rows == ObstacleRows::Point) {
      stack.jacobian(t) = Jo_.middleRows(3 * i, 3);
      stack.velocity(t) = pt.speed * pt.normal;
    } else {
      stack.jacobian(t) = Jd_.row(i);
      stack.velocity(t)[0] = pt.speed;
    }
    ++added;
  }
  return added;
}

}  // namespace nullspace::reactive
