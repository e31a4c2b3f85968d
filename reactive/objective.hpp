// The null-space objective that the kinematic, dynamic and multi-task controllers share: the
// weighted gradients of the measures of reactive/measures.hpp,
//     q̇_n = gain · (w_m ∇w − w_c ∇c − w_g ∇(gᵀWg) − w_l ∇H − w_p (q − q_p)),
// with c the condition measure of the tracking task: the lecture's ρ = √(σ_max/σ_min) by default,
// ∇ρ = ∇κ / (2ρ), or κ = σ_max/σ_min itself. Minimising either moves along the same direction
// (ρ is monotone in κ); they differ in how hard the pull is: ∇ρ is ∇κ scaled by 1/(2√κ), so ρ
// pulls less far from a singularity's neighbourhood and a weight means another speed.
// W = diag(1/τ_max,i²) (1 for a joint without an effort limit), so that gᵀWg compares each
// gravity torque with its drive's limit.
#pragma once

#include <Eigen/Core>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/reactive/measures.hpp"

namespace nullspace::reactive {

enum class ConditionMeasure {
  Rho,    // ρ = √(σ_max/σ_min), the lecture's condition number
  Kappa,  // κ = σ_max/σ_min, the usual condition number of numerical analysis
};

const char* to_string(ConditionMeasure measure);

/// q̇_n = gain · (w_m ∇w − w_c ∇c − w_g ∇(gᵀWg) − w_l ∇H − w_p ∇P), capped at max_speed (∞-norm).
struct NullSpaceObjective {
  double gain = 1.0;
  double manipulability = 0.0;    // w_m: maximise √det(J Jᵀ) of the tracking task
  double condition_number = 0.0;  // w_c: minimise the condition measure of the tracking task
  ConditionMeasure condition_measure = ConditionMeasure::Rho;
  double gravity_torque = 0.0;        // w_g: minimise gᵀWg, W = diag(1/τ_max²) (1 for unlimited joints)
  double joint_limits = 0.0;          // w_l: minimise the joint-limit measure
  double posture = 0.0;               // w_p: minimise ½‖q − q_p‖²
  Eigen::VectorXd preferred_posture;  // q_p (dim dof); empty: the middle of the joint ranges
  double max_speed = 1.0;             // rad/s (m/s for prismatic joints)
};

/// The condition measure c of J = T J_W and ∇c (grad may be empty); +inf and a zero gradient when
/// σ_min = 0.
double condition_measure(Measures& measures, ConditionMeasure kind, const Eigen::Ref<const Matrix6Xd>& J_W,
                         const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::Ref<Eigen::VectorXd> grad);

/// Evaluates a NullSpaceObjective for one model. Sized in the constructor; gradient() never
/// allocates and never throws.
class ObjectiveGradient {
 public:
  /// Throws std::invalid_argument when preferred_posture is neither empty nor of size dof.
  ObjectiveGradient(const RobotModel& model, const NullSpaceObjective& objective, int max_task_rows = 6);

  /// gain · (the weighted sum) at q, uncapped: J_W (6 × n) and T (m × 6) are the tracking task's
  /// world Jacobian and row map; data is scratch of the same model (the gravity measure runs
  /// gravity_torque on it). A term whose measure is not finite (a singular J for c) adds nothing.
  void gradient(RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Matrix6Xd>& J_W, const Eigen::Ref<const Eigen::MatrixXd>& T,
                Eigen::Ref<Eigen::VectorXd> out);
  /// The q̇_n that the controllers command: gradient(), then cap().
  void velocity(RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                const Eigen::Ref<const Matrix6Xd>& J_W, const Eigen::Ref<const Eigen::MatrixXd>& T,
                Eigen::Ref<Eigen::VectorXd> out);
  /// Scales v down to the objective's max_speed (∞-norm, keeping its direction) when it is
  /// faster; a v that is not finite becomes zero. Every controller's cap on its q̇_n (the dynamic
  /// controller's after its projection).
  void cap(Eigen::Ref<Eigen::VectorXd> v) const;

  const NullSpaceObjective& objective() const { return objective_; }
  /// q_p as used (the mid-range posture when the objective's is empty).
  const Eigen::VectorXd& preferred_posture() const { return q_pref_; }
  /// W of the gravity measure (dof × dof, diagonal).
  const Eigen::MatrixXd& gravity_weights() const { return Wg_; }

 private:
  const RobotModel& model_;
  NullSpaceObjective objective_;
  Measures measures_;
  Eigen::VectorXd q_pref_, grad_;
  Eigen::MatrixXd Wg_;
};

}  // namespace nullspace::reactive
