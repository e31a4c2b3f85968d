#include "nullspace/episode/run_record.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace::episode {
namespace {

constexpr double kLimitTolerance = 1e-4;  // rad or m beyond a limit before it counts as a violation
constexpr double kRatioTolerance = 1e-3;  // relative excess of a velocity, acceleration or torque limit

nlohmann::json finite_or_null(double x) {
  return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr);
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = p * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(idx));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

nlohmann::json name_or_null(const std::string& name) {
  return name.empty() ? nlohmann::json(nullptr) : nlohmann::json(name);
}
nlohmann::json point_json(const Eigen::Vector3d& p) {
  return {p.x(), p.y(), p.z()};
}

nlohmann::json contact_json(const std::optional<ContactEvent>& c, const Scene& scene) {
  if (!c) return nullptr;
  nlohmann::json j = {{"time_s", c->t},
                      {"link", name_or_null(link_name(scene, c->body))},
                      {"depth_m", c->depth},
                      {"point_m", point_json(c->point)}};
  if (c->obstacle >= 0) {
    j["obstacle"] = name_or_null(obstacle_name(scene, c->obstacle));
  } else {
    j["other_link"] = name_or_null(link_name(scene, c->other_body));
  }
  return j;
}

nlohmann::json stop_json(const std::optional<StopEvent>& e, const Scene& scene) {
  if (!e) return nullptr;
  nlohmann::json j = {{"time_s", e->t},
                      {"link", name_or_null(link_name(scene, e->body))},
                      {"obstacle", name_or_null(obstacle_name(scene, e->obstacle))},
                      {"distance_m", e->distance},
                      {"point_m", point_json(e->point)}};
  if (e->other_body >= 0) j["other_link"] = name_or_null(link_name(scene, e->other_body));
  if (!e->cause.empty()) j["cause"] = e->cause;  // a reflex's stop (docs/faults.md)
  return j;
}

// The time limit's detail: the final errors and whether the run had stalled (kStallWindow).
nlohmann::json time_limit_json(const RunRecord& r) {
  if (r.samples.empty()) return nullptr;
  const RunSample& last = r.samples.back();
  const double from = last.t - kStallWindow;
  const auto it = std::find_if(r.samples.begin(), r.samples.end(),
                               [&](const RunSample& s) { return s.t >= from - 1e-9; });
  const double dp = it->goal_position_error - last.goal_position_error;
  const double dr = it->goal_orientation_error - last.goal_orientation_error;
  return {{"final_position_error_m", r.final_position_error},
          {"final_orientation_error_rad", r.final_orientation_error},
          {"window_s", last.t - it->t},
          {"position_progress_m", dp},
          {"orientation_progress_rad", dr},
          {"stalled", dp < kStallPosition && dr < kStallOrientation}};
}
}  // namespace

// Names of what the indices of the simulation and the sensor refer to.
std::string link_name(const Scene& scene, int body) {
  const auto& bodies = scene.model.bodies();
  return body >= 0 && body < static_cast<int>(bodies.size()) ? bodies[body].name : std::string();
}
std::string obstacle_name(const Scene& scene, int obstacle) {
  const auto& obstacles = scene.world.obstacles;
  return obstacle >= 0 && obstacle < static_cast<int>(obstacles.size()) ? obstacles[obstacle].name
                                                                        : std::string();
}

void RunRecord::note_contacts(double t, const GroundTruth& truth) {
  ContactEvent e;
  for (const Contact& c : truth.contacts) {
    e = {t, c.body, c.obstacle, c.other_body, c.depth, c.point};
    if (c.obstacle < 0) {
      if (!first_self_contact) first_self_contact = e;
      continue;
    }
    if (!deepest_contact || c.depth > deepest_contact->depth) deepest_contact = e;
    if (!first_contact || (first_contact->t == t && c.depth > first_contact->depth)) first_contact = e;
  }
}

