#include "nullspace/planning/problem_generator.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <random>
#include <stdexcept>

#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/planning/ik.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/planning/planning_world.hpp"
#include "nullspace/planning/simulated_clearance.hpp"  // simulated_clearance: the unknown ball
#include "nullspace/planning/time_parameterization.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene_states.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace {
namespace {

// ---------------------------------------------------------------------------------------------
// Random numbers that are the same on every platform: std::mt19937_64 is specified exactly, the
// standard distributions are not.

std::uint64_t splitmix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(splitmix64(seed)) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }  // [0, 1)
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  int integer(int lo, int hi) {  // [lo, hi]
    if (hi <= lo) return lo;
    const auto span = static_cast<std::uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(engine_() % span);
  }
  double normal() {  // Box–Muller
    const double u1 = 1.0 - uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }

 private:
  std::mt19937_64 engine_;
};

// ---------------------------------------------------------------------------------------------
// Numbers in the YAML: fixed precision, no negative zero.

std::string num(double v, int precision = 4) {
  std::string s = fmt::format("{:.{}f}", v, precision);
  if (s.find_first_not_of("-0.") == std::string::npos) s = fmt::format("{:.{}f}", 0.0, precision);
  return s;
}

std::string vec(const Eigen::VectorXd& v, int precision = 4) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) s += (i ? ", " : "") + num(v[i], precision);
  return s + "]";
}

std::string vec3(const Eigen::Vector3d& v, int precision = 4) {
  return vec(Eigen::VectorXd(v), precision);
}

// ---------------------------------------------------------------------------------------------
// What every draw of a spec shares: the robot, its reach, the axes, the floor and the bounds.

struct Box {
  std::string name;
  Eigen::Vector3d size, centre;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // written as rpy
  bool known = true;                                // blocked, moving-blocker: the unknown wall
  std::vector<MotionWaypoint> motion{};             // moving-blocker: its slide into the corridor
};

struct Context {
  ProblemSpec spec;
  RobotModel model;
  int tip_frame = -1;
  std::string urdf_ref;          // robot.urdf as written
  std::string prefix;            // of the scene names
  std::vector<int> motion_axes;  // position rows the tip moves along
  std::vector<int> axes;         // the goal's controlled rows
  std::vector<int> chain;        // bodies moving the tip, parents first, with collision shapes
  double reach = 0.0;            // m: an upper bound on how far the chain reaches from its base
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // world position of the base body
  bool floor = false;
  double floor_top = 0.0;
  Eigen::Vector3d bounds_min = Eigen::Vector3d::Zero(), bounds_max = Eigen::Vector3d::Zero();

  bool moves_along(int axis) const {
    return std::find(motion_axes.begin(), motion_axes.end(), axis) != motion_axes.end();
  }
};

std::string relative_urdf(const ProblemSpec& spec) {
  namespace fs = std::filesystem;
  const fs::path urdf = fs::absolute(spec.urdf).lexically_normal();
  const fs::path dir =
      fs::absolute(spec.scene_dir.empty() ? fs::path(".") : fs::path(spec.scene_dir)).lexically_normal();
  const fs::path rel = urdf.lexically_relative(dir);
  return (rel.empty() ? urdf : rel).generic_string();
}

Context make_context(const ProblemSpec& spec) {
  if (spec.urdf.empty()) throw std::invalid_argument("ProblemSpec: no urdf");
  if (spec.plan_seed == 0) throw std::invalid_argument("ProblemSpec: plan_seed must be positive");
  if (!(spec.radius_min > 0.0 && spec.radius_min <= spec.radius_max) ||
      !(spec.fraction_min >= 0.0 && spec.fraction_min <= spec.fraction_max && spec.fraction_max <= 1.0) ||
      !(spec.speed_min > 0.0 && spec.speed_min <= spec.speed_max) || spec.known_boxes_min < 0 ||
      spec.known_boxes_max < spec.known_boxes_min || spec.max_draws < 1 || spec.placement_tries < 1) {
    throw std::invalid_argument("ProblemSpec: a range is empty or out of bounds");
  }
  Context c;
  c.spec = spec;
  ModelOptions model_options;
  model_options.X_WR = spec.base;
  c.model = RobotModel::from_urdf_file(spec.urdf, model_options);
  const RobotModel& model = c.model;
  c.tip_frame = spec.tip.empty() ? model.default_tip_frame() : model.frame_index(spec.tip);
  if (c.tip_frame < 0) {
    throw std::invalid_argument(spec.tip.empty() ? "ProblemSpec: the robot has no unique tip (name one)"
                                                 : "ProblemSpec: unknown tip link '" + spec.tip + "'");
  }
  c.urdf_ref = relative_urdf(spec);
  c.prefix = spec.name.empty() ? model.name() : spec.name;

  // The position rows the tip moves along, over configurations drawn from a fixed seed.
  {
    Rng rng(0x5eed);
    RobotData data(model);
    Matrix6Xd J(6, model.dof());
    Eigen::Vector3d largest = Eigen::Vector3d::Zero();
    for (int k = 0; k < 64; ++k) {
      Eigen::VectorXd q(model.dof());
      for (int i = 0; i < model.dof(); ++i) {
        const double lo = std::isfinite(model.lower_limits()[i]) ? model.lower_limits()[i] : -3.0;
        const double hi = std::isfinite(model.upper_limits()[i]) ? model.upper_limits()[i] : 3.0;
        q[i] = rng.uniform(lo, hi);
      }
      forward_kinematics(model, data, q);
      frame_jacobian(model, data, c.tip_frame, J);
      largest = largest.cwiseMax(J.topRows<3>().cwiseAbs().rowwise().maxCoeff());
    }
    for (int a = 0; a < 3; ++a) {
      if (largest[a] > 1e-6) c.motion_axes.push_back(a);
    }
    if (c.motion_axes.empty()) throw std::invalid_argument("ProblemSpec: the tip does not move");
  }
  c.axes = spec.axes.empty() ? c.motion_axes : spec.axes;
  std::sort(c.axes.begin(), c.axes.end());
  for (int a : c.axes) {
    if (a < 0 || a > 5) throw std::invalid_argument("ProblemSpec: an axis is outside 0..5");
  }

  // The chain and its reach.
  const int tip_body = model.frames()[c.tip_frame].body;
  std::vector<int> support = model.support(tip_body);
  std::sort(support.begin(), support.end());
  for (int b : support) {
    c.reach += model.bodies()[b].X_PJ.p.norm();
    for (const CollisionShape& s : model.collision_shapes()) {
      if (s.body == b) {
        c.chain.push_back(b);
        break;
      }
    }
  }
  c.reach += model.frames()[c.tip_frame].X_BF.p.norm();
  if (c.chain.empty())
    throw std::invalid_argument("ProblemSpec: no link moving the tip has collision geometry");
  const int base_body = model.bodies()[support.front()].parent;
  RobotData data(model);
  forward_kinematics(model, data, Eigen::VectorXd::Zero(model.dof()));
  c.origin = data.X_WB[std::max(base_body, 0)].p;

  // The floor: below the lowest point of the bodies that do not move (the base).
  c.floor = spec.floor && c.moves_along(2);
  if (c.floor) {
    double lowest = c.origin.z();
    for (const CollisionShape& s : model.collision_shapes()) {
      if (s.body != 0 && !model.support(s.body).empty()) continue;  // a moving body
      const Transform X = data.X_WB[s.body] * s.X_BS;
      switch (s.type) {
        case CollisionShape::Type::Sphere:
          lowest = std::min(lowest, X.p.z() - s.radius);
          break;
        case CollisionShape::Type::Capsule:
          lowest = std::min(lowest, X.p.z() - 0.5 * s.length * std::abs(X.R(2, 2)) - s.radius);
          break;
        case CollisionShape::Type::Box:
          lowest = std::min(lowest, X.p.z() - X.R.row(2).cwiseAbs().dot(s.half_extents));
          break;
        case CollisionShape::Type::Hull:
          for (const Eigen::Vector3d& v : s.hull->vertices) lowest = std::min(lowest, (X * v).z());
          break;
      }
    }
    c.floor_top = lowest - spec.floor_gap;
  }

  // The bounds: the reach around the base on the axes the tip moves along, 30 cm across the others.
  for (int a = 0; a < 3; ++a) {
    const double half = c.moves_along(a) ? c.reach + 0.1 : 0.3;
    c.bounds_min[a] = std::floor(100.0 * (c.origin[a] - half)) / 100.0;
    c.bounds_max[a] = std::ceil(100.0 * (c.origin[a] + half)) / 100.0;
  }
  if (c.floor)
    c.bounds_min.z() = std::max(c.bounds_min.z(), std::floor(100.0 * (c.floor_top - 0.06)) / 100.0);
  return c;
}

