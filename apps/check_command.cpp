// nullspace check SCENE [--collision exact|octomap]
#include <fmt/format.h>

#include <iostream>
#include <memory>
#include <optional>

#include "apps/commands.hpp"
#include "apps/scene_validation.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/scene_states.hpp"

namespace nullspace::apps {
namespace {

struct CheckOptions {
  std::string scene;
  std::string collision;  // empty: the scene's setting
};

std::string vec(const Eigen::Vector3d& v) {
  return fmt::format("[{:.4g}, {:.4g}, {:.4g}]", v.x(), v.y(), v.z());
}

int run_check(const CheckOptions& opt) {
  const Scene scene = load_scene(opt.scene);
  // The validation `plan` and `run` apply too: the sections, the states, a pose goal's reach and IK.
  const std::optional<CollisionMode> mode =
      opt.collision.empty()
          ? std::nullopt
          : std::optional(opt.collision == "octomap" ? CollisionMode::Octomap : CollisionMode::Exact);
  SceneValidation validation(scene, mode, episode::plan_section_from_scene(scene).seed.value_or(1));
  const CollisionSpace& space = validation.space();
  CollisionChecker& checker = validation.collision();
  const SceneStates& states = validation.states();

  const RobotModel& model = scene.model;
  int known = 0, unknown = 0, moving = 0, primitive = 0;
  for (const Obstacle& o : scene.world.obstacles) {
    (o.known ? known : unknown) += 1;
    moving += o.moving() ? 1 : 0;
    primitive += o.known && o.primitive() ? 1 : 0;
  }
  std::cout << fmt::format("scene {} ({}): valid\n", scene.name, scene.path);
  std::cout << fmt::format(
      "  robot {} ({}): {} DOF, tip {}, {} collision shapes, {} self-collision pairs checked\n", model.name(),
      scene.robot.urdf, model.dof(), scene.robot.tip, model.collision_shapes().size(),
      checker.self_pairs().size());
  std::cout << fmt::format("  world: bounds {} to {} m, resolution {} m\n", vec(scene.world.bounds_min),
                           vec(scene.world.bounds_max), scene.world.resolution);
  std::cout << fmt::format("  obstacles: {} ({} known, {} unknown, {} moving)\n",
                           scene.world.obstacles.size(), known, unknown, moving);
  if (space.mode() == CollisionMode::Exact) {
    std::cout << fmt::format("  collision: exact ({} known primitives exact, {} voxel obstacles", primitive,
                             known - primitive);
  } else {
    std::cout << fmt::format("  collision: octomap (all {} known obstacles as voxels", known);
  }
  if (space.field()) {
    std::cout << fmt::format("; distance field of {} voxels, quantization bound {:.1f} mm",
                             space.field()->occupied_count(), 1000.0 * space.field()->quantization_bound());
  }
  std::cout << fmt::format("), margin {} m\n", checker.margin());
  std::cout << fmt::format("  start: valid, {}\n", checker.describe(states.start));
  if (states.goal) {
    std::cout << fmt::format("  goal (joints): valid, {}\n", checker.describe(*states.goal));
  } else {
    const Eigen::Vector3d rpy = rpy_from_rotation(scene.goal.X_WG.R);
    std::string axes;
    for (int a : scene.goal.axes) axes += (axes.empty() ? "" : ",") + std::string(axis_name(a));
    std::cout << fmt::format(
        "  goal (pose): xyz {} rpy {}, axes {}: reachable ({} collision-free inverse-kinematics "
        "solution{}; the arm reaches {:.3f} m from its {})\n",
        vec(scene.goal.X_WG.p), vec(rpy), axes, validation.goals().size(),
        validation.goals().size() == 1 ? "" : "s", validation.reach()->reach, validation.reach()->base_name);
  }

  // Warnings last, and only for a valid scene (an invalid one gets its single error line).
  for (const auto& w : model.warnings()) std::cerr << "warning: " << w << "\n";
  for (const auto& w : space.warnings()) std::cerr << "warning: " << w << "\n";
  bool any_unknown = false;
  for (const Obstacle& o : scene.world.obstacles) any_unknown = any_unknown || !o.known;
  if (any_unknown) {
    // The start against the obstacles the planner does not know of: the simulation would begin in contact.
    SceneWorld hidden = scene.world;
    for (Obstacle& o : hidden.obstacles) o.known = !o.known;
    CollisionSpace::Options hidden_options;
    const CollisionSpace hidden_space(hidden, hidden_options);
    CollisionCheckerOptions copt = CollisionCheckerOptions::from(scene.collision);
    copt.self_collision = false;
    CollisionChecker hidden_checker(model, hidden_space, copt);
    const StateCheck c = hidden_checker.check(scene.robot.start);
    if (c.world_clearance < 0.0) {
      std::cerr << fmt::format("warning: the start touches an unknown obstacle: {}\n",
                               hidden_checker.describe(c));
    }
  }
  return kExitOk;
}

}  // namespace

Command add_check_command(CLI::App& app) {
  auto opt = std::make_shared<CheckOptions>();
  CLI::App* cmd =
      app.add_subcommand("check", "Validate a scene file; report the start's and the goal's clearance");
  cmd->add_option("scene", opt->scene, "scene file (YAML, see docs/scenes.md)")->required();
  cmd->add_option(
         "--collision", opt->collision,
         "exact: known primitives by exact distance (default); octomap: every known obstacle through the "
         "OctoMap's distance field (default: the scene's collision: setting)")
      ->check(CLI::IsMember({"exact", "octomap"}));
  return [opt] { return run_check(*opt); };
}

}  // namespace nullspace::apps
