// Forces on the critical points of the robot for obstacle avoidance at the dynamic level (the
// lecture's "Obstacle avoidance using virtual forces" and "... using impedance control"; Khatib,
// "Real-time obstacle avoidance for manipulators and mobile robots", IJRR 5(1), 1986). For every
// evaluated proximity pair i with distance d_i, unit normal n_i (from the obstacle to the robot)
// and J_d,i = n_iᵀ J_o,i (1 × n, J_o,i the linear rows of the critical point's Jacobian), the
// force F_o,i = f_i n_i acts at the critical point and maps to τ_o = Σ J_o,iᵀ F_o,i = Σ f_i J_d,iᵀ.
//
// Two shapings of the magnitude f_i, both through the kinematic level's activation λ(d)
// (reactive/activation.hpp, influence distance d_o, unity-gain distance d_m):
//  - virtual force:  f(d) = f_nom (λ(d) + max(0, d_m/d − 1)²), capped at f_max (f_max for
//    d ≤ 0): C¹ (below the cap), zero beyond d_o, λ(d) f_nom in the transition zone, f_nom at d_m,
//    then growing like 1/d² as the point closes in (2 f_nom at d_m/2);
//  - impedance:      f = m_d a, a = λ(d) max(0, K (d_o − d) − D ḋ), capped at a_max, with
//    m_d = (J_d H⁻¹ J_dᵀ)⁻¹ the robot's apparent mass at the critical point along n: the point
//    then responds (decoupled from the others) like the mass–spring–damper d̈ + λD ḋ + λK d =
//    λK d_o, never pulling towards the obstacle.
// Sized once; nothing allocates or throws after construction.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <vector>

#include "nullspace/reactive/activation.hpp"
#include "nullspace/reactive/tasks.hpp"

namespace nullspace::reactive {

struct VirtualForceParams {
  double nominal_force = 30.0;  // f_nom: the force at the unity-gain distance, N
  double max_force = 300.0;     // f_max, N
};

struct ImpedanceParams {
  double stiffness = 400.0;        // K: acceleration per metre inside d_o, 1/s²
  double damping = 40.0;           // D: 1/s
  double max_acceleration = 60.0;  // a_max, m/s²
};

/// f(d) ≥ 0 of the virtual force, N.
double virtual_force_magnitude(double d, const ActivationParams& activation, const VirtualForceParams& p);

/// a(d, ḋ) ≥ 0 of the impedance, m/s² (ḋ: rate of the distance, m/s, negative when approaching).
double impedance_acceleration(double d, double d_rate, const ActivationParams& activation,
                              const ImpedanceParams& p);

/// The forces on the critical points and their joint torque τ_o = Σ J_o,iᵀ F_o,i (unprojected).
class CriticalPointForces {
 public:
  CriticalPointForces(int dof, int max_pairs);

  /// Virtual forces from the evaluated pairs of `points` (ObstacleTasks::update done), each
  /// shaped by the activation its pair was evaluated with (ObstaclePoint::shape: the default one
  /// or its obstacle's own).
  void virtual_forces(const ObstacleTasks& points, const VirtualForceParams& params);
  /// Impedance forces: qd the joint velocity (dim dof), H_llt the Cholesky factor of the mass
  /// matrix of the same state (for the apparent masses). Points whose J_d is zero get no force.
  void impedance(const ObstacleTasks& points, const Eigen::Ref<const Eigen::VectorXd>& qd,
                 const Eigen::LLT<Eigen::MatrixXd>& H_llt, const ImpedanceParams& params);
  /// No forces.
  void clear();

  int size() const { return count_; }
  /// f_i of point i (N) and the rate ḋ_i = J_d,i q̇ (m/s; impedance only, else 0).
  double force(int i) const { return f_[i]; }
  double distance_rate(int i) const { return rate_[i]; }
  double max_force() const { return max_force_; }
  /// τ_o (dim dof).
  const Eigen::VectorXd& torque() const { return tau_; }

 private:
  std::vector<double> f_, rate_;
  Eigen::VectorXd tau_, x_;
  int count_ = 0;
  double max_force_ = 0.0;
};

}  // namespace nullspace::reactive