// ---------------------------------------------------------------------------------------------
// A draw.

Eigen::VectorXd random_configuration(const Context& c, Rng& rng) {
  const RobotModel& model = c.model;
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    double lo = model.lower_limits()[i], hi = model.upper_limits()[i];
    if (!std::isfinite(lo) || !std::isfinite(hi)) {
      lo = -std::numbers::pi;
      hi = std::numbers::pi;
    } else {
      const double m = c.spec.limit_margin * (hi - lo);
      lo += m;
      hi -= m;
    }
    q[i] = rng.uniform(lo, hi);
  }
  return q;
}

// A random unit vector in the span of the given position axes.
Eigen::Vector3d random_direction(const std::vector<int>& axes, Rng& rng) {
  for (;;) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    const double n0 = rng.normal(), n1 = rng.normal(), n2 = rng.normal();
    const double n[3] = {n0, n1, n2};
    for (int a : axes) d[a] = n[a];
    if (d.norm() > 1e-6) return d.normalized();
  }
}

std::vector<Box> known_boxes(const Context& c, Rng& rng) {
  std::vector<Box> boxes;
  if (c.floor) {
    Box f{"floor", Eigen::Vector3d::Zero(), c.origin};
    for (int a = 0; a < 2; ++a) f.size[a] = c.moves_along(a) ? 2.0 * (c.reach + 0.1) : 0.6;
    f.size.z() = 0.05;
    f.centre.z() = c.floor_top - 0.025;
    boxes.push_back(f);
  }
  const int count = rng.integer(c.spec.known_boxes_min, c.spec.known_boxes_max);
  const double arm = c.reach;
  for (int k = 0; k < count; ++k) {
    Box b{fmt::format("box{}", k + 1), Eigen::Vector3d::Zero(), c.origin};
    for (int a = 0; a < 3; ++a) b.size[a] = c.moves_along(a) ? rng.uniform(0.05, 0.25) : 0.6;
    const Eigen::Vector3d u = random_direction(c.motion_axes, rng);
    b.centre = c.origin + rng.uniform(0.3, 0.9) * arm * u;
    if (c.floor) b.centre.z() = std::max(b.centre.z(), c.floor_top + 0.5 * b.size.z());
    if (c.moves_along(0) && c.moves_along(1))
      b.R = Eigen::AngleAxisd(rng.uniform(-std::numbers::pi, std::numbers::pi), Eigen::Vector3d::UnitZ())
                .matrix();
    boxes.push_back(b);
  }
  return boxes;
}

// Signed distance from a point to a box.
double point_box_distance(const Box& b, const Eigen::Vector3d& p) {
  const Eigen::Vector3d local = b.R.transpose() * (p - b.centre);
  const Eigen::Vector3d excess = local.cwiseAbs() - 0.5 * b.size;
  const double outside = excess.cwiseMax(0.0).norm();
  return outside > 0.0 ? outside : excess.maxCoeff();
}

struct Ball {
  std::string name;
  double radius = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // surprise
  std::vector<MotionWaypoint> motion;                  // crossing
};

struct Draft {
  std::string name;
  std::vector<Box> boxes;
  Eigen::VectorXd start, goal;  // goal: the random configuration
  const Ball* ball = nullptr;
  std::string comment;
};

std::string axis_list(const std::vector<int>& axes) {
  std::string s = "[";
  for (std::size_t i = 0; i < axes.size(); ++i) s += (i ? ", " : "") + std::string(axis_name(axes[i]));
  return s + "]";
}

