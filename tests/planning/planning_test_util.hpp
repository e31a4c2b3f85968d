// Shared checks of planned trajectories: an independent dense re-check with FCL and the
// velocity and acceleration limits.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <string>

#include "fcl_checker.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/planning/time_parameterization.hpp"

namespace nullspace::test {

/// Cubic Hermite interpolation between two trajectory points (what a tracker does with t, q, q̇).
inline Eigen::VectorXd hermite(const JointTrajectory::Point& a, const JointTrajectory::Point& b, double s) {
  const double h = b.t - a.t;
  const double h00 = 2 * s * s * s - 3 * s * s + 1, h10 = s * s * s - 2 * s * s + s;
  const double h01 = -2 * s * s * s + 3 * s * s, h11 = s * s * s - s * s;
  return h00 * a.q + h10 * h * a.qd + h01 * b.q + h11 * h * b.qd;
}

struct RecheckResult {
  int samples = 0;
  int collisions = 0;
  double first_collision_t = -1.0;
  double min_distance = 1e9;  // FCL distance over every `distance_every`-th sample
};

/// Samples the trajectory (Hermite between points) so that no joint moves more than max_step
/// (rad) between samples, and checks each sample with FCL.
inline RecheckResult dense_recheck(FclChecker& fcl, const JointTrajectory& traj, double max_step = 0.005,
                                   int distance_every = 10) {
  RecheckResult r;
  auto check = [&](const Eigen::VectorXd& q, double t) {
    if (fcl.in_collision(q)) {
      if (r.collisions++ == 0) r.first_collision_t = t;
    }
    if (r.samples % distance_every == 0) r.min_distance = std::min(r.min_distance, fcl.clearance(q, 1e9));
    ++r.samples;
  };
  if (traj.points.empty()) return r;
  check(traj.points.front().q, 0.0);
  for (std::size_t i = 1; i < traj.points.size(); ++i) {
    const auto& a = traj.points[i - 1];
    const auto& b = traj.points[i];
    const int k = std::max(1, static_cast<int>(std::ceil((b.q - a.q).cwiseAbs().maxCoeff() / max_step)));
    for (int j = 1; j <= k; ++j) {
      const double s = static_cast<double>(j) / k;
      check(hermite(a, b, s), a.t + s * (b.t - a.t));
    }
  }
  return r;
}

/// Re-checks a certified trajectory densely with FCL: no sample in collision, a positive
/// certified clearance, and FCL's distances no smaller than it (it is a lower bound).
inline RecheckResult expect_certified(FclChecker& fcl, const JointTrajectory& traj, double min_clearance) {
  const RecheckResult r = dense_recheck(fcl, traj);
  EXPECT_EQ(r.collisions, 0) << "first at t = " << r.first_collision_t;
  EXPECT_GT(min_clearance, 0.0);
  EXPECT_GE(r.min_distance, min_clearance - 1e-6);
  return r;
}

/// |q̇| within the velocity limits at every point, finite-difference accelerations within the
/// acceleration limits (2 % for the grid), times increasing, at rest at both ends.
inline void expect_within_limits(const JointTrajectory& traj, const TimingOptions& timing) {
  ASSERT_FALSE(traj.points.empty());
  EXPECT_LT(traj.points.front().qd.norm(), 1e-12);
  EXPECT_LT(traj.points.back().qd.norm(), 1e-12);
  for (std::size_t i = 0; i < traj.points.size(); ++i) {
    const auto& p = traj.points[i];
    for (Eigen::Index j = 0; j < p.qd.size(); ++j) {
      ASSERT_LE(std::abs(p.qd[j]), timing.velocity[j] * (1 + 1e-9)) << "point " << i << " joint " << j;
    }
    if (i == 0) continue;
    const auto& a = traj.points[i - 1];
    ASSERT_GT(p.t, a.t) << "point " << i << " q " << p.q.transpose() << " prev " << a.q.transpose() << " qd "
                        << p.qd.transpose() << " / " << a.qd.transpose();
    for (Eigen::Index j = 0; j < p.qd.size(); ++j) {
      ASSERT_LE(std::abs(p.qd[j] - a.qd[j]) / (p.t - a.t), timing.acceleration[j] * 1.02)
          << "point " << i << " joint " << j;
    }
  }
}

}  // namespace nullspace::test
