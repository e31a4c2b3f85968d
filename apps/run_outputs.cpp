#include "apps/run_outputs.hpp"

#include <fmt/format.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <fstream>

#include "apps/cli_util.hpp"
#include "apps/path_json.hpp"
#include "apps/svg_plot.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/kinematics.hpp"

namespace nullspace::apps {
namespace {

using episode::ContactEvent;
using episode::link_name;
using episode::obstacle_name;
using episode::RunSample;
using episode::StopEvent;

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

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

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

void write_time_series_csv(const std::string& path, const RunRecord& r, const Scene& scene) {
  const RobotModel& model = scene.model;
  std::ofstream out(path);
  out << "t";
  for (const Joint& j : model.joints()) out << ",q_" << j.name;
  for (const Joint& j : model.joints()) out << ",qd_" << j.name;
  out << ",x,y,z,x_ref,y_ref,z_ref,position_error,orientation_error,min_clearance,closest_link,closest_"
         "obstacle,"
         "closest_distance,contacts,self_contacts,acceleration_ratio";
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
    out << fmt::format(",{},{},{:.6g}", s.contacts, s.self_contacts, s.acceleration_ratio);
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
void write_timing_csv(const std::string& path, const RunRecord& r) {
  std::ofstream out(path);
  out << "t,tick_us\n";
  for (const RunSample& s : r.samples) out << fmt::format("{:.6f},{:.3f}\n", s.t, s.tick_us);
}

void write_run_outputs(const std::string& dir, const Scene& scene, const episode::Episode& e,
                       const RunOutputOptions& options) {
  write_file_atomically(dir + "/metrics.json", "-o", episode::json_text(e.metrics, 2) + "\n");
  write_time_series_csv(dir + "/timeseries.csv", e.record, scene);
  write_timing_csv(dir + "/timing.csv", e.record);
  write_run_plots(dir, e.record, scene);
  if (!e.plan.points.empty()) {
    write_path_json(dir + "/path.json", e.plan, e.settings.planner, e.record.plan_time_s.value_or(0.0),
                    e.settings.seed);
  }
  if (options.replay) {
    const ReplayRun run{run_label(e.record), &e.record, &e.metrics};
    write_replay_page(dir + "/replay.html", replay_document(scene, {&run, 1}, scene.name, options.meshes),
                      "-o");
  }
}

}  // namespace nullspace::apps