std::string scene_yaml(const Context& c, const Draft& d) {
  const ProblemSpec& spec = c.spec;
  std::string y = d.comment;
  y += fmt::format("name: {}\n", d.name);
  y += "robot:\n";
  y += fmt::format("  urdf: {}\n", c.urdf_ref);
  if (!spec.tip.empty()) y += fmt::format("  tip: {}\n", spec.tip);
  if (spec.base.p != Eigen::Vector3d::Zero() || spec.base.R != Eigen::Matrix3d::Identity()) {
    y += fmt::format("  base: {{xyz: {}, rpy: {}}}\n", vec3(spec.base.p, 6),
                     vec3(rpy_from_rotation(spec.base.R), 6));
  }
  y += fmt::format("  start: {}\n", vec(d.start));
  y += "goal:\n";
  if (spec.goal_form == GoalForm::Joints) {
    y += fmt::format("  joints: {}\n", vec(d.goal));
  } else {
    RobotData data(c.model);
    forward_kinematics(c.model, data, d.goal);
    const Transform X = frame_pose(c.model, data, c.tip_frame);
    y += fmt::format("  pose: {{xyz: {}, rpy: {}}}\n", vec3(X.p), vec3(rpy_from_rotation(X.R)));
  }
  y += fmt::format("  axes: {}\n", axis_list(c.axes));
  y += fmt::format("  tolerance: {{position: {}, orientation: {}}}\n", spec.position_tolerance,
                   spec.orientation_tolerance);
  y += fmt::format("plan: {{planner: {}, time: {}, margin: {}, velocity_scale: {}, seed: {}}}\n",
                   spec.planner, spec.plan_time, spec.plan_margin, spec.plan_velocity_scale, spec.plan_seed);
  if (spec.safety_distance != 0.01)
    y += fmt::format("control: {{safety_distance: {}}}\n", spec.safety_distance);
  y += "world:\n";
  y += fmt::format("  bounds: {{min: {}, max: {}}}\n", vec3(c.bounds_min, 2), vec3(c.bounds_max, 2));
  y += "  obstacles:\n";
  for (const Box& b : d.boxes) {
    const std::string rpy =
        b.R != Eigen::Matrix3d::Identity() ? fmt::format(", rpy: {}", vec3(rpy_from_rotation(b.R))) : "";
    if (b.motion.empty()) {
      y += fmt::format("    - {{name: {}, shape: box, size: {}, pose: {{xyz: {}{}}}{}}}\n", b.name,
                       vec3(b.size), vec3(b.centre), rpy, b.known ? "" : ", known: false");
    } else {
      y += fmt::format("    - name: {}\n      shape: box\n      size: {}\n      pose: {{xyz: {}{}}}\n",
                       b.name, vec3(b.size), vec3(b.centre), rpy);
      if (!b.known) y += "      known: false\n";
      y += "      motion:\n";
      for (const MotionWaypoint& w : b.motion)
        y += fmt::format("        - {{t: {}, xyz: {}}}\n", num(w.t, 3), vec3(w.xyz));
    }
  }
  if (d.ball) {
    const Ball& b = *d.ball;
    if (b.motion.empty()) {
      y += fmt::format("    - {{name: {}, shape: sphere, radius: {}, known: false, pose: {{xyz: {}}}}}\n",
                       b.name, num(b.radius, 3), vec3(b.position));
    } else {
      y += fmt::format(
          "    - name: {}\n      shape: sphere\n      radius: {}\n      known: false\n      motion:\n",
          b.name, num(b.radius, 3));
      for (const MotionWaypoint& w : b.motion) {
        y += fmt::format("        - {{t: {}, xyz: {}}}\n", num(w.t, 3), vec3(w.xyz));
      }
    }
  }
  return y;
}

// The point of a collision shape at local parameters u (each in [0, 1)), in its body's frame.
Eigen::Vector3d shape_point(const CollisionShape& s, const Eigen::Vector3d& u) {
  switch (s.type) {
    case CollisionShape::Type::Sphere:
      return s.X_BS.p;
    case CollisionShape::Type::Capsule:
      return s.X_BS * Eigen::Vector3d(0.0, 0.0, (u.x() - 0.5) * s.length);
    case CollisionShape::Type::Box:
      return s.X_BS * ((u.array() - 0.5).matrix().cwiseProduct(s.half_extents));
    case CollisionShape::Type::Hull: {
      // A point on the segment between two hull vertices chosen by u: inside the hull.
      const auto& v = s.hull->vertices;
      const auto pick = [&](double w) {
        return std::min(v.size() - 1, static_cast<std::size_t>(w * v.size()));
      };
      return s.X_BS * Eigen::Vector3d(v[pick(u.x())] + u.z() * (v[pick(u.y())] - v[pick(u.x())]));
    }
  }
  return s.X_BS.p;
}

Eigen::Vector3d body_point(const RobotModel& model, RobotData& data, const Eigen::VectorXd& q, int body,
                           const Eigen::Vector3d& p_B) {
  forward_kinematics(model, data, q);
  return data.X_WB[body] * p_B;
}

// How fast a point can move across a line of direction `dir` (unit), at most: the largest, over
// 32 directions w across the line, of Σ_i |wᵀ J_i| v_max,i (J: the point's 3 × n position
// Jacobian; each joint at its own velocity limit, its sign the one that helps).
constexpr double kEscapeSpeedRatio = 2.0;
double lateral_speed_capacity(const Eigen::Ref<const Eigen::Matrix3Xd>& J, const Eigen::VectorXd& v_max,
                              const Eigen::Vector3d& dir) {
  const Eigen::Vector3d a = dir.unitOrthogonal(), b = dir.cross(a);
  double best = 0.0;
  for (int k = 0; k < 32; ++k) {
    const double th = std::numbers::pi * k / 32.0;  // w and −w give the same sum
    const Eigen::Vector3d w = std::cos(th) * a + std::sin(th) * b;
    double s = 0.0;
    for (int i = 0; i < J.cols(); ++i) {
      const double v = std::isfinite(v_max[i]) ? v_max[i] : 1e3;
      s += std::abs(w.dot(J.col(i))) * v;
    }
    best = std::max(best, s);
  }
  return best;
}

Obstacle ball_obstacle(const Ball& b) {
  Obstacle o;
  o.name = b.name;
  o.shape = ObstacleShape::Sphere;
  o.radius = b.radius;
  o.known = false;
  o.X_WO.p = b.motion.empty() ? b.position : b.motion.front().xyz;
  o.motion = b.motion;
  return o;
}

// ---------------------------------------------------------------------------------------------
// The known structures of the families trap, shelf, window and clutter, placed around the
// start's and the goal's operational points.

bool blocker_family(ProblemFamily f) {
  return f == ProblemFamily::Blocked || f == ProblemFamily::MovingBlocker;
}

bool structure_family(ProblemFamily f) {
  return f == ProblemFamily::Trap || f == ProblemFamily::Shelf || f == ProblemFamily::Window ||
         f == ProblemFamily::Clutter;
}

Obstacle box_obstacle(const Box& b) {
  Obstacle o;
  o.name = b.name;
  o.shape = ObstacleShape::Box;
  o.size = b.size;
  o.X_WO = Transform(b.R, b.centre);
  o.known = b.known;
  o.motion = b.motion;
  return o;
}

// The robot at start and at goal clear of these boxes by `need`.
bool clear_of(const Context& c, const std::vector<Box>& boxes, const Eigen::VectorXd& start,
              const Eigen::VectorXd& goal, double need) {
  if (boxes.empty()) return true;
  std::vector<Obstacle> obstacles;
  for (const Box& b : boxes) obstacles.push_back(box_obstacle(b));
  Simulation sim(c.model, obstacles, SimulationOptions{});
  return simulated_clearance(sim, start) >= need && simulated_clearance(sim, goal) >= need;
}

