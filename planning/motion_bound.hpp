// How far any point of a robot's collision geometry can move in a joint-space motion.
//
// For joint j, r_j bounds the distance from j's axis to any collision-shape point of the
// subtree j moves, over every configuration (revolute and continuous joints: m per rad;
// prismatic: 1, m per m). Along a straight joint-space motion from a to b every such point
// then travels at most d(a, b) = Σ_j r_j |b_j − a_j| (continuous joints along the shorter
// arc), and so does the change of any robot–obstacle distance and of any distance between two
// robot bodies (joints they share move both rigidly). This is the bound of Schwarzer, Saha and
// Latombe, "Adaptive dynamic collision checking for single and multiple articulated robots in
// complex environments", IEEE T-RO 21(3), 2005, in its configuration-independent form.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "nullspace/models/robot_model.hpp"

namespace nullspace {

class MotionBound {
 public:
  /// extra_radius (m) is added to every shape's extent: use it when a collision space checks
  /// geometry that reaches beyond the model's collision shapes (an inflated cover).
  explicit MotionBound(const RobotModel& model, double extra_radius = 0.0);

  int dof() const { return static_cast<int>(radii_.size()); }
  /// r_j for every joint (dim dof).
  const Eigen::VectorXd& radii() const { return radii_; }
  /// True for continuous joints (their coordinate wraps at ±π).
  bool wraps(int joint) const { return wraps_[joint] != 0; }

  /// b − a per joint; continuous joints take the shorter way round, in [−π, π].
  void difference(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::Ref<const Eigen::VectorXd>& b,
                  Eigen::Ref<Eigen::VectorXd> out) const;
  /// a + s (b − a) with difference(); continuous joints wrapped back into [−π, π).
  void interpolate(const Eigen::Ref<const Eigen::VectorXd>& a, const Eigen::Ref<const Eigen::VectorXd>& b,
                   double s, Eigen::Ref<Eigen::VectorXd> out) const;
  /// d(a, b) = Σ_j r_j |difference_j|, m.
  double distance(const Eigen::Ref<const Eigen::VectorXd>& a,
                  const Eigen::Ref<const Eigen::VectorXd>& b) const;
  /// Σ_j r_j |v_j| for a joint-space velocity or step v, m.
  double weighted_norm(const Eigen::Ref<const Eigen::VectorXd>& v) const { return radii_.dot(v.cwiseAbs()); }

 private:
  Eigen::VectorXd radii_;
  std::vector<char> wraps_;
};

/// Wraps an angle into [−π, π).
double wrap_angle(double a);

}  // namespace nullspace
