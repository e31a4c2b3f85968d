// The certificate never accepts a motion that touches an obstacle: random motions among the
// obstacles of a MotionBenchMaker shelf, each compared with a dense sampling by the same
// checker, whose clearances must also respect the certificate's lower bound.
#include "nullspace/planning/motion_certifier.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "nullspace/planning/collision_space_checker.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "sphere_checker.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

// The smallest clearance over a dense sampling of the straight motion a → b: every 0.5 mm of
// travel (2 mm under the sanitizers, where this sampling took 4.6 minutes; a coarser sampling
// only makes the checks below weaker, never wrong: the sampled minimum is at least the true one).
double dense_min(test::SphereChecker& checker, const MotionBound& bound, const Eigen::VectorXd& a,
                 const Eigen::VectorXd& b, double upto = 1.0) {
  constexpr double kTravel = test::kSanitized ? 2e-3 : 5e-4;
  const int k = std::max(2, static_cast<int>(std::ceil(bound.distance(a, b) / kTravel)));
  Eigen::VectorXd q(a.size());
  double best = 1e9;
  for (int i = 0; i <= k; ++i) {
    bound.interpolate(a, b, upto * i / k, q);
    best = std::min(best, checker.clearance(q));
  }
  return best;
}

// Valid states near the start and the goal of a MotionBenchMaker shelf problem (inside the
// shelf, where motions pass close to the boards), clearance > 1 mm on `checker`.
std::vector<Eigen::VectorXd> shelf_states(const Scene& scene, StateChecker& checker, std::size_t count,
                                          unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Eigen::VectorXd> states;
  while (states.size() < count) {
    const Eigen::VectorXd& centre = states.size() % 2 ? scene.goal.joints : scene.robot.start;
    const Eigen::VectorXd q = centre + test::random_vector(scene.model.dof(), rng, 0.6);
    bool inside = true;
    for (int j = 0; j < scene.model.dof(); ++j) {
      inside = inside && q[j] > scene.model.lower_limits()[j] && q[j] < scene.model.upper_limits()[j];
    }
    if (inside && checker.clearance(q) > 1e-3) states.push_back(q);
  }
  return states;
}

// The shelf problem's collision space with both of its checkers: the batch path and the scalar one.
struct Shelf {
  Scene scene = load_scene(test::mbm_path("bookshelf_small/mbm-bookshelf_small_panda-0001.yaml"));
  CollisionSpace space = CollisionSpace::build(scene);
  CollisionChecker collision = CollisionChecker::for_scene(scene, space);
  CollisionSpaceChecker batch{collision}, scalar{collision};
  MotionBound bound{scene.model};
  Shelf() { scalar.set_batch(false); }
};

