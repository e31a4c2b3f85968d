// The joint-velocity side shared by the kinematic controllers (reactive/velocity_limits.hpp):
// the bounds approach a position limit no faster than braking can still stop at it, the fitted
// command stays in them with the largest task scale that fits, the acceleration limit ramps the
// command without changing the direction of its change, deceleration removes a_max·dt per tick, and the
// protective stop's look-ahead counts the robot's approach over a period and half a stop but a
// moving obstacle's over one period only. Every expectation is worked out from the definitions.
#include "nullspace/reactive/velocity_limits.hpp"

#include <gtest/gtest.h>

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "nullspace/models/kinematics.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

constexpr double kDt = 0.01;
constexpr double kDecel = 4.0;

RobotModel panda() {
  return RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
}

TEST(JointVelocityLimits, BoundsReachButNeverCrossAPositionLimit) {
  const RobotModel model = panda();
  const int n = model.dof();
  JointVelocityLimits limits(model, 0.5, kDt, kDecel);
  const Eigen::VectorXd vmax = 0.5 * model.velocity_limits();
  Eigen::VectorXd q = 0.5 * (model.lower_limits() + model.upper_limits());
  limits.set_bounds(q);  // mid-range: the velocity limits alone
  EXPECT_TRUE(limits.upper().isApprox(vmax));
  EXPECT_TRUE(limits.lower().isApprox(-vmax));
  // Joint 0 a quarter period's travel below its upper limit, joint 1 past its lower limit.
  const double D = 0.25 * vmax[0] * kDt;
  q[0] = model.upper_limits()[0] - D;
  q[1] = model.lower_limits()[1] - 0.1;
  limits.set_bounds(q);
  // One period at the bound and then braking at kDecel end exactly kPositionLimitMargin short of
  // the limit: v dt + v²/2a = D − margin.
  const double v = limits.upper()[0];
  EXPECT_GT(v, 0.0);
  EXPECT_LT(v, 0.25 * vmax[0]);
  EXPECT_NEAR(v * kDt + v * v / (2.0 * kDecel), D - kPositionLimitMargin, 1e-12);
  EXPECT_DOUBLE_EQ(limits.lower()[0], -vmax[0]);
  EXPECT_DOUBLE_EQ(limits.lower()[1], 0.0);  // never further out
  EXPECT_DOUBLE_EQ(limits.upper()[1], vmax[1]);
  // A configuration that cannot be used: the velocity limits only.
  Eigen::VectorXd bad = q;
  bad[2] = std::numeric_limits<double>::quiet_NaN();
  limits.set_bounds(bad);
  EXPECT_TRUE(limits.upper().isApprox(vmax));
  limits.set_bounds(Eigen::VectorXd::Zero(n + 1));
  EXPECT_TRUE(limits.lower().isApprox(-vmax));
}

// From any speed within the bounds, one period at it and braking at a_max per tick never cross
// the position limit (checked by integrating the discrete stop), over random distances.
TEST(JointVelocityLimits, BrakingFromTheBoundNeverCrossesTheLimit) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> distance(0.0, 0.5), decel(0.5, 40.0), period(1e-4, 2e-2);
  for (int trial = 0; trial < 2000; ++trial) {
    const double D = distance(rng), a = decel(rng), dt = period(rng);
    double v = braking_speed(D, a, dt);
    ASSERT_GE(v, 0.0);
    ASSERT_LE(v, D / dt + 1e-12);
    double x = v * dt;  // the period at v
    while (v > 0.0) {
      v = std::max(0.0, v - a * dt);
      x += v * dt;
    }
    EXPECT_LE(x, D + 1e-12) << "D " << D << " a " << a << " dt " << dt;
  }
  EXPECT_DOUBLE_EQ(braking_speed(0.0, 5.0, 0.01), 0.0);
  EXPECT_DOUBLE_EQ(braking_speed(0.2, std::numeric_limits<double>::infinity(), 0.01), 0.2 / 0.01);
}

