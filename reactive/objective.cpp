#include "nullspace/reactive/objective.hpp"

#include <cmath>
#include <stdexcept>

namespace nullspace::reactive {

const char* to_string(ConditionMeasure measure) {
  switch (measure) {
    case ConditionMeasure::Rho:
      return "rho";
    case ConditionMeasure::Kappa:
      return "kappa";
  }
  return "?";
}

double condition_measure(Measures& measures, ConditionMeasure kind, const Eigen::Ref<const Matrix6Xd>& J_W,
                         const Eigen::Ref<const Eigen::MatrixXd>& T, Eigen::Ref<Eigen::VectorXd> grad) {
  const double kappa = measures.condition_number(J_W, T, grad);
  if (kind == ConditionMeasure::Kappa || !std::isfinite(kappa)) return kappa;
  const double rho = std::sqrt(kappa);
  if (grad.size() > 0) grad /= 2.0 * rho;  // ∇ρ = ∇κ / (2ρ)
  return rho;
}

ObjectiveGradient::ObjectiveGradient(const RobotModel& model, const NullSpaceObjective& objective,
                                     int max_task_rows)
    : model_(model), objective_(objective), measures_(model, max_task_rows) {
  const int n = model.dof();
  if (objective.preferred_posture.size() != 0 && objective.preferred_posture.size() != n) {
    throw std::invalid_argument(
        "null-space objective: preferred_posture has the wrong size (expected the robot's dof)");
  }
  grad_ = Eigen::VectorXd::Zero(n);
  q_pref_ = objective.preferred_posture;
  if (q_pref_.size() == 0) {
    q_pref_ = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      const double lo = model.lower_limits()[i];
      const double hi = model.upper_limits()[i];
      q_pref_[i] = std::isfinite(lo) && std::isfinite(hi) ? 0.5 * (lo + hi) : 0.0;
    }
  }
  Wg_ = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    const double e = model.effort_limits()[i];
    Wg_(i, i) = std::isfinite(e) && e > 0.0 ? 1.0 / (e * e) : 1.0;
  }
}

void ObjectiveGradient::gradient(RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Matrix6Xd>& J_W,
                                 const Eigen::Ref<const Eigen::MatrixXd>& T,
                                 Eigen::Ref<Eigen::VectorXd> out) {
  const NullSpaceObjective& o = objective_;
  out.setZero();
  if (o.manipulability != 0.0) {
    measures_.manipulability_cholesky(J_W, T, grad_);
    out += o.manipulability * grad_;
  }
  if (o.condition_number != 0.0) {
    const double c = condition_measure(measures_, o.condition_measure, J_W, T, grad_);
    if (std::isfinite(c)) out -= o.condition_number * grad_;
  }
  if (o.gravity_torque != 0.0) {
    measures_.gravity_torque_norm(model_, data, q, Wg_, grad_);
    out -= o.gravity_torque * grad_;
  }
  if (o.joint_limits != 0.0) {
    joint_limit_measure(model_, q, grad_);
    out -= o.joint_limits * grad_;
  }
  if (o.posture != 0.0) out -= o.posture * (q - q_pref_);
  out *= o.gain;
}

void ObjectiveGradient::velocity(RobotData& data, const Eigen::Ref<const Eigen::VectorXd>& q,
                                 const Eigen::Ref<const Matrix6Xd>& J_W,
                                 const Eigen::Ref<const Eigen::MatrixXd>& T,
                                 Eigen::Ref<Eigen::VectorXd> out) {
  gradient(data, q, J_W, T, out);
  cap(out);
}

void ObjectiveGradient::cap(Eigen::Ref<Eigen::VectorXd> v) const {
  const double max_speed = objective_.max_speed;
  const double peak = v.cwiseAbs().maxCoeff();
  if (peak > max_speed && peak > 0.0) v *= max_speed / peak;
  if (!v.allFinite()) v.setZero();
}

}  // namespace nullspace::reactive
