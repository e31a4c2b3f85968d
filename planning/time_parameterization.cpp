#include "nullspace/planning/time_parameterization.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>

namespace nullspace {
using detail::Affine;
using detail::StageBounds;
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTiny = 1e-12;

// −A ≤ alpha·u + beta·x ≤ A for every joint.
template <typename Alpha, typename Beta>
void add_acceleration(const Alpha& alpha, const Beta& beta, const Eigen::VectorXd& A, StageBounds& b) {
  for (Eigen::Index j = 0; j < alpha.size(); ++j) {
    const double al = alpha[j];
    const double be = beta[j];
    if (std::abs(al) > 1e-9) {
      const Affine lo{-A[j] / al, -be / al};
      const Affine hi{A[j] / al, -be / al};
      if (al > 0) {
        b.add(lo, hi);
      } else {
        b.add(hi, lo);
      }
    } else if (std::abs(be) > kTiny) {
      b.x_max = std::min(b.x_max, A[j] / std::abs(be));
    }
  }
}

}  // namespace

namespace detail {

double feasible_max_pairwise(const StageBounds& b, double x_cap) {
  double hi = std::min(x_cap, b.x_max);
  for (int i = 0; i < b.lower_count; ++i) {
    const Affine& l = b.lower[i];
    for (int k = 0; k < b.upper_count; ++k) {
      const Affine& h = b.upper[k];
      // l.c + l.d x ≤ h.c + h.d x  ⇔  (l.d − h.d) x ≤ h.c − l.c
      const double slope = l.d - h.d;
      if (slope > kTiny) hi = std::min(hi, (h.c - l.c) / slope);
    }
  }
  return std::max(0.0, hi);
}

// f(x) = max lower(x) − min upper(x) is convex and f(0) ≤ 0, so a Newton step on the pair
// active at x (taken with f's left slope) lands at or above f's largest root, on the crossing
// of that pair; each step changes the pair, and the one where f no longer exceeds 0 is the pair
// whose crossing the pairwise minimum takes. Typically one pass over the bounds without a
// division (the cap itself is feasible); the pairwise search where rounding leaves it undecided.
double feasible_max(const StageBounds& b, double x_cap) {
  double x = std::min(x_cap, b.x_max);
  if (!std::isfinite(x) || b.lower_count == 0 || b.upper_count == 0) return feasible_max_pairwise(b, x_cap);
  for (int step = 0; step <= b.lower_count + b.upper_count; ++step) {
    int li = 0, hi = 0;
    double lv = b.lower[0].at(x), hv = b.upper[0].at(x);
    for (int i = 1; i < b.lower_count; ++i) {
      const double v = b.lower[i].at(x);
      if (v > lv || (v == lv && b.lower[i].d < b.lower[li].d)) lv = v, li = i;
    }
    for (int k = 1; k < b.upper_count; ++k) {
      const double v = b.upper[k].at(x);
      if (v < hv || (v == hv && b.upper[k].d > b.upper[hi].d)) hv = v, hi = k;
    }
    if (lv <= hv) return std::max(0.0, x);
    if (!(lv > hv)) break;  // NaN
    const Affine& l = b.lower[li];
    const Affine& h = b.upper[hi];
    const double slope = l.d - h.d;
    if (!(slope > kTiny)) break;
    const double next = (h.c - l.c) / slope;
    if (!(next < x)) break;
    x = next;
    if (x <= 0.0) return 0.0;
  }
  return feasible_max_pairwise(b, x_cap);
}

}  // namespace detail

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
  Eigen::VectorXd tmp(n), tmp2(n), d1(n), d2(n);
  for (int i = 1; i < N; ++i) {
    const int a = piece_of[i - 1], b = piece_of[i];
    if (a == b) continue;
    path.eval(a, s[i], tmp, d1, tmp2);
    path.eval(b, s[i], tmp, d2, tmp2);
    if (d1.dot(d2) < 1.0 - 1e-6) rest[i] = 1;
  }
  // Per grid point q and q' (at the last point, from the last stage's piece); per stage q', q''
  // at both ends (from the stage's own piece). One column each.
  Eigen::MatrixXd q(n, N + 1), dq(n, N + 1), dq0(n, N), ddq0(n, N), dq1(n, N), ddq1(n, N);
  for (int i = 0; i < N; ++i) {
    path.eval(piece_of[i], s[i], q.col(i), dq0.col(i), ddq0.col(i));
    path.eval(piece_of[i], s[i + 1], tmp, dq1.col(i), ddq1.col(i));
    dq.col(i) = dq0.col(i);
  }
  path.eval(piece_of[N - 1], s[N], q.col(N), dq.col(N), tmp);
  // Velocity limits on x = ṡ² at each grid point.
  std::vector<double> x_vel(N + 1, kInf);
  for (int i = 0; i <= N; ++i) {
    if (rest[i]) {
      x_vel[i] = 0.0;
      continue;
    }
    for (int j = 0; j < n; ++j) {
      const double d = std::abs(dq(j, i));
      if (d > kTiny) x_vel[i] = std::min(x_vel[i], (options.velocity[j] / d) * (options.velocity[j] / d));
    }
  }
  // Each stage's acceleration bounds, computed once for both passes (room for one more: the
  // next controllable set, which the passes add).
  const int room = 2 * n + 1;
  std::vector<Affine> lower(static_cast<std::size_t>(N) * room), upper(lower.size());
  std::vector<StageBounds> stages(static_cast<std::size_t>(N));
  for (int i = 0; i < N; ++i) {
    StageBounds& b = stages[i];
    b.lower = lower.data() + static_cast<std::ptrdiff_t>(i) * room;
    b.upper = upper.data() + static_cast<std::ptrdiff_t>(i) * room;
    const double delta = s[i + 1] - s[i];
    add_acceleration(dq0.col(i), ddq0.col(i), options.acceleration, b);
    // At the stage's end: q'₁ u + q''₁ (x + 2Δu).
    tmp = dq1.col(i) + 2.0 * delta * ddq1.col(i);
    add_acceleration(tmp, ddq1.col(i), options.acceleration, b);
  }
  // The stage's bounds with the next controllable set [0, next_hi]: 0 ≤ x + 2Δu ≤ next_hi.
  auto stage_bounds = [&](int i, double next_hi) {
    StageBounds b = stages[i];
    const double delta = s[i + 1] - s[i];
    b.add({0.0, -1.0 / (2.0 * delta)}, {next_hi / (2.0 * delta), -1.0 / (2.0 * delta)});
    return b;
  };
  // Backward pass: the largest x at each grid point from which the end can still be reached.
  std::vector<double> K(N + 1, 0.0);
  K[N] = 0.0;
  for (int i = N - 1; i >= 0; --i) K[i] = detail::feasible_max(stage_bounds(i, K[i + 1]), x_vel[i]);
  // Forward pass: the largest admissible acceleration that stays controllable.
  std::vector<double> x(N + 1, 0.0);
  for (int i = 0; i < N; ++i) {
    const StageBounds b = stage_bounds(i, K[i + 1]);
    double lo = -kInf, hi = kInf;
    for (int k = 0; k < b.lower_count; ++k) lo = std::max(lo, b.lower[k].at(x[i]));
    for (int k = 0; k < b.upper_count; ++k) hi = std::min(hi, b.upper[k].at(x[i]));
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
    traj.points[i].q = q.col(i);
    traj.points[i].qd = dq.col(i) * std::sqrt(x[i]);
  }
  return traj;
}

}  // namespace nullspace
