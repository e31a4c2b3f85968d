#include "nullspace/world/scene.hpp"

#include <fmt/format.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "nullspace/models/error.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/srdf.hpp"
#include "nullspace/world/voxel_files.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;

// Core keys, then the optional sections this project defines, then the optional description
// (last, so that messages list the contract's keys first). A module that adds a section adds
// its name here and validates the section's content where it parses it.
const std::vector<std::string> kTopKeys = {"name", "robot",   "goal",    "world",      "collision",
                                           "plan", "control", "sensing", "description"};
const std::vector<std::string> kSceneSections = {"collision", "plan", "control", "sensing"};

constexpr double kLimitSlack = 1e-9;  // rad or m: joint values this close to a limit are accepted
constexpr const char* kAxisNames[6] = {"x", "y", "z", "rx", "ry", "rz"};

std::string resolve(const std::string& scene_path, const std::string& rel) {
  const fs::path p(rel);
  if (p.is_absolute()) return p.lexically_normal().string();
  fs::path dir = fs::path(scene_path).parent_path();
  return (dir / p).lexically_normal().string();
}

bool readable_file(const std::string& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  std::ifstream in(path);
  return static_cast<bool>(in);
}

std::string link_list(const RobotModel& model) {
  std::vector<std::string> names;
  for (const Frame& f : model.frames()) names.push_back(f.name);
  return YamlReader::join(names);
}

class SceneLoader {
 public:
  SceneLoader(const std::string& path) : r_(path) {}

  Scene load(const YAML::Node& root) {
    Scene scene;
    scene.path = r_.file();
    scene.marks.root = YamlReader::mark(root);
    if (root.IsNull() || !root.IsDefined()) {
      r_.fail(SourceMark{1, 1}, "", "the scene is empty (expected a map with keys robot, goal, world)");
    }
    r_.expect_map(root, "scene", kTopKeys);
    scene.name = fs::path(r_.file()).stem().string();
    if (const YAML::Node n = YamlReader::optional(root, "name")) scene.name = r_.string(n, "name");
    if (const YAML::Node n = YamlReader::optional(root, "description")) {
      if (!n.IsScalar()) r_.fail(n, "description", "expected a string (text describing the scene)");
      scene.description = n.Scalar();
    }

    const YAML::Node robot = r_.required(root, "robot", "scene");
    const YAML::Node goal = r_.required(root, "goal", "scene");
    const YAML::Node world = r_.required(root, "world", "scene");
    load_robot(robot, scene);
    load_goal(goal, scene);
    load_world(world, scene);
    if (const YAML::Node n = YamlReader::optional(root, "collision")) load_collision(n, scene);
    for (const auto& section : kSceneSections) {
      if (const YAML::Node n = YamlReader::optional(root, section)) scene.sections[section] = n;
    }
    return scene;
  }

 private:
  // One convention for a joint in every message: CONTEXT[i] (joint 'NAME'), i counting from 0
  // in URDF order (the YAML sequence index).
  Eigen::VectorXd configuration(const YAML::Node& node, const std::string& context,
                                const RobotModel& model) const {
    if (node.IsSequence() && static_cast<int>(node.size()) != model.dof()) {
      r_.fail(node, context,
              fmt::format("{} value{}, expected {} (one per actuated joint of '{}', in URDF order)",
                          node.size(), node.size() == 1 ? "" : "s", model.dof(), model.name()));
    }
    if (!node.IsSequence()) return r_.numbers(node, context, model.dof());  // fails: not a sequence
    Eigen::VectorXd q(model.dof());
    for (int i = 0; i < model.dof(); ++i) {
      const Joint& j = model.joints()[i];
      const std::string joint = fmt::format("{}[{}] (joint '{}')", context, i, j.name);
      q[i] = r_.number(node[i], joint);
      if (q[i] < j.lower - kLimitSlack || q[i] > j.upper + kLimitSlack) {
        r_.fail(node[i], "",
                fmt::format("{} = {} is outside the limits [{}, {}]", joint, q[i], j.lower, j.upper));
      }
    }
    return q;
  }