// A rotation [n u v]: n along `along` (within the axes the tip moves along), u across it (a planar
// arm: in its plane; a spatial one: horizontal), v = n × u (a planar arm: out of its plane).
bool structure_frame(const Context& c, const Eigen::Vector3d& along, Eigen::Matrix3d& F) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (int a : c.motion_axes) n[a] = along[a];
  if (n.norm() < 1e-6) return false;
  n.normalize();
  Eigen::Vector3d u;
  if (c.motion_axes.size() == 2) {
    const int w = 3 - c.motion_axes[0] - c.motion_axes[1];
    u = Eigen::Vector3d::Unit(w).cross(n);
  } else if (c.motion_axes.size() == 3) {
    u = Eigen::Vector3d::UnitZ().cross(n);
    if (u.norm() < 0.1) u = Eigen::Vector3d::UnitX().cross(n);
  } else {
    return false;
  }
  u.normalize();
  F.col(0) = n;
  F.col(1) = u;
  F.col(2) = n.cross(u);
  return true;
}

Box frame_box(const std::string& name, const Eigen::Matrix3d& F, const Eigen::Vector3d& centre,
              double along_n, double along_u, double along_v) {
  return Box{name, Eigen::Vector3d(along_n, along_u, along_v), centre, F};
}

constexpr double kPlate = 0.02;  // m: the thickness of walls and boards

// Trap: a U whose bottom stands across the straight line just before the goal, its sides
// reaching back toward the start (the U opens toward it), as world/scenes/trap.yaml.
bool trap(const Context& c, Rng& rng, const Eigen::Vector3d& s, const Eigen::Vector3d& g,
          std::vector<Box>& out) {
  Eigen::Matrix3d F;
  if (!structure_frame(c, g - s, F)) return false;
  const bool planar = c.motion_axes.size() == 2;
  const double width = rng.uniform(0.3, 0.45), depth = rng.uniform(0.15, 0.25),
               before = rng.uniform(0.08, 0.15);
  const double height = planar ? 0.6 : rng.uniform(0.25, 0.35);
  const Eigen::Vector3d n = F.col(0), u = F.col(1);
  const Eigen::Vector3d b = g - before * n;
  out.push_back(frame_box("trap_bottom", F, b, kPlate, width, height));
  out.push_back(frame_box("trap_side1", F, b + 0.5 * width * u - 0.5 * depth * n, depth, kPlate, height));
  out.push_back(frame_box("trap_side2", F, b - 0.5 * width * u - 0.5 * depth * n, depth, kPlate, height));
  return true;
}

// Shelf: the goal between two horizontal boards, a back wall behind it, the shelf opening toward
// the way the last link points at the goal (as world/scenes/shelf.yaml).
bool shelf(const Context& c, Rng& rng, const Eigen::VectorXd& goal, std::vector<Box>& out) {
  if (!c.moves_along(2)) return false;
  RobotData data(c.model);
  forward_kinematics(c.model, data, goal);
  const Eigen::Vector3d g = frame_pose(c.model, data, c.tip_frame).p;
  const int tip_body = c.model.frames()[c.tip_frame].body;
  const int wrist = std::max(c.model.bodies()[tip_body].parent, 0);
  Eigen::Vector3d a = g - data.X_WB[wrist].p;
  a.z() = 0.0;
  for (int k = 0; k < 2; ++k) {
    if (!c.moves_along(k)) a[k] = 0.0;
  }
  if (a.norm() < 0.02) return false;
  a.normalize();
  Eigen::Matrix3d F;
  F.col(0) = a;
  F.col(1) = Eigen::Vector3d::UnitZ().cross(a);
  F.col(2) = Eigen::Vector3d::UnitZ();
  const bool planar = c.motion_axes.size() == 2;
  const double depth = rng.uniform(0.25, 0.35), inside = rng.uniform(0.03, 0.08),
               half_gap = rng.uniform(0.12, 0.2);
  const double width = planar ? 0.6 : rng.uniform(0.4, 0.6);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d mid = g + (0.5 * depth - inside) * a;
  out.push_back(frame_box("shelf_low", F, mid - (half_gap + 0.5 * kPlate) * z, depth, width, kPlate));
  out.push_back(frame_box("shelf_high", F, mid + (half_gap + 0.5 * kPlate) * z, depth, width, kPlate));
  out.push_back(frame_box("shelf_back", F, g + (depth - inside + 0.5 * kPlate) * a, kPlate, width,
                          2.0 * half_gap + 2.0 * kPlate));
  return true;
}

// Window: a wall across the straight line between start and goal with a square opening near it
// (a planar arm: a gap in a wall across its plane).
bool window(const Context& c, Rng& rng, const Eigen::Vector3d& s, const Eigen::Vector3d& g,
            std::vector<Box>& out) {
  Eigen::Matrix3d F;
  if (!structure_frame(c, g - s, F)) return false;
  const bool planar = c.motion_axes.size() == 2;
  const double at = rng.uniform(0.4, 0.6), opening = rng.uniform(0.25, 0.4), rim = rng.uniform(0.2, 0.35);
  const double du = rng.uniform(-0.05, 0.05), dv = planar ? 0.0 : rng.uniform(-0.05, 0.05);
  const Eigen::Vector3d u = F.col(1), v = F.col(2);
  const Eigen::Vector3d h = s + at * (g - s) + du * u + dv * v;
  const double off = 0.5 * (opening + rim);
  const double tall = planar ? 0.6 : opening + 2.0 * rim;
  out.push_back(frame_box("window_side1", F, h + off * u, kPlate, rim, tall));
  out.push_back(frame_box("window_side2", F, h - off * u, kPlate, rim, tall));
  if (!planar) {
    out.push_back(frame_box("window_top", F, h + off * v, kPlate, opening, rim));
    out.push_back(frame_box("window_bottom", F, h - off * v, kPlate, opening, rim));
  }
  return true;
}

// Clutter: 3–6 more boxes around the straight line between start and goal, each redrawn until
// start and goal are clear of it (or left out).
void clutter(const Context& c, Rng& rng, const Eigen::Vector3d& s, const Eigen::Vector3d& g,
             const Eigen::VectorXd& start, const Eigen::VectorXd& goal, std::vector<Box>& out) {
  const int count = rng.integer(3, 6);
  for (int k = 0; k < count; ++k) {
    for (int attempt = 0; attempt < c.spec.placement_tries; ++attempt) {
      Box b{fmt::format("clutter{}", k + 1), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero()};
      for (int a = 0; a < 3; ++a) b.size[a] = c.moves_along(a) ? rng.uniform(0.05, 0.2) : 0.6;
      b.centre = s + rng.uniform(0.2, 0.8) * (g - s) +
                 rng.uniform(0.08, 0.25) * random_direction(c.motion_axes, rng);
      for (int a = 0; a < 3; ++a) {
        if (!c.moves_along(a)) b.centre[a] = c.origin[a];
      }
      if (c.floor) b.centre.z() = std::max(b.centre.z(), c.floor_top + 0.5 * b.size.z());
      if (c.moves_along(0) && c.moves_along(1))
        b.R = Eigen::AngleAxisd(rng.uniform(-std::numbers::pi, std::numbers::pi), Eigen::Vector3d::UnitZ())
                  .matrix();
      if (clear_of(c, {b}, start, goal, c.spec.known_clearance)) {
        out.push_back(b);
        break;
      }
    }
  }
}

