#include "apps/run_record.hpp"

#include <fmt/format.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "apps/svg_plot.hpp"
#include "nullspace/models/kinematics.hpp"

namespace nullspace::apps {
namespace {

constexpr double kLimitTolerance = 1e-4;  // rad or m beyond a limit before it counts as a violation

nlohmann::json finite_or_null(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); }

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
Eigen::Vector2d project(const Eigen::Vector3d& p, bool top) { return top ? Eigen::Vector2d(p.x(), p.y()) : Eigen::Vector2d(p.x(), p.z()); }

std::vector<Eigen::Vector2d> box_outline(const Transform& X, const Eigen::Vector3d& half, bool top) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d c((k & 1 ? 1 : -1) * half.x(), (k & 2 ? 1 : -1) * half.y(), (k & 4 ? 1 : -1) * half.z());
    pts.push_back(project(X * c, top));
  }
  return convex_hull(pts);
}

std::vector<Eigen::Vector2d> cylinder_outline(const Transform& X, double r, double length, bool top) {
  std::vector<Eigen::Vector2d> pts;
  for (int k = 0; k < 48; ++k) {
    const double a = 2.0 * M_PI * k / 48.0;
    for (double z : {-0.5 * length, 0.5 * length}) pts.push_back(project(X * Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z), top));
  }
  return convex_hull(pts);
}

void draw_obstacle(Drawing& d, const Obstacle& o, const Transform& X, bool top, const std::string& color, double opacity) {
  switch (o.shape) {
    case ObstacleShape::Box:
      d.polygons.push_back({box_outline(X, 0.5 * o.size, top), color, "#333333", opacity});
      break;
    case ObstacleShape::Sphere:
      d.circles.push_back({project(X.p, top), o.radius, color, "#333333", opacity});
      break;
    case ObstacleShape::Cylinder:
      d.polygons.push_back({cylinder_outline(X, o.radius, o.length, top), color, "#333333", opacity});
      break;
    case ObstacleShape::Capsule: {
      const Eigen::Vector3d a = X * Eigen::Vector3d(0, 0, -0.5 * o.length);
      const Eigen::Vector3d b = X * Eigen::Vector3d(0, 0, 0.5 * o.length);
      d.strokes.push_back({{project(a, top), project(b, top)}, color, 2.0 * o.radius, 1.5, false, opacity});
      break;
    }
    case ObstacleShape::Octomap: {
      if (!o.octree) break;
      int drawn = 0;
      for (auto it = o.octree->begin_leafs(); it != o.octree->end_leafs() && drawn < 20000; ++it) {
        if (!o.octree->isNodeOccupied(*it)) continue;
        const octomap::point3d c = it.getCoordinate();
        const double h = 0.5 * it.getSize();
        d.polygons.push_back({box_outline(X * Transform(Eigen::Matrix3d::Identity(), {c.x(), c.y(), c.z()}),
                                          Eigen::Vector3d::Constant(h), top),
                              color, "", opacity});
        ++drawn;
      }
      break;
    }
    case ObstacleShape::Points:
      if (!o.points) break;
      for (std::size_t i = 0; i < o.points->size() && i < 20000; ++i) {
        d.circles.push_back({project(X * (*o.points)[i], top), 0.004, color, "", opacity});
      }
      break;
  }
}

void draw_robot(Drawing& d, const RobotModel& model, const RobotData& data, const std::string& color, double opacity,
                bool top) {
  for (const CollisionShape& s : model.collision_shapes()) {
    const Transform X = data.X_WB[s.body] * s.X_BS;
    switch (s.type) {
      case CollisionShape::Type::Sphere:
        d.circles.push_back({project(X.p, top), s.radius, color, "", opacity});
        break;
      case CollisionShape::Type::Capsule: {
        const Eigen::Vector3d a = X * Eigen::Vector3d(0, 0, -0.5 * s.length);
        const Eigen::Vector3d b = X * Eigen::Vector3d(0, 0, 0.5 * s.length);
        d.strokes.push_back({{project(a, top), project(b, top)}, color, 2.0 * s.radius, 1.5, false, opacity});
        break;
      }
      case CollisionShape::Type::Box:
        d.polygons.push_back({box_outline(X, s.half_extents, top), color, "", opacity});
        break;
    }
  }
  // The skeleton: body origins, parent to child.
  for (int b = 1; b < model.num_bodies(); ++b) {
    d.strokes.push_back({{project(data.X_WB[model.bodies()[b].parent].p, top), project(data.X_WB[b].p, top)},
                         "#222222", 0.0, 1.0, false, opacity});
  }
}

