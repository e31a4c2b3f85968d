// Blended paths are continuous and tangent-continuous; their timing respects the limits,
// starts and ends at rest, and is as fast as bang-bang on a straight line.
#include "nullspace/planning/time_parameterization.hpp"

#include <gtest/gtest.h>

#include <random>

#include "test_util.hpp"

namespace nullspace {
namespace {

std::vector<Eigen::VectorXd> random_waypoints(int n, int count, std::mt19937& rng) {
  std::vector<Eigen::VectorXd> w;
  for (int i = 0; i < count; ++i) w.push_back(test::random_vector(n, rng, 2.0));
  return w;
}

TimingOptions random_limits(int n, std::mt19937& rng) {
  TimingOptions o;
  o.velocity = (test::random_vector(n, rng, 1.0).array() + 1.5).matrix();      // 0.5 .. 2.5
  o.acceleration = (test::random_vector(n, rng, 2.0).array() + 3.0).matrix();  // 1 .. 5
  return o;
}

TEST(BlendedPath, IsContinuousAndTangentContinuousAndStaysNearTheCorners) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 7;
    const auto w = random_waypoints(n, 6, rng);
    const double dev = 0.2;
    const BlendedPath path(w, std::vector<double>(w.size(), dev));
    Eigen::VectorXd q0(n), d0(n), dd0(n), q1(n), d1(n), dd1(n);
    const auto& pieces = path.pieces();
    ASSERT_FALSE(pieces.empty());
    path.eval(0, 0.0, q0, d0, dd0);
    EXPECT_LT((q0 - w.front()).norm(), 1e-12);
    path.eval(static_cast<int>(pieces.size()) - 1, path.length(), q1, d1, dd1);
    EXPECT_LT((q1 - w.back()).norm(), 1e-9);
    for (std::size_t k = 1; k < pieces.size(); ++k) {
      path.eval(static_cast<int>(k) - 1, pieces[k].s0, q0, d0, dd0);
      path.eval(static_cast<int>(k), pieces[k].s0, q1, d1, dd1);
      EXPECT_LT((q0 - q1).norm(), 1e-9);
      EXPECT_LT((d0 - d1).norm(), 1e-9);
      EXPECT_NEAR(d1.norm(), 1.0, 1e-9);
    }
    // Each arc's q'' is its curvature (1/r) times a unit vector, and q' ⟂ q''.
    for (std::size_t k = 0; k < pieces.size(); ++k) {
      if (!pieces[k].arc) continue;
      path.eval(static_cast<int>(k), pieces[k].s0 + 0.3 * pieces[k].length, q0, d0, dd0);
      EXPECT_NEAR(dd0.norm(), 1.0 / pieces[k].radius, 1e-9);
      EXPECT_NEAR(d0.dot(dd0), 0.0, 1e-9);
      // The arc's midpoint is within the allowed deviation of its corner.
      path.position(static_cast<int>(k), pieces[k].s0 + 0.5 * pieces[k].length, q0);
      EXPECT_LE((q0 - path.waypoints()[pieces[k].corner]).norm(), dev + 1e-9);
    }
  }
}

TEST(TimeParameterization, RespectsVelocityAndAccelerationLimitsFromRestToRest) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    const int n = 7;
    const auto w = random_waypoints(n, 5, rng);
    TimingOptions opt = random_limits(n, rng);
    opt.step = 0.01;
    const BlendedPath path(w, std::vector<double>(w.size(), trial % 4 == 0 ? 0.0 : 0.1));
    const JointTrajectory traj = time_parameterize(path, opt, {});
    ASSERT_GE(traj.points.size(), 2u);
    EXPECT_LT(traj.points.front().qd.norm(), 1e-12);
    EXPECT_LT(traj.points.back().qd.norm(), 1e-12);
    EXPECT_LT((traj.points.front().q - w.front()).norm(), 1e-12);
    EXPECT_LT((traj.points.back().q - w.back()).norm(), 1e-9);
    for (std::size_t i = 0; i < traj.points.size(); ++i) {
      const auto& p = traj.points[i];
      for (int j = 0; j < n; ++j) EXPECT_LE(std::abs(p.qd[j]), opt.velocity[j] * (1 + 1e-9)) << "point " << i;
      if (i == 0) continue;
      const auto& a = traj.points[i - 1];
      const double dt = p.t - a.t;
      ASSERT_GT(dt, 0.0) << "point " << i;
      for (int j = 0; j < n; ++j) {
        EXPECT_LE(std::abs(p.qd[j] - a.qd[j]) / dt, opt.acceleration[j] * 1.02)
            << "point " << i << " joint " << j;
      }
      // Positions agree with the velocities (trapezoidal rule), to the grid's accuracy.
      const Eigen::VectorXd predicted = a.q + 0.5 * dt * (a.qd + p.qd);
      EXPECT_LT((predicted - p.q).norm(), 2e-3 * std::max(1.0, (p.q - a.q).norm() * 100)) << "point " << i;
    }
    if (trial % 4 == 0) {
      // No blends: the motion stops at every corner.
      for (std::size_t k = 1; k + 1 < w.size(); ++k) {
        double best = 1e9, speed = 0;
        for (const auto& p : traj.points) {
          const double d = (p.q - w[k]).norm();
          if (d < best) best = d, speed = p.qd.norm();
        }
        EXPECT_LT(best, 1e-9);
        EXPECT_LT(speed, 1e-9);
      }
    }
  }
}

