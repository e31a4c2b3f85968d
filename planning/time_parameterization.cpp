#include "nullspace/planning/time_parameterization.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace nullspace {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTiny = 1e-12;

// Affine bound c + d·x on u, for a given x = ṡ².
struct Affine {
  double c, d;
  double at(double x) const { return c + d * x; }
};

// The constraints of one stage on (x, u), x = ṡ² at its start and u = s̈ over it.
struct StageBounds {
  std::vector<Affine> lower, upper;  // lower(x) ≤ u ≤ upper(x)
  double x_max = kInf;               // constraints on x alone (velocity, accelerations with q' = 0)
};

// −A ≤ alpha·u + beta·x ≤ A for every joint.
void add_acceleration(const Eigen::VectorXd& alpha, const Eigen::VectorXd& beta, const Eigen::VectorXd& A,
                      StageBounds& b) {
  for (Eigen::Index j = 0; j < alpha.size(); ++j) {
    const double al = alpha[j];
    const double be = beta[j];
    if (std::abs(al) > 1e-9) {
      const Affine lo{-A[j] / al, -be / al};
      const Affine hi{A[j] / al, -be / al};
      if (al > 0) {
        b.lower.push_back(lo);
        b.upper.push_back(hi);
      } else {
        b.lower.push_back(hi);
        b.upper.push_back(lo);
      }
    } else if (std::abs(be) > kTiny) {
      b.x_max = std::min(b.x_max, A[j] / std::abs(be));
    }
  }
}

// The largest x in [0, x_cap] for which some u satisfies every bound of the stage (0 is
// always feasible: u = 0 keeps x at 0, which every next set contains).
double feasible_max(const StageBounds& b, double x_cap) {
  double hi = std::min(x_cap, b.x_max);
  for (const Affine& l : b.lower) {
    for (const Affine& h : b.upper) {
      // l.c + l.d x ≤ h.c + h.d x  ⇔  (l.d − h.d) x ≤ h.c − l.c
      const double k = l.d - h.d;
      if (k > kTiny) hi = std::min(hi, (h.c - l.c) / k);
    }
  }
  return std::max(0.0, hi);
}

}  // namespace

TimingOptions default_timing(const RobotModel& model, double velocity_scale) {
  TimingOptions o;
  o.velocity.resize(model.dof());
  o.acceleration.resize(model.dof());
  for (int j = 0; j < model.dof(); ++j) {
    double v = model.joints()[j].velocity;
    if (!std::isfinite(v) || v <= 0.0) v = kDefaultJointVelocity;
    o.velocity[j] = v * velocity_scale;
    o.acceleration[j] = kDefaultAccelerationPerVelocity * o.velocity[j];
  }
  return o;
}

BlendedPath::BlendedPath(const std::vector<Eigen::VectorXd>& waypoints,
                         const std::vector<double>& deviation) {
  if (waypoints.empty()) throw std::invalid_argument("BlendedPath: no waypoints");
  dof_ = static_cast<int>(waypoints.front().size());
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (!waypoints_.empty() && (waypoints[i] - waypoints_.back()).norm() < 1e-9) continue;
    waypoints_.push_back(waypoints[i]);
    source_.push_back(static_cast<int>(i));
  }
  const int m = static_cast<int>(waypoints_.size());
  // Blend at every inner corner: distance ℓ from the corner to where the arc meets each segment.
  std::vector<double> ell(m, 0.0), radius(m, 0.0);
  for (int k = 1; k + 1 < m; ++k) {
    const Eigen::VectorXd a = waypoints_[k] - waypoints_[k - 1];
    const Eigen::VectorXd b = waypoints_[k + 1] - waypoints_[k];
    const double la = a.norm(), lb = b.norm();
    const double cos_alpha = std::clamp(a.dot(b) / (la * lb), -1.0, 1.0);
    const double alpha = std::acos(cos_alpha);
    const double dev = deviation.empty() ? 0.0 : deviation[source_[k]];
    if (alpha < 1e-9 || dev <= 0.0 || alpha > std::numbers::pi - 1e-3) continue;
    const double half = 0.5 * alpha;
    const double l = std::min({0.5 * la, 0.5 * lb, dev * std::sin(half) / (1.0 - std::cos(half))});
    ell[k] = l;
    radius[k] = l / std::tan(half);
  }
  double s = 0.0;
  Eigen::VectorXd from = waypoints_.front();
  auto add_line = [&](const Eigen::VectorXd& to) {
    const double len = (to - from).norm();
    if (len < 1e-12) return;
    Piece p;
    p.s0 = s;
    p.length = len;
    p.p = from;
    p.u = (to - from) / len;
    pieces_.push_back(std::move(p));
    s += len;
  };
  for (int k = 1; k < m; ++k) {
    if (k + 1 < m && ell[k] > 0.0) {
      const Eigen::VectorXd y1 = (waypoints_[k] - waypoints_[k - 1]).normalized();
      const Eigen::VectorXd y2 = (waypoints_[k + 1] - waypoints_[k]).normalized();
      const Eigen::VectorXd start = waypoints_[k] - ell[k] * y1;
      add_line(start);
      const double alpha = std::acos(std::clamp(y1.dot(y2), -1.0, 1.0));
      Piece arc;
      arc.arc = true;
      arc.corner = k;
      arc.s0 = s;
      arc.radius = radius[k];
      arc.length = radius[k] * alpha;
      arc.p = waypoints_[k] + (y2 - y1).normalized() * (radius[k] / std::cos(0.5 * alpha));
      arc.u = (start - arc.p).normalized();
      arc.w = y1;
      pieces_.push_back(arc);
      s += arc.length;
      from = waypoints_[k] + ell[k] * y2;
    } else {
      add_line(waypoints_[k]);
      from = waypoints_[k];
    }
  }
  length_ = s;
}