Drawing scene_view(const RunRecord& record, const Scene& scene, bool top) {
  Drawing d;
  d.title = fmt::format("{}: {} ({}, {}), {} view", record.scene, record.strategy, record.controller, record.avoidance,
                        top ? "top" : "side");
  d.x_label = "x [m]";
  d.y_label = top ? "y [m]" : "z [m]";
  const double t_end = record.samples.empty() ? 0.0 : record.samples.back().t;
  for (const Obstacle& o : scene.world.obstacles) {
    const std::string color = o.known ? "#9e9e9e" : "#ff9800";
    if (o.moving()) {
      draw_obstacle(d, o, o.pose_at(0.0), top, color, 0.25);
      draw_obstacle(d, o, o.pose_at(t_end), top, color, 0.7);
      std::vector<Eigen::Vector2d> path;
      for (const MotionWaypoint& w : o.motion) path.push_back(project(w.xyz, top));
      d.strokes.push_back({path, color, 0.0, 1.2, true, 1.0});
    } else {
      draw_obstacle(d, o, o.X_WO, top, color, 0.7);
    }
  }
  // The robot at several instants (stroboscopic), later ones darker.
  RobotData data(scene.model);
  constexpr int kInstants = 6;
  for (int k = 0; k < kInstants && !record.samples.empty(); ++k) {
    const std::size_t i = (record.samples.size() - 1) * k / (kInstants - 1);
    forward_kinematics(scene.model, data, record.samples[i].q);
    draw_robot(d, scene.model, data, "#1f77b4", 0.12 + 0.5 * k / (kInstants - 1), top);
  }
  if (!record.planned_op_path.empty()) {
    std::vector<Eigen::Vector2d> path;
    for (const auto& p : record.planned_op_path) path.push_back(project(p, top));
    d.strokes.push_back({path, "#2ca02c", 0.0, 2.0, true, 1.0});
  }
  std::vector<Eigen::Vector2d> trace;
  for (const RunSample& s : record.samples) trace.push_back(project(s.p_op, top));
  d.strokes.push_back({trace, "#d62728", 0.0, 2.0, false, 1.0});
  const Eigen::Vector2d goal = project(scene.goal.X_WG.p, top);
  d.circles.push_back({goal, 0.012, "#2ca02c", "#000000", 1.0});
  d.labels.push_back({goal, "goal"});
  d.legend = {{"#9e9e9e", "known obstacle"},
              {"#ff9800", "unknown obstacle (dashed: motion)"},
              {"#1f77b4", "robot at 6 instants (darker = later)"},
              {"#d62728", "executed operational-point path"}};
  if (!record.planned_op_path.empty()) d.legend.push_back({"#2ca02c", "planned path (dashed)"});
  return d;
}

}  // namespace

nlohmann::json run_metrics(const RunRecord& r, const RobotModel& model) {
  int contact_steps = 0, self_contact_steps = 0, violations = 0, limited = 0, saturated = 0, invalid = 0;
  double torque_ratio = 0.0;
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
    self_contact_steps += s.self_contacts > 0;
    min_clearance = std::min(min_clearance, s.min_clearance);
    sq += s.position_error * s.position_error;
    if (k > 0) path += (s.p_op - r.samples[k - 1].p_op).norm();
    bool violated = false;
    for (int i = 0; i < model.dof(); ++i) {
      violated |= s.q[i] < model.lower_limits()[i] - kLimitTolerance || s.q[i] > model.upper_limits()[i] + kLimitTolerance;
      vel_ratio = std::max(vel_ratio, std::abs(s.qd[i]) / model.velocity_limits()[i]);
    }
    violations += violated;
    if (k > 0) ticks.push_back(s.tick_us);  // the first tick warms caches
  }
  const bool collided = contact_steps > 0;
  double mean_tick = 0.0;
  for (double t : ticks) mean_tick += t;
  if (!ticks.empty()) mean_tick /= static_cast<double>(ticks.size());
  nlohmann::json m;
  m["scene"] = r.scene;
  m["strategy"] = r.strategy;
  m["controller"] = r.controller;
  m["avoidance"] = r.avoidance;
  m["success"] = r.goal_reached && !collided && !r.protective_stop;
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
  m["control_step_us"] = {{"mean", mean_tick}, {"p99", percentile(ticks, 0.99)},
                          {"max", ticks.empty() ? 0.0 : *std::max_element(ticks.begin(), ticks.end())}};
  m["wall_time_s"] = r.wall_time_s;
  m["end_reason"] = r.end_reason;
  m["steps"] = r.samples.size();
  return m;
}

