#include "nullspace/reactive/velocity_limits.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace nullspace::reactive {

double braking_speed(double distance, double deceleration, double dt) {
  const double a = deceleration;
  if (!std::isfinite(a)) return distance / dt;
  return -a * dt + std::sqrt(a * a * dt * dt + 2.0 * a * std::max(0.0, distance));
}

bool valid_state(const RobotModel& model, const RobotState& state, bool velocity_required) {
  const int n = model.dof();
  if (state.q.size() != n || !state.q.allFinite()) return false;
  if (state.qd.size() == 0) return !velocity_required;
  return state.qd.size() == n && state.qd.allFinite();
}

bool valid_reference(const PoseReference& reference) {
  return reference.X_WD.R.allFinite() && reference.X_WD.p.allFinite() && reference.V_WD.allFinite() &&
         reference.R_WT.allFinite();
}

bool valid_pairs(const RobotModel& model, std::span<const ProximityPair> pairs) {
  for (const ProximityPair& pr : pairs) {
    if (pr.body < 0 || pr.body >= model.num_bodies()) return false;
    if (!std::isfinite(pr.distance) || !pr.p_robot.allFinite() || !pr.normal.allFinite()) return false;
    if (std::abs(pr.normal.squaredNorm() - 1.0) > 1e-3) return false;  // the normal must be a unit vector
  }
  return true;
}

JointVelocityLimits::JointVelocityLimits(const RobotModel& model, double velocity_scale, double dt,
                                         double max_deceleration, const Eigen::VectorXd& max_acceleration)
    : model_(model), dt_(dt), max_deceleration_(max_deceleration) {
  if (!(dt > 0.0)) throw std::invalid_argument("JointVelocityLimits: dt must be positive (expected seconds)");
  if (!(max_deceleration > 0.0)) {
    throw std::invalid_argument("JointVelocityLimits: max_deceleration must be positive (expected rad/s²)");
  }
  const int n = model.dof();
  if (max_acceleration.size() != 0 && max_acceleration.size() != n) {
    throw std::invalid_argument(
        "JointVelocityLimits: max_acceleration has the wrong size (expected the robot's dof)");
  }
  if (max_acceleration.size() != 0 && !(max_acceleration.array() > 0.0).all()) {
    throw std::invalid_argument("JointVelocityLimits: max_acceleration must be positive (expected rad/s²)");
  }
  amax_ = max_acceleration.size() ? max_acceleration
                                  : Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  vmax_ = model.velocity_limits() * velocity_scale;
  lo_ = -vmax_;
  hi_ = vmax_;
  last_ = Eigen::VectorXd::Zero(n);
  low_ = last_;
  high_ = last_;
}

void JointVelocityLimits::set_bounds(const Eigen::VectorXd& q) {
  const int n = model_.dof();
  if (q.size() != n || !q.allFinite()) {
    lo_ = -vmax_;
    hi_ = vmax_;
    return;
  }
  for (int i = 0; i < n; ++i) {
    double lo = -vmax_[i];
    double hi = vmax_[i];
    const double qlo = model_.lower_limits()[i];
    const double qhi = model_.upper_limits()[i];
    const double a = std::min(max_deceleration_, amax_[i]);
    const double m = position_limit_margin(qlo, qhi);
    if (std::isfinite(qlo)) lo = std::max(lo, -braking_speed(std::max(0.0, q[i] - (qlo + m)), a, dt_));
    if (std::isfinite(qhi)) hi = std::min(hi, braking_speed(std::max(0.0, (qhi - m) - q[i]), a, dt_));
    lo_[i] = lo;
    hi_[i] = hi;
  }
}

namespace {

// The largest scale c ∈ [0, 1] with base + c part inside [lo, hi] on every joint, given that some
// c ∈ [0, 1] keeps it inside (the upper end of that interval: a joint whose base is outside
// constrains c from below only, which the caller's known feasible scale satisfies). part(i) gives
// the part's entries.
template <class Part>
double largest_scale(const Eigen::VectorXd& base, Part part, const Eigen::VectorXd& lo,
                     const Eigen::VectorXd& hi) {
  double c = 1.0;
  for (int i = 0; i < base.size(); ++i) {
    const double v = part(i);
    if (v > 0.0) c = std::min(c, (hi[i] - base[i]) / v);
    if (v < 0.0) c = std::min(c, (lo[i] - base[i]) / v);
  }
  return std::max(0.0, c);
}

}  // namespace