// With a_max: each command differs from the last accepted one by at most a_max dt per joint, the
// change points the way the unlimited command lies (q̇ − q̇_prev = γ (q̇* − q̇_prev)), and a
// constant target is reached in the number of ticks the largest change needs.
TEST(JointVelocityLimits, AccelerationLimitRampsTheCommand) {
  const RobotModel model = panda();
  const int n = model.dof();
  const Eigen::VectorXd amax = Eigen::VectorXd::LinSpaced(n, 5.0, 20.0);
  JointVelocityLimits limits(model, 1.0, kDt, kDecel, amax);
  JointVelocityLimits unlimited(model, 1.0, kDt, kDecel);
  const Eigen::VectorXd q = 0.5 * (model.lower_limits() + model.upper_limits());
  limits.set_bounds(q);
  unlimited.set_bounds(q);
  std::mt19937 rng(8);
  Eigen::VectorXd qd(n), target(n), previous = Eigen::VectorXd::Zero(n);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd task = test::random_vector(n, rng, 2.0);
    const Eigen::VectorXd null = test::random_vector(n, rng, 0.5);
    unlimited.fit(task, null, target);
    const JointVelocityLimits::Fit f = limits.fit(task, null, qd);
    const Eigen::VectorXd change = qd - previous;
    for (int i = 0; i < n; ++i) EXPECT_LE(std::abs(change[i]), amax[i] * kDt * (1 + 1e-12));
    EXPECT_LT((change - f.ramp * (target - previous)).norm(), 1e-12);
    EXPECT_EQ(f.limited, f.ramp < 1.0 || f.task_scale < 1.0 || f.null_scale < 1.0);
    limits.accept(qd);
    previous = qd;
  }
  // A constant target: reached after ceil(max_i |Δ_i| / (a_max,i dt)) ticks, not before.
  const Eigen::VectorXd task = 0.3 * model.velocity_limits();
  unlimited.fit(task, zero, target);
  double ticks = 0.0;
  for (int i = 0; i < n; ++i) ticks = std::max(ticks, std::abs(target[i] - previous[i]) / (amax[i] * kDt));
  const int needed = static_cast<int>(std::ceil(ticks - 1e-9));
  for (int k = 1; k <= needed; ++k) {
    limits.fit(task, zero, qd);
    limits.accept(qd);
    EXPECT_EQ((qd - target).norm() < 1e-12, k == needed) << "tick " << k << " of " << needed;
  }
}

TEST(JointVelocityLimits, FitKeepsTheTaskDirectionWithTheLargestScale) {
  const RobotModel model = panda();
  const int n = model.dof();
  JointVelocityLimits limits(model, 1.0, kDt, kDecel);
  std::mt19937 rng(5);
  std::normal_distribution<double> normal(0.0, 2.0);
  Eigen::VectorXd task(n), null(n), qd(n);
  int scaled = 0;
  for (int trial = 0; trial < 500; ++trial) {
    limits.set_bounds(test::random_configuration(model, rng));
    for (int i = 0; i < n; ++i) task[i] = normal(rng), null[i] = normal(rng);
    const JointVelocityLimits::Fit f = limits.fit(task, null, qd);
    ASSERT_GE(f.task_scale, 0.0);
    ASSERT_LE(f.task_scale, 1.0);
    ASSERT_GE(f.null_scale, 0.0);
    ASSERT_LE(f.null_scale, 1.0);
    for (int i = 0; i < n; ++i) {
      ASSERT_GE(qd[i], limits.lower()[i]);
      ASSERT_LE(qd[i], limits.upper()[i]);
    }
    ASSERT_LT((qd - (f.task_scale * task + f.null_scale * null)).cwiseAbs().maxCoeff(), 1e-12);
    // Largest: a slightly larger task scale leaves some joint outside its bounds.
    if (f.task_scale < 1.0) {
      ++scaled;
      const Eigen::VectorXd more = (f.task_scale + 1e-6) * task;
      bool outside = false;
      for (int i = 0; i < n; ++i) outside |= more[i] > limits.upper()[i] || more[i] < limits.lower()[i];
      EXPECT_TRUE(outside) << "trial " << trial;
      EXPECT_TRUE(f.limited);
    }
  }
  EXPECT_GT(scaled, 100);  // the trials did exercise the scaling
  // Inside the bounds: untouched.
  limits.set_bounds(0.5 * (model.lower_limits() + model.upper_limits()));
  task = 0.1 * limits.upper();
  null = -0.1 * limits.upper();
  const JointVelocityLimits::Fit f = limits.fit(task, null, qd);
  EXPECT_EQ(f.task_scale, 1.0);
  EXPECT_EQ(f.null_scale, 1.0);
  EXPECT_FALSE(f.limited);
}