// The family's structure, redrawn until start and goal are clear of it (spec.placement_tries).
bool place_structure(const Context& c, Rng& rng, const Eigen::VectorXd& start, const Eigen::VectorXd& goal,
                     std::vector<Box>& out, std::string& why) {
  RobotData data(c.model);
  forward_kinematics(c.model, data, start);
  const Eigen::Vector3d s = frame_pose(c.model, data, c.tip_frame).p;
  forward_kinematics(c.model, data, goal);
  const Eigen::Vector3d g = frame_pose(c.model, data, c.tip_frame).p;
  const ProblemFamily f = c.spec.family;
  if (f == ProblemFamily::Clutter) {
    clutter(c, rng, s, g, start, goal, out);
    if (out.empty()) why = "no placement of the clutter";
    return !out.empty();
  }
  why = fmt::format("no placement of the {}", to_string(f));
  for (int attempt = 0; attempt < c.spec.placement_tries; ++attempt) {
    out.clear();
    const bool made = f == ProblemFamily::Trap    ? trap(c, rng, s, g, out)
                      : f == ProblemFamily::Shelf ? shelf(c, rng, goal, out)
                                                  : window(c, rng, s, g, out);
    if (!made) {
      why = fmt::format("no {} for this robot or goal", to_string(f));
      return false;
    }
    if (clear_of(c, out, start, goal, c.spec.known_clearance)) return true;
  }
  out.clear();
  return false;
}

ProblemDraw reject(std::string reason) {
  ProblemDraw d;
  d.reason = std::move(reason);
  return d;
}

// Where the unknown obstacle meets the planned motion (GeneratedProblem's meet_* fields).
void set_meeting(GeneratedProblem& g, const JointTrajectory& traj, double t_meet, const std::string& link,
                 const Eigen::Vector3d& point, double speed, const std::string& obstacle) {
  g.meet_time = t_meet;
  g.meet_fraction = t_meet / traj.duration();
  Eigen::VectorXd q(traj.points.front().q.size()), qd(q.size());
  traj.sample(t_meet, q, qd);
  g.meet_q = q;
  g.meet_link = link;
  g.meet_point = point;
  g.speed = speed;
  g.unknown_obstacle = g.scene.world.find(obstacle);
}

// Blocked and moving-blocker: an unknown wall (a plate kPlate thick, 25–45 cm wide and high; a
// planar arm: 60 cm out of its plane) across the planned motion where the plan's tip passes at a
// fraction 0.3–0.7 of its duration, its face normal to the tip's direction of travel there, so
// that the tip's own path runs into it. moving-blocker: the wall starts beside the corridor (its
// centre half its width plus kBlockerOffset away, across the travel) and slides in at
// 10–30 cm/s, arriving when the plan is halfway to the meeting time, then stays. Checked: the
// start (over the first fifth of the meeting time) and the goal clear of the wall by
// unknown_clearance, the robot on its plan clear of a sliding wall until it has arrived, and
// another route: a certified plan over the known obstacles plus the wall where it ends up.
constexpr double kBlockerOffset = 0.1;                            // m
constexpr double kBlockerSpeedMin = 0.1, kBlockerSpeedMax = 0.3;  // m/s

template <class Accepted>
ProblemDraw place_blocker(const Context& c, Rng& frng, Draft& d, const Scene& scene,
                          const std::string& scene_path, const JointTrajectory& traj,
                          const PlannerOptions& po, const std::vector<Eigen::VectorXd>& goals,
                          Accepted&& accepted) {
  const ProblemSpec& spec = c.spec;
  const RobotModel& model = c.model;
  const bool moving = spec.family == ProblemFamily::MovingBlocker;
  const bool planar = c.motion_axes.size() == 2;
  const double duration = traj.duration();
  const Eigen::VectorXd& end_q = traj.points.back().q;
  auto round3 = [](double t) { return std::round(1e3 * t) / 1e3; };
  auto round4 = [](const Eigen::Vector3d& p) -> Eigen::Vector3d {
    return (p * 1e4).array().round().matrix() / 1e4;
  };
  RobotData data(model);
  Eigen::VectorXd q(model.dof()), qd(model.dof());
  auto tip_at = [&](double t) {
    traj.sample(std::clamp(t, 0.0, duration), q, qd);
    forward_kinematics(model, data, q);
    return frame_pose(model, data, c.tip_frame).p;
  };
  std::string last_failure = "no placement of the blocking wall";
  for (int attempt = 0; attempt < spec.placement_tries; ++attempt) {
    const double fraction = frng.uniform(spec.fraction_min, spec.fraction_max);
    const double width = frng.uniform(0.25, 0.45);
    const double height = planar ? 0.6 : frng.uniform(0.25, 0.45);
    const double speed = frng.uniform(kBlockerSpeedMin, kBlockerSpeedMax);
    const double side = frng.uniform() < 0.5 ? -1.0 : 1.0;
    const double t_meet = round3(fraction * duration);
    const double h = std::min(0.02, 0.5 * t_meet);
    const Eigen::Vector3d P = round4(tip_at(t_meet));
    Eigen::Matrix3d F;
    if (!structure_frame(c, tip_at(t_meet + h) - tip_at(t_meet - h), F)) {
      last_failure = "the plan's tip does not move there";
      continue;
    }
    Box wall = frame_box(moving ? "blocker" : "wall", F, P, kPlate, width, height);
    wall.known = false;
    double t_arrive = 0.0;
    if (moving) {
      t_arrive = round3(0.5 * t_meet);
      const double offset = 0.5 * width + kBlockerOffset;
      const double t_start = round3(t_arrive - offset / speed);
      if (t_start < 0.0) {
        last_failure = "the blocker cannot close the corridor in time";
        continue;
      }
      const Eigen::Vector3d A = round4(P + side * offset * F.col(1));
      wall.centre = A;
      wall.motion.push_back({0.0, A});
      if (t_start > 0.0) wall.motion.push_back({t_start, A});
      wall.motion.push_back({t_arrive, P});
    }
    Simulation sim(model, {box_obstacle(wall)}, SimulationOptions{});
    double start_min = simulated_clearance(sim, scene.robot.start, 0.0);
    for (int k = 1; k <= 10; ++k)
      start_min = std::min(start_min, simulated_clearance(sim, scene.robot.start, 0.2 * t_meet * k / 10));
    if (start_min < spec.unknown_clearance) {
      last_failure = "blocking wall near the start";
      continue;
    }
    if (simulated_clearance(sim, end_q, std::max(duration, t_arrive)) < spec.unknown_clearance) {
      last_failure = "blocking wall near the goal";
      continue;
    }
    bool swept_clear = true;  // a sliding wall must not run into the arm on its way in
    for (double t = 0.0; moving && t <= t_arrive && swept_clear; t += 0.02) {
      traj.sample(t, q, qd);
      swept_clear = simulated_clearance(sim, q, t) >= spec.unknown_clearance;
    }
    if (!swept_clear) {
      last_failure = "the blocker runs into the arm";
      continue;
    }
    // Another route: a certified plan with the wall known where it ends up.
    Draft known = d;
    Box placed = wall;
    placed.known = true;
    placed.motion.clear();
    placed.centre = P;
    {
      // The plan runs into it there (its tip's own path crosses the wall's face).
      Simulation at_rest(model, {box_obstacle(placed)}, SimulationOptions{});
      traj.sample(t_meet, q, qd);
      if (simulated_clearance(at_rest, q, t_meet) >= 0.0) {
        last_failure = "the plan misses the blocking wall";
        continue;
      }
    }
    known.boxes.push_back(placed);
    Scene with_wall;
    try {
      with_wall = load_scene_from_string(scene_yaml(c, known), scene_path);
    } catch (const InputError&) {
      last_failure = "scene does not load";
      continue;
    }
    PlanningWorld world(with_wall);
    world.set_margin(run_plan_margin(world, with_wall, spec.safety_distance + spec.plan_margin));
    Planner planner(model, world.checker(), po);
    if (planner.plan(with_wall.robot.start, goals).status != PlanStatus::Solved) {
      last_failure = "no route around the blocking wall";
      continue;
    }
    d.boxes.push_back(wall);
    const std::string family(to_string(spec.family));
    d.comment = fmt::format(
        "# Generated by nullspace's problem generator (planning/problem_generator.hpp): family {}, seed {}.\n"
        "# An unknown wall ({} x {} m) across the plan where its tip passes at t = {} s (fraction {:.2f} of "
        "{:.3f} s){}:\n"
        "# the tip's own path runs into it; a route around it exists.\n",
        family, d.name.substr(d.name.rfind('-') + 1), num(width, 3), num(height, 3), num(t_meet, 3),
        t_meet / duration, duration,
        moving ? fmt::format(", sliding in at {} m/s until t = {} s", num(speed, 3), num(t_arrive, 3))
               : std::string());
    ProblemDraw out = accepted();
    set_meeting(out.problem, traj, t_meet, model.bodies()[model.frames()[c.tip_frame].body].name, P,
                moving ? speed : 0.0, wall.name);
    return out;
  }
  return reject(last_failure);
}