JointVelocityLimits::Fit JointVelocityLimits::fit(const Eigen::VectorXd& qd_first,
                                                  const Eigen::VectorXd& qd_task,
                                                  const Eigen::VectorXd& qd_null, Eigen::VectorXd& qd) const {
  const int n = model_.dof();
  const bool first = qd_first.size() == n;
  // qd accumulates the parts in priority order, each scaled into what those before it left.
  qd.setZero(n);
  double s1 = 1.0;
  if (first) {
    // The first part's own scale, but never below the whole task part's: where the rest frees
    // the joints the first part alone would saturate, scaling both alike gives the first more.
    s1 = std::max(largest_scale(
                      qd, [&](int i) { return qd_first[i]; }, lo_, hi_),
                  largest_scale(
                      qd, [&](int i) { return qd_task[i]; }, lo_, hi_));
    qd = s1 * qd_first;
  }
  // The rest: the largest scale that keeps the joints inside (at least s₁ when s₁ came from the
  // whole task part, which keeps them inside).
  const auto rest = [&](int i) { return first ? qd_task[i] - qd_first[i] : qd_task[i]; };
  const double s = largest_scale(qd, rest, lo_, hi_);
  for (int i = 0; i < n; ++i) qd[i] += s * rest(i);
  const double beta = largest_scale(
      qd, [&](int i) { return qd_null[i]; }, lo_, hi_);
  qd += beta * qd_null;
  // The acceleration limit: from the last command towards qd, keeping the change's direction.
  double gamma = 1.0;
  for (int i = 0; i < n; ++i) {
    const double change = std::abs(qd[i] - last_[i]);
    const double room = amax_[i] * dt_;
    if (change > room) gamma = std::min(gamma, room / change);
  }
  if (gamma < 1.0) qd = last_ + gamma * (qd - last_);
  // Within the bounds, but never by a change beyond a_max dt: where the arm has come nearer a
  // position limit than the last command meant (a command applied late, a reading off), the
  // braking it now asks for is taken at a_max and the joint spends part of the limit's margin
  // (kPositionLimitMargin) instead of jumping.
  for (int i = 0; i < n; ++i) {
    const double room = amax_[i] * dt_;
    qd[i] = std::clamp(std::clamp(qd[i], lo_[i], hi_[i]), last_[i] - room, last_[i] + room);
  }
  Fit f;
  f.first_scale = s1;
  f.task_scale = s;
  f.null_scale = beta;
  f.ramp = gamma;
  f.limited = (s1 < 1.0 && qd_first.squaredNorm() > 0.0) || s < 1.0 ||
              (beta < 1.0 && qd_null.squaredNorm() > 0.0) || gamma < 1.0;
  return f;
}

double raise_along_row(const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row,
                       double wanted, const Eigen::VectorXd& lo, const Eigen::VectorXd& hi, double tolerance,
                       Eigen::VectorXd& x) {
  const int n = static_cast<int>(x.size());
  const auto room = [&](int i) {
    if (!(lo[i] <= hi[i])) return false;
    return row[i] > 0.0 ? x[i] < hi[i] : row[i] < 0.0 && x[i] > lo[i];
  };
  double lost = wanted - row.dot(x);
  for (int pass = 0; pass < n && lost > tolerance; ++pass) {
    double norm2 = 0.0;
    for (int i = 0; i < n; ++i) {
      if (room(i)) norm2 += row[i] * row[i];
    }
    if (!(norm2 > 1e-18)) break;
    for (int i = 0; i < n; ++i) {
      if (room(i)) x[i] = std::clamp(x[i] + row[i] / norm2 * lost, lo[i], hi[i]);
    }
    lost = wanted - row.dot(x);
  }
  return std::max(0.0, lost);
}

