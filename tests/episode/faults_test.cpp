// Faults in the loop (episode/faults.hpp, docs/faults.md): the --fault texts and their refusals,
// the fault layer's identity when nothing is injected, and each reflex on the shipped scenes —
// a short sensor dropout slows the arm down and it still arrives, a long one stops it before any
// contact, a frozen encoder is caught by the motor-side reading, weaker velocity drives slow the
// reference down, a missed obstacle's collision is reported (never silent). Every run: no
// non-finite number, and the joint limits kept where the outcome is a stop or a success.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "nullspace/episode/episode.hpp"
#include "nullspace/episode/faults.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/planning/problem_generator.hpp"
#include "nullspace/world/scene.hpp"
#include "test_util.hpp"

namespace nullspace::episode {
namespace {

Scene scene(const char* name) {
  return load_scene(test::source_path(std::string("world/scenes/") + name));
}

Episode run(const Scene& sc, std::vector<std::string> faults, RunOverrides o = {}) {
  o.faults = std::move(faults);
  return run_episode(sc, resolve_settings(sc, o));
}

// Every number of the record finite; no joint beyond its position or velocity limit (1e-6).
void expect_finite_and_within_limits(const Scene& sc, const Episode& e) {
  const RobotModel& m = sc.model;
  for (const RunSample& s : e.record.samples) {
    ASSERT_TRUE(s.q.allFinite() && s.qd.allFinite()) << "t = " << s.t;
    for (int i = 0; i < m.dof(); ++i) {
      ASSERT_GE(s.q[i], m.lower_limits()[i] - 1e-6) << "t = " << s.t << ", joint " << i;
      ASSERT_LE(s.q[i], m.upper_limits()[i] + 1e-6) << "t = " << s.t << ", joint " << i;
      ASSERT_LE(std::abs(s.qd[i]), m.velocity_limits()[i] + 1e-6) << "t = " << s.t << ", joint " << i;
    }
  }
  EXPECT_TRUE(e.metrics["limits_exceeded"].empty()) << e.metrics["limits_exceeded"].dump();
}

bool has_event(const Episode& e, const std::string& what) {
  for (const auto& x : e.metrics["fault_events"])
    if (x["event"] == what) return true;
  return false;
}

TEST(Faults, TextsParseAndBadOnesAreRefusedInOneLine) {
  const Scene sc = scene("surprise.yaml");
  const std::vector<std::string> good = {"sensor-dropout:at=1,for=0.3",
                                         "sensor-delay:delay=0.03",
                                         "sensor-noise:sigma=0.002",
                                         "missed-obstacle:obstacle=surprise_box,at=0.5,for=1",
                                         "joint-noise:sigma=1e-4,velocity_sigma=1e-3",
                                         "frozen-encoder:joint=panda_joint4,at=0.5",
                                         "velocity-limit:factor=0.5",
                                         "effort-limit:factor=0.5",
                                         "latency:ticks=5",
                                         "overrun:every=10,ticks=3",
                                         "payload:mass=1.5"};
  const std::vector<Fault> f = parse_faults(good, sc);
  ASSERT_EQ(f.size(), good.size());
  EXPECT_DOUBLE_EQ(f[0].at, 1.0);
  EXPECT_DOUBLE_EQ(f[0].until, 1.3);
  EXPECT_EQ(f[3].index, 1);  // surprise_box
  EXPECT_EQ(f[5].index, 3);  // panda_joint4
  EXPECT_EQ(f[9].every, 10);
  EXPECT_EQ(f[9].ticks, 3);
  EXPECT_EQ(faults_json(f)[2], "sensor-noise:sigma=0.002");

  for (const char* bad :
       {"sensor-blackout", "sensor-dropout", "sensor-dropout:for=0", "sensor-dropout:for=x",
        "sensor-dropout:for=1,for=2", "sensor-noise:sigma=-1", "sensor-noise:gain=1",
        "missed-obstacle:obstacle=nothing", "frozen-encoder:joint=elbow", "latency:ticks=0",
        "latency:ticks=2.5", "overrun:every=3,ticks=3", "payload:mass=0", "velocity-limit:factor=1.5",
        "sensor-delay:delay=2", "joint-noise", "payload:mass", "payload:=1", "payload:mass=1,at=2"}) {
    SCOPED_TRACE(bad);
    try {
      parse_faults(std::vector<std::string>{bad}, sc);
      ADD_FAILURE() << "accepted";
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_EQ(what.find('\n'), std::string::npos);
      EXPECT_NE(what.find("--fault"), std::string::npos) << what;
      EXPECT_NE(what.find("expected"), std::string::npos) << what;
    }
  }
  // Faults of drives or sensing the run does not have.
  RunOverrides o;
  o.faults = {"velocity-limit:factor=0.5"};
  o.controller = "dynamic";
  EXPECT_THROW(resolve_settings(sc, o), InputError);
  o.faults = {"effort-limit:factor=0.5"};
  o.controller = "kinematic";
  EXPECT_THROW(resolve_settings(sc, o), InputError);
  o.faults = {"sensor-dropout:for=1"};
  o.strategy = "global";
  EXPECT_THROW(resolve_settings(sc, o), InputError);
}

// The layer and the monitor on their own: a joint frozen by two faults holds; a latency counts
// periods, missed ones included; the stop's cause is the reflex that latched it, whatever came
// after; the velocity reflex sits above the controllers' own velocity_scale.
TEST(Faults, TheLayerAndTheMonitorOnTheirOwn) {
  const Scene sc = scene("surprise.yaml");
  const RobotModel& m = sc.model;
  const int n = m.dof();
  {
    FaultLayer layer(parse_faults(std::vector<std::string>{"frozen-encoder:joint=panda_joint2,at=0.1,for=0.1",
                                                           "frozen-encoder:joint=panda_joint2,at=0.15"},
                                  sc),
                     m, 4, 1e-3, 1);
    RobotState truth;
    truth.q = Eigen::VectorXd::Zero(n);
    truth.qd = Eigen::VectorXd::Constant(n, 0.5);
    for (int k = 0; k <= 400; ++k) {
      truth.t = 1e-3 * k;
      truth.q[1] = 0.5 * truth.t;
      const RobotState& r = layer.read(truth);
      if (truth.t >= 0.1 - 1e-12) {
        ASSERT_DOUBLE_EQ(r.q[1], 0.05) << truth.t;  // held from 0.1 s on, through both faults
        ASSERT_EQ(r.qd[1], 0.0);
      } else {
        ASSERT_EQ(r.q[1], truth.q[1]);
      }
      ASSERT_EQ(r.q[0], truth.q[0]);
    }
  }
  {
    FaultLayer layer(parse_faults(std::vector<std::string>{"latency:ticks=2", "overrun:every=4,ticks=1"}, sc),
                     m, 4, 1e-3, 1);
    Eigen::VectorXd applied(n);
    std::vector<double> sent, got;
    for (long k = 0; k < 12; ++k) {
      const Eigen::VectorXd c = Eigen::VectorXd::Constant(n, static_cast<double>(k));
      const bool missed = layer.misses(k, 1e-3 * static_cast<double>(k));
      EXPECT_EQ(missed, k % 4 == 3) << k;
      layer.actuate(1e-3 * static_cast<double>(k), missed ? nullptr : &c, CommandMode::Velocity, applied);
      sent.push_back(missed ? sent.back() : static_cast<double>(k));
      got.push_back(applied[0]);
    }
    for (std::size_t k = 2; k < got.size(); ++k) EXPECT_EQ(got[k], sent[k - 2]) << k;  // two periods late
  }
  {
    FaultMonitor monitor(m, 1e-3, Eigen::VectorXd::Constant(n, 25.0), 0.8);
    RobotState s;
    s.q = 0.5 * (m.lower_limits() + m.upper_limits());  // mid-range: far from the position limits
    s.qd = Eigen::VectorXd::Zero(n);
    const double nan = std::numeric_limits<double>::quiet_NaN();
    monitor.update(0.0, nan, s, s, true);
    s.qd[0] = 0.96 * m.velocity_limits()[0];
    monitor.update(1e-3, nan, s, s, false);  // "drive clear" after the reflex, in the same tick
    monitor.update(2e-3, nan, s, s, true);
    EXPECT_TRUE(monitor.stop());
    EXPECT_EQ(monitor.stop_cause(), "joint limit reflex");
    EXPECT_NE(monitor.events().back().what, "joint limit reflex");
    FaultMonitor full_speed(m, 1e-3, Eigen::VectorXd::Constant(n, 25.0), 1.0);
    full_speed.update(0.0, nan, s, s, false);  // 0.96 of the limit: a controller allowed all of it
    EXPECT_FALSE(full_speed.stop());
  }
}

// A fault that begins after the run has ended changes nothing of the record: the layer between
// the world and the controller is the identity, and the monitor's rate stays 1.
TEST(Faults, AFaultAfterTheEndChangesNothing) {
  const Scene sc = scene("surprise.yaml");
  for (const char* controller : {"kinematic", "dynamic"}) {
    SCOPED_TRACE(controller);
    RunOverrides o;
    o.controller = controller;
    const Episode nominal = run(sc, {}, o);
    const Episode late = run(
        sc, {"sensor-dropout:at=900,for=1", "latency:ticks=3,at=900", "joint-noise:sigma=0.01,at=900"}, o);
    ASSERT_EQ(nominal.record.samples.size(), late.record.samples.size());
    for (std::size_t k = 0; k < nominal.record.samples.size(); ++k) {
      ASSERT_EQ(nominal.record.samples[k].q, late.record.samples[k].q) << k;
      ASSERT_EQ(nominal.record.samples[k].qd, late.record.samples[k].qd) << k;
    }
    EXPECT_EQ(late.metrics["min_reference_rate"], 1.0);
    EXPECT_TRUE(late.metrics["fault_events"].empty());
    EXPECT_FALSE(nominal.metrics.contains("faults"));
    EXPECT_EQ(nominal.metrics["success"], late.metrics["success"]);
  }
}

TEST(Faults, AShortSensorDropoutSlowsTheArmAndItStillArrives) {
  for (const char* name : {"surprise.yaml", "crossing.yaml"}) {
    SCOPED_TRACE(name);
    const Scene sc = scene(name);
    const Episode e = run(sc, {"sensor-dropout:at=0.8,for=0.15"});
    EXPECT_TRUE(e.success()) << e.metrics.dump(1);
    EXPECT_EQ(e.metrics["contact_steps"], 0);
    EXPECT_TRUE(has_event(e, "sensor stale"));
    EXPECT_TRUE(has_event(e, "sensor fresh"));
    EXPECT_FALSE(has_event(e, "sensor timeout"));
    const double r = e.metrics["min_reference_rate"];
    EXPECT_LT(r, 0.9);  // it slowed down ...
    EXPECT_GT(r, 0.0);  // ... without stopping
    expect_finite_and_within_limits(sc, e);
  }
}

// Runs `fault` with each controller and checks the run ends in a reflex's protective stop with
// that cause, at rest, without contact, every state finite and within the limits; gives the runs.
std::vector<Episode> expect_reflex_stop(const Scene& sc, const std::string& fault, const std::string& cause) {
  std::vector<Episode> out;
  for (const char* controller : {"kinematic", "dynamic"}) {
    SCOPED_TRACE(controller);
    RunOverrides o;
    o.controller = controller;
    out.push_back(run(sc, {fault}, o));
    const Episode& e = out.back();
    EXPECT_EQ(e.metrics["end_reason"], "protective stop") << e.metrics.dump(1);
    EXPECT_EQ(e.metrics["end_detail"]["protective_stop"]["cause"], cause);
    EXPECT_EQ(e.metrics["contact_steps"], 0);
    EXPECT_LT(e.record.samples.back().qd.cwiseAbs().maxCoeff(), 1e-3);  // at rest at the end
    expect_finite_and_within_limits(sc, e);
  }
  return out;
}

TEST(Faults, ALongSensorDropoutStopsTheArmBeforeAnyContact) {
  const Scene sc = scene("crossing.yaml");
  for (const Episode& e : expect_reflex_stop(sc, "sensor-dropout:at=0.5,for=5", "sensor timeout")) {
    const nlohmann::json& stop = e.metrics["end_detail"]["protective_stop"];
    // Latched when the reading was kSensorTimeout old (the last fresh one at 0.5 s).
    EXPECT_NEAR(stop["time_s"].get<double>(), 0.5 + FaultMonitor::kSensorTimeout, 2e-3);
  }
}

TEST(Faults, AFrozenEncoderIsCaughtByTheMotorSideReading) {
  const Scene sc = scene("surprise.yaml");
  for (const Episode& e :
       expect_reflex_stop(sc, "frozen-encoder:joint=panda_joint1,at=0.5", "encoder disagreement")) {
    // The true joint 1 never got farther than the tolerance (plus one braking) from the frozen value.
    const double frozen = [&] {
      for (const RunSample& s : e.record.samples)
        if (s.t >= 0.5 - 1e-9) return s.q[0];
      return 0.0;
    }();
    double farthest = 0.0;
    for (const RunSample& s : e.record.samples)
      if (s.t >= 0.5) farthest = std::max(farthest, std::abs(s.q[0] - frozen));
    EXPECT_GT(farthest, FaultMonitor::kEncoderTolerance - 2e-3);  // it did move: the fault was real
    EXPECT_LT(farthest, 3.0 * FaultMonitor::kEncoderTolerance);
  }
}

TEST(Faults, WeakerVelocityDrivesSlowTheReferenceDown) {
  const Scene sc = scene("surprise.yaml");
  const Episode e = run(sc, {"velocity-limit:factor=0.3"});
  EXPECT_TRUE(e.success()) << e.metrics.dump(1);
  EXPECT_EQ(e.metrics["contact_steps"], 0);
  EXPECT_TRUE(has_event(e, "drive limiting"));
  EXPECT_LT(e.metrics["min_reference_rate"].get<double>(), 0.5);
  // What the arm did never exceeded the weaker drives.
  for (const RunSample& s : e.record.samples)
    for (int i = 0; i < sc.model.dof(); ++i)
      ASSERT_LE(std::abs(s.qd[i]), 0.3 * sc.model.velocity_limits()[i] + 1e-3) << s.t;
  expect_finite_and_within_limits(sc, e);
}

TEST(Faults, NoiseLatencyAndOverrunsOnAStaticUnknownObstacle) {
  const Scene sc = scene("surprise.yaml");
  for (const char* f : {"sensor-noise:sigma=0.002", "joint-noise:sigma=1e-4,velocity_sigma=1e-3",
                        "latency:ticks=5", "overrun:every=10,ticks=3", "sensor-delay:delay=0.03"}) {
    SCOPED_TRACE(f);
    const Episode e = run(sc, {f});
    EXPECT_TRUE(e.success()) << e.metrics.dump(1);
    EXPECT_EQ(e.metrics["contact_steps"], 0);
    expect_finite_and_within_limits(sc, e);
  }
  // Noise is seeded: the same run twice gives the same record.
  const Episode a = run(sc, {"sensor-noise:sigma=0.002"}), b = run(sc, {"sensor-noise:sigma=0.002"});
  ASSERT_EQ(a.record.samples.size(), b.record.samples.size());
  EXPECT_EQ(a.record.samples.back().q, b.record.samples.back().q);
}

// An unknown 1 kg payload at the Panda's flange, dynamic level: the disturbance observer
// (control.dynamic.observer_bandwidth, default 50 rad/s) estimates what the model misses and the
// arm reaches the goal within every limit; without it the arm does not succeed (it stalls short
// of the goal, held by the gravity the model misses, or runs past a limit and is stopped).
TEST(Faults, TheDisturbanceObserverCarriesAnUnknownPayload) {
  const std::string path = test::source_path("world/scenes/surprise.yaml");
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  RunOverrides o;
  o.controller = "dynamic";
  const Scene with = load_scene_from_string(text.str(), path);
  const Episode e = run(with, {"payload:mass=1"}, o);
  EXPECT_TRUE(e.success()) << e.metrics.dump(1);
  expect_finite_and_within_limits(with, e);
  const Scene without =
      load_scene_from_string(text.str() + "control: {dynamic: {observer_bandwidth: 0}}\n", path);
  const Episode f = run(without, {"payload:mass=1"}, o);
  EXPECT_FALSE(f.success());
  EXPECT_GT(f.metrics["final_position_error_m"].get<double>(),
            e.metrics["final_position_error_m"].get<double>());
  // Without a payload the observer changes next to nothing: the nominal run succeeds either way.
  EXPECT_TRUE(run(with, {}, o).success());
  EXPECT_TRUE(run(without, {}, o).success());
}

// Torque drives at half their URDF effort: the drives report the joints they limit, and the
// dynamic controller plans with what they applied from then on, so that each drive limits at
// most once (one period). Before, on this scene, the drives clipped for 954 periods while the
// controller planned its accelerations and its braking with torques it did not get. (The run
// does not reach the goal either way: with half the effort, even known from the start through
// control.dynamic.torque_scale, the controller leaves the path; docs/faults.md.)
TEST(Faults, WeakerTorqueDrivesAreTakenAtTheirWord) {
  const Scene sc = scene("surprise.yaml");
  RunOverrides o;
  o.controller = "dynamic";
  const Episode e = run(sc, {"effort-limit:factor=0.5"}, o);
  ASSERT_TRUE(has_event(e, "drive limiting")) << "the drives must limit for the test to mean anything";
  double limiting = 0.0, since = -1.0;
  for (const auto& x : e.metrics["fault_events"]) {
    if (x["event"] == "drive limiting") since = x["time_s"].get<double>();
    if (x["event"] == "drive clear" && since >= 0.0)
      limiting += x["time_s"].get<double>() - since, since = -1.0;
  }
  EXPECT_LT(since, 0.0) << "a drive still limits at the end";
  EXPECT_LE(limiting, sc.model.dof() * 1e-3 + 1e-9) << e.metrics["fault_events"].dump(1);
  EXPECT_EQ(e.metrics["contact_steps"], 0);
  for (const RunSample& x : e.record.samples) ASSERT_TRUE(x.q.allFinite() && x.qd.allFinite()) << x.t;
}

// A sensor that misses the obstacle for the whole run cannot be answered by the reflexes: the
// collision that follows is reported as one (never a silent collision, never a success).
TEST(Faults, AMissedObstaclesCollisionIsReported) {
  const Scene sc = scene("surprise.yaml");
  const Episode e = run(sc, {"missed-obstacle:obstacle=surprise_box"});
  EXPECT_FALSE(e.success());
  EXPECT_EQ(e.metrics["end_reason"], "collision");
  EXPECT_GT(e.metrics["contact_steps"].get<int>(), 0);
}

// A generated problem whose plan parks panda_joint5 at its upper limit (2.8973 rad): with the
// commands applied 5 periods late, or the joints read with noise, the arm would pass the limit the
// controller brakes for and hit the simulated hard stop (an acceleration far beyond a_max). The
// controllers stop kPositionLimitMargin short of it, which absorbs both.
TEST(Faults, AJointParkedAtItsLimitStaysWithinItUnderLatencyAndNoise) {
  ProblemSpec spec;
  spec.urdf = test::source_path("models/urdf/panda.urdf");
  spec.scene_dir = testing::TempDir();
  spec.name = "panda-faults";
  spec.family = ProblemFamily::Surprise;
  const GeneratedProblem g = generate_problem(spec, (std::uint64_t{1} << 32) + (std::uint64_t{1} << 16));
  const double upper = g.scene.model.upper_limits()[4];
  for (const char* f : {"latency:ticks=5", "joint-noise:sigma=1e-4,velocity_sigma=1e-3"}) {
    SCOPED_TRACE(f);
    RunOverrides o;
    o.strategy = "hybrid";
    o.faults = {f};
    const Episode e = run_episode(g.scene, resolve_settings(g.scene, o), &g.plan, g.plan_time_s);
    double highest = -1e9;
    for (const RunSample& s : e.record.samples) highest = std::max(highest, s.q[4]);
    EXPECT_GT(highest, upper - 0.01);  // the plan does take it to the limit
    EXPECT_LE(highest, upper);
    EXPECT_TRUE(e.metrics["limits_exceeded"].empty()) << e.metrics["limits_exceeded"].dump();
  }
}

// Property runs under faults, over generated problems (surprise, crossing), hybrid with the
// kinematic (exact) and the dynamic (virtual-force) controller, one fault set per run drawn in
// turn from every kind. Asserted on every run: every state finite; a success re-checked (goal
// within tolerance at the end, no contact, no limit exceeded); a contact never a success (never
// silent); a reflex's stop ends at rest.
TEST(Faults, PropertiesHoldOverGeneratedProblemsUnderEveryFault) {
  const std::vector<std::vector<std::string>> sets = {{"sensor-dropout:at=0.5,for=0.15"},
                                                      {"sensor-dropout:at=0.5,for=2"},
                                                      {"sensor-delay:delay=0.05"},
                                                      {"sensor-noise:sigma=0.002"},
                                                      {"joint-noise:sigma=1e-4,velocity_sigma=1e-3"},
                                                      {"frozen-encoder:joint=panda_joint2,at=0.5"},
                                                      {"velocity-limit:factor=0.5"},
                                                      {"latency:ticks=5"},
                                                      {"overrun:every=10,ticks=3"},
                                                      {"payload:mass=1"},
                                                      {"effort-limit:factor=0.5"}};
  int k = 0, runs = 0;
  for (const ProblemFamily family : {ProblemFamily::Surprise, ProblemFamily::Crossing}) {
    ProblemSpec spec;
    spec.urdf = test::source_path("models/urdf/panda.urdf");
    spec.scene_dir = testing::TempDir();
    spec.family = family;
    for (const GeneratedProblem& g : generate_problems(spec, 11, test::kSanitized ? 2 : 5)) {
      for (const char* controller : {"kinematic", "dynamic"}) {
        std::vector<std::string> faults;
        for (std::size_t tries = 0; tries < sets.size(); ++tries) {  // the next set this controller takes
          faults = sets[static_cast<std::size_t>(k++) % sets.size()];
          const bool velocity = faults[0].rfind("velocity-limit", 0) == 0,
                     effort = faults[0].rfind("effort-limit", 0) == 0;
          if (!(velocity && std::string(controller) == "dynamic") &&
              !(effort && std::string(controller) == "kinematic"))
            break;
        }
        SCOPED_TRACE(g.scene.name + " " + controller + " " + faults[0]);
        RunOverrides o;
        o.strategy = "hybrid";
        o.controller = controller;
        o.faults = faults;
        const Episode e = run_episode(g.scene, resolve_settings(g.scene, o), &g.plan, g.plan_time_s);
        ++runs;
        for (const RunSample& s : e.record.samples) {
          ASSERT_TRUE(s.q.allFinite() && s.qd.allFinite() && std::isfinite(s.min_clearance)) << s.t;
        }
        const nlohmann::json& m = e.metrics;
        const bool contact = m["contact_steps"].get<int>() > 0;
        if (contact) {
          EXPECT_FALSE(e.success());
          EXPECT_EQ(m["end_reason"], "collision");
        }
        if (e.success()) {
          EXPECT_LE(e.record.final_position_error, g.scene.goal.position_tolerance);
          EXPECT_FALSE(contact);
          EXPECT_TRUE(m["limits_exceeded"].empty());
        }
        if (m["end_detail"]["protective_stop"].is_object() &&
            m["end_detail"]["protective_stop"].contains("cause") &&
            m["end_detail"]["ended_by"] == "protective stop") {
          EXPECT_LT(e.record.samples.back().qd.cwiseAbs().maxCoeff(), 1e-3);
        }
      }
    }
  }
  EXPECT_EQ(runs, 2 * 2 * (test::kSanitized ? 2 : 5));
}

}  // namespace
}  // namespace nullspace::episode