ProblemDraw draw(const Context& c, std::uint64_t seed) {
  const ProblemSpec& spec = c.spec;
  const RobotModel& model = c.model;
  const std::string family(to_string(spec.family));
  namespace fs = std::filesystem;
  const std::string scene_path = (fs::path(spec.scene_dir.empty() ? "." : spec.scene_dir) /
                                  fmt::format("{}-{}-{}.yaml", c.prefix, family, seed))
                                     .generic_string();

  // The problem without its unknown obstacle: one stream of draws for every family, so that the
  // families of a seed share start, goal and known obstacles.
  Rng rng(seed);
  Draft d;
  d.name = fmt::format("{}-{}-{}", c.prefix, family, seed);
  d.boxes = known_boxes(c, rng);
  d.start = random_configuration(c, rng);
  d.goal = random_configuration(c, rng);
  {
    RobotData data(model);
    forward_kinematics(model, data, d.start);
    const Eigen::Vector3d a = frame_pose(model, data, c.tip_frame).p;
    forward_kinematics(model, data, d.goal);
    const Eigen::Vector3d b = frame_pose(model, data, c.tip_frame).p;
    double dist2 = 0.0;
    for (int axis : c.axes) {
      if (axis < 3) dist2 += (a[axis] - b[axis]) * (a[axis] - b[axis]);
    }
    if (std::sqrt(dist2) < spec.min_goal_distance) return reject("goal too close to the start");
  }
  Scene scene;
  try {
    scene = load_scene_from_string(scene_yaml(c, d), scene_path);
  } catch (const InputError&) {
    return reject("scene does not load");
  }

  // Start and goal: clear of the known obstacles (and of the robot itself) in the planner's
  // collision model (planning/planning_world.hpp)...
  const Eigen::VectorXd goal_q = spec.goal_form == GoalForm::Joints ? scene.goal.joints : d.goal;
  {
    PlanningWorld probe(scene, 0.0);
    if (probe.checker().clearance(scene.robot.start, spec.known_clearance) < spec.known_clearance)
      return reject("start near a known obstacle or itself");
    if (probe.checker().clearance(goal_q, spec.known_clearance) < spec.known_clearance)
      return reject("goal near a known obstacle or itself");
  }
  // ... and valid for `nullspace check` (its collision space, self pairs by distance).
  auto invalid_for_check = [&]() -> std::optional<std::string> {
    try {
      const CollisionSpace space = CollisionSpace::build(scene);
      CollisionChecker checker = CollisionChecker::for_scene(scene, space);
      check_scene_states(scene, checker);
      if (!checker.check(goal_q).valid()) return "goal invalid in the collision space";
    } catch (const InputError&) {
      return "start or goal invalid in the collision space";
    }
    return std::nullopt;
  };
  if (const auto invalid = invalid_for_check()) return reject(*invalid);

  // The family's own draws: a stream of their own.
  Rng frng(seed ^ (0xa5a5a5a5ULL * (1 + static_cast<std::uint64_t>(spec.family))));
  std::vector<std::string> structure_names;
  if (structure_family(spec.family)) {
    std::vector<Box> structure;
    std::string why;
    if (!place_structure(c, frng, scene.robot.start, goal_q, structure, why)) return reject(why);
    for (const Box& b : structure) {
      structure_names.push_back(b.name);
      d.boxes.push_back(b);
    }
    try {
      scene = load_scene_from_string(scene_yaml(c, d), scene_path);
    } catch (const InputError&) {
      return reject("start or goal invalid in the collision space");
    }
    if (const auto invalid = invalid_for_check()) return reject(*invalid);
    PlanningWorld all(scene, 0.0);
    if (all.checker().clearance(scene.robot.start, spec.known_clearance) < spec.known_clearance ||
        all.checker().clearance(goal_q, spec.known_clearance) < spec.known_clearance)
      return reject(fmt::format("no placement of the {}", family));
  }

  // The plan, exactly as `nullspace run` makes it (episode/episode.cpp): the same collision model,
  // margin, planner, timing and seed.
  PlanningWorld world(scene);
  world.set_margin(run_plan_margin(world, scene, spec.safety_distance + spec.plan_margin));
  StateChecker& checker = world.checker();
  PlannerOptions po;
  po.timing = default_timing(model, spec.plan_velocity_scale);
  po.planner = spec.planner;
  // Found or not by a count of iterations, not by the clock, so that a draw's verdict does not
  // depend on the machine's load (the study's --jobs, a busy shard); the time budget is a
  // safety net that should never bind. `nullspace run` plans the written scene with its own time
  // budget, and finds the same plan whenever its solve ends within it.
  po.time = std::max(30.0, 10.0 * spec.plan_time);
  po.max_iterations = spec.plan_iterations;
  po.seed = spec.plan_seed;
  po.objective = PlanObjective::Length;
  seed_ompl(po.seed);
  Planner planner(model, checker, po);
  std::vector<Eigen::VectorXd> goals;
  if (scene.goal.kind == GoalKind::Joints) {
    goals.push_back(scene.goal.joints);
  } else {
    IkOptions io;
    io.seed = spec.plan_seed;
    const IkResult ik = solve_pose_goal(model, pose_target(scene), scene.robot.start, &checker,
                                        planner.valid_threshold(), io);
    if (ik.solutions.empty()) return reject("goal pose: no valid inverse-kinematics solution");
    goals = ik.solutions;
  }
  const PlanResult plan = planner.plan(scene.robot.start, goals);
  if (plan.status != PlanStatus::Solved) return reject("no plan");
  const JointTrajectory& traj = plan.trajectory;
  const double duration = traj.duration();
  if (!(duration > 0.0)) return reject("no plan");
  const Eigen::VectorXd& end_q = traj.points.back().q;
  // The accepted problem: the scene as written (d, with its comment) and the plan.
  auto accepted = [&] {
    ProblemDraw out;
    out.accepted = true;
    GeneratedProblem& g = out.problem;
    g.seed = seed;
    g.draw_seed = seed;
    g.yaml = scene_yaml(c, d);
    g.scene = load_scene_from_string(g.yaml, scene_path);
    g.plan = traj;
    g.plan_time_s = plan.total_time_s;
    return out;
  };

  if (structure_family(spec.family)) {
    std::string names;
    for (const auto& n : structure_names) names += (names.empty() ? "" : ", ") + n;
    d.comment = fmt::format(
        "# Generated by nullspace's problem generator (planning/problem_generator.hpp): family {}, seed {}.\n"
        "# The family's known obstacles: {}. A certified plan over them takes {:.3f} s.\n",
        family, seed, names, duration);
    return accepted();
  }

  if (blocker_family(spec.family))
    return place_blocker(c, frng, d, scene, scene_path, traj, po, goals, accepted);

  // The unknown ball.
  std::vector<double> weights;
  const int m = static_cast<int>(c.chain.size());
  for (int k = 1; k <= m; ++k) weights.push_back(std::min(k, m + 1 - k));  // middle links preferred
  if (spec.meet_region != MeetRegion::Any) {
    // The chosen third of the chain, evenly (body k of m is in third ⌊3k/m⌋).
    const int third = spec.meet_region == MeetRegion::Base     ? 0
                      : spec.meet_region == MeetRegion::Middle ? 1
                                                               : 2;
    bool any = false;
    for (int k = 0; k < m; ++k) any = any || (3 * k) / m == third;
    for (int k = 0; k < m; ++k) weights[k] = !any || (3 * k) / m == third ? 1.0 : 0.0;
  }
  double total_weight = 0.0;
  for (double w : weights) total_weight += w;
  RobotData data(model);
  Eigen::VectorXd q(model.dof()), qd(model.dof());
  Ball ball;
  ball.name = family;
  std::string last_failure = "no placement of the unknown ball";
  for (int attempt = 0; attempt < spec.placement_tries; ++attempt) {
    const double fraction = frng.uniform(spec.fraction_min, spec.fraction_max);
    double pick = frng.uniform(0.0, total_weight);
    int body = c.chain.back();
    for (int k = 0; k < m; ++k) {
      if (pick < weights[k]) {
        body = c.chain[k];
        break;
      }
      pick -= weights[k];
    }
    std::vector<const CollisionShape*> shapes;
    for (const CollisionShape& s : model.collision_shapes()) {
      if (s.body == body) shapes.push_back(&s);
    }
    const CollisionShape& shape = *shapes[frng.integer(0, static_cast<int>(shapes.size()) - 1)];
    const Eigen::Vector3d u(frng.uniform(), frng.uniform(), frng.uniform());
    const Eigen::Vector3d p_B = shape_point(shape, u);
    ball.radius = frng.uniform(spec.radius_min, spec.radius_max);
    const double speed = frng.uniform(spec.speed_min, spec.speed_max);
    const Eigen::Vector3d dir0 = random_direction(c.motion_axes, frng);
    const double side = frng.uniform() < 0.5 ? -1.0 : 1.0;

    // Rounded as written, so that the loaded scene is what was checked.
    const double t_meet = std::round(1e3 * fraction * duration) / 1e3;
    traj.sample(t_meet, q, qd);
    const Eigen::Vector3d P = body_point(model, data, q, body, p_B);
    const Eigen::Vector3d P_round = (P * 1e4).array().round().matrix() / 1e4;
    bool clear_of_known = true;
    for (const Box& b : d.boxes) {
      if (point_box_distance(b, P_round) - ball.radius < spec.safety_distance) clear_of_known = false;
    }
    if (!clear_of_known) {
      last_failure = "unknown ball on a known obstacle";
      continue;
    }
    ball.radius = std::round(1e3 * ball.radius) / 1e3;
    ball.motion.clear();
    if (spec.family == ProblemFamily::Surprise) {
      ball.position = P_round;
    } else {
      // Across the point's motion: the direction drawn, made orthogonal to the point's velocity.
      const double h = std::min(0.02, 0.5 * t_meet);
      traj.sample(t_meet + h, q, qd);
      const Eigen::Vector3d P1 = body_point(model, data, q, body, p_B);
      traj.sample(t_meet - h, q, qd);
      const Eigen::Vector3d P0 = body_point(model, data, q, body, p_B);
      const Eigen::Vector3d v = P1 - P0;
      Eigen::Vector3d dir = dir0;
      if (v.norm() > 1e-9) {
        const Eigen::Vector3d vn = v.normalized();
        dir -= dir.dot(vn) * vn;
        if (dir.norm() < 1e-3) {
          for (int a : c.motion_axes) {  // drawn along the motion: take an axis across it
            Eigen::Vector3d e = Eigen::Vector3d::Unit(a);
            e -= e.dot(vn) * vn;
            if (e.norm() > 0.1) {
              dir = e;
              break;
            }
          }
        }
        dir = side * dir.normalized();
      }
      // An escape must exist: the meeting point can leave the ball's line sideways at least
      // kEscapeSpeedRatio times as fast as the ball comes (its first-order speed capacity within
      // the velocity limits at the meeting configuration, over the directions across the line).
      // A ball through the shoulder of an arm, whose points there can barely move, is redrawn.
      traj.sample(t_meet, q, qd);
      forward_kinematics(model, data, q);
      Matrix6Xd J(6, model.dof());
      point_jacobian(model, data, body, P, J);
      if (lateral_speed_capacity(J.topRows<3>(), model.velocity_limits(), dir) < kEscapeSpeedRatio * speed) {
        last_failure = "the ball outruns the arm at the meeting point";
        continue;
      }
      const double before = speed * t_meet;
      const double after = std::max(spec.crossing_travel, before);
      const double t_end = std::round(1e3 * (t_meet + after / speed)) / 1e3;
      const Eigen::Vector3d a = P_round - before * dir, b = P_round + (t_end - t_meet) * speed * dir;
      ball.motion.push_back({0.0, (a * 1e4).array().round().matrix() / 1e4});
      ball.motion.push_back({t_end, (b * 1e4).array().round().matrix() / 1e4});
      ball.position = ball.motion.front().xyz;
    }

    // The start and the goal clear of the ball: the start over the first fifth of the meeting
    // time (the robot has hardly moved yet), the goal from the plan's end on.
    Simulation sim(model, {ball_obstacle(ball)}, SimulationOptions{});
    double start_min = simulated_clearance(sim, scene.robot.start, 0.0);
    double goal_min = simulated_clearance(sim, end_q, duration);
    if (!ball.motion.empty()) {
      const double t_end = ball.motion.back().t;
      const int samples = 10;
      for (int k = 1; k <= samples; ++k)
        start_min =
            std::min(start_min, simulated_clearance(sim, scene.robot.start, 0.2 * t_meet * k / samples));
      const double travel = speed * std::max(0.0, t_end - duration);
      const int n = std::max(1, static_cast<int>(std::ceil(travel / 0.01)));
      for (int k = 1; k <= n; ++k)
        goal_min = std::min(goal_min, simulated_clearance(sim, end_q, duration + (t_end - duration) * k / n));
    }
    if (start_min < spec.unknown_clearance) {
      last_failure = "unknown ball near the start";
      continue;
    }
    if (goal_min < spec.unknown_clearance) {
      last_failure = "unknown ball near the goal";
      continue;
    }

    d.ball = &ball;
    d.comment = fmt::format(
        "# Generated by nullspace's problem generator (planning/problem_generator.hpp): family {}, seed {}.\n"
        "# The unknown ball (r = {} m{}) has its centre on link '{}' at t = {} s of the plan\n"
        "# (fraction {:.2f} of {:.3f} s): tracking the plan blindly hits it.\n",
        family, seed, num(ball.radius, 3),
        spec.family == ProblemFamily::Crossing ? fmt::format(", {} m/s", num(speed, 3)) : std::string(),
        model.bodies()[body].name, num(t_meet, 3), t_meet / duration, duration);
    ProblemDraw out = accepted();
    set_meeting(out.problem, traj, t_meet, model.bodies()[body].name, P_round,
                spec.family == ProblemFamily::Crossing ? speed : 0.0, ball.name);
    out.problem.radius = ball.radius;
    return out;
  }
  return reject(last_failure);
}

}  // namespace

