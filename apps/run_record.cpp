#include "apps/run_record.hpp"

#include <fmt/format.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "apps/svg_plot.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace::apps {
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

void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

// Projection of world points onto a view plane: top (x, y) or side (x, z).
Eigen::Vector2d project(const Eigen::Vector3d& p, bool top) {
  return top ? Eigen::Vector2d(p.x(), p.y()) : Eigen::Vector2d(p.x(), p.z());
}

std::vector<Eigen::Vector2d> box_outline(const Transform& X, const Eigen::Vector3d& half, bool top) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(),
                            (k & 4 ? 1 : -1) * half.z());
    pts.push_back(project(X * c, top));
  }
  return convex_hull(pts);
}

std::vector<Eigen::Vector2d> cylinder_outline(const Transform& X, double r, double length, bool top) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 48; ++k) {
    const double a = 2.0 * M_PI * k / 48.0;
    for (double z : {-0.5 * length, 0.5 * length})
      pts.push_back(project(X * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z), top));
  }
  return convex_hull(pts);
}

// How an obstacle is drawn: fill (layer under the robot) or outline (over it).
struct ObstacleStyle {
  std::string fill, stroke;
  double opacity = 0.7;
  int layer = 0;
  std::string css_class;
  bool hatched = false, dashed = false;
  double stroke_px = 1.0;
};

void add_outline(Drawing& d, std::vector<Eigen::Vector2d> points, const ObstacleStyle& s) {
  d.polygons.push_back({std::move(points), s.fill, s.stroke, s.opacity, s.layer, s.css_class, s.hatched,
                        s.dashed, s.stroke_px});
}