nlohmann::json run_metrics(const RunRecord& r, const Scene& scene) {
  const RobotModel& model = scene.model;
  int contact_steps = 0, self_contact_steps = 0, violations = 0, limited = 0, saturated = 0, invalid = 0;
  double torque_ratio = 0.0, acceleration_ratio = 0.0;
  double min_clearance = std::numeric_limits<double>::infinity();
  double path = 0.0, sq = 0.0, vel_ratio = 0.0;
  std::vector<double> ticks;
  ticks.reserve(r.samples.size());
  for (std::size_t k = 0; k < r.samples.size(); ++k) {
    const RunSample& s = r.samples[k];
    contact_steps += s.contacts > 0;
    limited += s.limited;
    saturated += s.saturated;
    invalid += s.invalid_input;
    torque_ratio = std::max(torque_ratio, s.torque_ratio);
    acceleration_ratio = std::max(acceleration_ratio, s.acceleration_ratio);
    self_contact_steps += s.self_contacts > 0;
    min_clearance = std::min(min_clearance, s.min_clearance);
    sq += s.position_error * s.position_error;
    if (k > 0) path += (s.p_op - r.samples[k - 1].p_op).norm();
    bool violated = false;
    for (int i = 0; i < model.dof(); ++i) {
      violated |= s.q[i] < model.lower_limits()[i] - kLimitTolerance ||
                  s.q[i] > model.upper_limits()[i] + kLimitTolerance;
      vel_ratio = std::max(vel_ratio, std::abs(s.qd[i]) / model.velocity_limits()[i]);
    }
    violations += violated;
    if (k > 0) ticks.push_back(s.tick_us);  // the first tick warms caches
  }
  const bool collided = contact_steps > 0;
  // The limits a real arm enforces: a run that went beyond one does not succeed.
  std::vector<std::string> exceeded;
  if (violations > 0) exceeded.push_back("position");
  if (vel_ratio > 1.0 + kRatioTolerance) exceeded.push_back("velocity");
  if (acceleration_ratio > 1.0 + kRatioTolerance) exceeded.push_back("acceleration");
  if (r.torque_mode && torque_ratio > 1.0 + kRatioTolerance) exceeded.push_back("torque");
  double mean_tick = 0.0;
  for (double t : ticks) mean_tick += t;
  if (!ticks.empty()) mean_tick /= static_cast<double>(ticks.size());
  nlohmann::json m;
  m["scene"] = r.scene;
  m["strategy"] = r.strategy;
  m["controller"] = r.controller;
  m["avoidance"] = r.avoidance;
  m["success"] = r.goal_reached && !collided && !r.protective_stop && exceeded.empty();
  m["collided"] = collided;
  m["contact_steps"] = contact_steps;
  m["self_contact_steps"] = self_contact_steps;
  m["min_clearance_m"] = finite_or_null(min_clearance);
  m["final_position_error_m"] = r.final_position_error;
  m["final_orientation_error_rad"] = r.final_orientation_error;
  m["duration_s"] = r.samples.empty() ? 0.0 : r.samples.back().t;
  m["plan_time_s"] = r.plan_time_s ? nlohmann::json(*r.plan_time_s) : nlohmann::json(nullptr);
  m["path_length_ee_m"] = path;
  m["tracking_error_rms_m"] = r.samples.empty() ? 0.0 : std::sqrt(sq / static_cast<double>(r.samples.size()));
  m["joint_limit_violations"] = violations;
  m["max_joint_velocity_ratio"] = vel_ratio;
  m["protective_stop"] = r.protective_stop;
  m["limited_steps"] = limited;
  m["saturated_steps"] = saturated;
  m["invalid_input_steps"] = invalid;
  m["max_torque_ratio"] = r.torque_mode ? nlohmann::json(torque_ratio) : nlohmann::json(nullptr);
  m["max_joint_acceleration_ratio"] = acceleration_ratio;
  m["limits_exceeded"] = exceeded;
  m["replans"] = r.replans.size();
  nlohmann::json events = nlohmann::json::array();
  for (const ReplanEvent& e : r.replans) {
    events.push_back({{"t", e.t},
                      {"trigger", e.trigger},
                      {"planned_at", e.planned_at},
                      {"plan_time_s", e.plan_time_s},
                      {"status", e.status},
                      {"message", e.message},
                      {"perceived", e.perceived},
                      {"p_op_m", point_json(e.p_op)}});
  }
  m["replan_events"] = events;
  m["control_step_us"] = {{"mean", mean_tick},
                          {"p99", percentile(ticks, 0.99)},
                          {"max", ticks.empty() ? 0.0 : *std::max_element(ticks.begin(), ticks.end())}};
  m["wall_time_s"] = r.wall_time_s;
  // The cause, most telling first: a collision, else a protective stop, else the goal, else the clock.
  const bool success = m["success"].get<bool>();
  const std::string end_reason = collided            ? "collision"
                                 : r.protective_stop ? "protective stop"
                                 : !exceeded.empty() ? "limit exceeded"
                                 : success           ? "goal reached"
                                                     : "time limit";
  m["end_reason"] = end_reason;
  m["end_detail"] = {
      {"ended_by", r.ended_by},
      {"first_contact", contact_json(r.first_contact, scene)},
      {"deepest_contact", contact_json(r.deepest_contact, scene)},
      {"first_self_contact", contact_json(r.first_self_contact, scene)},
      {"protective_stop", stop_json(r.stop, scene)},
      {"time_limit", end_reason == "time limit" ? time_limit_json(r) : nlohmann::json(nullptr)}};
  m["steps"] = r.samples.size();
  m["seed"] = r.identity.seed;
  m["planner"] = r.identity.planner ? nlohmann::json(*r.identity.planner) : nlohmann::json(nullptr);
  m["sensing"] = r.identity.sensing;
  m["priority"] = r.identity.priority;
  m["settings_digest"] = r.identity.settings_digest;
  m["sensed_pairs_dropped"] = r.dropped_pairs;
  return m;
}
namespace {

std::string quoted_or(const nlohmann::json& name, const char* fallback) {
  return name.is_string() ? fmt::format("'{}'", name.get<std::string>()) : std::string(fallback);
}

}  // namespace

