// The sampled self-collision matrix (MoveIt's setup assistant's rules): on arms built here whose
// pair distances are known in closed form, every verdict, the contact fractions, the never
// margin, same seed same bytes, and the SRDF it writes read back into the collision checker;
// on the real Panda with its meshes, no "never" pair touches in an independent set of samples.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "nullspace/models/error.hpp"
#include "nullspace/models/srdf.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/self_collision_matrix.hpp"
#include "nullspace/world/simulation.hpp"
#include "temp_dir.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string sphere(double r, double x, double y = 0.0, double z = 0.0) {
  return "<collision><origin xyz=\"" + std::to_string(x) + " " + std::to_string(y) + " " + std::to_string(z) +
         "\"/><geometry><sphere radius=\"" + std::to_string(r) + "\"/></geometry></collision>";
}

std::string link(const std::string& name, const std::string& geometry) {
  return "<link name=\"" + name +
         "\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" iyy=\"0.01\" izz=\"0.01\" ixy=\"0\" "
         "ixz=\"0\" "
         "iyz=\"0\"/></inertial>" +
         geometry + "</link>";
}

std::string joint(const std::string& name, const std::string& type, const std::string& parent,
                  const std::string& child, double x, double lo, double hi,
                  const std::string& axis = "0 0 1") {
  return "<joint name=\"" + name + "\" type=\"" + type + "\"><parent link=\"" + parent +
         "\"/><child link=\"" + child + "\"/><origin xyz=\"" + std::to_string(x) + " 0 0\"/><axis xyz=\"" +
         axis + "\"/><limit lower=\"" + std::to_string(lo) + "\" upper=\"" + std::to_string(hi) +
         "\" effort=\"10\" velocity=\"1\"/></joint>";
}

// A planar arm, every joint about z over [−π, π]:
//   l0: ball r 0.1 at the origin;  l1: ball r 0.05 at x = 0.5;  l2 (joint at x = 1): ball r 0.1 at
//   its origin;  l3 (joint at l2's origin): ball r 0.1 at x = 0.9;  l4 (joint at l3's ball): ball
//   r 0.05 at x = −0.9, on l2's ball when q4 = 0.
// So l0–l2 are always 1 − 0.2 = 0.8 m apart; l1–l3 at least |0.5 − 0.9| − 0.15 = 0.25 m; l0–l3
// touch when |1 + 0.9 e^{iφ}| < 0.2 (φ = q2 + q3), a known fraction of the samples; l2–l4
// touch at the reference configuration.
RobotModel planar_arm() {
  const double pi = M_PI;
  const std::string xml =
      "<robot name=\"planar\">" + link("l0", sphere(0.1, 0)) + link("l1", sphere(0.05, 0.5)) +
      link("l2", sphere(0.1, 0)) + link("l3", sphere(0.1, 0.9)) + link("l4", sphere(0.05, -0.9)) +
      joint("j1", "revolute", "l0", "l1", 0, -pi, pi) + joint("j2", "revolute", "l1", "l2", 1.0, -pi, pi) +
      joint("j3", "revolute", "l2", "l3", 0, -pi, pi) + joint("j4", "revolute", "l3", "l4", 0.9, -pi, pi) +
      "</robot>";
  return RobotModel::from_urdf_string(xml, "planar.urdf");
}

const SelfCollisionPair& pair_of(const SelfCollisionMatrix& m, const std::string& a, const std::string& b) {
  for (const SelfCollisionPair& p : m.pairs) {
    if ((p.link1 == a && p.link2 == b) || (p.link1 == b && p.link2 == a)) return p;
  }
  throw std::runtime_error("no pair " + a + "–" + b);
}

