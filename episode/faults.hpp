// Faults in the loop (`nullspace run --fault`, a study's `faults:`): what goes wrong between
// the simulated world and the controller — the proximity sensor, the joint readings, the
// drives, the model — and the reflexes that keep the robot safe when it does (docs/faults.md).
//
// The controller never sees a fault directly. It sees what a real arm's controller would: the
// sensor's readings with their time stamps, the joint encoders' readings (link side) beside the
// drives' own (motor side), and the drives' report of what they applied. The reflexes
// (FaultMonitor) act on those alone:
//  - a reading that is not of now (delayed, or held through a dropout) is predicted to now
//    (StaleReadingPredictor: the robot's points moved with their bodies from the joints read
//    at its stamp, the obstacle's at its sensed velocity); one older than kFreshAge also slows
//    the reference down in proportion to its age, and one older than kSensorTimeout latches a
//    protective stop;
//  - link- and motor-side readings that disagree by more than kEncoderTolerance latch a
//    protective stop, braked on the motor-side reading;
//  - a drive that limits its command slows the reference down while it does, and latches a
//    protective stop when it still limits kDriveTimeout after the reference came to rest;
//  - a joint faster than kVelocityReflex of its URDF limit, or one that would pass a position
//    limit even braking at its acceleration limit from now, latches a protective stop (the
//    controllers keep both by themselves; this is for when the arm does not do what they expect:
//    an unknown payload, weaker drives, a wrong model). On in every run.
// The slow-down is a rate r ∈ [0, 1] of the reference clock that moves at most kRateSlew per
// second, so the reference slows without a jump.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/types.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace::episode {

enum class FaultKind {
  SensorDropout,   // no reading arrives
  SensorDelay,     // every reading arrives `value` seconds late
  SensorNoise,     // distances + N(0, value²)
  MissedObstacle,  // obstacle `index` is not reported
  JointNoise,      // link-side readings: q + N(0, value²), q̇ + N(0, value2²)
  FrozenEncoder,   // joint `index`'s link-side reading holds (q̇ reads 0)
  VelocityLimit,   // velocity drives: |q̇_cmd| clipped at value × the URDF limit (kinematic)
  EffortLimit,     // torque drives: |τ| clipped at value × the URDF limit (dynamic)
  Latency,         // the drives apply the command of `ticks` ticks before
  Overrun,         // from `at` on, every `every` ticks the controller misses `ticks` periods
  Payload,         // a point mass of `value` kg at the operational point, unknown to the controller
};

struct Fault {
  FaultKind kind = FaultKind::SensorDropout;
  std::string text;                                        // as given ("sensor-dropout:at=1,for=0.3")
  double at = 0.0;                                         // s, simulated: when it begins
  double until = std::numeric_limits<double>::infinity();  // s: when it ends (at + for)
  double value = 0.0;
  double value2 = 0.0;
  int index = -1;  // obstacle or joint
  int ticks = 0;
  int every = 0;
  bool active(double t) const { return t >= at - 1e-12 && t < until - 1e-12; }
};

/// Parses `--fault` texts, `KIND[:KEY=VALUE[,KEY=VALUE...]]` (docs/faults.md lists the kinds and
/// their keys): an unknown kind or key, a missing or bad value, an obstacle or joint the scene
/// does not have: InputError naming `origin` (the flag, or the study spec's place).
std::vector<Fault> parse_faults(std::span<const std::string> texts, const Scene& scene,
                                const std::string& origin = "--fault");
/// Whether a run with this controller has the part the fault is of: velocity-limit needs velocity
/// drives (kinematic), effort-limit torque drives (dynamic), a sensing fault a controller that
/// senses (`senses`: not the global strategy).
bool fault_applies(FaultKind kind, const std::string& controller, bool senses);
/// Refuses faults that do not apply (fault_applies) with one line that says why.
void check_faults(const std::vector<Fault>& faults, const std::string& controller, bool senses);
/// metrics.json's `faults`: the texts, in order.
nlohmann::json faults_json(const std::vector<Fault>& faults);
/// The model the simulation runs with a payload fault (mass at the scene's operational point),
/// else nothing changes (returns false).
bool simulated_model(const std::vector<Fault>& faults, const Scene& scene, RobotModel& out);

/// The faults between the world and the controller. Sized in the constructor; sense(), read()
/// and actuate() never allocate. Noise is drawn from its own generator seeded by `seed`.
class FaultLayer {
 public:
  FaultLayer(std::vector<Fault> faults, const RobotModel& model, int max_pairs, double dt,
             std::uint32_t seed);

  bool any() const { return !faults_.empty(); }

  /// The sensor: `pairs`, sensed by the world at t, become the reading the controller gets,
  /// in place. Returns the reading's time stamp (t when fresh; the held reading's during a
  /// dropout, which leaves the last reading in `pairs`; t − delay when delayed).
  double sense(double t, std::vector<ProximityPair>& pairs);
  /// The link-side joint readings (what the controller reads) of the true state.
  const RobotState& read(const RobotState& truth);
  /// The drives' period: the controller's command → what they apply, in `applied`. Returns
  /// whether a drive limited it (the drives' report). `command` null: the controller missed its
  /// period (overrun) and the drives take its last command again. A latency of K delays by K
  /// periods, missed ones included.
  bool actuate(double t, const Eigen::VectorXd* command, CommandMode mode, Eigen::VectorXd& applied);
  /// Per joint, whether its drive limited the last actuate()'s command (then it applied its
  /// limit, ±|applied|): the drives' report, joint by joint.
  const std::vector<char>& clipped() const { return clipped_; }
  /// Whether the controller misses the period of tick k (from 0) at time t (overrun).
  bool misses(long k, double t) const;
  /// Whether the sensor does not report obstacle i at time t (missed-obstacle): what the
  /// replanner must not perceive either.
  bool hides(int obstacle, double t) const;
  /// Whether no reading arrives at time t (sensor-dropout).
  bool blind(double t) const;