std::string depth_text(double depth_m) {
  return depth_m >= 1e-4 ? fmt::format("{:.1f} mm", 1e3 * depth_m) : fmt::format("{:.2g} m", depth_m);
}

std::string end_cause(const nlohmann::json& m) {
  const std::string reason = m.value("end_reason", std::string());
  if (!m.contains("end_detail") || !m["end_detail"].is_object()) return reason;
  const nlohmann::json& d = m["end_detail"];
  auto num = [](const nlohmann::json& j, const char* key) {
    return j.contains(key) && j[key].is_number() ? j[key].get<double>() : 0.0;
  };
  if (reason == "collision" && d["first_contact"].is_object()) {
    const nlohmann::json& c = d["first_contact"];
    const nlohmann::json& deep = d["deepest_contact"];
    std::string text = fmt::format("collision at {:.3f} s, link {} into obstacle {}", num(c, "time_s"),
                                   quoted_or(c["link"], "?"), quoted_or(c["obstacle"], "?"));
    if (deep.is_object()) {
      text +=
          fmt::format(", deepest {} at {:.3f} s (link {}, obstacle {})", depth_text(num(deep, "depth_m")),
                      num(deep, "time_s"), quoted_or(deep["link"], "?"), quoted_or(deep["obstacle"], "?"));
    }
    if (d["ended_by"].is_string())
      text += fmt::format("; the run ended by {}", d["ended_by"].get<std::string>());
    return text;
  }
  if (reason == "protective stop" && d["protective_stop"].is_object()) {
    const nlohmann::json& e = d["protective_stop"];
    if (e.contains("cause") && e["cause"].is_string())
      return fmt::format("protective stop at {:.3f} s: {}", num(e, "time_s"), e["cause"].get<std::string>());
    const std::string other = e["obstacle"].is_string()  ? "obstacle " + quoted_or(e["obstacle"], "?")
                              : e.contains("other_link") ? "link " + quoted_or(e["other_link"], "?")
                                                         : std::string("an unattributed obstacle");
    return fmt::format("protective stop at {:.3f} s, link {} {:.1f} mm from {}", num(e, "time_s"),
                       quoted_or(e["link"], "?"), 1e3 * num(e, "distance_m"), other);
  }
  if (reason == "time limit" && d["time_limit"].is_object()) {
    const nlohmann::json& t = d["time_limit"];
    return fmt::format(
        "time limit, final error {:.4g} m / {:.4g} rad, {} (the error to the goal fell {:.1f} mm over "
        "the last {:.2g} s)",
        num(t, "final_position_error_m"), num(t, "final_orientation_error_rad"),
        t.value("stalled", false) ? "stalled" : "still progressing", 1e3 * num(t, "position_progress_m"),
        num(t, "window_s"));
  }
  if (reason == "limit exceeded" && m.contains("limits_exceeded") && m["limits_exceeded"].is_array()) {
    std::string text = "limit exceeded:";
    const auto ratio = [&](const char* key) {
      return m.contains(key) && m[key].is_number() ? m[key].get<double>() : 0.0;
    };
    for (const auto& l : m["limits_exceeded"]) {
      const std::string name = l.is_string() ? l.get<std::string>() : "?";
      if (name == "position")
        text +=
            fmt::format(" joint positions on {} step(s)", static_cast<int>(ratio("joint_limit_violations")));
      else if (name == "velocity")
        text += fmt::format(" velocity {:.3g}× its limit", ratio("max_joint_velocity_ratio"));
      else if (name == "acceleration")
        text += fmt::format(" acceleration {:.3g}× its limit", ratio("max_joint_acceleration_ratio"));
      else if (name == "torque")
        text += fmt::format(" torque {:.3g}× its limit", ratio("max_torque_ratio"));
      text += ",";
    }
    text.pop_back();
    return text;
  }
  return reason;
}