TEST(SelfCollisionMatrix, VerdictsOfAnArmWhoseDistancesAreKnown) {
  const RobotModel model = planar_arm();
  SelfCollisionSampling s;
  s.samples = 20000;
  const SelfCollisionMatrix m = sample_self_collisions(model, s);
  EXPECT_EQ(m.pairs.size(), 10u);  // 5 bodies
  for (const auto& [a, b] : {std::pair{"l0", "l1"}, {"l1", "l2"}, {"l2", "l3"}, {"l3", "l4"}}) {
    EXPECT_EQ(pair_of(m, a, b).verdict, SelfPairVerdict::Adjacent) << a << "–" << b;
  }
  const SelfCollisionPair& p02 = pair_of(m, "l0", "l2");
  EXPECT_EQ(p02.verdict, SelfPairVerdict::Never);
  EXPECT_EQ(p02.contacts, 0);
  EXPECT_NEAR(p02.min_distance, 0.8, 1e-9);
  const SelfCollisionPair& p13 = pair_of(m, "l1", "l3");
  EXPECT_EQ(p13.verdict, SelfPairVerdict::Never);
  EXPECT_GE(p13.min_distance, 0.25 - 1e-9);
  EXPECT_LT(p13.min_distance, 0.26);  // the samples come close to the bound
  EXPECT_EQ(pair_of(m, "l2", "l4").verdict, SelfPairVerdict::Default);

  // l0–l3: the l3 ball's centre is at 1 + 0.9 e^{iφ} from l0's (l1's frame), φ = q2 + q3, which is
  // uniform mod 2π; contact when cos φ < (0.2² − 1 − 0.81) / 1.8.
  const SelfCollisionPair& p03 = pair_of(m, "l0", "l3");
  EXPECT_EQ(p03.verdict, SelfPairVerdict::Checked);
  const double fraction = std::acos((1.0 + 0.81 - 0.04) / 1.8) / M_PI;
  const double sigma = std::sqrt(s.samples * fraction * (1 - fraction));
  EXPECT_NEAR(p03.contacts, s.samples * fraction, 4 * sigma) << "expected fraction " << fraction;
  EXPECT_NEAR(p03.min_distance, -0.1, 0.01);  // the deepest: centres 0.1 apart
}

TEST(SelfCollisionMatrix, AlwaysInContactButNotAtTheReference) {
  // l0 has two balls r 0.49 at x = ±0.55; l1 slides along x over [−1, 1] (no geometry); l2 (a
  // revolute child of l1) is a ball r 0.05 at l1's origin (l0 and l2 are not adjacent). l0–l2 touch unless
  // |q1| < 0.01: 99 % of the samples, but not at the reference q1 = 0.
  const std::string xml = "<robot name=\"slider\">" + link("l0", sphere(0.49, 0.55) + sphere(0.49, -0.55)) +
                          link("l1", "") + link("l2", sphere(0.05, 0)) +
                          joint("j1", "prismatic", "l0", "l1", 0, -1, 1, "1 0 0") +
                          joint("j2", "revolute", "l1", "l2", 0, -1, 1) + "</robot>";
  const RobotModel model = RobotModel::from_urdf_string(xml, "slider.urdf");
  SelfCollisionSampling s;
  s.samples = 5000;
  const SelfCollisionMatrix m = sample_self_collisions(model, s);
  const SelfCollisionPair& p = pair_of(m, "l0", "l2");
  EXPECT_EQ(p.verdict, SelfPairVerdict::Always);
  EXPECT_NEAR(p.contacts, 0.99 * s.samples, 4 * std::sqrt(s.samples * 0.99 * 0.01));
  // With a higher bar than 99 % it is checked like any other.
  s.always_fraction = 0.999;
  EXPECT_EQ(pair_of(sample_self_collisions(model, s), "l0", "l2").verdict, SelfPairVerdict::Checked);
}

TEST(SelfCollisionMatrix, TheNeverMarginKeepsPairsThatComeClose) {
  const RobotModel model = planar_arm();
  SelfCollisionSampling s;
  s.samples = 2000;
  s.never_margin = 0.5;  // l0–l2 stay 0.8 m apart: never; l1–l3 come within 0.25 m: checked
  const SelfCollisionMatrix m = sample_self_collisions(model, s);
  EXPECT_EQ(pair_of(m, "l0", "l2").verdict, SelfPairVerdict::Never);
  EXPECT_EQ(pair_of(m, "l1", "l3").verdict, SelfPairVerdict::Checked);
}

TEST(SelfCollisionMatrix, SameSeedSameBytesAndAnotherSeedOtherSamples) {
  const RobotModel model = planar_arm();
  SelfCollisionSampling s;
  s.samples = 3000;
  const std::string a = srdf_disable_collisions(sample_self_collisions(model, s), "planar");
  EXPECT_EQ(a, srdf_disable_collisions(sample_self_collisions(model, s), "planar"));
  const int contacts = pair_of(sample_self_collisions(model, s), "l0", "l3").contacts;
  s.seed = 2;
  EXPECT_NE(pair_of(sample_self_collisions(model, s), "l0", "l3").contacts, contacts);
  EXPECT_THROW(sample_self_collisions(model, SelfCollisionSampling{0}), std::invalid_argument);
}

// TinyXML reads past its buffer on a UTF-8 character cut by the end of the text (found by fuzzing
// the URDF loader): an SRDF is checked for UTF-8 before it is parsed, as a URDF is.
TEST(SelfCollisionMatrix, AnSrdfThatIsNotUtf8IsOneError) {
  test::TempDir dir;
  const std::string path =
      dir.write("cut.srdf", "<robot name=\"x\"><disable_collisions link1=\"a\" link2=\"b\"/>\xE2");
  try {
    read_srdf_disabled_collisions(path);
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("not UTF-8"), std::string::npos) << e.what();
  }
}