TEST(TimeParameterization, MatchesBangBangOnAStraightLine) {
  for (double length : {0.05, 0.5, 3.0}) {
    TimingOptions opt;
    opt.velocity = Eigen::VectorXd::Constant(1, 1.2);
    opt.acceleration = Eigen::VectorXd::Constant(1, 2.0);
    opt.step = 0.001;
    std::vector<Eigen::VectorXd> w{Eigen::VectorXd::Zero(1), Eigen::VectorXd::Constant(1, length)};
    const JointTrajectory traj = time_parameterize(BlendedPath(w, {}), opt, {"j"});
    const double v = 1.2, a = 2.0;
    const double expected = length >= v * v / a ? length / v + v / a : 2.0 * std::sqrt(length / a);
    EXPECT_NEAR(traj.duration(), expected, 0.01 * expected) << "length " << length;
    EXPECT_EQ(traj.joint_names, std::vector<std::string>{"j"});
  }
}

// The Newton search of a stage's largest feasible ṡ² finds what the pair-by-pair minimum
// finds, on random stages shaped like the timing's: two acceleration bounds per joint at each
// end of the stage (−A ≤ α u + β x ≤ A), the next controllable set, repeated bounds (ties),
// caps that bind and caps that do not.
TEST(TimeParameterization, FeasibleMaxEqualsThePairwiseSearch) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<detail::Affine> lower(64), upper(64);
  int at_cap = 0, inside = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    detail::StageBounds b;
    b.lower = lower.data();
    b.upper = upper.data();
    const int n = 1 + trial % 7;
    for (int j = 0; j < 2 * n; ++j) {
      const double alpha = uniform(rng), beta = 3.0 * uniform(rng), A = 0.5 + 4.0 * std::abs(uniform(rng));
      if (std::abs(alpha) < 1e-3) continue;
      const detail::Affine lo{-A / alpha, -beta / alpha}, hi{A / alpha, -beta / alpha};
      alpha > 0 ? b.add(lo, hi) : b.add(hi, lo);
      if (trial % 11 == 0) alpha > 0 ? b.add(lo, hi) : b.add(hi, lo);  // the same bound twice
    }
    const double delta = 0.001 + 0.02 * std::abs(uniform(rng)), next = 4.0 * std::abs(uniform(rng));
    b.add({0.0, -1.0 / (2.0 * delta)}, {next / (2.0 * delta), -1.0 / (2.0 * delta)});
    if (trial % 13 == 0) b.x_max = std::abs(uniform(rng));
    const double cap = trial % 3 == 0 ? 1e6 : 10.0 * std::abs(uniform(rng));
    const double newton = detail::feasible_max(b, cap), pairwise = detail::feasible_max_pairwise(b, cap);
    ASSERT_NEAR(newton, pairwise, 1e-12 * (1.0 + pairwise)) << "trial " << trial;
    if (pairwise == std::min(cap, b.x_max)) {
      ++at_cap;
    } else {
      ++inside;
    }
  }
  EXPECT_GT(at_cap, 1000);
  EXPECT_GT(inside, 5000);
}

}  // namespace
}  // namespace nullspace
