// Faults in the loop and the reflexes against them (faults.hpp).
#include "nullspace/episode/faults.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>

#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"

namespace nullspace::episode {
namespace {

struct KindInfo {
  const char* name;
  FaultKind kind;
  std::vector<const char*> keys;      // beside at and for
  std::vector<const char*> required;  // of keys (and "for")
};

const std::vector<KindInfo>& kinds() {
  static const std::vector<KindInfo> k = {
      {"sensor-dropout", FaultKind::SensorDropout, {}, {"for"}},
      {"sensor-delay", FaultKind::SensorDelay, {"delay"}, {"delay"}},
      {"sensor-noise", FaultKind::SensorNoise, {"sigma"}, {"sigma"}},
      {"missed-obstacle", FaultKind::MissedObstacle, {"obstacle"}, {"obstacle"}},
      {"joint-noise", FaultKind::JointNoise, {"sigma", "velocity_sigma"}, {}},
      {"frozen-encoder", FaultKind::FrozenEncoder, {"joint"}, {"joint"}},
      {"velocity-limit", FaultKind::VelocityLimit, {"factor"}, {"factor"}},
      {"effort-limit", FaultKind::EffortLimit, {"factor"}, {"factor"}},
      {"latency", FaultKind::Latency, {"ticks"}, {"ticks"}},
      {"overrun", FaultKind::Overrun, {"every", "ticks"}, {"every"}},
      {"payload", FaultKind::Payload, {"mass"}, {"mass"}},
  };
  return k;
}

std::string kind_list() {
  std::string s;
  for (const KindInfo& k : kinds()) s += (s.empty() ? "" : ", ") + std::string(k.name);
  return s;
}

// The kinds a given controller's drives and sensing have (check_faults).
bool is_sensing(FaultKind k) {
  return k == FaultKind::SensorDropout || k == FaultKind::SensorDelay || k == FaultKind::SensorNoise ||
         k == FaultKind::MissedObstacle;
}

// SplitMix64 and Box–Muller: the same numbers on every platform (std::normal_distribution is
// the standard library's own).
std::uint64_t next(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The slot of a ring of `size` entries, `n` of them written so far, that holds the entry `back`
// places before the newest (back = −1: the slot the next one is written to). 0 ≤ back < min(n, size).
std::size_t ring_slot(long n, long back, std::size_t size) {
  return static_cast<std::size_t>(n - 1 - back) % size;
}

}  // namespace

std::vector<Fault> parse_faults(std::span<const std::string> texts, const Scene& scene,
                                const std::string& origin) {
  std::vector<Fault> out;
  for (const std::string& text : texts) {
    auto fail = [&](const std::string& what) {
      throw InputError(fmt::format("{} '{}': {}", origin, text, what));
    };
    const std::size_t colon = text.find(':');
    const std::string name = text.substr(0, colon);
    const auto info =
        std::find_if(kinds().begin(), kinds().end(), [&](const KindInfo& k) { return name == k.name; });
    if (info == kinds().end())
      fail(fmt::format("unknown fault '{}' (expected one of: {})", name, kind_list()));
    Fault f;
    f.kind = info->kind;
    f.text = text;
    std::map<std::string, std::string> values;
    if (colon != std::string::npos) {
      const std::string rest = text.substr(colon + 1);
      std::size_t begin = 0;
      while (begin <= rest.size()) {
        const std::size_t comma = std::min(rest.find(',', begin), rest.size());
        const std::string item = rest.substr(begin, comma - begin);
        const std::size_t eq = item.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
          fail(fmt::format("'{}': expected KEY=VALUE", item));
        const std::string key = item.substr(0, eq);
        const bool allowed = key == "at" || key == "for" ||
                             std::find_if(info->keys.begin(), info->keys.end(),
                                          [&](const char* k) { return key == k; }) != info->keys.end();
        if (!allowed) {
          std::string list = "at, for";
          for (const char* k : info->keys) list += ", " + std::string(k);
          fail(fmt::format("unknown key '{}' (expected one of: {})", key, list));
        }
        if (!values.emplace(key, item.substr(eq + 1)).second)
          fail(fmt::format("key '{}' given twice (expected each key once)", key));
        begin = comma + 1;
      }
    }
    for (const char* r : info->required) {
      if (!values.count(r)) fail(fmt::format("'{}' is missing (expected {}=VALUE)", r, r));
    }
    auto number = [&](const char* key, double lo, double hi, bool lo_open) {
      const std::string& v = values.at(key);
      double x = 0.0;
      const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
      if (ec != std::errc() || end != v.data() + v.size() || !std::isfinite(x) || x > hi ||
          (lo_open ? x <= lo : x < lo))
        fail(fmt::format("{}={}: expected a number {} {} and at most {}", key, v, lo_open ? "above" : "from",
                         lo, hi));
      return x;
    };
    auto integer = [&](const char* key, int lo, int hi) {
      const std::string& v = values.at(key);
      int x = 0;
      const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
      if (ec != std::errc() || end != v.data() + v.size() || x < lo || x > hi)
        fail(fmt::format("{}={}: expected a whole number from {} to {}", key, v, lo, hi));
      return x;
    };
    auto indexed = [&](const char* key, int count, auto name_of, const char* what) {
      const std::string& v = values.at(key);
      for (int i = 0; i < count; ++i) {
        if (name_of(i) == v) return i;
      }
      std::string list;
      for (int i = 0; i < count && i < 20; ++i) list += (i ? ", " : "") + name_of(i);
      fail(fmt::format("{}={}: no such {} (expected one of: {})", key, v, what, list));
      return -1;
    };
    if (values.count("at")) f.at = number("at", 0.0, 1e6, false);
    if (values.count("for")) f.until = f.at + number("for", 0.0, 1e6, true);
    switch (f.kind) {
      case FaultKind::SensorDropout:
        break;
      case FaultKind::SensorDelay:
        f.value = number("delay", 0.0, 1.0, true);
        break;
      case FaultKind::SensorNoise:
        f.value = number("sigma", 0.0, 0.1, false);
        break;
      case FaultKind::MissedObstacle:
        f.index = indexed(
            "obstacle", static_cast<int>(scene.world.obstacles.size()),
            [&](int i) { return scene.world.obstacles[i].name; }, "obstacle");
        break;
      case FaultKind::JointNoise:
        if (!values.count("sigma") && !values.count("velocity_sigma"))
          fail("no noise given (expected sigma=RAD and/or velocity_sigma=RAD_PER_S)");
        if (values.count("sigma")) f.value = number("sigma", 0.0, 0.1, false);
        if (values.count("velocity_sigma")) f.value2 = number("velocity_sigma", 0.0, 1.0, false);
        break;
      case FaultKind::FrozenEncoder:
        f.index = indexed(
            "joint", scene.model.dof(), [&](int i) { return scene.model.joints()[i].name; },
            "actuated joint");
        break;
      case FaultKind::VelocityLimit:
      case FaultKind::EffortLimit:
        f.value = number("factor", 0.0, 1.0, true);
        break;
      case FaultKind::Latency:
        f.ticks = integer("ticks", 1, 1000);
        break;
      case FaultKind::Overrun:
        f.every = integer("every", 2, 100000);
        f.ticks = values.count("ticks") ? integer("ticks", 1, f.every - 1) : 1;
        break;
      case FaultKind::Payload:
        if (values.count("at") || values.count("for"))
          fail("a payload is carried from the start (expected mass=KG alone, no at or for)");
        f.value = number("mass", 0.0, 1000.0, true);
        break;
    }
    out.push_back(std::move(f));
  }
  return out;
}

bool fault_applies(FaultKind kind, const std::string& controller, bool senses) {
  if (kind == FaultKind::VelocityLimit) return controller == "kinematic";
  if (kind == FaultKind::EffortLimit) return controller == "dynamic";
  return senses || !is_sensing(kind);
}

void check_faults(const std::vector<Fault>& faults, const std::string& controller, bool senses) {
  for (const Fault& f : faults) {
    if (fault_applies(f.kind, controller, senses)) continue;
    const char* why =
        f.kind == FaultKind::VelocityLimit
            ? "velocity-limit is a fault of velocity drives (expected --controller kinematic; the "
              "dynamic controller's drives take effort-limit)"
        : f.kind == FaultKind::EffortLimit
            ? "effort-limit is a fault of torque drives (expected --controller dynamic; velocity "
              "drives take velocity-limit)"
            : "this run's controller senses nothing (the global strategy's joint tracker; expected a "
              "sensing fault with local, hybrid or replan)";
    throw InputError(fmt::format("--fault '{}': {}", f.text, why));
  }
}

nlohmann::json faults_json(const std::vector<Fault>& faults) {
  nlohmann::json j = nlohmann::json::array();
  for (const Fault& f : faults) j.push_back(f.text);
  return j;
}

bool simulated_model(const std::vector<Fault>& faults, const Scene& scene, RobotModel& out) {
  double mass = 0.0;
  for (const Fault& f : faults) {
    if (f.kind == FaultKind::Payload) mass += f.value;
  }
  if (!(mass > 0.0)) return false;
  const Frame& tip = scene.model.frames()[scene.robot.tip_frame];
  const Eigen::Vector3d c = tip.X_BF * scene.robot.X_TO.p;  // the operational point, tip body frame
  out = scene.model.with_point_mass(tip.body, mass, c);
  return true;
}

// ---------------------------------------------------------------------------------------------

FaultLayer::FaultLayer(std::vector<Fault> faults, const RobotModel& model, int max_pairs, double dt,
                       std::uint32_t seed)
    : faults_(std::move(faults)), model_(model), dt_(dt), rng_(0x6e756c6c73706163ULL ^ seed) {
  const int n = model.dof();
  int delay_ticks = 0, latency = 0;
  for (const Fault& f : faults_) {
    if (f.kind == FaultKind::SensorDelay)
      delay_ticks = std::max(delay_ticks, static_cast<int>(std::lround(f.value / dt)));
    if (f.kind == FaultKind::Latency) latency = std::max(latency, f.ticks);
  }
  if (delay_ticks > 0) {
    ring_.resize(static_cast<std::size_t>(delay_ticks) + 1);
    for (auto& r : ring_) r.reserve(static_cast<std::size_t>(std::max(1, max_pairs)));
    ring_t_.assign(ring_.size(), 0.0);
  }
  held_.reserve(static_cast<std::size_t>(std::max(1, max_pairs)));
  read_.q = Eigen::VectorXd::Zero(n);
  read_.qd = Eigen::VectorXd::Zero(n);
  frozen_q_ = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  commands_.assign(static_cast<std::size_t>(latency) + 1, Eigen::VectorXd::Zero(n));
  last_command_ = Eigen::VectorXd::Zero(n);
  clipped_.assign(static_cast<std::size_t>(n), 0);
  frozen_active_.assign(static_cast<std::size_t>(n), 0);
  limit_ = Eigen::VectorXd::Zero(n);
}

double FaultLayer::normal() {
  // Box–Muller on two uniform draws in (0, 1].
  const double u1 = (static_cast<double>(next(rng_) >> 11) + 1.0) * 0x1.0p-53;
  const double u2 = static_cast<double>(next(rng_) >> 11) * 0x1.0p-53;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
}

double FaultLayer::sense(double t, std::vector<ProximityPair>& pairs) {
  double stamp = t;
  if (!ring_.empty()) {
    // Every reading enters the ring; while a delay is active, the one of `delay` ago comes out.
    const std::size_t size = ring_.size();
    ring_[ring_slot(ring_n_, -1, size)] = pairs;
    ring_t_[ring_slot(ring_n_, -1, size)] = t;
    ++ring_n_;
    for (const Fault& f : faults_) {
      if (f.kind != FaultKind::SensorDelay || !f.active(t)) continue;
      const long k = std::min<long>(std::lround(f.value / dt_), ring_n_ - 1);
      const std::size_t i = ring_slot(ring_n_, k, size);
      pairs = ring_[i];
      stamp = ring_t_[i];
      break;
    }
  }
  for (const Fault& f : faults_) {
    if (!f.active(t)) continue;
    if (f.kind == FaultKind::MissedObstacle) {
      std::erase_if(pairs, [&](const ProximityPair& p) { return p.obstacle == f.index; });
    } else if (f.kind == FaultKind::SensorNoise && f.value > 0.0) {
      for (ProximityPair& p : pairs) p.distance += f.value * normal();
    }
  }
  if (blind(t)) {
    pairs = held_;  // nothing arrived: the last reading, with its stamp
    return held_t_;
  }
  held_ = pairs;
  held_t_ = stamp;
  return stamp;
}

const RobotState& FaultLayer::read(const RobotState& truth) {
  read_.t = truth.t;
  read_.q = truth.q;
  read_.qd = truth.qd;
  for (const Fault& f : faults_) {
    if (f.kind == FaultKind::JointNoise && f.active(truth.t)) {
      for (int i = 0; i < read_.q.size(); ++i) {
        if (f.value > 0.0) read_.q[i] += f.value * normal();
        if (f.value2 > 0.0) read_.qd[i] += f.value2 * normal();
      }
    }
  }
  // A joint is frozen while any of its frozen-encoder faults is active; it holds the value it
  // had when that began and reads again once none is.
  std::fill(frozen_active_.begin(), frozen_active_.end(), 0);
  for (const Fault& f : faults_) {
    if (f.kind == FaultKind::FrozenEncoder && f.active(truth.t)) frozen_active_[f.index] = 1;
  }
  for (int j = 0; j < read_.q.size(); ++j) {
    if (!frozen_active_[j]) {
      frozen_q_[j] = std::numeric_limits<double>::quiet_NaN();
      continue;
    }
    if (std::isnan(frozen_q_[j])) frozen_q_[j] = truth.q[j];
    read_.q[j] = frozen_q_[j];
    read_.qd[j] = 0.0;
  }
  return read_;
}

bool FaultLayer::hides(int obstacle, double t) const {
  return std::any_of(faults_.begin(), faults_.end(), [&](const Fault& f) {
    return f.kind == FaultKind::MissedObstacle && f.index == obstacle && f.active(t);
  });
}

bool FaultLayer::blind(double t) const {
  return std::any_of(faults_.begin(), faults_.end(),
                     [&](const Fault& f) { return f.kind == FaultKind::SensorDropout && f.active(t); });
}

bool FaultLayer::misses(long k, double t) const {
  for (const Fault& f : faults_) {
    if (f.kind != FaultKind::Overrun || !f.active(t)) continue;
    const long k0 = static_cast<long>(std::ceil(f.at / dt_ - 1e-9));
    if ((k - k0) % f.every >= f.every - f.ticks) return true;
  }
  return false;
}

bool FaultLayer::actuate(double t, const Eigen::VectorXd* command, CommandMode mode,
                         Eigen::VectorXd& applied) {
  // The drives' period: the command that arrived (the last one again when the controller missed
  // its period, an overrun), delayed by the latency, clipped by weaker limits.
  const std::size_t size = commands_.size();
  if (command) last_command_ = *command;
  commands_[ring_slot(commands_n_, -1, size)] = last_command_;
  ++commands_n_;
  long k = 0;
  for (const Fault& f : faults_) {
    if (f.kind == FaultKind::Latency && f.active(t)) k = std::max<long>(k, f.ticks);
  }
  k = std::min<long>(k, commands_n_ - 1);
  applied = commands_[ring_slot(commands_n_, k, size)];
  bool limited = false;
  std::fill(clipped_.begin(), clipped_.end(), 0);
  for (const Fault& f : faults_) {
    if (!f.active(t)) continue;
    const bool velocity = f.kind == FaultKind::VelocityLimit && mode == CommandMode::Velocity;
    const bool effort = f.kind == FaultKind::EffortLimit && mode == CommandMode::Torque;
    if (!velocity && !effort) continue;
    limit_ = f.value * (velocity ? model_.velocity_limits() : model_.effort_limits());
    for (int i = 0; i < applied.size(); ++i) {
      if (!std::isfinite(limit_[i])) continue;
      const double a = std::clamp(applied[i], -limit_[i], limit_[i]);
      if (a != applied[i]) limited = true, clipped_[static_cast<std::size_t>(i)] = 1;
      applied[i] = a;
    }
  }
  return limited;
}

// ---------------------------------------------------------------------------------------------

StaleReadingPredictor::StaleReadingPredictor(const RobotModel& model, double dt, double horizon)
    : model_(model), dt_(dt), then_(model), now_(model) {
  const std::size_t size = static_cast<std::size_t>(std::ceil(horizon / dt)) + 2;
  q_.assign(size, Eigen::VectorXd::Zero(model.dof()));
  t_.assign(size, 0.0);
}

void StaleReadingPredictor::push(double t, const Eigen::VectorXd& q) {
  const std::size_t i = ring_slot(n_, -1, q_.size());
  q_[i] = q;
  t_[i] = t;
  ++n_;
}

void StaleReadingPredictor::predict(double stamp, std::span<ProximityPair> pairs) {
  if (n_ == 0 || pairs.empty()) return;
  const std::size_t size = q_.size();
  const std::size_t last = ring_slot(n_, 0, size);
  const double age = t_[last] - stamp;
  if (!(age > 0.5 * dt_)) return;
  const long back = std::min<long>(std::lround(age / dt_), std::min<long>(n_, static_cast<long>(size)) - 1);
  const std::size_t then = ring_slot(n_, back, size);
  forward_kinematics(model_, then_, q_[then]);
  forward_kinematics(model_, now_, q_[last]);
  for (ProximityPair& p : pairs) {
    const Eigen::Vector3d p_old = p.p_robot;
    if (p.body >= 0 && p.body < static_cast<int>(now_.X_WB.size()))
      p.p_robot = now_.X_WB[p.body] * (then_.X_WB[p.body].inverse() * p_old);
    const Eigen::Vector3d obstacle_motion = age * p.v_obstacle;
    p.p_obstacle += obstacle_motion;
    p.distance += p.normal.dot((p.p_robot - p_old) - obstacle_motion);
  }
}

// ---------------------------------------------------------------------------------------------

FaultMonitor::FaultMonitor(const RobotModel& model, double dt, const Eigen::VectorXd& max_acceleration,
                           double velocity_scale)
    : model_(model),
      dt_(dt),
      max_acceleration_(max_acceleration),
      velocity_reflex_(std::max(kVelocityReflex, velocity_scale + 0.05)) {
  events_.reserve(kMaxEvents);  // the record's bound: no reallocation in the loop
}

void FaultMonitor::latch(double t, const char* what, std::string detail) {
  if (!stop_) stop_cause_ = what;
  stop_ = true;
  note(t, what, std::move(detail));
}

void FaultMonitor::note(double t, const char* what, std::string detail) {
  if (events_.size() >= kMaxEvents) return;  // a bound on the record: transitions past it are not kept
  events_.push_back(Event{t, what, std::move(detail)});
}

double FaultMonitor::update(double t, double stamp, const RobotState& link, const RobotState& motor,
                            bool drive_limited) {
  double target = 1.0;
  if (!std::isnan(stamp)) {
    const double age = t - stamp;
    if (age > kFreshAge + 1e-9) {
      if (!stale_) note(t, "sensor stale", fmt::format("the reading is {:.3f} s old", age));
      stale_ = true;
      target = std::clamp((kSensorTimeout - age) / (kSensorTimeout - kFreshAge), 0.0, 1.0);
    } else if (stale_) {
      note(t, "sensor fresh");
      stale_ = false;
    }
    if (age >= kSensorTimeout - 1e-9 && !stop_)
      latch(t, "sensor timeout", fmt::format("no reading for {:.3f} s", age));
  }
  if (!use_motor_) {
    for (int i = 0; i < link.q.size(); ++i) {
      const double e = std::abs(link.q[i] - motor.q[i]);
      if (e > kEncoderTolerance) {
        use_motor_ = true;
        latch(t, "encoder disagreement",
              fmt::format("joint '{}': link and motor sides {:.4f} apart", model_.joints()[i].name, e));
        break;
      }
    }
  }
  // The limit reflex, on the motor-side (true) reading.
  for (int i = 0; i < motor.q.size() && !stop_; ++i) {
    const double v = motor.qd[i], vmax = model_.velocity_limits()[i];
    const double q_stop = motor.q[i] + v * std::abs(v) / (2.0 * max_acceleration_[i]);
    const bool too_fast = std::isfinite(vmax) && std::abs(v) > velocity_reflex_ * vmax;
    const bool too_far = q_stop > model_.upper_limits()[i] || q_stop < model_.lower_limits()[i];
    if (too_fast || too_far) {
      latch(t, "joint limit reflex",
            too_fast ? fmt::format("joint '{}' at {:.2f} of its velocity limit", model_.joints()[i].name,
                                   std::abs(v) / vmax)
                     : fmt::format("joint '{}' would stop at {:.4f}, beyond its limits [{:.4f}, {:.4f}]",
                                   model_.joints()[i].name, q_stop, model_.lower_limits()[i],
                                   model_.upper_limits()[i]));
    }
  }
  if (drive_limited) {
    if (!limiting_) note(t, "drive limiting");
    limiting_ = true;
    drive_cap_ = std::max(0.0, drive_cap_ - kDriveSlowdown * dt_);
    limited_at_rest_ = rate_ <= 0.0 ? limited_at_rest_ + dt_ : 0.0;
    if (limited_at_rest_ >= kDriveTimeout - 1e-9 && !stop_)
      latch(t, "drive timeout",
            fmt::format("limited for {:.3f} s with the reference at rest", limited_at_rest_));
  } else {
    if (limiting_) note(t, "drive clear");
    limiting_ = false;
    limited_at_rest_ = 0.0;
    drive_cap_ = std::min(1.0, drive_cap_ + kDriveRecovery * dt_);
  }
  target = std::min(target, drive_cap_);
  rate_ = std::clamp(target, rate_ - kRateSlew * dt_, rate_ + kRateSlew * dt_);
  min_rate_ = std::min(min_rate_, rate_);
  return rate_;
}

nlohmann::json FaultMonitor::events_json() const {
  nlohmann::json j = nlohmann::json::array();
  for (const Event& e : events_) {
    nlohmann::json x = {{"time_s", e.t}, {"event", e.what}};
    if (!e.detail.empty()) x["detail"] = e.detail;
    j.push_back(std::move(x));
  }
  return j;
}

}  // namespace nullspace::episode