double restore_rows(const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::VectorXd>& wanted, const Eigen::VectorXd& lo,
                    const Eigen::VectorXd& hi, double tolerance, RowRestoreScratch& scratch,
                    Eigen::VectorXd& x) {
  const int m = static_cast<int>(A.rows()), n = static_cast<int>(x.size());
  auto r = scratch.residual.head(m);
  auto c = scratch.multipliers.head(m);
  auto AF = scratch.A_free.topLeftCorner(m, n);
  auto G = scratch.gram.topLeftCorner(m, m);
  auto dx = scratch.step.head(n);
  auto fixed = scratch.fixed.head(n);
  for (int i = 0; i < n; ++i) fixed[i] = lo[i] <= hi[i] ? 0.0 : 1.0;  // an empty interval: no room
  r.noalias() = wanted - A * x;
  for (int pass = 0; pass < 4 * n + 1 && r.norm() > tolerance; ++pass) {
    int free = 0;
    for (int i = 0; i < n; ++i) {
      if (fixed[i] == 0.0) {
        AF.col(i) = A.col(i);
        ++free;
      } else {
        AF.col(i).setZero();
      }
    }
    if (free == 0) break;
    G.noalias() = AF * AF.transpose();
    G.diagonal().array() += 1e-9 * std::max(G.trace() / m, 1e-12);
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(G);
    if (llt.info() != Eigen::Success) break;
    c = r;
    llt.solveInPlace(c);
    dx.noalias() = AF.transpose() * c;
    // An entry at a bound that the step would push out of it is fixed, and the step solved again.
    bool blocked = false;
    for (int i = 0; i < n; ++i) {
      if (fixed[i] == 0.0 && ((x[i] >= hi[i] && dx[i] > 0.0) || (x[i] <= lo[i] && dx[i] < 0.0))) {
        fixed[i] = 1.0;
        blocked = true;
      }
    }
    if (blocked) continue;
    // Along the step as far as the first bound (so that the residual only shrinks).
    double t = 1.0;
    int first = -1;
    for (int i = 0; i < n; ++i) {
      if (fixed[i] != 0.0 || dx[i] == 0.0) continue;
      const double ti = dx[i] > 0.0 ? (hi[i] - x[i]) / dx[i] : (lo[i] - x[i]) / dx[i];
      if (ti < t) t = ti, first = i;
    }
    for (int i = 0; i < n; ++i) {
      if (fixed[i] == 0.0) x[i] = std::clamp(x[i] + t * dx[i], lo[i], hi[i]);
    }
    if (first >= 0) x[first] = dx[first] > 0.0 ? hi[first] : lo[first];
    r.noalias() = wanted - A * x;
    // A fixed entry whose bound the residual now pulls it away from has room again (the
    // release of an active-set least-squares solver).
    for (int i = 0; i < n; ++i) {
      if (fixed[i] == 0.0 || !(lo[i] <= hi[i])) continue;
      const double g = A.col(i).dot(r);
      if ((x[i] >= hi[i] && g < 0.0) || (x[i] <= lo[i] && g > 0.0)) fixed[i] = 0.0;
    }
  }
  return r.norm();
}

double JointVelocityLimits::raise_along(
    const Eigen::Ref<const Eigen::RowVectorXd, 0, Eigen::InnerStride<>>& row, double wanted,
    Eigen::VectorXd& qd) const {
  for (int i = 0; i < static_cast<int>(qd.size()); ++i) {
    low_[i] = std::max(lo_[i], last_[i] - amax_[i] * dt_);
    high_[i] = std::min(hi_[i], last_[i] + amax_[i] * dt_);
  }
  return raise_along_row(row, wanted, low_, high_, 1e-12, qd);
}

void JointVelocityLimits::decelerate(const RobotState& state, Eigen::VectorXd& qd) {
  const int n = model_.dof();
  const bool measured = state.qd.size() == n && state.qd.allFinite();
  const bool positioned = state.q.size() == n;
  for (int i = 0; i < n; ++i) {
    const double dv = std::min(max_deceleration_, amax_[i]) * dt_;
    // With an acceleration limit the command must not jump: from the last one sent.
    const double v = measured && !std::isfinite(amax_[i]) ? state.qd[i] : last_[i];
    double next = std::copysign(std::max(0.0, std::abs(v) - dv), v);
    if (positioned && std::isfinite(state.q[i])) next = std::clamp(next, lo_[i], hi_[i]);
    qd[i] = next;
  }
  last_ = qd;
}

double yield_weight(double ahead, double safety_distance, double margin, double previous, double dt,
                    double release) {
  const double shortfall = safety_distance + margin - ahead;
  const double target = shortfall <= 0.0 ? 0.0 : margin > 0.0 ? std::min(1.0, shortfall / margin) : 1.0;
  return std::clamp(std::max(target, previous - dt / release), 0.0, 1.0);
}

double JointVelocityLimits::look_ahead(const ObstacleTasks& obstacles, const Eigen::VectorXd& qd, int* worst,
                                       double stop_fraction) const {
  const double t_stop = qd.cwiseAbs().maxCoeff() / max_deceleration_;
  const double horizon = dt_ + stop_fraction * t_stop;
  int index = -1;
  double smallest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < obstacles.size(); ++i) {
    const ObstaclePoint& pt = obstacles.point(i);
    const double ddot = obstacles.normal_jacobian(i).dot(qd);
    const double ahead =
        pt.distance + dt_ * std::min(0.0, ddot - pt.obstacle_rate) + (horizon - dt_) * std::min(0.0, ddot);
    const double d = std::min(pt.distance, ahead);
    if (d < smallest) {
      index = i;
      smallest = d;
    }
  }
  if (worst != nullptr) *worst = index;
  return smallest;
}

int JointVelocityLimits::breach(const ObstacleTasks& obstacles, const Eigen::VectorXd& qd,
                                double safety_distance) const {
  int worst = -1;
  return look_ahead(obstacles, qd, &worst) < safety_distance ? worst : -1;
}

}  // namespace nullspace::reactive
