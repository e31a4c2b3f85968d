#include "nullspace/planning/motion_bound.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace nullspace {
namespace {

// Largest travel of a joint coordinate from zero (prismatic joints shift their child frame).
double prismatic_travel(const Joint& j) {
  if (j.type != JointType::Prismatic) return 0.0;
  return std::max(std::abs(j.lower), std::abs(j.upper));
}

}  // namespace

double wrap_angle(double a) {
  constexpr double kPi = std::numbers::pi;
  a = std::fmod(a + kPi, 2.0 * kPi);
  if (a < 0.0) a += 2.0 * kPi;
  return a - kPi;
}

MotionBound::MotionBound(const RobotModel& model, double extra_radius)
    : radii_(Eigen::VectorXd::Zero(model.dof())), wraps_(model.dof(), 0) {
  const auto& bodies = model.bodies();
  const auto& joints = model.joints();
  for (int j = 0; j < model.dof(); ++j) {
    wraps_[j] = joints[j].type == JointType::Continuous ? 1 : 0;
    if (joints[j].type == JointType::Prismatic) {
      radii_[j] = 1.0;
      continue;
    }
    const int bj = j + 1;
    const Eigen::Vector3d& axis = bodies[bj].axis;
    auto perp = [&](const Eigen::Vector3d& p) { return (p - p.dot(axis) * axis).norm(); };
    double r = 0.0;
    for (const CollisionShape& s : model.collision_shapes()) {
      if (!model.is_ancestor(bj, s.body)) continue;
      const double extent = bounding_radius(s) + extra_radius;
      double bound = 0.0;
      if (s.body == bj) {
        bound = perp(s.X_BS.p) + extent;
      } else {
        // Walk up from the shape's body to the child of bj: p − o_j = t_1 + R_1 (t_2 + ...), and
        // the component perpendicular to j's axis is at most |perp(t_1)| + |t_2| + ... .
        int b = s.body;
        bound = s.X_BS.p.norm() + extent;
        while (bodies[b].parent != bj) {
          bound += bodies[b].X_PJ.p.norm() + prismatic_travel(joints[b - 1]);
          b = bodies[b].parent;
        }
        bound += perp(bodies[b].X_PJ.p) + prismatic_travel(joints[b - 1]);
      }
      r = std::max(r, bound);
    }
    radii_[j] = r;
  }
}

void MotionBound::difference(const Eigen::Ref<const Eigen::VectorXd>& a,
                             const Eigen::Ref<const Eigen::VectorXd>& b,
                             Eigen::Ref<Eigen::VectorXd> out) const {
  for (int j = 0; j < dof(); ++j) {
    const double d = b[j] - a[j];
    out[j] = wraps_[j] ? wrap_angle(d) : d;
  }
}

void MotionBound::interpolate(const Eigen::Ref<const Eigen::VectorXd>& a,
                              const Eigen::Ref<const Eigen::VectorXd>& b, double s,
                              Eigen::Ref<Eigen::VectorXd> out) const {
  for (int j = 0; j < dof(); ++j) {
    if (wraps_[j]) {
      out[j] = wrap_angle(a[j] + s * wrap_angle(b[j] - a[j]));
    } else {
      out[j] = a[j] + s * (b[j] - a[j]);
    }
  }
}

double MotionBound::distance(const Eigen::Ref<const Eigen::VectorXd>& a,
                             const Eigen::Ref<const Eigen::VectorXd>& b) const {
  double d = 0.0;
  for (int j = 0; j < dof(); ++j) {
    const double dj = b[j] - a[j];
    d += radii_[j] * std::abs(wraps_[j] ? wrap_angle(dj) : dj);
  }
  return d;
}

}  // namespace nullspace