 private:
  double normal();

  std::vector<Fault> faults_;
  const RobotModel& model_;
  double dt_;
  std::uint64_t rng_;
  // The delayed sensor: a ring of past readings and their stamps.
  std::vector<std::vector<ProximityPair>> ring_;
  std::vector<double> ring_t_;
  long ring_n_ = 0;
  std::vector<ProximityPair> held_;  // the last reading delivered
  double held_t_ = 0.0;
  RobotState read_;
  Eigen::VectorXd frozen_q_;               // per joint: the value a frozen encoder holds (NaN: not frozen)
  std::vector<char> frozen_active_;        // per joint, this tick
  std::vector<Eigen::VectorXd> commands_;  // latency: the last periods' commands
  long commands_n_ = 0;
  Eigen::VectorXd last_command_, limit_;
  std::vector<char> clipped_;  // per joint, the last actuate()
};

/// A sensor reading of time `stamp` carried to now, to first order: each pair's robot point
/// moves with its body from the joints the loop read at the stamp to those of now, its obstacle
/// point at the sensed velocity v_o, and the distance d + nᵀ(Δp_robot − v_o age) along the
/// reading's normal n (exact for translations at constant velocity while the normal holds). The
/// loop's own readings of the last kSensorTimeout are kept for it. Never allocates after
/// construction.
class StaleReadingPredictor {
 public:
  StaleReadingPredictor(const RobotModel& model, double dt, double horizon);
  /// The joints read at time t (every tick, before predict()).
  void push(double t, const Eigen::VectorXd& q);
  /// `pairs` of time `stamp` → now (the last push()). Nothing to do when the stamp is now; a
  /// stamp older than the horizon uses the oldest joints kept.
  void predict(double stamp, std::span<ProximityPair> pairs);

 private:
  const RobotModel& model_;
  double dt_;
  std::vector<Eigen::VectorXd> q_;
  std::vector<double> t_;
  long n_ = 0;
  RobotData then_, now_;
};

/// The reflexes (file comment). One per episode; update() never allocates.
class FaultMonitor {
 public:
  static constexpr double kFreshAge = 0.05;          // s: older readings slow the reference
  static constexpr double kSensorTimeout = 0.25;     // s: older readings stop the robot
  static constexpr double kEncoderTolerance = 0.02;  // rad (m for prismatic joints)
  static constexpr double kDriveTimeout = 0.25;      // s, at r = 0, still limited: stop
  static constexpr double kRateSlew = 4.0;           // 1/s: r from 1 to 0 in 0.25 s at most
  static constexpr double kDriveSlowdown = 2.0;      // 1/s: the drives' rate cap falls while limited
  static constexpr double kDriveRecovery = 0.25;     // 1/s: and recovers while not
  static constexpr double kVelocityReflex = 0.95;    // of the URDF velocity limit (or velocity_scale + 0.05)
  static constexpr std::size_t kMaxEvents = 1000;    // transitions kept in the record

  struct Event {
    double t = 0.0;
    std::string what;  // "sensor stale" | "sensor fresh" | "sensor timeout" | "encoder disagreement" |
                       // "drive limiting" | "drive clear" | "drive timeout" | "joint limit reflex"
    std::string detail;
  };

  /// `max_acceleration`: a_max per joint (the run's, RunRecord::max_acceleration);
  /// `velocity_scale`: the fraction of the URDF velocity limits the controllers may use (the
  /// velocity reflex fires above max(kVelocityReflex, velocity_scale + 0.05) of them).
  FaultMonitor(const RobotModel& model, double dt, const Eigen::VectorXd& max_acceleration,
               double velocity_scale);

  /// One tick at t: the sensor reading's stamp (NaN: the controller senses nothing), the link-
  /// and motor-side readings, whether the drives limited the last command. Returns the
  /// reference clock's rate r; stop() tells whether a stop is due.
  double update(double t, double stamp, const RobotState& link, const RobotState& motor, bool drive_limited);

  bool stop() const { return stop_; }
  /// The reflex that latched the stop ("sensor timeout", ...), empty before.
  const std::string& stop_cause() const { return stop_cause_; }
  /// The reading the controller is to use: the motor side once the encoders disagreed.
  bool use_motor_side() const { return use_motor_; }
  double min_rate() const { return min_rate_; }
  const std::vector<Event>& events() const { return events_; }
  nlohmann::json events_json() const;

 private:
  void note(double t, const char* what, std::string detail = {});
  void latch(double t, const char* what, std::string detail);

  const RobotModel& model_;
  double dt_;
  Eigen::VectorXd max_acceleration_;
  double velocity_reflex_;
  std::string stop_cause_;
  double rate_ = 1.0, drive_cap_ = 1.0, min_rate_ = 1.0;
  double limited_at_rest_ = 0.0;
  bool stale_ = false, limiting_ = false, stop_ = false, use_motor_ = false;
  std::vector<Event> events_;
};

}  // namespace nullspace::episode