// A capsule's silhouette: the hull of its end spheres' outlines.
std::vector<Eigen::Vector2d> capsule_outline(const Transform& X, double r, double length, bool top) {
  std::vector<Eigen::Vector2d> pts;
  for (const double z : {-0.5 * length, 0.5 * length}) {
    const Eigen::Vector2d c = project(X * Eigen::Vector3d(0, 0, z), top);
    for (int k = 0; k < 32; ++k) {
      const double a = 2.0 * M_PI * k / 32.0;
      pts.push_back(c + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
    }
  }
  return convex_hull(pts);
}

void draw_obstacle(Drawing& d, const Obstacle& o, const Transform& X, bool top, const ObstacleStyle& style) {
  switch (o.shape) {
    case ObstacleShape::Box:
      add_outline(d, box_outline(X, 0.5 * o.size, top), style);
      break;
    case ObstacleShape::Sphere:
      d.circles.push_back({project(X.p, top), o.radius, style.fill, style.stroke, style.opacity, style.layer,
                           style.css_class, style.hatched, style.dashed, style.stroke_px});
      break;
    case ObstacleShape::Cylinder:
      add_outline(d, cylinder_outline(X, o.radius, o.length, top), style);
      break;
    case ObstacleShape::Capsule:
      add_outline(d, capsule_outline(X, o.radius, o.length, top), style);
      break;
    case ObstacleShape::Octomap:
    case ObstacleShape::Points: {
      // Voxel sources: filled, each voxel (or point) on its own; outlined, the hull of them all.
      const bool outline_only = style.fill.empty();
      std::vector<Eigen::Vector2d> hull;
      auto voxel = [&](const Eigen::Vector3d& c, double h) {
        if (outline_only) {
          const auto box =
              box_outline(X * Transform(Eigen::Matrix3d::Identity(), c), Eigen::Vector3d::Constant(h), top);
          hull.insert(hull.end(), box.begin(), box.end());
        } else {
          d.polygons.push_back(
              {box_outline(X * Transform(Eigen::Matrix3d::Identity(), c), Eigen::Vector3d::Constant(h), top),
               style.fill, "", style.opacity, style.layer, style.css_class});
        }
      };
      int drawn = 0;
      if (o.shape == ObstacleShape::Octomap && o.octree) {
        for (auto it = o.octree->begin_leafs(); it != o.octree->end_leafs() && drawn < 20000; ++it) {
          if (!o.octree->isNodeOccupied(*it)) continue;
          const octomap::point3d c = it.getCoordinate();
          voxel({c.x(), c.y(), c.z()}, 0.5 * it.getSize());
          ++drawn;
        }
      }
      if (o.shape == ObstacleShape::Points && o.points) {
        for (std::size_t i = 0; i < o.points->size() && i < 20000; ++i) voxel((*o.points)[i], 0.004);
      }
      if (outline_only && hull.size() >= 3) add_outline(d, convex_hull(hull), style);
      break;
    }
  }
}

// The scene views' layers, bottom to top.
enum Layer : int {
  kObstacleFill = 0,  // every obstacle, filled (unknown ones hatched)
  kRobot = 1,         // the robot at several instants, translucent
  kObstacleEdge = 2,  // every obstacle's outline again, over the robot
  kExecutedPath = 3,
  kPlannedPath = 4,  // over the executed path, thinner and dashed
  kMarkers = 5,      // goal, first contact, protective stop
};

constexpr const char* kKnownFill = "#9e9e9e";
constexpr const char* kKnownEdge = "#333333";
constexpr const char* kUnknownFill = "#ff9800";
constexpr const char* kUnknownEdge = "#e65100";
constexpr const char* kRobotColor = "#1f77b4";
constexpr const char* kExecutedColor = "#d62728";
constexpr const char* kPlannedColor = "#2ca02c";
constexpr const char* kContactColor = "#b71c1c";
constexpr const char* kStopColor = "#9467bd";
constexpr int kRobotInstants = 6;
constexpr int kObstacleInstants = 5;  // a moving obstacle drawn at this many instants

void draw_robot(Drawing& d, const RobotModel& model, const RobotData& data, const std::string& color,
                double opacity, bool top) {
  const std::string cls = "robot";
  for (const CollisionShape& s : model.collision_shapes()) {
    const Transform X = data.X_WB[s.body] * s.X_BS;
    switch (s.type) {
      case CollisionShape::Type::Sphere:
        d.circles.push_back({project(X.p, top), s.radius, color, "", opacity, kRobot, cls});
        break;
      case CollisionShape::Type::Capsule: {
        const Eigen::Vector3d a = X * Eigen::Vector3d(0, 0, -0.5 * s.length);
        const Eigen::Vector3d b = X * Eigen::Vector3d(0, 0, 0.5 * s.length);
        d.strokes.push_back(
            {{project(a, top), project(b, top)}, color, 2.0 * s.radius, 1.5, false, opacity, kRobot, cls});
        break;
      }
      case CollisionShape::Type::Box:
        d.polygons.push_back({box_outline(X, s.half_extents, top), color, "", opacity, kRobot, cls});
        break;
      case CollisionShape::Type::Hull: {
        std::vector<Eigen::Vector2d> pts;
        for (const Eigen::Vector3d& v : s.hull->vertices) pts.push_back(project(X * v, top));
        d.polygons.push_back({convex_hull(pts), color, "", opacity, kRobot, cls});
        break;
      }
    }
  }
  // The skeleton: body origins, parent to child.
  for (int b = 1; b < model.num_bodies(); ++b) {
    d.strokes.push_back({{project(data.X_WB[model.bodies()[b].parent].p, top), project(data.X_WB[b].p, top)},
                         "#222222",
                         0.0,
                         1.0,
                         false,
                         opacity,
                         kRobot,
                         cls});
  }
}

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

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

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

Drawing scene_view(const RunRecord& record, const Scene& scene, bool top) {
  Drawing d;
  d.title = fmt::format("{}: {} ({}, {}), {} view", record.scene, record.strategy, record.controller,
                        record.avoidance, top ? "top" : "side");
  d.x_label = "x [m]";
  d.y_label = top ? "y [m]" : "z [m]";
  const double t_end = record.samples.empty() ? 0.0 : record.samples.back().t;
  bool any_unknown = false, any_moving = false;
  for (const Obstacle& o : scene.world.obstacles) {
    any_unknown |= !o.known;
    // Filled under the robot; outlined again over it, so that nothing hides an obstacle.
    ObstacleStyle fill, edge;
    if (o.known) {
      fill = {kKnownFill, kKnownEdge, 0.7, kObstacleFill, "obstacle-known"};
      edge = {"", kKnownEdge, 1.0, kObstacleEdge, "obstacle-known-edge", false, false, 1.0};
    } else {
      fill = {kUnknownFill, kUnknownEdge, 0.35, kObstacleFill, "obstacle-unknown", true, false, 1.0};
      edge = {"", kUnknownEdge, 1.0, kObstacleEdge, "obstacle-unknown-edge", false, true, 2.0};
    }
    if (!o.moving()) {
      draw_obstacle(d, o, o.X_WO, top, fill);
      draw_obstacle(d, o, o.X_WO, top, edge);
      continue;
    }
    // A moving obstacle at several instants of the run, later ones more opaque, along its path.
    any_moving = true;
    for (int k = 0; k < kObstacleInstants; ++k) {
      const double t = t_end * k / (kObstacleInstants - 1);
      ObstacleStyle f = fill, e = edge;
      f.opacity = (0.15 + 0.5 * k / (kObstacleInstants - 1)) * (o.known ? 1.0 : 0.6);
      f.css_class += " obstacle-moving";
      e.css_class += " obstacle-moving";
      draw_obstacle(d, o, o.pose_at(t), top, f);
      draw_obstacle(d, o, o.pose_at(t), top, e);
      d.labels.push_back({project(o.pose_at(t).p, top), fmt::format("{:.1f} s", t)});
    }
    std::vector<Eigen::Vector2d> path;
    for (const MotionWaypoint& w : o.motion) path.push_back(project(w.xyz, top));
    d.strokes.push_back(
        {path, o.known ? kKnownEdge : kUnknownEdge, 0.0, 1.2, true, 1.0, kObstacleEdge, "obstacle-path"});
  }
  // The robot at several instants (stroboscopic), later ones darker.
  RobotData data(scene.model);
  for (int k = 0; k < kRobotInstants && !record.samples.empty(); ++k) {
    const std::size_t i = (record.samples.size() - 1) * k / (kRobotInstants - 1);
    forward_kinematics(scene.model, data, record.samples[i].q);
    draw_robot(d, scene.model, data, kRobotColor, 0.12 + 0.5 * k / (kRobotInstants - 1), top);
  }
  std::vector<Eigen::Vector2d> trace;
  for (const RunSample& s : record.samples) trace.push_back(project(s.p_op, top));
  d.strokes.push_back({trace, kExecutedColor, 0.0, 3.0, false, 0.9, kExecutedPath, "executed-path"});
  if (!record.planned_op_path.empty()) {
    std::vector<Eigen::Vector2d> path;
    for (const auto& p : record.planned_op_path) path.push_back(project(p, top));
    d.strokes.push_back({path, kPlannedColor, 0.0, 1.6, true, 1.0, kPlannedPath, "planned-path"});
  }
  const Eigen::Vector2d goal = project(scene.goal.X_WG.p, top);
  d.circles.push_back({goal, 0.012, kPlannedColor, "#000000", 1.0, kMarkers, "goal"});
  d.labels.push_back({goal, "goal"});
  using Symbol = Drawing::Symbol;
  d.legend.push_back({kKnownFill, "known obstacle"});
  if (any_unknown)
    d.legend.push_back({kUnknownEdge, "unknown obstacle (hatched, dashed outline)", Symbol::Hatched});
  if (any_moving) {
    d.legend.push_back(
        {kKnownEdge, fmt::format("moving obstacle: its path, and at {} instants (times)", kObstacleInstants),
         Symbol::DashedLine});
  }
  d.legend.push_back({kRobotColor, fmt::format("robot at {} instants (darker = later)", kRobotInstants)});
  d.legend.push_back({kExecutedColor, "executed operational-point path", Symbol::Line});
  if (!record.planned_op_path.empty())
    d.legend.push_back({kPlannedColor, "planned path (dashed, on top)", Symbol::DashedLine});
  if (const auto& c = record.first_contact) {
    const std::string what = fmt::format("first contact at {:.3f} s: link '{}', obstacle '{}'", c->t,
                                         link_name(scene, c->body), obstacle_name(scene, c->obstacle));
    d.markers.push_back(
        {project(c->point, top), Symbol::Cross, kContactColor, what, kMarkers, "marker-contact"});
    d.legend.push_back({kContactColor, what, Symbol::Cross});
  }
  if (const auto& e = record.stop) {
    const std::string other = e->obstacle >= 0
                                  ? fmt::format("obstacle '{}'", obstacle_name(scene, e->obstacle))
                              : e->other_body >= 0 ? fmt::format("link '{}'", link_name(scene, e->other_body))
                                                   : "an obstacle";
    const std::string what = fmt::format("protective stop at {:.3f} s: link '{}' {:.1f} mm from {}", e->t,
                                         link_name(scene, e->body), 1e3 * e->distance, other);
    const std::string op = fmt::format("operational point at the protective stop ({:.3f} s)", e->t);
    d.markers.push_back({project(e->point, top), Symbol::Diamond, kStopColor, what, kMarkers, "marker-stop"});
    d.markers.push_back({project(e->p_op, top), Symbol::Cross, kStopColor, op, kMarkers, "marker-stop", 4.0});
    d.legend.push_back({kStopColor, what, Symbol::Diamond});
    d.legend.push_back({kStopColor, op, Symbol::Cross});
  }
  return d;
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
  m["replans"] = 0;  // no strategy replans yet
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
  return m;
}

void write_time_series_csv(const std::string& path, const RunRecord& r, const Scene& scene) {
  const RobotModel& model = scene.model;
  std::ofstream out(path);
  out << "t";
  for (const Joint& j : model.joints()) out << ",q_" << j.name;
  for (const Joint& j : model.joints()) out << ",qd_" << j.name;
  out << ",x,y,z,x_ref,y_ref,z_ref,position_error,orientation_error,min_clearance,closest_link,closest_"
         "obstacle,"
         "closest_distance,contacts,self_contacts,tick_us,acceleration_ratio";
  for (const auto& name : r.task_names) out << ",activation_" << name;
  out << "\n";
  for (const RunSample& s : r.samples) {
    out << fmt::format("{:.6f}", s.t);
    for (int i = 0; i < model.dof(); ++i) out << fmt::format(",{:.9g}", s.q[i]);
    for (int i = 0; i < model.dof(); ++i) out << fmt::format(",{:.9g}", s.qd[i]);
    out << fmt::format(",{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g}", s.p_op.x(),
                       s.p_op.y(), s.p_op.z(), s.p_ref.x(), s.p_ref.y(), s.p_ref.z(), s.position_error,
                       s.orientation_error, s.min_clearance);
    const bool closest = s.closest_body >= 0 && s.closest_obstacle >= 0;  // none without obstacles
    out << "," << csv_field(link_name(scene, s.closest_body)) << ","
        << csv_field(obstacle_name(scene, s.closest_obstacle)) << ","
        << (closest ? fmt::format("{:.9g}", s.min_clearance) : std::string());
    out << fmt::format(",{},{},{:.3f},{:.6g}", s.contacts, s.self_contacts, s.tick_us, s.acceleration_ratio);
    for (std::size_t k = 0; k < r.task_names.size(); ++k) {
      out << fmt::format(",{:.6g}", k < s.activations.size() ? s.activations[k] : 0.0);
    }
    out << "\n";
  }
}

void write_run_plots(const std::string& dir, const RunRecord& r, const Scene& scene) {
  const RobotModel& model = scene.model;
  std::vector<double> t;
  for (const RunSample& s : r.samples) t.push_back(s.t);
  auto column = [&](auto get) {
    std::vector<double> v;
    for (const RunSample& s : r.samples) v.push_back(get(s));
    return v;
  };
  {
    LinePlot p;
    p.title = fmt::format("{}: minimum clearance ({})", r.scene, r.strategy);
    p.x_label = "time [s]";
    p.y_label = "distance to the nearest obstacle [m]";
    p.series.push_back(
        {"true clearance", t, column([](const RunSample& s) { return s.min_clearance; }), "", false});
    if (r.safety_distance > 0) p.lines.push_back({r.safety_distance, "safety distance", "#d62728"});
    if (r.influence_distance > 0) p.lines.push_back({r.influence_distance, "influence distance", "#ff9800"});
    p.lines.push_back({0.0, "contact", "#000000"});
    write_file(dir + "/clearance.svg", render_line_plot(p));
  }
  {
    LinePlot p;
    p.title = fmt::format("{}: tracking error ({})", r.scene, r.strategy);
    p.x_label = "time [s]";
    p.y_label = "error";
    p.series.push_back(
        {"position [m]", t, column([](const RunSample& s) { return s.position_error; }), "", false});
    p.series.push_back(
        {"orientation [rad]", t, column([](const RunSample& s) { return s.orientation_error; }), "", true});
    write_file(dir + "/tracking_error.svg", render_line_plot(p));
  }
  {
    LinePlot p;
    p.title = fmt::format("{}: joint positions within their limits", r.scene);
    p.x_label = "time [s]";
    p.y_label = "(q − lower) / (upper − lower)";
    for (int i = 0; i < model.dof(); ++i) {
      const double lo = model.lower_limits()[i], hi = model.upper_limits()[i];
      const bool bounded = std::isfinite(lo) && std::isfinite(hi) && hi > lo;
      p.series.push_back(
          {model.joints()[i].name, t,
           column([&](const RunSample& s) { return bounded ? (s.q[i] - lo) / (hi - lo) : 0.5; }), "", false});
    }
    p.lines.push_back({0.0, "lower limit", "#000000"});
    p.lines.push_back({1.0, "upper limit", "#000000"});
    write_file(dir + "/joints.svg", render_line_plot(p, 820, 380));
  }
  // Wide enough for the legend's named events.
  write_file(dir + "/top_view.svg", render_drawing(scene_view(r, scene, true), 640, 480));
  write_file(dir + "/side_view.svg", render_drawing(scene_view(r, scene, false), 640, 480));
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

std::string run_summary(const nlohmann::json& m) {
  auto num = [&](const char* key) {
    return m[key].is_null() ? std::string("n/a") : fmt::format("{:.4g}", m[key].get<double>());
  };
  return fmt::format(
      "{} on {} ({} controller, avoidance {}): {} after {} s: {}. Minimum clearance {} m, {} contact "
      "step(s); "
      "final error {} m / {} rad; tracking error RMS {} m; plan time {} s; control tick mean {:.1f} us, p99 "
      "{:.1f} us; "
      "wall time {:.2f} s.",
      m["strategy"].get<std::string>(), m["scene"].get<std::string>(), m["controller"].get<std::string>(),
      m["avoidance"].get<std::string>(), m["success"].get<bool>() ? "SUCCESS" : "FAILURE", num("duration_s"),
      end_cause(m), num("min_clearance_m"), m["contact_steps"].get<int>(), num("final_position_error_m"),
      num("final_orientation_error_rad"), num("tracking_error_rms_m"), num("plan_time_s"),
      m["control_step_us"]["mean"].get<double>(), m["control_step_us"]["p99"].get<double>(),
      m["wall_time_s"].get<double>());
}

}  // namespace nullspace::apps