// The part with the higher priority is fitted first: it keeps the larger of the largest scale it
// has alone and the whole task part's, the rest of the task part takes the largest scale left
// after it, the null-space part what is left after both; a zero first part is the two-part fit
// exactly.
// raise_along (the evasive stop's): row·q̇ rises to the wanted value when the joints' room
// allows it, else to the most the room allows (every joint that helps at its bound), never
// leaving the bounds or a_max dt from the last command; a row already at or above it is left.
TEST(JointVelocityLimits, RaiseAlongReachesTheWantedRateOrTheMostTheRoomAllows) {
  const RobotModel model = panda();
  const int n = model.dof();
  const Eigen::VectorXd amax = Eigen::VectorXd::Constant(n, 20.0);
  JointVelocityLimits limits(model, 1.0, kDt, kDecel, amax);
  std::mt19937 rng(19);
  Eigen::VectorXd qd(n);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  int reached = 0, capped = 0;
  for (int trial = 0; trial < 500; ++trial) {
    limits.set_bounds(test::random_configuration(model, rng));
    const Eigen::VectorXd last =
        test::random_vector(n, rng, 1.0).cwiseMax(limits.lower()).cwiseMin(limits.upper());
    limits.accept(last);
    limits.fit(test::random_vector(n, rng, 2.0), zero, qd);  // a command within the bounds and the ramp
    const Eigen::RowVectorXd row = test::random_vector(n, rng, 1.0).transpose();
    Eigen::VectorXd lo(n), hi(n);
    double most = 0.0;
    for (int i = 0; i < n; ++i) {
      lo[i] = std::max(limits.lower()[i], last[i] - amax[i] * kDt);
      hi[i] = std::min(limits.upper()[i], last[i] + amax[i] * kDt);
      most += row[i] * (row[i] > 0.0 ? hi[i] : lo[i]);
    }
    const double before = row.dot(qd);
    const double wanted = before + std::uniform_real_distribution<double>(-0.05, 3.0)(rng);
    const Eigen::VectorXd given = qd;
    const double shortfall = limits.raise_along(row, wanted, qd);
    for (int i = 0; i < n; ++i) {
      ASSERT_GE(qd[i], lo[i] - 1e-12) << "trial " << trial;
      ASSERT_LE(qd[i], hi[i] + 1e-12) << "trial " << trial;
    }
    if (wanted <= before) {
      EXPECT_EQ(qd, given) << "trial " << trial;
    } else if (wanted <= most - 1e-9) {
      EXPECT_NEAR(row.dot(qd), wanted, 1e-9) << "trial " << trial;
      EXPECT_LT(shortfall, 1e-9);
      ++reached;
    } else {
      EXPECT_NEAR(row.dot(qd), most, 1e-9) << "trial " << trial;
      EXPECT_NEAR(shortfall, wanted - most, 1e-9);
      ++capped;
    }
  }
  EXPECT_GT(reached, 50);
  EXPECT_GT(capped, 20);
}

// restore_rows (the dynamic controller's saturation in the null space for the task): x never
// leaves its bounds; the residual never grows; from inside the bounds with a small shortfall, A x
// reaches `wanted` by the least-norm change (the pseudo-inverse's); larger shortfalls, some
// entries starting at a bound, are taken up too where the room allows. Random 2–6 rows over 7
// entries.
TEST(RestoreRows, KeepsTheBoundsAndTakesUpTheRowsByTheLeastNormChange) {
  std::mt19937 rng(29);
  const int n = 7;
  RowRestoreScratch scratch(6, n);
  int exact = 0, solved = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const int m = 2 + static_cast<int>(rng() % 5u);
    const Eigen::MatrixXd A = Eigen::MatrixXd::Random(m, n);
    const Eigen::VectorXd lo =
        -Eigen::VectorXd::Constant(n, 1.0) - test::random_vector(n, rng, 0.5).cwiseAbs();
    const Eigen::VectorXd hi =
        Eigen::VectorXd::Constant(n, 1.0) + test::random_vector(n, rng, 0.5).cwiseAbs();
    Eigen::VectorXd x = test::random_vector(n, rng, 1.0).cwiseMax(lo).cwiseMin(hi);
    const bool small = trial % 2 == 0;  // a small shortfall from inside: taken up unclipped
    const int pinned = small ? 0 : static_cast<int>(rng() % 3u);  // entries that start at a bound
    for (int k = 0; k < pinned; ++k) x[k] = rng() % 2u ? hi[k] : lo[k];
    const Eigen::VectorXd wanted = A * x + test::random_vector(m, rng, small ? 1e-3 : 2.0);
    const Eigen::VectorXd given = x;
    const double before = (wanted - A * x).norm();
    const double left = restore_rows(A, wanted, lo, hi, 1e-12, scratch, x);
    for (int i = 0; i < n; ++i) {
      ASSERT_GE(x[i], lo[i]) << "trial " << trial;
      ASSERT_LE(x[i], hi[i]) << "trial " << trial;
    }
    EXPECT_NEAR(left, (wanted - A * x).norm(), 1e-12);
    EXPECT_LE(left, before + 1e-12) << "trial " << trial;
    if (small) {
      // The least-norm change, as the pseudo-inverse gives it.
      const Eigen::VectorXd dx = A.completeOrthogonalDecomposition().solve(wanted - A * given);
      EXPECT_LT((x - given - dx).norm(), 1e-6 * (1.0 + dx.norm())) << "trial " << trial;
      EXPECT_LT(left, 1e-9) << "trial " << trial;
      ++exact;
    } else if (left < 1e-9) {
      ++solved;
    }
  }
  EXPECT_GT(exact, 150);
  EXPECT_GT(solved, 20) << "larger shortfalls are taken up too, clipping some entries";
}