void BlendedPath::position(int k, double s, Eigen::Ref<Eigen::VectorXd> q) const {
  const Piece& p = pieces_[k];
  const double t = std::clamp(s - p.s0, 0.0, p.length);
  if (!p.arc) {
    q.noalias() = p.p + t * p.u;
  } else {
    const double phi = t / p.radius;
    q.noalias() = p.p + p.radius * (std::cos(phi) * p.u + std::sin(phi) * p.w);
  }
}

void BlendedPath::eval(int k, double s, Eigen::Ref<Eigen::VectorXd> q, Eigen::Ref<Eigen::VectorXd> dq,
                       Eigen::Ref<Eigen::VectorXd> ddq) const {
  const Piece& p = pieces_[k];
  const double t = std::clamp(s - p.s0, 0.0, p.length);
  if (!p.arc) {
    q.noalias() = p.p + t * p.u;
    dq = p.u;
    ddq.setZero();
  } else {
    const double phi = t / p.radius;
    const double c = std::cos(phi), sn = std::sin(phi);
    q.noalias() = p.p + p.radius * (c * p.u + sn * p.w);
    dq.noalias() = -sn * p.u + c * p.w;
    ddq.noalias() = -(c * p.u + sn * p.w) / p.radius;
  }
}

JointTrajectory time_parameterize(const BlendedPath& path, const TimingOptions& options,
                                  const std::vector<std::string>& joint_names) {
  const int n = path.dof();
  JointTrajectory traj;
  traj.joint_names = joint_names;
  const auto& pieces = path.pieces();
  if (pieces.empty()) {
    traj.points.push_back({0.0, path.waypoints().front(), Eigen::VectorXd::Zero(n)});
    return traj;
  }
  // Grid: every piece boundary, and steps of at most options.step inside pieces. Stage i runs
  // from grid point i to i + 1 inside piece piece_of[i].
  std::vector<double> s;
  std::vector<int> piece_of;
  for (int k = 0; k < static_cast<int>(pieces.size()); ++k) {
    if (pieces[k].length < 1e-9) continue;  // nothing to time (and no room for two stages)
    // At least two stages per piece, so that the motion can start and stop inside one; on arcs,
    // at most 0.1 rad of turn per stage (q' turns with it, and the limits hold at grid points).
    const double h = pieces[k].arc ? std::min(options.step, 0.1 * pieces[k].radius) : options.step;
    const int steps = std::max(2, static_cast<int>(std::ceil(pieces[k].length / h)));
    for (int i = 0; i < steps; ++i) {
      s.push_back(pieces[k].s0 + pieces[k].length * i / steps);
      piece_of.push_back(k);
    }
  }
  if (s.empty()) {
    traj.points.push_back({0.0, path.waypoints().front(), Eigen::VectorXd::Zero(n)});
    return traj;
  }
  s.push_back(path.length());
  const int N = static_cast<int>(s.size()) - 1;  // stages
  // Rest points: the path start and end, and corners where the tangent jumps (no blend).
  std::vector<char> rest(N + 1, 0);
  rest[0] = rest[N] = 1;
  for (int i = 1; i < N; ++i) {
    const int a = piece_of[i - 1], b = piece_of[i];
    if (a == b) continue;
    Eigen::VectorXd q(n), d1(n), d2(n), dd(n);
    path.eval(a, s[i], q, d1, dd);
    path.eval(b, s[i], q, d2, dd);
    if (d1.dot(d2) < 1.0 - 1e-6) rest[i] = 1;
  }
  // Per stage: q', q'' at both ends (from the stage's own piece).
  std::vector<Eigen::VectorXd> q(N + 1, Eigen::VectorXd(n)), dq(N + 1, Eigen::VectorXd(n));
  std::vector<Eigen::VectorXd> dq0(N, Eigen::VectorXd(n)), ddq0(N, Eigen::VectorXd(n));
  std::vector<Eigen::VectorXd> dq1(N, Eigen::VectorXd(n)), ddq1(N, Eigen::VectorXd(n));
  Eigen::VectorXd tmp(n);
  for (int i = 0; i < N; ++i) {
    path.eval(piece_of[i], s[i], q[i], dq0[i], ddq0[i]);
    path.eval(piece_of[i], s[i + 1], tmp, dq1[i], ddq1[i]);
    dq[i] = dq0[i];
  }
  path.eval(piece_of[N - 1], s[N], q[N], dq[N], tmp);
  // Velocity limits on x = ṡ² at each grid point.
  std::vector<double> x_vel(N + 1, kInf);
  for (int i = 0; i <= N; ++i) {
    if (rest[i]) {
      x_vel[i] = 0.0;
      continue;
    }
    for (int j = 0; j < n; ++j) {
      const double d = std::abs(dq[i][j]);
      if (d > kTiny) x_vel[i] = std::min(x_vel[i], (options.velocity[j] / d) * (options.velocity[j] / d));
    }
  }
  auto stage_bounds = [&](int i, double next_hi) {
    StageBounds b;
    const double delta = s[i + 1] - s[i];
    add_acceleration(dq0[i], ddq0[i], options.acceleration, b);
    // At the stage's end: q'₁ u + q''₁ (x + 2Δu).
    add_acceleration(dq1[i] + 2.0 * delta * ddq1[i], ddq1[i], options.acceleration, b);
    // Reach the next controllable set [0, next_hi]: 0 ≤ x + 2Δu ≤ next_hi.
    b.lower.push_back({0.0, -1.0 / (2.0 * delta)});
    b.upper.push_back({next_hi / (2.0 * delta), -1.0 / (2.0 * delta)});
    return b;
  };
  // Backward pass: the largest x at each grid point from which the end can still be reached.
  std::vector<double> K(N + 1, 0.0);
  K[N] = 0.0;
  for (int i = N - 1; i >= 0; --i) K[i] = feasible_max(stage_bounds(i, K[i + 1]), x_vel[i]);
  // Forward pass: the largest admissible acceleration that stays controllable.
  std::vector<double> x(N + 1, 0.0);
  for (int i = 0; i < N; ++i) {
    const StageBounds b = stage_bounds(i, K[i + 1]);
    double lo = -kInf, hi = kInf;
    for (const Affine& l : b.lower) lo = std::max(lo, l.at(x[i]));
    for (const Affine& h : b.upper) hi = std::min(hi, h.at(x[i]));
    const double u = hi >= lo ? hi : lo;  // hi, unless rounding made the interval empty
    const double delta = s[i + 1] - s[i];
    x[i + 1] = std::clamp(x[i] + 2.0 * delta * u, 0.0, K[i + 1]);
  }
  traj.points.resize(N + 1);
  double t = 0.0;
  for (int i = 0; i <= N; ++i) {
    if (i > 0) {
      const double v = std::sqrt(x[i - 1]) + std::sqrt(x[i]);
      const double delta = s[i] - s[i - 1];
      t += v > kTiny ? 2.0 * delta / v : 0.0;
    }
    traj.points[i].t = t;
    traj.points[i].q = q[i];
    traj.points[i].qd = dq[i] * std::sqrt(x[i]);
  }
  return traj;
}

}  // namespace nullspace