std::string_view to_string(ProblemFamily family) {
  switch (family) {
    case ProblemFamily::Surprise:
      return "surprise";
    case ProblemFamily::Crossing:
      return "crossing";
    case ProblemFamily::Trap:
      return "trap";
    case ProblemFamily::Shelf:
      return "shelf";
    case ProblemFamily::Window:
      return "window";
    case ProblemFamily::Clutter:
      return "clutter";
    case ProblemFamily::Blocked:
      return "blocked";
    case ProblemFamily::MovingBlocker:
      return "moving-blocker";
  }
  return "?";
}

const std::vector<std::string>& problem_family_names() {
  static const std::vector<std::string> names = {"surprise", "crossing", "trap",    "shelf",
                                                 "window",   "clutter",  "blocked", "moving-blocker"};
  return names;
}

ProblemFamily problem_family(std::string_view name) {
  if (name == "surprise") return ProblemFamily::Surprise;
  if (name == "crossing") return ProblemFamily::Crossing;
  if (name == "trap") return ProblemFamily::Trap;
  if (name == "shelf") return ProblemFamily::Shelf;
  if (name == "window") return ProblemFamily::Window;
  if (name == "clutter") return ProblemFamily::Clutter;
  if (name == "blocked") return ProblemFamily::Blocked;
  if (name == "moving-blocker") return ProblemFamily::MovingBlocker;
  throw std::invalid_argument("unknown problem family '" + std::string(name) + "'");
}