TEST(JointVelocityLimits, AFirstPartKeepsItsScaleBeforeTheRestOfTheTask) {
  const RobotModel model = panda();
  const int n = model.dof();
  JointVelocityLimits limits(model, 1.0, kDt, kDecel);
  std::mt19937 rng(12);
  Eigen::VectorXd qd(n), two(n), alone(n);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  auto inside = [&](const Eigen::VectorXd& v) {
    for (int i = 0; i < n; ++i)
      if (v[i] > limits.upper()[i] + 1e-12 || v[i] < limits.lower()[i] - 1e-12) return false;
    return true;
  };
  int first_scaled = 0, rest_given_up = 0, uniform_won = 0;
  for (int trial = 0; trial < 500; ++trial) {
    limits.set_bounds(test::random_configuration(model, rng));
    const Eigen::VectorXd first = test::random_vector(n, rng, 1.5);
    const Eigen::VectorXd task = first + test::random_vector(n, rng, 3.0);
    const Eigen::VectorXd null = test::random_vector(n, rng, 1.0);
    const JointVelocityLimits::Fit f = limits.fit(first, task, null, qd);
    ASSERT_TRUE(inside(qd)) << "trial " << trial;
    ASSERT_LT((qd - (f.first_scale * first + f.task_scale * (task - first) + f.null_scale * null))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12);
    // s₁: the larger of the first part's own largest scale and the whole task part's.
    const JointVelocityLimits::Fit a = limits.fit(first, zero, alone);
    const JointVelocityLimits::Fit w = limits.fit(task, zero, alone);
    EXPECT_NEAR(f.first_scale, std::max(a.task_scale, w.task_scale), 1e-12) << "trial " << trial;
    if (w.task_scale >= a.task_scale) {  // s₁ from the whole task part: the rest keeps at least as much
      EXPECT_GE(f.task_scale, w.task_scale - 1e-12) << "trial " << trial;
    }
    uniform_won += w.task_scale > a.task_scale;
    // Largest at each step: a little more of the rest, or of the null-space part, leaves the bounds.
    if (f.task_scale < 1.0) {
      const Eigen::VectorXd more = f.first_scale * first + (f.task_scale + 1e-6) * (task - first);
      EXPECT_FALSE(inside(more)) << "trial " << trial;
    }
    if (f.null_scale < 1.0) {
      const Eigen::VectorXd more = qd + 1e-6 * null;
      EXPECT_FALSE(inside(more)) << "trial " << trial;
    }
    first_scaled += f.first_scale < 1.0;
    rest_given_up += f.task_scale < f.first_scale;
    // With no first part: the two-part fit, bit for bit.
    const JointVelocityLimits::Fit g = limits.fit(zero, task, null, qd);
    const JointVelocityLimits::Fit h = limits.fit(task, null, two);
    EXPECT_EQ(qd, two);
    EXPECT_EQ(g.task_scale, h.task_scale);
    EXPECT_EQ(g.null_scale, h.null_scale);
    EXPECT_EQ(g.first_scale, 1.0);
  }
  EXPECT_GT(first_scaled, 50);    // the trials exercised a first part beyond the bounds
  EXPECT_GT(rest_given_up, 200);  // and the rest given up before it
  EXPECT_GT(uniform_won, 20);     // and the whole task part's scale above the first part's own
}

