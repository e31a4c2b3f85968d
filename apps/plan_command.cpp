// nullspace plan SCENE [-o PATH.json] [--planner NAME] [--time S] [--seed N] [--collision exact|octomap]
// (the objective comes from the scene's plan: section)
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "apps/cli_util.hpp"
#include "apps/commands.hpp"
#include "apps/scene_validation.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/planning/collision_space_checker.hpp"
#include "nullspace/planning/ik.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/scene_states.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace::apps {
namespace {

struct PlanCommandOptions {
  std::string scene;
  std::string output;
  std::string planner = "rrtconnect";
  double time = 2.0;
  std::uint32_t seed = 1;
  std::string objective = "length";
  std::string collision;
  bool planner_given = false, time_given = false, seed_given = false;  // on the command line
};

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json a = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v[i]);
  return a;
}

void write_path(const std::string& file, const Scene& scene, const PlanResult& r,
                const PlanCommandOptions& opt) {
  nlohmann::json j;
  j["scene"] = scene.name;
  j["joint_names"] = r.trajectory.joint_names;
  nlohmann::json points = nlohmann::json::array();
  for (const auto& p : r.trajectory.points)
    points.push_back({{"t", p.t}, {"q", vector_json(p.q)}, {"qd", vector_json(p.qd)}});
  j["points"] = points;
  j["planner"] = r.planner;
  j["plan_time_s"] = r.total_time_s;  // the whole pipeline; its parts follow
  j["solve_time_s"] = r.plan_time_s;
  j["simplify_time_s"] = r.simplify_time_s;
  j["parameterize_time_s"] = r.parameterize_time_s;
  j["seed"] = opt.seed;
  j["min_clearance_m"] = r.min_clearance;
  j["min_checked_clearance_m"] = r.min_checked_clearance;
  j["path_length_rad"] = r.path_length;
  j["duration_s"] = r.trajectory.duration();
  nlohmann::json waypoints = nlohmann::json::array();
  for (const auto& q : r.path) waypoints.push_back(vector_json(q));
  j["waypoints"] = waypoints;
  write_file_atomically(file, "-o", episode::json_text(j, 1) + "\n");
}

int run_plan(const PlanCommandOptions& given) {
  const Scene scene = load_scene(given.scene);
  // The scene's plan: section, then the command-line flags over it.
  const episode::PlanSection section = episode::plan_section_from_scene(scene);
  PlanCommandOptions opt = given;
  if (!opt.planner_given && section.planner) opt.planner = *section.planner;
  if (!opt.time_given && section.time) opt.time = *section.time;
  if (!opt.seed_given && section.seed) opt.seed = *section.seed;
  if (section.objective) opt.objective = *section.objective;
  if (!opt.output.empty()) check_output_file(opt.output, "-o");
  // The validation `check` and `run` apply too (the sections, the start and a joint goal free of
  // collision, a pose goal within reach with a valid IK solution): InputError at the node.
  const std::optional<CollisionMode> mode =
      opt.collision.empty()
          ? std::nullopt
          : std::optional(opt.collision == "octomap" ? CollisionMode::Octomap : CollisionMode::Exact);
  SceneValidation validation(scene, mode, opt.seed);
  const CollisionSpace& space = validation.space();
  CollisionSpaceChecker& checker = validation.checker();

  PlannerOptions po;
  po.planner = opt.planner;
  po.time = opt.time;
  po.seed = opt.seed;
  po.objective = opt.objective == "clearance" ? PlanObjective::Clearance : PlanObjective::Length;
  Planner planner(scene.model, checker, po);

  const std::vector<Eigen::VectorXd>& goals = validation.goals();

  const PlanResult r = planner.plan(scene.robot.start, goals);
  switch (r.status) {
    case PlanStatus::InvalidStart:
      throw InputError(fmt::format("{}: robot.start: {}", scene.path, r.message));
    case PlanStatus::InvalidGoal:
      throw InputError(fmt::format("{}: goal: {}", scene.path, r.message));
    case PlanStatus::NotFound:
      std::cout << fmt::format("plan {}: {}: {} (solve {:.1f} ms)\n", scene.name, r.planner, r.message,
                               1e3 * r.plan_time_s);
      return kExitNotAchieved;
    case PlanStatus::Solved:
      break;
  }
  std::cout << fmt::format(
      "plan {}: found by {} in {:.1f} ms (solve {:.1f} ms, simplify {:.1f} ms, timing {:.1f} ms)\n",
      scene.name, r.planner, 1e3 * r.total_time_s, 1e3 * r.plan_time_s, 1e3 * r.simplify_time_s,
      1e3 * r.parameterize_time_s);
  std::cout << fmt::format("  path: {} waypoints, length {:.3f} rad, duration {:.2f} s ({} points)\n",
                           r.path.size(), r.path_length, r.trajectory.duration(), r.trajectory.points.size());
  std::cout << fmt::format(
      "  clearance: at least {:.1f} mm along the whole path (smallest checked {:.1f} mm)\n",
      1e3 * r.min_clearance, 1e3 * r.min_checked_clearance);
  if (goals.size() > 1)
    std::cout << fmt::format("  goal: inverse-kinematics solution {} of {}\n", r.goal + 1, goals.size());
  if (!opt.output.empty()) {
    write_path(opt.output, scene, r, opt);
    std::cout << fmt::format("  wrote {} (seed {})\n", opt.output, opt.seed);
  }
  for (const auto& w : scene.model.warnings()) std::cerr << "warning: " << w << "\n";
  for (const auto& w : space.warnings()) std::cerr << "warning: " << w << "\n";
  return kExitOk;
}

}  // namespace

Command add_plan_command(CLI::App& app) {
  auto opt = std::make_shared<PlanCommandOptions>();
  CLI::App* cmd =
      app.add_subcommand("plan", "Plan a collision-free joint path with OMPL and time it; write PATH.json");
  cmd->add_option("scene", opt->scene, "scene file (YAML, see docs/scenes.md)")->required();
  cmd->add_option("-o,--output", opt->output, "PATH.json to write (joint_names, points with t, q, qd, ...)");
  CLI::Option* planner =
      cmd->add_option("--planner", opt->planner, "OMPL planner (default rrtconnect, or plan.planner)")
          ->check(CLI::IsMember(planner_names()));
  CLI::Option* time =
      cmd->add_option("--time", opt->time, "planning budget of the solve, s (default 2, or plan.time)")
          ->check(positive_number("seconds"));
  CLI::Option* seed = cmd->add_option("--seed", opt->seed,
                                      "random seed (default 1, or plan.seed); OMPL's process-wide seed is "
                                      "taken once, see docs/planning.md")
                          ->check(seed_number());
  cmd->add_option(
         "--collision", opt->collision,
         "exact: known primitives by exact distance (default); octomap: every known obstacle through the "
         "OctoMap's distance field (default: the scene's collision: setting)")
      ->check(CLI::IsMember({"exact", "octomap"}));
  return [opt, planner, time, seed] {
    opt->planner_given = planner->count() > 0;
    opt->time_given = time->count() > 0;
    opt->seed_given = seed->count() > 0;
    return run_plan(*opt);
  };
}

}  // namespace nullspace::apps
