#include "nullspace/reactive/virtual_forces.hpp"

#include <algorithm>
#include <cmath>

namespace nullspace::reactive {

double virtual_force_magnitude(double d, const ActivationParams& activation_params,
                               const VirtualForceParams& p) {
  if (!(d > 0.0)) return p.max_force;  // touching, penetrating or NaN: the safe side
  const double r = std::max(0.0, activation_params.unity_gain_distance / d - 1.0);  // 0 beyond d_m
  const double f = p.nominal_force * (activation(d, activation_params) + r * r);
  return std::min(p.max_force, f);
}

double impedance_acceleration(double d, double d_rate, const ActivationParams& activation_params,
                              const ImpedanceParams& p) {
  if (!(d > 0.0)) return p.max_acceleration;
  const double lambda = activation(d, activation_params);
  if (lambda <= 0.0) return 0.0;
  const double a = p.stiffness * (activation_params.influence_distance - d) - p.damping * d_rate;
  return std::clamp(lambda * a, 0.0, p.max_acceleration);
}

CriticalPointForces::CriticalPointForces(int dof, int max_pairs)
    : f_(max_pairs, 0.0),
      rate_(max_pairs, 0.0),
      tau_(Eigen::VectorXd::Zero(dof)),
      x_(Eigen::VectorXd::Zero(dof)) {}

void CriticalPointForces::clear() {
  count_ = 0;
  max_force_ = 0.0;
  tau_.setZero();
}

void CriticalPointForces::virtual_forces(const ObstacleTasks& points, const VirtualForceParams& params) {
  clear();
  count_ = std::min(points.size(), static_cast<int>(f_.size()));
  for (int i = 0; i < count_; ++i) {
    const ObstaclePoint& pt = points.point(i);
    rate_[i] = 0.0;
    f_[i] = pt.activation > 0.0 ? virtual_force_magnitude(pt.distance, pt.shape, params) : 0.0;
    if (f_[i] == 0.0) continue;
    tau_.noalias() += f_[i] * points.normal_jacobian(i).transpose();
    max_force_ = std::max(max_force_, f_[i]);
  }
}

void CriticalPointForces::impedance(const ObstacleTasks& points, const Eigen::Ref<const Eigen::VectorXd>& qd,
                                    const Eigen::LLT<Eigen::MatrixXd>& H_llt, const ImpedanceParams& params) {
  clear();
  count_ = std::min(points.size(), static_cast<int>(f_.size()));
  for (int i = 0; i < count_; ++i) {
    const ObstaclePoint& pt = points.point(i);
    const auto Jd = points.normal_jacobian(i);
    rate_[i] = Jd.dot(qd) - pt.obstacle_rate;  // ḋ
    f_[i] = 0.0;
    if (!(pt.activation > 0.0)) continue;
    const double a = impedance_acceleration(pt.distance, rate_[i], pt.shape, params);
    if (a <= 0.0) continue;
    x_ = Jd.transpose();
    H_llt.solveInPlace(x_);
    const double inv_mass = Jd.dot(x_);  // J_d H⁻¹ J_dᵀ, 1/kg
    if (!(inv_mass > 1e-12) || !std::isfinite(inv_mass)) continue;
    f_[i] = a / inv_mass;
    tau_.noalias() += f_[i] * Jd.transpose();
    max_force_ = std::max(max_force_, f_[i]);
  }
}

}  // namespace nullspace::reactive