TEST(JointVelocityLimits, DecelerationRemovesAMaxDtPerTick) {
  const RobotModel model = panda();
  const int n = model.dof();
  JointVelocityLimits limits(model, 1.0, kDt, kDecel);
  RobotState s;
  s.q = 0.5 * (model.lower_limits() + model.upper_limits());
  s.qd = Eigen::VectorXd::Zero(n);
  s.qd[0] = 0.1;
  s.qd[1] = -0.01;  // less than one step from rest
  limits.set_bounds(s.q);
  Eigen::VectorXd qd(n);
  limits.decelerate(s, qd);
  EXPECT_NEAR(qd[0], 0.1 - kDecel * kDt, 1e-15);
  EXPECT_EQ(qd[1], 0.0);
  // No measurement: from the last command.
  RobotState blind = s;
  blind.qd = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  Eigen::VectorXd sent = Eigen::VectorXd::Zero(n);
  sent[2] = -0.5;
  limits.accept(sent);
  limits.decelerate(blind, qd);
  EXPECT_NEAR(qd[2], -0.5 + kDecel * kDt, 1e-15);
  limits.decelerate(blind, qd);  // and on from there
  EXPECT_NEAR(qd[2], -0.5 + 2 * kDecel * kDt, 1e-15);
  // With an acceleration limit: from the last command even with a measurement (which a contact
  // or a drive that lags may have moved away from it), so that the command never jumps.
  JointVelocityLimits ramped(model, 1.0, kDt, kDecel, Eigen::VectorXd::Constant(n, 2.0 * kDecel));
  ramped.set_bounds(s.q);
  ramped.accept(sent);
  ramped.decelerate(s, qd);  // s.qd[2] = 0 was measured; the command was −0.5
  EXPECT_NEAR(qd[2], -0.5 + kDecel * kDt, 1e-15);
  EXPECT_EQ(qd[0], 0.0);  // the command was 0 there, whatever was measured
}

TEST(JointVelocityLimits, ProtectiveStopLooksAheadAPeriodAndHalfAStop) {
  const RobotModel model = panda();
  const int n = model.dof();
  JointVelocityLimits limits(model, 1.0, kDt, kDecel);
  RobotData data(model);
  const Eigen::VectorXd q = 0.5 * (model.lower_limits() + model.upper_limits());
  forward_kinematics(model, data, q);
  ObstacleTasks obstacles(model, 4);
  ActivationParams wide;  // every pair of this test is within the influence distance
  wide.influence_distance = 1.0;
  wide.unity_gain_distance = 0.5;
  // One pair on the last body: the obstacle below its origin, normal +z.
  const int body = model.num_bodies() - 1;
  ProximityPair pr;
  pr.body = body;
  pr.obstacle = 0;
  pr.p_robot = data.X_WB[body].p;
  pr.normal = Eigen::Vector3d::UnitZ();
  const double safety = 0.01;
  pr.distance = 0.05;
  pr.p_obstacle = pr.p_robot - pr.distance * pr.normal;
  obstacles.update(model, data, std::span<const ProximityPair>(&pr, 1), wide);
  ASSERT_EQ(obstacles.size(), 1);
  // A joint velocity, scaled so that the point approaches (ḋ < 0) at 0.2 m/s.
  const double speed = 0.2;
  const Eigen::RowVectorXd Jd = obstacles.normal_jacobian(0);
  int j = 0;
  Jd.cwiseAbs().maxCoeff(&j);
  Eigen::VectorXd qd = Eigen::VectorXd::Zero(n);
  qd[j] = -speed / Jd[j];
  const double t_stop = std::abs(qd[j]) / kDecel;
  const double reach = speed * (kDt + 0.5 * t_stop);  // over the look-ahead
  // The look-ahead is exact: just outside it is fine, just inside it is a breach.
  for (const double margin : {+1e-4, -1e-4}) {
    pr.distance = safety + reach + margin;
    pr.p_obstacle = pr.p_robot - pr.distance * pr.normal;
    obstacles.update(model, data, std::span<const ProximityPair>(&pr, 1), wide);
    EXPECT_EQ(limits.breaches(obstacles, qd, safety), margin < 0) << margin;
    EXPECT_FALSE(limits.breaches(obstacles, -qd, safety)) << "moving away is never a breach";
  }
  // Already closer than the safety distance: a breach whatever the command.
  pr.distance = 0.5 * safety;
  obstacles.update(model, data, std::span<const ProximityPair>(&pr, 1), wide);
  EXPECT_TRUE(limits.breaches(obstacles, Eigen::VectorXd::Zero(n), safety));
  // An obstacle approaching at 2 m/s, the robot at rest: it counts over one period only.
  pr.v_obstacle = Eigen::Vector3d(0, 0, 2.0);
  for (const double margin : {+1e-4, -1e-4}) {
    pr.distance = safety + 2.0 * kDt + margin;
    pr.p_obstacle = pr.p_robot - pr.distance * pr.normal;
    obstacles.update(model, data, std::span<const ProximityPair>(&pr, 1), wide);
    EXPECT_EQ(limits.breaches(obstacles, Eigen::VectorXd::Zero(n), safety), margin < 0) << margin;
  }
}