std::string replan_summary(const nlohmann::json& m) {
  const nlohmann::json events = m.value("replan_events", nlohmann::json::array());
  if (events.empty()) return "";
  std::string list;
  for (const nlohmann::json& e : events) {
    list += fmt::format("{}{} at {:.3f} s: {}", list.empty() ? "" : "; ", e.value("trigger", std::string()),
                        e.value("t", 0.0), e.value("status", std::string()));
  }
  return fmt::format("{} replan{} ({})", events.size(), events.size() == 1 ? "" : "s", list);
}

std::string run_summary(const nlohmann::json& m) {
  auto num = [&](const char* key) {
    return m[key].is_null() ? std::string("n/a") : fmt::format("{:.4g}", m[key].get<double>());
  };
  return fmt::format(
             "{} on {} ({} controller, avoidance {}): {} after {} s: {}. Minimum clearance {} m, {} contact "
             "step(s); "
             "final error {} m / {} rad; tracking error RMS {} m; plan time {} s; control tick mean {:.1f} "
             "us, p99 "
             "{:.1f} us; "
             "wall time {:.2f} s.",
             m["strategy"].get<std::string>(), m["scene"].get<std::string>(),
             m["controller"].get<std::string>(), m["avoidance"].get<std::string>(),
             m["success"].get<bool>() ? "SUCCESS" : "FAILURE", num("duration_s"), end_cause(m),
             num("min_clearance_m"), m["contact_steps"].get<int>(), num("final_position_error_m"),
             num("final_orientation_error_rad"), num("tracking_error_rms_m"), num("plan_time_s"),
             m["control_step_us"]["mean"].get<double>(), m["control_step_us"]["p99"].get<double>(),
             m["wall_time_s"].get<double>()) +
         (replan_summary(m).empty() ? std::string() : " " + replan_summary(m) + ".");
}

}  // namespace nullspace::episode