TEST(MotionCertifier, NeverAcceptsAMotionThroughAnObstacle) {
  const Scene scene = load_scene(test::mbm_path("bookshelf_small/mbm-bookshelf_small_panda-0001.yaml"));
  test::SphereChecker checker(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  const MotionBound bound(scene.model);
  MotionCertifier certifier(checker, bound, 0.002);
  int accepted = 0, rejected = 0, colliding = 0;
  // Valid states near the start and the goal (inside the shelf), joined by short and long motions
  // (about 250 of them; 70 under the sanitizers: 52 accepted and 18 colliding with seed 17).
  const std::vector<Eigen::VectorXd> states = shelf_states(scene, checker, test::kSanitized ? 20 : 60, 17);
  for (std::size_t i = 0; i < states.size(); ++i) {
    for (std::size_t j = i + 1; j < states.size(); j += (test::kSanitized ? 3 : 7)) {
      const Eigen::VectorXd &a = states[i], &b = states[j];
      const double ca = checker.clearance(a), cb = checker.clearance(b);
      certifier.reset_stats();
      const bool ok = certifier.straight(a, b, ca, cb);
      const double truth = dense_min(checker, bound, a, b);
      if (truth < 0.0) ++colliding;
      if (ok) {
        ++accepted;
        EXPECT_GT(truth, 0.0) << "accepted a colliding motion " << i << " → " << j;
        EXPECT_GE(truth, certifier.stats().lower_bound - 1e-12);
        EXPECT_GE(certifier.stats().lower_bound, 0.25 * std::min({0.002, ca, cb}));
      } else {
        ++rejected;
      }
      // The prefix version: everything before the last valid fraction is free.
      double fraction = 0.0;
      Eigen::VectorXd last(a.size());
      if (!certifier.straight_prefix(a, b, ca, cb, fraction, last)) {
        EXPECT_GT(dense_min(checker, bound, a, b, fraction), 0.0);
        EXPECT_GE(checker.clearance(last), 0.0);
      }
    }
  }
  // Both outcomes occur, and every colliding motion was among the rejected ones.
  EXPECT_GT(accepted, 10);
  EXPECT_GT(colliding, 10);
  EXPECT_GE(rejected, colliding);
}

// The batch path (thresholds on four configurations at a time) against a dense sampling by an
// independent checker: a motion it accepts keeps the clearance its certificate promises; one it
// refuses comes closer than 2τ somewhere (the rule of the exact path, whose verdicts it matches
// on nearly every motion); it decides every motion itself.
TEST(MotionCertifier, BatchPathNeverAcceptsAMotionThroughAnObstacle) {
  const Scene scene = load_scene(test::mbm_path("bookshelf_small/mbm-bookshelf_small_panda-0001.yaml"));
  const CollisionSpace space = CollisionSpace::build(scene);
  CollisionChecker collision = CollisionChecker::for_scene(scene, space);
  CollisionSpaceChecker checker(collision);
  ASSERT_TRUE(checker.has_batch());
  test::SphereChecker reference(scene.model, scene.world.obstacles, 0.0, &scene.robot.start);
  const MotionBound bound(scene.model);
  constexpr double kMargin = 0.002;
  MotionCertifier certifier(checker, bound, kMargin);
  const std::vector<Eigen::VectorXd> states = shelf_states(scene, checker, test::kSanitized ? 20 : 40, 17);
  int accepted = 0, refused = 0, colliding = 0, agree = 0, motions = 0;
  for (std::size_t i = 0; i < states.size(); ++i) {
    for (std::size_t j = i + 1; j < states.size(); j += (test::kSanitized ? 3 : 7)) {
      const Eigen::VectorXd &a = states[i], &b = states[j];
      const double ca = checker.clearance(a), cb = checker.clearance(b);
      const MotionCertifier::Decision d = certifier.straight_batch(a, b, 0.0);
      ASSERT_NE(d, MotionCertifier::Decision::Unknown) << i << " → " << j;
      const double truth = dense_min(reference, bound, a, b);
      const double tau = 0.5 * std::min({kMargin, ca, cb});
      if (truth < 0.0) ++colliding;
      if (d == MotionCertifier::Decision::Valid) {
        ++accepted;
        EXPECT_GE(truth, tau - 1e-9) << "accepted " << i << " → " << j << " closer than τ";
      } else {
        ++refused;
        EXPECT_LT(truth, 2.0 * tau + 1e-9) << "refused " << i << " → " << j << " that keeps 2τ";
      }
      ++motions;
      agree += (d == MotionCertifier::Decision::Valid) == certifier.straight(a, b, ca, cb);
    }
  }
  EXPECT_GT(accepted, 10);
  EXPECT_GT(colliding, 10);
  EXPECT_GE(refused, colliding);
  EXPECT_GE(agree, motions * 95 / 100) << "batch and exact verdicts differ on more than 5 % of the motions";
}

// curve() measures a wave of gaps at a time: the same certificate, the same checks and the same
// lower bound as one configuration at a time (the batch path switched off).
TEST(MotionCertifier, BatchedCurveEqualsOneConfigurationAtATime) {
  Shelf shelf;
  const Scene& scene = shelf.scene;
  CollisionSpaceChecker &batch = shelf.batch, &scalar = shelf.scalar;
  ASSERT_TRUE(batch.has_batch());
  const MotionBound& bound = shelf.bound;
  MotionCertifier with_batch(batch, bound, 0.002), without(scalar, bound, 0.002);
  for (MotionCertifier* c : {&with_batch, &without}) {
    c->set_capped_queries(false);
    c->set_step_fraction(0.5);
    c->set_tau_fraction(0.25);
  }
  const std::vector<Eigen::VectorXd> states = shelf_states(scene, scalar, test::kSanitized ? 12 : 30, 5);
  int accepted = 0, refused = 0;
  for (std::size_t i = 0; i + 1 < states.size(); ++i) {
    const Eigen::VectorXd &a = states[i], &b = states[i + 1];
    const double ca = scalar.clearance(a), cb = scalar.clearance(b);
    with_batch.reset_stats();
    without.reset_stats();
    const bool x = with_batch.straight_unwrapped(a, b, ca, cb), y = without.straight_unwrapped(a, b, ca, cb);
    ASSERT_EQ(x, y) << i;
    if (x) {
      ++accepted;
      EXPECT_EQ(with_batch.stats().checks, without.stats().checks) << i;
      EXPECT_NEAR(with_batch.stats().lower_bound, without.stats().lower_bound, 1e-12) << i;
      EXPECT_NEAR(with_batch.stats().min_checked, without.stats().min_checked, 1e-12) << i;
    } else {
      ++refused;
    }
  }
  EXPECT_GT(accepted, 3);
  EXPECT_GT(refused, 3);
}

// clearances_along caps each query by a neighbour's clearance plus the bound's distance (the
// clearance is 1-Lipschitz in it): the values are the uncapped ones, on the batch path and on
// the scalar one, for configurations close together (a sampled motion through the shelf, in
// and out of contact) and for configurations far apart.
TEST(MotionCertifier, ClearancesAlongEqualUncappedClearances) {
  Shelf shelf;
  ASSERT_TRUE(shelf.batch.has_batch());
  const int dof = shelf.scene.model.dof();
  const std::vector<Eigen::VectorXd> states = shelf_states(shelf.scene, shelf.scalar, 6, 3);
  std::vector<double> Q;
  Eigen::VectorXd q(dof);
  for (std::size_t i = 0; i + 1 < states.size(); ++i) {
    for (int k = 0; k < 23; ++k) {
      shelf.bound.interpolate(states[i], states[i + 1], k / 23.0, q);
      Q.insert(Q.end(), q.data(), q.data() + q.size());
    }
  }
  for (const Eigen::VectorXd& s : states) Q.insert(Q.end(), s.data(), s.data() + s.size());  // far apart
  const int n = static_cast<int>(Q.size()) / dof;
  const std::vector<double> uncapped_caps(n, std::numeric_limits<double>::infinity());
  int touching = 0;
  for (CollisionSpaceChecker* checker : {&shelf.batch, &shelf.scalar}) {
    MotionCertifier certifier(*checker, shelf.bound, 0.002);
    std::vector<double> along(n), uncapped(n);
    ASSERT_TRUE(
        certifier.clearances_along(Q.data(), n, -std::numeric_limits<double>::infinity(), along.data()));
    ASSERT_TRUE(checker->clearances(Q.data(), n, uncapped_caps.data(),
                                    -std::numeric_limits<double>::infinity(), uncapped.data()));
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(along[i], uncapped[i], 1e-12) << "configuration " << i;
      touching += uncapped[i] < 0.0;
    }
    // Stopping below a threshold: false once one is below it.
    EXPECT_EQ(certifier.clearances_along(Q.data(), n, 0.0, along.data()),
              *std::min_element(uncapped.begin(), uncapped.end()) >= 0.0);
  }
  EXPECT_GT(touching, 0) << "the sampled motions never enter an obstacle: the test would not see a wrong cap";
}