TEST(JointVelocityLimits, BreachNamesTheCriticalPointThatBreachesWorst) {
  const RobotModel model = panda();
  const int n = model.dof();
  JointVelocityLimits limits(model, 1.0, kDt, kDecel);
  RobotData data(model);
  forward_kinematics(model, data, 0.5 * (model.lower_limits() + model.upper_limits()));
  ActivationParams wide;
  wide.influence_distance = 1.0;
  wide.unity_gain_distance = 0.5;
  const double safety = 0.02;
  // Three pairs on three bodies: clear, inside the safety distance, and deeper inside.
  std::vector<ProximityPair> pairs;
  for (const double d : {0.3, 0.015, 0.005}) {
    ProximityPair pr;
    pr.body = static_cast<int>(pairs.size()) + 3;
    pr.obstacle = 0;
    pr.p_robot = data.X_WB[pr.body].p;
    pr.distance = d;
    pr.p_obstacle = pr.p_robot - d * pr.normal;
    pairs.push_back(pr);
  }
  ObstacleTasks obstacles(model, 4);
  obstacles.update(model, data, pairs, wide);
  ASSERT_EQ(obstacles.size(), 3);
  const int worst = limits.breach(obstacles, Eigen::VectorXd::Zero(n), safety);
  ASSERT_GE(worst, 0);
  EXPECT_EQ(obstacles.point(worst).source, 2) << "the deepest pair, as an index into the input";
  EXPECT_TRUE(limits.breaches(obstacles, Eigen::VectorXd::Zero(n), safety));
  // Only the clear pair: no breach.
  obstacles.update(model, data, std::span<const ProximityPair>(pairs.data(), 1), wide);
  EXPECT_EQ(limits.breach(obstacles, Eigen::VectorXd::Zero(n), safety), -1);
}

TEST(JointVelocityLimits, InputChecks) {
  const RobotModel model = panda();
  const int n = model.dof();
  RobotState s;
  s.q = Eigen::VectorXd::Zero(n);
  EXPECT_TRUE(valid_state(model, s, false));
  EXPECT_FALSE(valid_state(model, s, true));  // no velocity where one is required
  s.qd = Eigen::VectorXd::Zero(n);
  EXPECT_TRUE(valid_state(model, s, true));
  s.qd[3] = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(valid_state(model, s, false));
  s.qd = Eigen::VectorXd::Zero(n - 1);
  EXPECT_FALSE(valid_state(model, s, false));
  PoseReference ref;
  EXPECT_TRUE(valid_reference(ref));
  ref.V_WD[4] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(valid_reference(ref));
  ProximityPair pr;
  pr.body = 1;
  EXPECT_TRUE(valid_pairs(model, std::span<const ProximityPair>(&pr, 1)));
  pr.normal = Eigen::Vector3d(0, 0, 2);  // not a unit vector
  EXPECT_FALSE(valid_pairs(model, std::span<const ProximityPair>(&pr, 1)));
  pr.normal = Eigen::Vector3d::UnitX();
  pr.body = model.num_bodies();
  EXPECT_FALSE(valid_pairs(model, std::span<const ProximityPair>(&pr, 1)));
  EXPECT_THROW(JointVelocityLimits(model, 1.0, 0.0, kDecel), std::invalid_argument);
  EXPECT_THROW(JointVelocityLimits(model, 1.0, kDt, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace nullspace::reactive