void write_time_series_csv(const std::string& path, const RunRecord& r, const RobotModel& model) {
  std::ofstream out(path);
  out << "t";
  for (const Joint& j : model.joints()) out << ",q_" << j.name;
  for (const Joint& j : model.joints()) out << ",qd_" << j.name;
  out << ",x,y,z,x_ref,y_ref,z_ref,position_error,orientation_error,min_clearance,contacts,self_contacts,tick_us";
  for (const auto& name : r.task_names) out << ",activation_" << name;
  out << "\n";
  for (const RunSample& s : r.samples) {
    out << fmt::format("{:.6f}", s.t);
    for (int i = 0; i < model.dof(); ++i) out << fmt::format(",{:.9g}", s.q[i]);
    for (int i = 0; i < model.dof(); ++i) out << fmt::format(",{:.9g}", s.qd[i]);
    out << fmt::format(",{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{},{},{:.3f}", s.p_op.x(),
                       s.p_op.y(), s.p_op.z(), s.p_ref.x(), s.p_ref.y(), s.p_ref.z(), s.position_error,
                       s.orientation_error, s.min_clearance, s.contacts, s.self_contacts, s.tick_us);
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
    p.series.push_back({"true clearance", t, column([](const RunSample& s) { return s.min_clearance; }), "", false});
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
    p.series.push_back({"position [m]", t, column([](const RunSample& s) { return s.position_error; }), "", false});
    p.series.push_back({"orientation [rad]", t, column([](const RunSample& s) { return s.orientation_error; }), "", true});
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
      p.series.push_back({model.joints()[i].name, t,
                          column([&](const RunSample& s) { return bounded ? (s.q[i] - lo) / (hi - lo) : 0.5; }), "",
                          false});
    }
    p.lines.push_back({0.0, "lower limit", "#000000"});
    p.lines.push_back({1.0, "upper limit", "#000000"});
    write_file(dir + "/joints.svg", render_line_plot(p, 820, 380));
  }
  write_file(dir + "/top_view.svg", render_drawing(scene_view(r, scene, true)));
  write_file(dir + "/side_view.svg", render_drawing(scene_view(r, scene, false)));
}

std::string run_summary(const nlohmann::json& m) {
  auto num = [&](const char* key) { return m[key].is_null() ? std::string("n/a") : fmt::format("{:.4g}", m[key].get<double>()); };
  return fmt::format(
      "{} on {} ({} controller, avoidance {}): {} after {} s ({}). Minimum clearance {} m, {} contact step(s); "
      "final error {} m / {} rad; tracking error RMS {} m; plan time {} s; control tick mean {:.1f} us, p99 {:.1f} us; "
      "wall time {:.2f} s.",
      m["strategy"].get<std::string>(), m["scene"].get<std::string>(), m["controller"].get<std::string>(),
      m["avoidance"].get<std::string>(), m["success"].get<bool>() ? "SUCCESS" : "FAILURE", num("duration_s"),
      m["end_reason"].get<std::string>(), num("min_clearance_m"), m["contact_steps"].get<int>(),
      num("final_position_error_m"), num("final_orientation_error_rad"), num("tracking_error_rms_m"),
      num("plan_time_s"), m["control_step_us"]["mean"].get<double>(), m["control_step_us"]["p99"].get<double>(),
      m["wall_time_s"].get<double>());
}

}  // namespace nullspace::apps