int GeneratedProblem::rejected() const {
  int n = 0;
  for (const auto& [reason, count] : rejections) n += count;
  return n;
}

ProblemDraw draw_problem(const ProblemSpec& spec, std::uint64_t seed) {
  return draw(make_context(spec), seed);
}

namespace {

GeneratedProblem generate_from(const Context& c, std::uint64_t seed) {
  std::map<std::string, int> rejections;
  for (int k = 0; k < c.spec.max_draws; ++k) {
    ProblemDraw d = draw(c, seed + static_cast<std::uint64_t>(k));
    if (d.accepted) {
      d.problem.seed = seed;
      d.problem.rejections = std::move(rejections);
      return std::move(d.problem);
    }
    rejections[d.reason] += 1;
  }
  std::string reasons;
  for (const auto& [reason, count] : rejections)
    reasons += fmt::format("{}{}: {}", reasons.empty() ? "" : "; ", reason, count);
  throw std::runtime_error(fmt::format("generate_problem: no draw accepted from seed {} in {} draws ({})",
                                       seed, c.spec.max_draws, reasons));
}

}  // namespace

GeneratedProblem generate_problem(const ProblemSpec& spec, std::uint64_t seed) {
  return generate_from(make_context(spec), seed);
}

std::vector<GeneratedProblem> generate_problems(const ProblemSpec& spec, std::uint64_t first_seed,
                                                int count) {
  const Context c = make_context(spec);
  std::vector<GeneratedProblem> out;
  std::uint64_t seed = first_seed;
  for (int i = 0; i < count; ++i) {
    out.push_back(generate_from(c, seed));
    seed = out.back().draw_seed + 1;
  }
  return out;
}

}  // namespace nullspace
