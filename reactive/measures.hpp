// Performance measures of a redundant robot and their ANALYTIC gradients with respect to q,
// for the null-space velocity q̇_n = ±k ∇p (derivations in docs/theory.md, "Measures").
//
//  - manipulability w = √det(J Jᵀ) = Π σ_i (Yoshikawa, "Manipulability of robotic mechanisms",
//    IJRR 4(2), 1985), ∂w/∂q_k = Σ_i (w/σ_i) u_iᵀ (∂J/∂q_k) v_i;
//  - condition number κ = σ_max/σ_min, ∂κ/∂q_k = (σ_min ∂σ_max − σ_max ∂σ_min)/σ_min²,
//    ∂σ_i/∂q_k = u_iᵀ (∂J/∂q_k) v_i (distinct singular values);
//  - gravity-torque norm p = gᵀ W g, ∇p = 2 (∂g/∂q)ᵀ W g, with ∂g/∂q computed analytically
//    from subtree centres of mass (no finite differences);
//  - joint-limit measure H = (1/2n) Σ ((q_i − q̄_i)/(q_max,i − q_min,i))² (Liégeois, IEEE Trans.
//    SMC 7(12), 1977), to be minimised; continuous joints do not contribute;
//  - distance from a preferred posture P = ½ Σ w_i (q_i − q_p,i)².
//
// The Jacobian measures take the world-frame 6 × n point Jacobian J_W of the operational point
// and a constant row map T (m × 6: axis selection, task-frame rotation) so that J = T J_W.
// ∂J_W/∂q_k comes from the columns of J_W themselves (see jacobian_derivative).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/reactive/svd.hpp"

namespace nullspace::reactive {

/// ∂J/∂q_k for a geometric point Jacobian J (6 × n, rows [linear; angular], world frame, as
/// models' point_jacobian gives: the columns of joints that do not move the point are zero, the
/// others are ordered parents first). With column j = [v_j; ω_j] (ω_j = 0 for a prismatic joint):
///   i ≥ k:  ∂J_i/∂q_k = [ω_k × v_i; ω_k × ω_i]
///   i < k:  ∂J_i/∂q_k = [ω_i × v_k; 0].
void jacobian_derivative(const Eigen::Ref<const Matrix6Xd>& J, int k, Eigen::Ref<Matrix6Xd> dJ);

/// ∇_q f (dim n) of a function f of the point Jacobian J (6 × n) given G = ∂f/∂J (6 × n, same
/// layout), by contracting G with ∂J/∂q_k in O(n) total:
///   ∂f/∂q_k = ω_k · Σ_{i≥k} (v_i × g_i + ω_i × h_i) + v_k · Σ_{i<k} g_i × ω_i,  G_i = [g_i; h_i].
void jacobian_gradient(const Eigen::Ref<const Matrix6Xd>& J, const Eigen::Ref<const Matrix6Xd>& G,
                       Eigen::Ref<Eigen::VectorXd> grad);

/// ∂g/∂q (n × n, symmetric: the Hessian of the potential energy) of the gravity torque g(q).
/// Requires gravity_torque(model, data, q) at the same q (it fills the poses and the subtree
/// masses and first moments this uses). Never allocates.
void gravity_torque_derivative(const RobotModel& model, const RobotData& data,
                               Eigen::Ref<Eigen::MatrixXd> dg_dq);

/// Joint-limit measure of Liégeois (to minimise) and its gradient (dim dof; may be empty).
double joint_limit_measure(const RobotModel& model, const Eigen::Ref<const Eigen::VectorXd>& q,
                           Eigen::Ref<Eigen::VectorXd> grad);

/// ½ Σ w_i (q_i − q_p,i)² and its gradient w ∘ (q − q_p) (w: per-joint weights, dim dof).
double posture_distance(const Eigen::Ref<const Eigen::VectorXd>& q,
                        const Eigen::Ref<const Eigen::VectorXd>& q_pref,
                        const Eigen::Ref<const Eigen::VectorXd>& weights, Eigen::Ref<Eigen::VectorXd> grad);

/// Workspace for the Jacobian and gravity measures; sized once for one model.
class Measures {
 public:
  /// For task Jacobians of up to max_task_rows rows.
  explicit Measures(const RobotModel& model, int max_task_rows = 6);

  /// w = Π σ_i of J = T J_W (= √det(J Jᵀ) for m ≤ n) and ∇w. T: m × 6.
  double manipulability(const Eigen::Ref<const Matrix6Xd>& J_W, const Eigen::Ref<const Eigen::MatrixXd>& T,
                        Eigen::Ref<Eigen::VectorXd> grad);
  /// The same from an SVD of J = T J_W that the caller already has (svd of exactly that matrix).
  double manipulability(const JacobiSvd& svd, const Eigen::Ref<const Matrix6Xd>& J_W,
                        const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::Ref<Eigen::VectorXd> grad);

  /// The same through a Cholesky factor of J Jᵀ (m ≤ n): w = √det(J Jᵀ), ∂w/∂J = w (J Jᵀ)⁻¹ J,
  /// which is w (J⁺)ᵀ; cheaper than an SVD. Falls back to the SVD form when J Jᵀ is not
  /// positive definite (w ≈ 0).
  double manipulability_cholesky(const Eigen::Ref<const Matrix6Xd>& J_W,
                                 const Eigen::Ref<const Eigen::MatrixXd>& T,
                                 Eigen::Ref<Eigen::VectorXd> grad);

  /// κ = σ_max/σ_min of J = T J_W and ∇κ. Returns +inf and a zero gradient when σ_min = 0.
  double condition_number(const Eigen::Ref<const Matrix6Xd>& J_W, const Eigen::Ref<const Eigen::MatrixXd>& T,
                          Eigen::Ref<Eigen::VectorXd> grad);
  double condition_number(const JacobiSvd& svd, const Eigen::Ref<const Matrix6Xd>& J_W,
                          const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::Ref<Eigen::VectorXd> grad);

  /// p = gᵀ W g at q and ∇p = 2 (∂g/∂q)ᵀ W g (W: dof × dof, symmetric). Runs gravity_torque
  /// on data. Never allocates.
  double gravity_torque_norm(const RobotModel& model, RobotData& data,
                             const Eigen::Ref<const Eigen::VectorXd>& q,
                             const Eigen::Ref<const Eigen::MatrixXd>& W, Eigen::Ref<Eigen::VectorXd> grad);

  /// ∂g/∂q of the last gravity_torque_norm call.
  const Eigen::MatrixXd& gravity_derivative() const { return dg_; }

 private:
  JacobiSvd svd_;
  Eigen::MatrixXd J_;   // T J_W
  Eigen::MatrixXd Gt_;  // ∂f/∂J in task rows, m × n
  Matrix6Xd G_;         // ∂f/∂J_W
  Eigen::MatrixXd dg_;  // ∂g/∂q
  Eigen::MatrixXd A_;   // J Jᵀ and its factor
  Eigen::VectorXd Wg_;
};

}  // namespace nullspace::reactive