// curves() certifies a chain of curves with every curve's gaps of a wave in one batch: the same
// verdict, checks and lower bound as curve() after curve(), with the timing stage's settings
// (exact queries, half steps, a quarter τ), on the segments of a planned path (certified) and on
// chains of random shelf states (mostly through the boards).
TEST(MotionCertifier, CurvesEqualOneCurveAfterAnother) {
  Shelf shelf;
  const Scene& scene = shelf.scene;
  CollisionSpaceChecker& checker = shelf.batch;
  const MotionBound& bound = shelf.bound;
  Planner planner(scene.model, checker);
  const PlanResult plan = planner.plan(scene.robot.start, {scene.goal.joints});
  ASSERT_EQ(plan.status, PlanStatus::Solved) << plan.message;
  std::vector<std::vector<Eigen::VectorXd>> chains{plan.path};
  for (unsigned seed : {1u, 2u, 3u}) chains.push_back(shelf_states(scene, checker, 5, seed));
  int valid = 0, invalid = 0;
  for (const auto& chain : chains) {
    const int count = static_cast<int>(chain.size()) - 1;
    std::vector<double> c(chain.size()), lengths(static_cast<std::size_t>(count));
    for (std::size_t i = 0; i < chain.size(); ++i) c[i] = checker.clearance(chain[i]);
    for (int k = 0; k < count; ++k) lengths[k] = bound.weighted_norm(chain[k + 1] - chain[k]);
    MotionCertifier together(checker, bound, 0.002), apart(checker, bound, 0.002);
    for (MotionCertifier* m : {&together, &apart}) {
      m->set_capped_queries(false);
      m->set_step_fraction(0.5);
      m->set_tau_fraction(0.25);
    }
    const auto eval = [&](int k, double u, Eigen::VectorXd& q) {
      q = chain[k] + (u / lengths[k]) * (chain[k + 1] - chain[k]);
    };
    const bool x = together.curves(count, eval, lengths.data(), c.data());
    bool y = true;
    for (int k = 0; k < count && y; ++k) {
      y = apart.curve([&](double u, Eigen::VectorXd& q) { eval(k, u, q); }, lengths[k], c[k], c[k + 1]);
    }
    ASSERT_EQ(x, y);
    if (!x) {
      ++invalid;
      continue;
    }
    ++valid;
    EXPECT_EQ(together.stats().checks, apart.stats().checks);
    EXPECT_EQ(together.stats().motions, apart.stats().motions);
    EXPECT_NEAR(together.stats().lower_bound, apart.stats().lower_bound, 1e-12);
    EXPECT_NEAR(together.stats().min_checked, apart.stats().min_checked, 1e-12);
  }
  EXPECT_GE(valid, 1);
  EXPECT_GE(invalid, 1);
}

TEST(MotionCertifier, EndpointsWithoutClearanceAreRefused) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/planar4r.urdf"));
  test::SphereChecker checker(model, {}, 0.0);
  const MotionBound bound(model);
  MotionCertifier certifier(checker, bound, 0.002);
  const Eigen::VectorXd a = Eigen::VectorXd::Zero(4), b = Eigen::VectorXd::Constant(4, 0.1);
  EXPECT_FALSE(certifier.straight(a, b, 0.0, 1.0));
  EXPECT_FALSE(certifier.straight(a, b, 1.0, -0.01));
  EXPECT_TRUE(certifier.straight(a, b, 10.0, 10.0));  // far from everything: no check needed
  EXPECT_EQ(certifier.stats().checks, 0);
}

}  // namespace
}  // namespace nullspace
