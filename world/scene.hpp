// A scene file (docs/scenes.md, the format's reference): the robot with its start,
// the goal, and the world of obstacles. Loading validates everything that can be checked
// without a collision space; every failure is an InputError with one line
// "FILE:LINE:COL: what is wrong (expected ...)".
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/models/spatial.hpp"
#include "nullspace/world/obstacle.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace {

struct SceneRobot {
  std::string urdf;  // path resolved against the scene file
  Transform X_WR;    // `base`: pose of the URDF root link in the world
  std::string tip;   // link of the operational point
  int tip_frame = -1;
  Transform X_TO;         // `tool`: operational point in the tip link frame
  Eigen::VectorXd start;  // dim dof, within the joint limits
  ModelOptions options;   // how the URDF was loaded (packages, meshes), for tools that read it again
};

enum class GoalKind { Joints, Pose };

struct SceneGoal {
  GoalKind kind = GoalKind::Pose;
  Eigen::VectorXd joints;  // kind == Joints: dim dof, within the joint limits
  /// Operational-point pose in the world: as given (Pose), or at `joints` (Joints).
  Transform X_WG;
  /// Controlled components as row indices of a 6-row Jacobian [x, y, z, rx, ry, rz]
  /// (linear rows first), ascending. Default all six.
  std::vector<int> axes{0, 1, 2, 3, 4, 5};
  double position_tolerance = 0.005;    // m
  double orientation_tolerance = 0.02;  // rad
};

struct SceneWorld {
  Eigen::Vector3d bounds_min = Eigen::Vector3d::Zero();
  Eigen::Vector3d bounds_max = Eigen::Vector3d::Zero();
  double resolution = 0.02;  // voxel edge, m
  std::vector<Obstacle> obstacles;

  /// Index of the obstacle with that name, or −1.
  int find(const std::string& name) const;
};

/// How robot–world collisions are decided (the optional `collision:` section).
enum class CollisionMode {
  Exact,    // known primitives by exact signed distance, voxel sources by the distance field
  Octomap,  // every known obstacle through the OctoMap's distance field (MoveIt with an octomap)
};

std::string_view to_string(CollisionMode mode);

struct CollisionSettings {
  CollisionMode mode = CollisionMode::Exact;
  /// A state is valid when every robot–world and checked self distance is >= margin, m.
  double margin = 0.0;
  bool self_collision = true;
  /// Link pairs never checked against each other (in addition to the automatic ones).
  std::vector<std::pair<std::string, std::string>> ignore;
};

/// Positions in the scene file, for messages about a loaded scene.
struct SceneMarks {
  SourceMark root, robot, start, goal, goal_joints, goal_pose, world, bounds, resolution, collision;
};

struct Scene {
  std::string name;         // `name`, default the file name without extension
  std::string description;  // `description`: what the scene shows (reports), default empty
  std::string path;         // the scene file as given
  SceneRobot robot;
  RobotModel model;  // loaded from robot.urdf with the root at robot.X_WR
  SceneGoal goal;
  SceneWorld world;
  CollisionSettings collision;
  /// Optional top-level sections other modules parse (see kSceneSections in scene.cpp).
  std::map<std::string, YAML::Node> sections;
  SceneMarks marks;

  /// Operational point pose X_WB·X_BT·X_TO. Requires forward_kinematics on data.
  Transform operational_point(const RobotData& data) const;
};

/// Loads and validates a scene file. Paths inside are resolved against the file's folder.
Scene load_scene(const std::string& path);
/// The same from text; `path` names the file in messages and anchors relative paths.
Scene load_scene_from_string(const std::string& text, const std::string& path);

/// "x", "y", "z", "rx", "ry", "rz" for rows 0..5.
std::string_view axis_name(int row);

}  // namespace nullspace
