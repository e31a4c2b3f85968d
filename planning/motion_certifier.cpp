#include "nullspace/planning/motion_certifier.hpp"

#include <algorithm>

namespace nullspace {

MotionCertifier::MotionCertifier(StateChecker& checker, const MotionBound& bound, double margin)
    : checker_(checker), bound_(bound), margin_(margin), q_(bound.dof()) {}

bool MotionCertifier::straight(const Eigen::Ref<const Eigen::VectorXd>& a,
                               const Eigen::Ref<const Eigen::VectorXd>& b, double c_a, double c_b) {
  const double length = bound_.distance(a, b);
  return curve([&](double u, Eigen::VectorXd& q) { bound_.interpolate(a, b, u / length, q); }, length, c_a,
               c_b);
}

bool MotionCertifier::straight_unwrapped(const Eigen::Ref<const Eigen::VectorXd>& a,
                                         const Eigen::Ref<const Eigen::VectorXd>& b, double c_a, double c_b) {
  const double length = bound_.weighted_norm(b - a);
  return curve([&](double u, Eigen::VectorXd& q) { q = a + (u / length) * (b - a); }, length, c_a, c_b);
}

bool MotionCertifier::straight_prefix(const Eigen::Ref<const Eigen::VectorXd>& a,
                                      const Eigen::Ref<const Eigen::VectorXd>& b, double c_a, double c_b,
                                      double& last_fraction, Eigen::Ref<Eigen::VectorXd> last_q) {
  ++stats_.motions;
  last_fraction = 0.0;
  last_q = a;
  const double length = bound_.distance(a, b);
  const bool end_valid = c_b > 0.0;
  const double tau = 0.5 * std::min({margin_, c_a, end_valid ? c_b : margin_});
  if (!(tau > 0.0)) return false;
  if (!(length > 0.0)) return end_valid;
  // Without a valid end, the whole motion must be covered from a (and then it fails at b).
  const double hi = end_valid ? length - (c_b - tau) : length + tau;
  double lo = c_a - tau;
  while (lo < hi) {
    const double u = std::min(lo, length);
    bound_.interpolate(a, b, u / length, q_);
    const double c = clearance(q_, hi - u + tau);
    if (c < 2.0 * tau) return false;
    last_fraction = u / length;
    last_q = q_;
    if (u >= length) return false;  // reached b, which is not valid
    lo = u + (c - tau);
  }
  if (!end_valid) return false;
  if (tau < stats_.lower_bound) stats_.lower_bound = tau;
  return true;
}

}  // namespace nullspace
