#include "nullspace/reactive/dynamic_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/velocity_limits.hpp"

namespace nullspace::reactive {

const char* to_string(DynamicStatus status) {
  switch (status) {
    case DynamicStatus::Ok:
      return "ok";
    case DynamicStatus::Limited:
      return "limited";
    case DynamicStatus::Saturated:
      return "saturated";
    case DynamicStatus::InvalidInput:
      return "invalid_input";
    case DynamicStatus::ProtectiveStop:
      return "protective_stop";
  }
  return "?";
}

const char* to_string(DynamicAvoidance avoidance) {
  switch (avoidance) {
    case DynamicAvoidance::None:
      return "none";
    case DynamicAvoidance::VirtualForce:
      return "virtual-force";
    case DynamicAvoidance::Impedance:
      return "impedance";
  }
  return "?";
}

namespace {

constexpr double kRestSpeed = 0.02;  // rad/s (m/s): below it a braking joint is held where it is

}  // namespace

DynamicController::DynamicController(const RobotModel& model, const DynamicControllerOptions& options)
    : model_(model),
      options_(options),
      data_(model),
      pose_(model, options.pose),
      obstacles_(model, std::max(1, options.max_pairs)),
      forces_(model.dof(), std::max(1, options.max_pairs)),
      inv_(6, model.dof()),
      objective_(model, options.null_space),
      llt_(model.dof()) {
  const int n = model.dof();
  const int m = pose_.rows();
  if (options.max_pairs < 1) throw std::invalid_argument("DynamicController: max_pairs must be at least 1");
  if (!(options.dt > 0.0))
    throw std::invalid_argument("DynamicController: dt must be positive (expected seconds)");
  if (!(options.torque_scale > 0.0)) {
    throw std::invalid_argument(
        "DynamicController: torque_scale must be positive (expected a fraction of the limits)");
  }
  if (!(options.max_deceleration > 0.0) || !(options.brake_bandwidth > 0.0)) {
    throw std::invalid_argument("DynamicController: max_deceleration and brake_bandwidth must be positive");
  }
  if (!(options.max_correction_speed > 0.0) || !(options.max_correction_angular_speed > 0.0)) {
    throw std::invalid_argument(
        "DynamicController: max_correction_speed and max_correction_angular_speed must be positive");
  }
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  out_.tau = zero;
  out_.tau_bias = zero;
  out_.tau_task = zero;
  out_.tau_null = zero;
  out_.tau_avoid = zero;
  out_.qdd = zero;
  out_.phi_dot = zero;
  out_.xdd_c = Eigen::VectorXd::Zero(m);
  H_ = Eigen::MatrixXd::Identity(n, n);
  gram_ = Eigen::MatrixXd::Identity(n, n);
  qdd_ = zero;
  qdd_n_ = zero;
  x_ = zero;
  z_ = zero;
  zero_ = zero;
  bias_correction_ = zero;
  w_ = zero;
  base_ = zero;
  q_hold_ = zero;
  q_last_ = zero;
  qd_last_ = zero;
  phi_ = zero;
  delta_ = zero;
  rhs_ = Eigen::VectorXd::Zero(m);
  kp_ = Eigen::VectorXd::Zero(m);
  kv_ = Eigen::VectorXd::Zero(m);
  ki_ = Eigen::VectorXd::Zero(m);
  integral_ = Eigen::VectorXd::Zero(m);
  correction_ = Eigen::VectorXd::Zero(m);
  out_.integral = integral_;
  for (int a = 0, r = 0; a < 6; ++a) {
    if (!options.pose.axes[a]) continue;
    if (a < 3) ++linear_rows_;
    kp_[r] = a < 3 ? options.kp_position : options.kp_orientation;
    kv_[r] = a < 3 ? options.kv_position : options.kv_orientation;
    ki_[r] = a < 3 ? options.ki_position : options.ki_orientation;
    ++r;
  }
  tau_max_ = model.effort_limits() * options.torque_scale;
  vmax_ = model.velocity_limits() * options.velocity_scale;
  const Eigen::VectorXd& a = options.max_acceleration;
  if (a.size() != 0 && (a.size() != n || !(a.array() > 0.0).all())) {
    throw std::invalid_argument(
        "DynamicController: max_acceleration must hold one positive limit per joint (rad/s²)");
  }
  if (!(options.velocity_scale > 0.0)) {
    throw std::invalid_argument("DynamicController: velocity_scale must be positive");
  }
  amax_ = a.size() ? a : Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  qdd_lo_ = Eigen::VectorXd::Constant(n, -std::numeric_limits<double>::infinity());
  qdd_wanted_ = Eigen::VectorXd::Zero(n);
  qdd_torque_ = Eigen::VectorXd::Zero(n);
  task_wanted_ = Eigen::VectorXd::Zero(m);
  task_restore_ = RowRestoreScratch(m, n);
  qdd_hi_ = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  null_acceleration_ = zero;
}

bool DynamicController::valid(const RobotState& state, const PoseReference& reference, const Vector6d& A_WD,
                              std::span<const ProximityPair> pairs) const {
  return valid_state(model_, state, true) && valid_reference(reference) && A_WD.allFinite() &&
         valid_pairs(model_, pairs);
}

double DynamicController::fit(const Eigen::VectorXd& base,
                              const Eigen::Ref<const Eigen::VectorXd>& part) const {
  // The largest s in [0, 1] with |base + s part| ≤ τ_max, never pushing a joint that is already
  // past its limit further out.
  double s = 1.0;
  for (int i = 0; i < static_cast<int>(part.size()); ++i) {
    const double lim = tau_max_[i];
    const double v = part[i];
    if (!std::isfinite(lim) || v == 0.0) continue;
    if (base[i] + v > lim && v > 0.0) s = std::min(s, std::max(0.0, lim - base[i]) / v);
    if (base[i] + v < -lim && v < 0.0) s = std::min(s, std::min(0.0, -lim - base[i]) / v);
  }
  return std::max(0.0, s);
}

namespace {
constexpr double kLimitHorizon = 0.01;     // s, over which a joint's velocity may close on its bound
constexpr double kBrakeTorqueShare = 0.5;  // of a drive's torque beyond the bias, for braking at a limit
constexpr double kMinBrakeShare = 0.1;     // the braking deceleration never planned below this share
}  // namespace

bool DynamicController::keep_joint_limits(const RobotState& state) {
  const int n = model_.dof();
  const double dt = options_.dt;
  out_.limited_joints = 0;
  qdd_wanted_ = out_.qdd;
  for (int i = 0; i < n; ++i) {
    const double v = state.qd[i];
    // The velocity limit is closed on over kLimitHorizon, not in one period: a joint nearing it
    // eases off instead of needing a step in q̈ (and torque) to stop accelerating. The braking
    // speed of a position limit falls as the joint nears it and is followed within the period
    // (braking at a_b ≤ a_max), lest the joint lag behind it past the limit.
    const double horizon = std::max(dt, kLimitHorizon);
    double alo = (-vmax_[i] - v) / horizon, ahi = (vmax_[i] - v) / horizon;
    const double qlo = model_.lower_limits()[i], qhi = model_.upper_limits()[i];
    // The deceleration a position limit is braked for: at most what the drive has left beyond
    // the bias, (τ_max − |b|)/H_ii, halved for what the other joints' accelerations take of it
    // through H's coupling (kBrakeTorqueShare), so that the joint is not brought closer to its
    // limit than its torque can stop it from.
    double brake = std::min(options_.max_deceleration, amax_[i]);
    if (std::isfinite(tau_max_[i]) && H_(i, i) > 0.0) {
      const double available = kBrakeTorqueShare * (tau_max_[i] - std::abs(base_[i])) / H_(i, i);
      brake = std::min(brake, std::max(available, kMinBrakeShare * brake));
    }
    const double m = position_limit_margin(qlo, qhi);
    if (std::isfinite(qlo)) alo = std::max(alo, (-braking_speed(state.q[i] - (qlo + m), brake, dt) - v) / dt);
    if (std::isfinite(qhi)) ahi = std::min(ahi, (braking_speed((qhi - m) - state.q[i], brake, dt) - v) / dt);
    if (alo > ahi) alo = ahi = 0.5 * (alo + ahi);  // too fast for one of the bounds: between them
    // Within a_max; where the interval lies beyond it, the bound of a_max nearest to it.
    alo = std::clamp(alo, -amax_[i], amax_[i]);
    ahi = std::clamp(ahi, -amax_[i], amax_[i]);
    qdd_lo_[i] = alo;
    qdd_hi_[i] = ahi;
    if (out_.qdd[i] < alo || out_.qdd[i] > ahi) ++out_.limited_joints;
  }
  if (out_.limited_joints == 0) return false;
  // Each joint outside its interval is clipped into it; the joints still inside take up what
  // the clipping took from the task's acceleration J q̈ (restore_rows: saturation in the null
  // space, Flacco, De Luca & Khatib, IEEE T-RO 31(3) 2015), so that a self-motion driven into a
  // velocity or position bound gives way instead of pulling the operational point off its path.
  for (int i = 0; i < n; ++i) out_.qdd[i] = std::clamp(out_.qdd[i], qdd_lo_[i], qdd_hi_[i]);
  const Eigen::MatrixXd& J = pose_.jacobian();
  task_wanted_.noalias() = J * qdd_wanted_;
  restore_rows(J, task_wanted_, qdd_lo_, qdd_hi_, 1e-9, task_restore_, out_.qdd);
  recover_avoidance(state);
  // τ = b + γ H q̈ with the largest γ ∈ [0, 1] that keeps the torque limits (fit): q̈ keeps its
  // direction, and stays within the intervals wherever they hold 0. Clipping τ instead would
  // move a light distal joint's q̈ = H⁻¹(τ − b) by a coupling's share of another joint's cut,
  // hundreds of rad/s² out of its interval. Only where the bias alone exceeds a limit is τ
  // clipped (Saturated).
  qdd_torque_.noalias() = H_ * out_.qdd;
  const double gamma = fit(base_, qdd_torque_);
  out_.tau = base_ + gamma * qdd_torque_;
  for (int i = 0; i < n; ++i) {
    const double lim = tau_max_[i];
    if (std::abs(out_.tau[i]) > lim * (1.0 + 1e-12)) ++out_.saturated_joints;
    out_.tau[i] = std::clamp(out_.tau[i], -lim, lim);
  }
  out_.qdd = out_.tau - base_;
  llt_.solveInPlace(out_.qdd);
  return true;
}

// Saturation in the null space for the avoidance (after Flacco, De Luca & Khatib, IEEE T-RO 31(3)
// 2015): clipping a joint's q̈ into its interval also removes that joint's share of the normal
// acceleration the avoidance asked of the critical point that matters most (the one whose
// distance, extrapolated over a whole stop at its present ḋ, is smallest among the active
// pairs), and an arm whose joints are at their velocity limits would then run into the obstacle
// with its avoidance clipped away. What was lost along that normal, J_d (q̈_wanted − q̈), is given
// back by the joints still inside their intervals, in proportion to their share of J_d (the
// least-norm change of those joints), clipped again, for at most n passes. The torque limits
// then apply as to every q̈ of this step (the passes of keep_joint_limits: clipped where they
// must be, counted as Saturated).
double DynamicController::stop_time(const Eigen::VectorXd& qd) const {
  return qd.cwiseAbs().maxCoeff() / std::max(1e-9, options_.max_deceleration);
}

double DynamicController::stop_ahead(int i, const Eigen::VectorXd& qd) const {
  const double t_stop = stop_time(qd);
  const double rate = obstacles_.normal_jacobian(i).dot(qd) - obstacles_.point(i).obstacle_rate;
  return obstacles_.point(i).distance + (options_.dt + t_stop) * std::min(0.0, rate);
}

// The correction term K_v ν v_c of ẍ_c (file comment, step 3), v_c = K_v⁻¹K_p e on the rows with
// K_v > 0 (K_p e as it is on the others), into correction_; out_.time_scale = min(ν_lin, ν_ang).
void DynamicController::correct(const Eigen::VectorXd& e) {
  const int m = static_cast<int>(e.size());
  double lin2 = 0.0, ang2 = 0.0;
  for (int r = 0; r < m; ++r) {
    correction_[r] = kv_[r] > 0.0 ? kp_[r] / kv_[r] * e[r] : 0.0;
    (r < linear_rows_ ? lin2 : ang2) += correction_[r] * correction_[r];
  }
  auto cap = [](double norm2, double limit) {
    return norm2 > limit * limit ? limit / std::sqrt(norm2) : 1.0;
  };
  const double nu_lin = cap(lin2, options_.max_correction_speed);
  const double nu_ang = cap(ang2, options_.max_correction_angular_speed);
  for (int r = 0; r < m; ++r) {
    const double nu = r < linear_rows_ ? nu_lin : nu_ang;
    correction_[r] = kv_[r] > 0.0 ? kv_[r] * nu * correction_[r] : kp_[r] * e[r];
  }
  out_.time_scale = std::min(nu_lin, nu_ang);
}

void DynamicController::recover_avoidance(const RobotState& state) {
  int w = -1;
  double worst = INFINITY;
  for (int i = 0; i < obstacles_.size(); ++i) {
    if (!(obstacles_.point(i).activation > 0.0)) continue;
    const double ahead = stop_ahead(i, state.qd);
    if (ahead < worst) {
      worst = ahead;
      w = i;
    }
  }
  if (w < 0) return;
  const auto Jd = obstacles_.normal_jacobian(w);
  raise_along_row(Jd, Jd.dot(qdd_wanted_), qdd_lo_, qdd_hi_, 1e-9, out_.qdd);  // only a cut-back avoidance
}

void DynamicController::project_null_torque(const Eigen::Ref<const Eigen::VectorXd>& x,
                                            Eigen::Ref<Eigen::VectorXd> y) const {
  // N̄ᵀ = (I − J̄J)ᵀ = H Z Zᵀ with Z the H-orthonormal basis of null(J) (N̄ = Z Zᵀ H).
  const auto Z = inv_.null_basis();
  const auto nz = Z.cols();
  if (!solved_ || nz == 0) {
    y.setZero();
    return;
  }
  auto c = w_.head(nz);
  c.noalias() = Z.transpose() * x;
  z_.noalias() = Z * c;
  y.noalias() = H_ * z_;
}

void DynamicController::self_motion(const Eigen::VectorXd& q) {
  Eigen::VectorXd& phi = out_.phi_dot;
  objective_.gradient(data_, q, pose_.jacobian_world(), pose_.row_map(), phi);
  // Orthogonal projection on null(J) = span(Z): P = Z (ZᵀZ)⁻¹ Zᵀ. The gradient projected by P is
  // an ascent (descent) direction within the null space; projected by the oblique N̄ it need not be.
  const auto Z = inv_.null_basis();
  const auto nz = Z.cols();
  if (nz == 0) {
    phi.setZero();
  } else {
    auto G = gram_.topLeftCorner(nz, nz);
    G.noalias() = Z.transpose() * Z;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(G);
    auto c = w_.head(nz);
    c.noalias() = Z.transpose() * phi;
    llt.solveInPlace(c);
    phi.noalias() = Z * c;
  }
  objective_.cap(phi);
}

void DynamicController::brake(const RobotState& state, bool q_valid, bool qd_valid) {
  const int n = model_.dof();
  have_phi_ = false;  // the self-motion reference and the integral restart after braking
  integral_.setZero();
  out_.integral.setZero();
  out_.tau_null.setZero();
  out_.tau_avoid.setZero();
  out_.tau_task.setZero();
  out_.phi_dot.setZero();
  out_.avoidance_scale = 0.0;
  out_.null_scale = 0.0;
  out_.saturated_joints = 0;
  out_.limited_joints = 0;
  if (q_valid) {
    q_last_ = state.q;
    have_last_ = true;
  }
  if (!have_last_) {  // no configuration ever seen: nothing better than no torque
    out_.tau.setZero();
    out_.qdd.setZero();
    out_.task_scale = 0.0;
    return;
  }
  if (qd_valid) {
    qd_last_ = state.qd;
  } else {
    qd_last_.setZero();
  }
  mass_matrix(model_, data_, q_last_);
  H_ = data_.H;
  base_ = rnea(model_, data_, q_last_, qd_last_, zero_);
  if (options_.compensate_damping) {
    for (int i = 0; i < n; ++i) base_[i] += model_.joints()[i].damping * qd_last_[i];
  }
  out_.tau_bias = base_;
  if (correct_bias_) base_ += bias_correction_;
  if (!have_hold_) {
    q_hold_ = q_last_;
    have_hold_ = true;
  }
  const double w = options_.brake_bandwidth;
  const double a_max = options_.max_deceleration;
  for (int i = 0; i < n; ++i) {
    if (std::abs(qd_last_[i]) > kRestSpeed) q_hold_[i] = q_last_[i];
    const double a = std::min(a_max, amax_[i]);  // braking within the acceleration limits too
    qdd_[i] = std::clamp(-2.0 * w * qd_last_[i] - w * w * (q_last_[i] - q_hold_[i]), -a, a);
  }
  out_.tau_task.noalias() = H_ * qdd_;  // while braking: the braking torque H q̈_b
  const double s = fit(base_, out_.tau_task);
  out_.task_scale = s;
  out_.tau = base_ + s * out_.tau_task;
  for (int i = 0; i < n; ++i) {
    const double lim = tau_max_[i];
    if (std::abs(out_.tau[i]) > lim * (1.0 + 1e-12)) ++out_.saturated_joints;
    out_.tau[i] = std::clamp(out_.tau[i], -lim, lim);
  }
  llt_.compute(H_);
  out_.qdd = out_.tau - base_;
  if (llt_.info() == Eigen::Success) {
    llt_.solveInPlace(out_.qdd);
  } else {
    out_.qdd.setZero();
  }
  solved_ = false;
}

const DynamicOutput& DynamicController::update(const RobotState& state, const PoseReference& reference,
                                               const Vector6d& A_WD, std::span<const ProximityPair> pairs) {
  const int n = model_.dof();
  out_.active_pairs = 0;
  out_.dropped_pairs = 0;
  out_.max_force = 0.0;
  out_.yield = 0.0;
  out_.time_scale = 1.0;
  if (!valid(state, reference, A_WD, pairs)) {
    const bool q_valid = state.q.size() == n && state.q.allFinite();
    const bool qd_valid = state.qd.size() == n && state.qd.allFinite();
    brake(state, q_valid, qd_valid);
    out_.status = DynamicStatus::InvalidInput;
    return out_;
  }
  // A stop a critical point latched may evade (step 2), decided once the pairs are evaluated.
  const bool evading = latched_ && options_.evade && !evade_blocked_ && stop_pair_ >= 0 &&
                       options_.avoidance != DynamicAvoidance::None;
  if (latched_ && !evading) {
    brake(state, true, true);
    out_.status = DynamicStatus::ProtectiveStop;
    return out_;
  }
  const Eigen::VectorXd& q = state.q;
  const Eigen::VectorXd& qd = state.qd;
  q_last_ = q;
  have_last_ = true;

  // Dynamics: H, b = h + g (+ d q̇), and the factorizations.
  mass_matrix(model_, data_, q);
  H_ = data_.H;
  base_ = rnea(model_, data_, q, qd, zero_);  // leaves the poses of q in data_
  if (options_.compensate_damping) {
    for (int i = 0; i < n; ++i) base_[i] += model_.joints()[i].damping * qd[i];
  }
  out_.tau_bias = base_;  // the model's (without the correction)
  if (correct_bias_) base_ += bias_correction_;
  llt_.compute(H_);
  if (llt_.info() != Eigen::Success || !inv_.set_weight(H_)) {
    brake(state, true, true);
    out_.status = DynamicStatus::InvalidInput;
    return out_;
  }

  // Obstacles: the critical points and their forces.
  obstacles_.update(model_, data_, pairs, options_.activation, options_.obstacle_activation);
  out_.active_pairs = obstacles_.active();
  out_.dropped_pairs = obstacles_.dropped();
  out_.min_distance = obstacles_.min_distance();
  if (evading && !obstacles_.obstacle_approaches()) {  // nothing approaches: to rest from here
    brake(state, true, true);
    out_.status = DynamicStatus::ProtectiveStop;
    return out_;
  }
  // The yield (options.yield): μ from the distance the current velocity leads to over one period
  // and a whole stop, d̂ = d + (dt + t_stop) min(0, ḋ − ḋ_obstacle), t_stop = ‖q̇‖∞ / a_b, rising
  // from 0 at d_s + yield_margin to 1 at d_s, released at most dt / yield_release per tick.
  double mu = 0.0;
  if (options_.yield && options_.avoidance != DynamicAvoidance::None) {
    double ahead = INFINITY;
    for (int i = 0; i < obstacles_.size(); ++i) ahead = std::min(ahead, stop_ahead(i, qd));
    mu = yield_weight(ahead, options_.safety_distance, options_.yield_margin, yield_, options_.dt,
                      options_.yield_release);
  }
  if (evading) mu = 1.0;  // the evasive stop: the operational point braked, the forces on the whole arm
  yield_ = mu;
  out_.yield = mu;
  // Task: ẍ_c = ẍ_d + K_v ė + K_p e in the task frame, and q̈_task = J̄ (ẍ_c − J̇q̇).
  pose_.update(model_, data_, evading ? hold_ : reference);
  const int body = model_.frames()[pose_.frame()].body;
  const Vector6d Jdqd = point_jdot_qdot(model_, data_, qd, body, pose_.pose().p);
  Vector6d V_err = evading ? hold_.V_WD : reference.V_WD;
  V_err.noalias() -= pose_.jacobian_world() * qd;
  const Eigen::MatrixXd& T = pose_.row_map();
  out_.xdd_c.noalias() = T * (evading ? Vector6d::Zero() : A_WD);
  rhs_.noalias() = T * V_err;  // ė
  out_.xdd_c += kv_.cwiseProduct(rhs_) + ki_.cwiseProduct(integral_);
  correct(pose_.error());
  out_.xdd_c += correction_;
  if (mu > 0.0) {
    // Yielding: the task's acceleration blends towards braking the operational point to rest,
    // ẍ_c ← (1 − μ) ẍ_c − μ K_v J q̇, so that the arm can give way to the avoidance forces
    // instead of being driven along its path into the obstacle.
    Vector6d V;
    V.noalias() = pose_.jacobian_world() * qd;
    rhs_.noalias() = T * V;
    out_.xdd_c = (1.0 - mu) * out_.xdd_c - mu * kv_.cwiseProduct(rhs_);
  }
  rhs_ = out_.xdd_c;
  rhs_.noalias() -= T * Jdqd;
  inv_.compute(pose_.jacobian(), options_.inverse);
  solved_ = true;
  out_.rank = inv_.rank();
  inv_.solve(rhs_, qdd_);
  out_.tau_task.noalias() = H_ * qdd_;

  switch (options_.avoidance) {
    case DynamicAvoidance::None:
      forces_.clear();
      out_.tau_avoid.setZero();
      break;
    case DynamicAvoidance::VirtualForce:
      forces_.virtual_forces(obstacles_, options_.virtual_force);
      project_null_torque(forces_.torque(), out_.tau_avoid);
      // Yielding: the forces act on the whole arm by μ, not only through the self-motion.
      if (mu > 0.0) out_.tau_avoid = (1.0 - mu) * out_.tau_avoid + mu * forces_.torque();
      break;
    case DynamicAvoidance::Impedance:
      forces_.impedance(obstacles_, qd, llt_, options_.impedance);
      out_.tau_avoid = forces_.torque();
      break;
  }
  out_.max_force = forces_.max_force();

  // Self-motion: q̈_n = K_n (φ̇ − q̇) + K_s N̄ (φ − q), torque N̄ᵀ H q̈_n.
  self_motion(q);
  if (evading) {  // no objective, no pull back to φ: the self-motion is only damped
    out_.phi_dot.setZero();
    have_phi_ = false;
  }
  if (!have_phi_) {
    phi_ = q;
    have_phi_ = true;
  }
  x_ = phi_ - q;
  inv_.project_null(x_, delta_);  // N̄ (φ − q)
  qdd_n_ = options_.null_space.damping * (out_.phi_dot - qd) + options_.null_space.stiffness * delta_;
  if (!evading) qdd_n_ += null_acceleration_;
  x_.noalias() = H_ * qdd_n_;
  project_null_torque(x_, out_.tau_null);

  if (!out_.tau_task.allFinite() || !out_.tau_null.allFinite() || !out_.tau_avoid.allFinite() ||
      !base_.allFinite()) {
    brake(state, true, true);
    out_.status = DynamicStatus::InvalidInput;
    return out_;
  }

  // Torque limits: bias, then avoidance, task and self-motion, each scaled to what is left.
  Eigen::VectorXd& tau = out_.tau;
  tau = base_;
  const double alpha = fit(tau, out_.tau_avoid);
  tau += alpha * out_.tau_avoid;
  const double s = fit(tau, out_.tau_task);
  tau += s * out_.tau_task;
  const double beta = fit(tau, out_.tau_null);
  tau += beta * out_.tau_null;
  out_.avoidance_scale = alpha;
  out_.task_scale = s;
  out_.null_scale = beta;
  out_.saturated_joints = 0;
  for (int i = 0; i < n; ++i) {
    const double lim = tau_max_[i];
    if (std::abs(tau[i]) > lim * (1.0 + 1e-12)) ++out_.saturated_joints;
    tau[i] = std::clamp(tau[i], -lim, lim);
  }
  const bool limited = (alpha < 1.0 && out_.tau_avoid.squaredNorm() > 0.0) || s < 1.0 ||
                       (beta < 1.0 && out_.tau_null.squaredNorm() > 0.0);

  // The joint acceleration the model expects, within the joint limits; the safety check one
  // period and half a stop ahead (the robot's own approach only over the stop: braking does not
  // slow an obstacle down).
  out_.qdd = tau - base_;
  llt_.solveInPlace(out_.qdd);
  const bool joint_limited = options_.max_acceleration.size() != 0 && keep_joint_limits(state);
  const double dt = options_.dt;
  const double half_stop = 0.5 * stop_time(qd);
  const auto ahead_of = [&](int i) {
    const auto Jd = obstacles_.normal_jacobian(i);
    const double approach = Jd.dot(qd);
    return obstacles_.point(i).distance + dt * (approach - obstacles_.point(i).obstacle_rate) +
           0.5 * dt * dt * Jd.dot(out_.qdd) + half_stop * std::min(0.0, approach);
  };
  if (evading) {  // still latched: no integral, the stop is what is reported
    // The evasion gives way to an obstacle that approaches; it must not run the arm into one
    // that does not. A critical point whose obstacle is not approaching and that the evasive
    // command would bring closer, within the safety distance, ends the evasion: the stop brakes
    // from here on.
    for (int i = 0; i < obstacles_.size(); ++i) {
      if (obstacles_.approaches(i)) continue;
      const double ahead = ahead_of(i);
      if (ahead < options_.safety_distance && ahead < obstacles_.point(i).distance) {
        evade_blocked_ = true;
        brake(state, true, true);
        out_.status = DynamicStatus::ProtectiveStop;
        return out_;
      }
    }
    have_hold_ = false;
    have_phi_ = false;
    out_.status = DynamicStatus::ProtectiveStop;
    return out_;
  }
  int breach = -1;  // the critical point that breaches worst
  double worst = options_.safety_distance;
  for (int i = 0; i < obstacles_.size(); ++i) {
    const double d = obstacles_.point(i).distance;
    const double ahead = ahead_of(i);
    if (std::min(d, ahead) < worst) {
      breach = i;
      worst = std::min(d, ahead);
    }
  }
  if (breach >= 0) {
    latched_ = true;
    stop_pair_ = obstacles_.point(breach).source;
    hold_.X_WD = pose_.pose();  // where the evasive stop holds the operational point
    hold_.V_WD.setZero();
    hold_.R_WT = reference.R_WT;
    brake(state, true, true);
    out_.status = DynamicStatus::ProtectiveStop;
    return out_;
  }
  have_hold_ = false;
  phi_ = q + delta_ + dt * out_.phi_dot;
  if (s >= 1.0) {  // anti-windup: no integration while the task torque is scaled down
    const double lim = options_.max_integral;
    for (int r = 0; r < static_cast<int>(integral_.size()); ++r) {
      if (ki_[r] != 0.0) integral_[r] = std::clamp(integral_[r] + dt * pose_.error()[r], -lim, lim);
    }
  }
  out_.integral = integral_;
  if (out_.saturated_joints > 0) {
    out_.status = DynamicStatus::Saturated;
  } else {
    out_.status = limited || joint_limited ? DynamicStatus::Limited : DynamicStatus::Ok;
  }
  return out_;
}

void DynamicController::set_obstacle_activation(int obstacle, const ActivationParams& params) {
  reactive::set_obstacle_activation(options_.obstacle_activation, obstacle, options_.activation, params);
}

}  // namespace nullspace::reactive