TEST(SelfCollisionMatrix, ItsSrdfLeavesTheCheckerExactlyTheCheckedPairs) {
  const RobotModel model = planar_arm();
  SelfCollisionSampling s;
  s.samples = 3000;
  const SelfCollisionMatrix m = sample_self_collisions(model, s);
  test::TempDir dir;
  const std::string path = dir.write("planar.srdf", srdf_disable_collisions(m, "planar"));
  const auto disabled = read_srdf_disabled_collisions(path);
  EXPECT_EQ(disabled, m.disabled());
  const CollisionSpace space(SceneWorld{}, CollisionSpace::Options{});
  CollisionCheckerOptions o;
  o.ignore = disabled;
  const CollisionChecker checker(model, space, o);
  std::vector<std::pair<int, int>> checked;
  for (const SelfCollisionPair& p : m.pairs) {
    if (p.verdict == SelfPairVerdict::Checked) checked.emplace_back(p.body1, p.body2);
  }
  EXPECT_EQ(checker.self_pairs(), checked);
  EXPECT_FALSE(checked.empty());
}

TEST(SelfCollisionMatrix, NoNeverPairOfTheMeshPandaTouchesInOtherSamples) {
  const std::string urdf = test::source_path("robots/real/panda_arm.urdf");
  const RobotModel model = RobotModel::from_urdf_file(urdf);
  SelfCollisionSampling s;
  s.samples = 4000;
  const SelfCollisionMatrix m = sample_self_collisions(model, s);
  // What the Panda's kinematics make plain: the base cannot reach links 2 and 3, and the wrist
  // can fold onto the base.
  EXPECT_EQ(pair_of(m, "panda_link0", "panda_link2").verdict, SelfPairVerdict::Never);
  EXPECT_EQ(pair_of(m, "panda_link0", "panda_link3").verdict, SelfPairVerdict::Never);
  EXPECT_EQ(pair_of(m, "panda_link0", "panda_link6").verdict, SelfPairVerdict::Checked);
  EXPECT_GT(m.count(SelfPairVerdict::Never), 5);
  // Independent samples (another generator): every "never" pair stays apart.
  const CollisionSpace space(SceneWorld{}, CollisionSpace::Options{});
  CollisionCheckerOptions o;
  o.self_collision = false;
  CollisionChecker checker(model, space, o);
  std::mt19937 rng(99);
  for (int k = 0; k < 4000; ++k) {
    checker.set_configuration(test::random_configuration(model, rng));
    for (const SelfCollisionPair& p : m.pairs) {
      if (p.verdict != SelfPairVerdict::Never) continue;
      ASSERT_GT(checker.body_distance(p.body1, p.body2), 0.0) << p.link1 << "–" << p.link2 << " sample " << k;
    }
  }
}

// The simulation looks for self-contacts between the pairs the checker checks (one rule): at
// q = (0, 0, π, 0) the planar arm's l3 ball lies on l0's and l4's on l2's; l0–l3 is a contact,
// l2–l4 (in contact at the reference configuration) is not looked at, and neither is l0–l3 once
// the scene ignores it.
TEST(SelfCollisionMatrix, TheSimulationReportsSelfContactsOfTheCheckedPairsOnly) {
  const RobotModel model = planar_arm();
  const Eigen::Vector4d q(0.0, 0.0, M_PI, 0.0);
  const auto self_contacts = [&](const SimulationOptions& o) {
    Simulation sim(model, {}, o);
    sim.reset(q, Eigen::VectorXd::Zero(4));
    std::vector<std::pair<std::string, std::string>> out;
    for (const Contact& c : sim.ground_truth().contacts) {
      if (c.obstacle < 0) out.emplace_back(model.bodies()[c.body].name, model.bodies()[c.other_body].name);
    }
    std::sort(out.begin(), out.end());
    return out;
  };
  SimulationOptions o;
  o.gravity = false;
  const auto contacts = self_contacts(o);
  ASSERT_EQ(contacts.size(), 1u);
  EXPECT_EQ(contacts[0], (std::pair<std::string, std::string>{"l0", "l3"}));
  o.self_ignore = {{"l3", "l0"}};
  EXPECT_TRUE(self_contacts(o).empty());
  o.self_ignore.clear();
  o.self_collision = false;
  EXPECT_TRUE(self_contacts(o).empty());
}

}  // namespace
}  // namespace nullspace