  void load_robot(const YAML::Node& node, Scene& scene) {
    scene.marks.robot = YamlReader::mark(node);
    r_.expect_map(node, "robot",
                  {"urdf", "base", "tip", "tool", "start", "srdf", "packages", "meshes", "missing_meshes",
                   "sphere_budget", "convex_parts"});
    const YAML::Node urdf = r_.required(node, "urdf", "robot");
    const std::string rel = r_.string(urdf, "robot.urdf");
    SceneRobot& robot = scene.robot;
    robot.urdf = resolve(r_.file(), rel);
    if (const YAML::Node n = YamlReader::optional(node, "base")) robot.X_WR = r_.pose(n, "robot.base");
    if (!readable_file(robot.urdf)) {
      r_.fail(
          urdf, "robot.urdf",
          fmt::format("cannot read '{}' (resolved to '{}'; expected a readable URDF file)", rel, robot.urdf));
    }
    ModelOptions options;
    options.X_WR = robot.X_WR;
    if (const YAML::Node n = YamlReader::optional(node, "packages")) {
      if (!n.IsMap()) r_.fail(n, "robot.packages", "expected a map of package name to folder");
      for (const auto& kv : n) {
        const std::string name = r_.string(kv.first, "robot.packages");
        const std::string folder = resolve(r_.file(), r_.string(kv.second, "robot.packages." + name));
        std::error_code ec;
        if (!std::filesystem::is_directory(folder, ec)) {
          r_.fail(kv.second, "robot.packages." + name,
                  fmt::format("'{}' is not a folder (expected the folder of package '{}')", folder, name));
        }
        options.packages[name] = folder;
      }
    }
    auto choice = [&](const char* key, std::initializer_list<const char*> allowed) -> std::string {
      const YAML::Node n = YamlReader::optional(node, key);
      if (!n) return *allowed.begin();
      const std::string v = r_.string(n, std::string("robot.") + key);
      for (const char* a : allowed) {
        if (v == a) return v;
      }
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : " or ") + std::string(a);
      r_.fail(n, std::string("robot.") + key, fmt::format("unknown value '{}' (expected {})", v, list));
    };
    options.meshes = choice("meshes", {"hull", "skeleton"}) == "hull" ? ModelOptions::Meshes::Hull
                                                                      : ModelOptions::Meshes::Skeleton;
    options.missing_meshes_as_skeleton = choice("missing_meshes", {"error", "skeleton"}) == "skeleton";
    if (const YAML::Node n = YamlReader::optional(node, "sphere_budget")) {
      const double v = r_.number(n, "robot.sphere_budget");
      if (v != std::floor(v) || v < 1.0 || v > 1000.0) {
        r_.fail(n, "robot.sphere_budget", fmt::format("{} is not a whole number from 1 to 1000", v));
      }
      options.sphere_budget = static_cast<int>(v);
    }
    if (const YAML::Node n = YamlReader::optional(node, "convex_parts")) {
      const double v = r_.number(n, "robot.convex_parts");
      if (v != std::floor(v) || v < 1.0 || v > 64.0) {
        r_.fail(n, "robot.convex_parts", fmt::format("{} is not a whole number from 1 to 64", v));
      }
      options.convex_parts = static_cast<int>(v);
    }
    robot.options = options;
    try {
      scene.model = RobotModel::from_urdf_file(robot.urdf, options);
    } catch (const ModelError& e) {
      r_.fail(urdf, "robot.urdf", e.what());
    }
    const RobotModel& model = scene.model;
    if (const YAML::Node n = YamlReader::optional(node, "srdf")) {
      // Its disabled pairs join collision.ignore; pairs of links this URDF lacks (a hand the
      // arm's URDF leaves out) are skipped.
      const std::string rel_srdf = r_.string(n, "robot.srdf");
      const std::string srdf = resolve(r_.file(), rel_srdf);
      try {
        for (const auto& [a, b] : read_srdf_disabled_collisions(srdf)) {
          if (model.frame_index(a) >= 0 && model.frame_index(b) >= 0)
            scene.collision.ignore.emplace_back(a, b);
        }
      } catch (const ModelError& e) {
        r_.fail(n, "robot.srdf", e.what());
      }
    }
    if (const YAML::Node n = YamlReader::optional(node, "tip")) {
      robot.tip = r_.string(n, "robot.tip");
      robot.tip_frame = model.frame_index(robot.tip);
      if (robot.tip_frame < 0) {
        r_.fail(n, "robot.tip",
                fmt::format("no link named '{}' in '{}' (expected one of: {})", robot.tip, model.name(),
                            link_list(model)));
      }
    } else {
      robot.tip_frame = model.default_tip_frame();
      if (robot.tip_frame < 0) {
        r_.fail(
            node, "robot",
            fmt::format("'{}' has several end links (or none), so 'tip' is required (expected one of: {})",
                        model.name(), link_list(model)));
      }
      robot.tip = model.frames()[robot.tip_frame].name;
    }
    if (const YAML::Node n = YamlReader::optional(node, "tool")) robot.X_TO = r_.pose(n, "robot.tool");
    const YAML::Node start = r_.required(node, "start", "robot");
    scene.marks.start = YamlReader::mark(start);
    robot.start = configuration(start, "robot.start", model);
  }

  void load_goal(const YAML::Node& node, Scene& scene) {
    scene.marks.goal = YamlReader::mark(node);
    r_.expect_map(node, "goal", {"joints", "pose", "axes", "tolerance"});
    const YAML::Node joints = YamlReader::optional(node, "joints");
    const YAML::Node pose = YamlReader::optional(node, "pose");
    if (joints && pose) r_.fail(node, "goal", "has both 'joints' and 'pose' (expected exactly one of them)");
    if (!joints && !pose)
      r_.fail(node, "goal", "has neither 'joints' nor 'pose' (expected exactly one of them)");
    SceneGoal& goal = scene.goal;
    if (joints) {
      scene.marks.goal_joints = YamlReader::mark(joints);
      goal.kind = GoalKind::Joints;
      goal.joints = configuration(joints, "goal.joints", scene.model);
      RobotData data(scene.model);
      forward_kinematics(scene.model, data, goal.joints);
      goal.X_WG = scene.operational_point(data);
    } else {
      scene.marks.goal_pose = YamlReader::mark(pose);
      goal.kind = GoalKind::Pose;
      goal.X_WG = r_.pose(pose, "goal.pose");
    }
    if (const YAML::Node axes = YamlReader::optional(node, "axes")) {
      if (!axes.IsSequence() || axes.size() == 0) {
        r_.fail(axes, "goal.axes", "expected a non-empty sequence of x, y, z, rx, ry, rz");
      }
      std::vector<int> rows;
      for (std::size_t i = 0; i < axes.size(); ++i) {
        const std::string context = fmt::format("goal.axes[{}]", i);
        const std::string a = r_.string(axes[i], context);
        int row = -1;
        for (int k = 0; k < 6; ++k) {
          if (a == kAxisNames[k]) row = k;
        }
        if (row < 0)
          r_.fail(axes[i], context,
                  fmt::format("unknown axis '{}' (expected one of: x, y, z, rx, ry, rz)", a));
        if (std::find(rows.begin(), rows.end(), row) != rows.end()) {
          r_.fail(axes[i], context, fmt::format("axis '{}' given twice", a));
        }
        rows.push_back(row);
      }
      std::sort(rows.begin(), rows.end());
      goal.axes = rows;
    }
    if (const YAML::Node tol = YamlReader::optional(node, "tolerance")) {
      r_.expect_map(tol, "goal.tolerance", {"position", "orientation"});
      if (const YAML::Node n = YamlReader::optional(tol, "position")) {
        goal.position_tolerance = r_.positive(n, "goal.tolerance.position");
      }
      if (const YAML::Node n = YamlReader::optional(tol, "orientation")) {
        goal.orientation_tolerance = r_.positive(n, "goal.tolerance.orientation");
      }
    }
  }

  void load_world(const YAML::Node& node, Scene& scene) {
    scene.marks.world = YamlReader::mark(node);
    r_.expect_map(node, "world", {"bounds", "resolution", "obstacles"});
    SceneWorld& world = scene.world;
    const YAML::Node bounds = r_.required(node, "bounds", "world");
    scene.marks.bounds = YamlReader::mark(bounds);
    r_.expect_map(bounds, "world.bounds", {"min", "max"});
    world.bounds_min = r_.vector3(r_.required(bounds, "min", "world.bounds"), "world.bounds.min");
    world.bounds_max = r_.vector3(r_.required(bounds, "max", "world.bounds"), "world.bounds.max");
    for (int k = 0; k < 3; ++k) {
      if (!(world.bounds_max[k] > world.bounds_min[k])) {
        r_.fail(bounds, "world.bounds",
                fmt::format("empty or inverted along {} (min {}, max {}; expected max > min on every axis)",
                            kAxisNames[k], world.bounds_min[k], world.bounds_max[k]));
      }
    }
    const YAML::Node resolution = YamlReader::optional(node, "resolution");
    if (resolution) {
      scene.marks.resolution = YamlReader::mark(resolution);
      world.resolution = r_.positive(resolution, "world.resolution");
    }
    // A voxel larger than the world along some axis: the grid would not resolve that axis.
    Eigen::Index thin = 0;
    const double extent = (world.bounds_max - world.bounds_min).minCoeff(&thin);
    if (world.resolution > extent) {
      const std::string what = fmt::format(
          "{} m is larger than the world bounds along {} ({:.4g} m; expected a voxel edge no larger "
          "than the bounds' smallest extent)",
          world.resolution, kAxisNames[thin], extent);
      if (resolution) r_.fail(resolution, "world.resolution", what);
      r_.fail(bounds, "world.bounds", "the default world.resolution of " + what);
    }
    // OctoMap keys are 16 bits centred on the origin: coordinates must stay within ±32767 voxels.
    const double reach = 32767.0 * world.resolution;
    if (world.bounds_min.cwiseAbs().maxCoeff() >= reach || world.bounds_max.cwiseAbs().maxCoeff() >= reach) {
      r_.fail(
          bounds, "world.bounds",
          fmt::format(
              "reaches beyond the OctoMap's range of ±{:.4g} m at resolution {} m (expected smaller bounds "
              "or a coarser resolution)",
              reach, world.resolution));
    }
    if (const YAML::Node obstacles = YamlReader::optional(node, "obstacles")) {
      const auto list = r_.sequence(obstacles, "world.obstacles");
      for (std::size_t i = 0; i < list.size(); ++i) load_obstacle(list[i], i, world);
    }
  }

  void load_obstacle(const YAML::Node& node, std::size_t index, SceneWorld& world) {
    const std::string at = fmt::format("world.obstacles[{}]", index);
    if (!node.IsMap()) r_.fail(node, at, "expected a map with keys name, shape, ...");
    Obstacle o;
    o.mark = YamlReader::mark(node);
    o.name = r_.string(r_.required(node, "name", at), at + ".name");
    const std::string context = fmt::format("obstacle '{}'", o.name);
    const int previous = world.find(o.name);
    if (previous >= 0) {
      const SourceMark& m = world.obstacles[previous].mark;
      r_.fail(YamlReader::optional(node, "name"), context,
              fmt::format("duplicate obstacle name (first used at line {}; expected unique names)", m.line));
    }
    const YAML::Node shape_node = r_.required(node, "shape", context);
    const std::string shape = r_.string(shape_node, context + ": shape");
    std::vector<std::string> keys = {"name", "shape"};
    if (shape == "box") {
      o.shape = ObstacleShape::Box;
      keys.push_back("size");
    } else if (shape == "sphere") {
      o.shape = ObstacleShape::Sphere;
      keys.push_back("radius");
    } else if (shape == "cylinder" || shape == "capsule") {
      o.shape = shape == "cylinder" ? ObstacleShape::Cylinder : ObstacleShape::Capsule;
      keys.push_back("radius");
      keys.push_back("length");
    } else if (shape == "octomap" || shape == "points") {
      o.shape = shape == "octomap" ? ObstacleShape::Octomap : ObstacleShape::Points;
      keys.push_back("file");
    } else {
      r_.fail(
          shape_node, context,
          fmt::format("unknown shape '{}' (expected one of: box, sphere, cylinder, capsule, octomap, points)",
                      shape));
    }
    for (const char* k : {"pose", "known", "motion"}) keys.push_back(k);
    r_.expect_map(node, context, keys);

    switch (o.shape) {
      case ObstacleShape::Box: {
        const YAML::Node size = r_.required(node, "size", context);
        o.size = r_.vector3(size, context + ": size");
        for (int k = 0; k < 3; ++k) {
          if (o.size[k] <= 0.0) {
            r_.fail(size[k], context, fmt::format("size[{}] must be positive, got {}", k, o.size[k]));
          }
        }
        break;
      }
      case ObstacleShape::Sphere:
        o.radius = r_.positive(r_.required(node, "radius", context), context + ": radius");
        break;
      case ObstacleShape::Cylinder:
        o.radius = r_.positive(r_.required(node, "radius", context), context + ": radius");
        o.length = r_.positive(r_.required(node, "length", context), context + ": length");
        break;
      case ObstacleShape::Capsule:
        o.radius = r_.positive(r_.required(node, "radius", context), context + ": radius");
        o.length = r_.non_negative(r_.required(node, "length", context), context + ": length");
        break;
      case ObstacleShape::Octomap:
      case ObstacleShape::Points: {
        const YAML::Node file = r_.required(node, "file", context);
        const std::string rel = r_.string(file, context + ": file");
        o.file = resolve(r_.file(), rel);
        if (!readable_file(o.file)) {
          r_.fail(file, context,
                  fmt::format("cannot read '{}' (resolved to '{}'; expected a readable {} file)", rel, o.file,
                              o.shape == ObstacleShape::Octomap ? "OctoMap .bt or .ot" : "ASCII point"));
        }
        try {
          if (o.shape == ObstacleShape::Octomap) {
            o.octree = read_octomap_file(o.file);
          } else {
            o.points = std::make_shared<const std::vector<Eigen::Vector3d>>(read_point_file(o.file));
          }
        } catch (const InputError& e) {
          r_.fail(file, context, e.what());
        }
        break;
      }
    }
    if (const YAML::Node n = YamlReader::optional(node, "pose")) o.X_WO = r_.pose(n, context + ": pose");
    if (const YAML::Node n = YamlReader::optional(node, "known"))
      o.known = r_.boolean(n, context + ": known");
    if (const YAML::Node motion = YamlReader::optional(node, "motion")) {
      if (!motion.IsSequence() || motion.size() == 0) {
        r_.fail(motion, context, "motion: expected a non-empty sequence of {t: time, xyz: [x, y, z]}");
      }
      for (std::size_t k = 0; k < motion.size(); ++k) {
        const std::string wc = fmt::format("{}: motion[{}]", context, k);
        const YAML::Node w = motion[k];
        r_.expect_map(w, wc, {"t", "xyz"});
        MotionWaypoint p;
        const YAML::Node t = r_.required(w, "t", wc);
        p.t = r_.number(t, wc + ".t");
        p.xyz = r_.vector3(r_.required(w, "xyz", wc), wc + ".xyz");
        if (!o.motion.empty() && !(p.t > o.motion.back().t)) {
          r_.fail(t, wc,
                  fmt::format("time {} does not increase (previous {}; expected strictly increasing times)",
                              p.t, o.motion.back().t));
        }
        o.motion.push_back(p);
      }
    }
    world.obstacles.push_back(std::move(o));
  }

  void load_collision(const YAML::Node& node, Scene& scene) {
    scene.marks.collision = YamlReader::mark(node);
    CollisionSettings& c = scene.collision;
    auto mode = [&](const YAML::Node& n, const std::string& context) {
      const std::string m = r_.string(n, context);
      if (m == "exact") return CollisionMode::Exact;
      if (m == "octomap") return CollisionMode::Octomap;
      r_.fail(n, context, fmt::format("unknown mode '{}' (expected exact or octomap)", m));
    };
    if (node.IsScalar()) {
      c.mode = mode(node, "collision");
      return;
    }
    r_.expect_map(node, "collision", {"mode", "margin", "self_collision", "ignore"});
    if (const YAML::Node n = YamlReader::optional(node, "mode")) c.mode = mode(n, "collision.mode");
    if (const YAML::Node n = YamlReader::optional(node, "margin"))
      c.margin = r_.non_negative(n, "collision.margin");
    if (const YAML::Node n = YamlReader::optional(node, "self_collision")) {
      c.self_collision = r_.boolean(n, "collision.self_collision");
    }
    if (const YAML::Node n = YamlReader::optional(node, "ignore")) {
      const auto pairs = r_.sequence(n, "collision.ignore");
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        const std::string context = fmt::format("collision.ignore[{}]", i);
        if (!pairs[i].IsSequence() || pairs[i].size() != 2) {
          r_.fail(pairs[i], context, "expected a pair of link names [link_a, link_b]");
        }
        std::string names[2];
        for (int k = 0; k < 2; ++k) {
          names[k] = r_.string(pairs[i][k], context);
          if (scene.model.frame_index(names[k]) < 0) {
            r_.fail(
                pairs[i][k], context,
                fmt::format("no link named '{}' (expected one of: {})", names[k], link_list(scene.model)));
          }
        }
        c.ignore.emplace_back(names[0], names[1]);
      }
    }
  }

  YamlReader r_;
};

}  // namespace

std::string_view to_string(CollisionMode mode) {
  return mode == CollisionMode::Exact ? "exact" : "octomap";
}

std::string_view axis_name(int row) {
  return row >= 0 && row < 6 ? kAxisNames[row] : "?";
}

int SceneWorld::find(const std::string& name) const {
  for (std::size_t i = 0; i < obstacles.size(); ++i) {
    if (obstacles[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

Transform Scene::operational_point(const RobotData& data) const {
  return frame_pose(model, data, robot.tip_frame) * robot.X_TO;
}

Scene load_scene(const std::string& path) {
  const YamlReader reader(path);
  return SceneLoader(path).load(reader.load_file());
}

Scene load_scene_from_string(const std::string& text, const std::string& path) {
  const YamlReader reader(path);
  return SceneLoader(path).load(reader.load_string(text));
}

}  // namespace nullspace
