// nullspace run SCENE [--strategy global|local|hybrid|replan] [--path PATH.json] [--controller ...]
//                     [--avoidance ...] [--seed N] [-o DIR]
// Parses, checks the scene and the output folder before any work, runs the episode
// (episode/episode.hpp) and writes its files.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "apps/cli_util.hpp"
#include "apps/commands.hpp"
#include "apps/path_json.hpp"
#include "apps/replay.hpp"
#include "apps/run_outputs.hpp"
#include "apps/scene_validation.hpp"
#include "nullspace/episode/episode.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/planning/planner.hpp"

namespace nullspace::apps {
namespace {

struct RunArgs {
  std::string scene;
  std::string path;
  std::string out;
  bool no_replay = false;
  std::string replay_meshes = "auto";
  episode::RunOverrides overrides;
};

int run(const RunArgs& args) {
  const Scene scene = load_scene(args.scene);
  const episode::RunSettings s = episode::resolve_settings(scene, args.overrides);
  const std::string out = args.out.empty() ? fmt::format("out/run-{}-{}", scene.name, s.strategy) : args.out;
  // Before any work: the scene as `check` and `plan` validate it (every strategy: a pose goal
  // beyond reach is refused here, not after simulating), the path to track, the output folder.
  const SceneValidation validation(scene, std::nullopt, s.seed);
  if (!args.path.empty() && s.strategy == "local") {
    throw InputError(
        "--path: the local strategy tracks no plan (expected --strategy global, hybrid or replan)");
  }
  const JointTrajectory given_path =
      args.path.empty() ? JointTrajectory{} : read_path_json(args.path, scene.model, scene.robot.start);
  const OutputFolder output_folder(out, "-o");

  const episode::Episode e = episode::run_episode(scene, s, args.path.empty() ? nullptr : &given_path);
  if (e.status == episode::EpisodeStatus::NoPlan) {
    std::cerr << fmt::format("run: no plan found ({}); nothing executed\n", e.message);
    return kExitNotAchieved;
  }
  std::filesystem::create_directories(out);
  write_run_outputs(out, scene, e, {!args.no_replay, replay_meshes(args.replay_meshes)});
  std::cout << episode::run_summary(e.metrics) << "\n";
  std::cout << fmt::format("run: outputs in {}/ (metrics.json, timeseries.csv, *.svg{})\n", out,
                           args.no_replay ? "" : ", replay.html");
  return e.success() ? kExitOk : kExitNotAchieved;
}

}  // namespace

Command add_run_command(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd =
      app.add_subcommand("run",
                         "Simulate a scene under a strategy and controller; write metrics, a time "
                         "series and plots");
  cmd->add_option("scene", a->scene, "scene file (YAML, see docs/scenes.md)")->required();
  cmd->add_option("--strategy", a->overrides.strategy,
                  "global | local | hybrid | replan (default hybrid, or control.strategy)");
  cmd->add_option("--path", a->path,
                  "PATH.json from `nullspace plan` to track instead of planning (global, hybrid, replan)");
  cmd->add_option("--controller", a->overrides.controller, "kinematic | dynamic (default kinematic)");
  cmd->add_option(
      "--avoidance", a->overrides.avoidance,
      "kinematic: exact | redefined | approximate | none (default exact); dynamic: virtual-force | "
      "impedance | none (default virtual-force)");
  cmd->add_option("--priority", a->overrides.priority,
                  "avoidance priority against tracking: lower | higher | blended");
  cmd->add_option("--planner", a->overrides.planner,
                  "OMPL planner for global, hybrid and replan (default rrtconnect)")
      ->check(CLI::IsMember(planner_names()));
  cmd->add_option("--plan-time", a->overrides.plan_time, "planning budget, s (default 2)")
      ->check(positive_number("seconds"));
  cmd->add_option("--time-limit", a->overrides.time_limit,
                  "simulated time limit, s (default: reference duration + 10 s)")
      ->check(positive_number("seconds"));
  cmd->add_option("--model-error", a->overrides.model_error,
                  "dynamic: the controller's model has masses and inertias times this factor (default 1)")
      ->check(positive_number("a factor of the inertias"));
  cmd->add_option("--fault", a->overrides.faults,
                  "a fault in the loop, KIND[:KEY=VALUE,...] (repeatable; docs/faults.md), e.g. "
                  "sensor-dropout:at=1,for=0.2")
      ->expected(1)
      ->take_all();
  cmd->add_option("--seed", a->overrides.seed, "seed of the planner (default 1)")->check(seed_number());
  cmd->add_option("-o,--output", a->out, "output folder (default out/run-SCENE-STRATEGY)");
  cmd->add_flag("--no-replay", a->no_replay, "write no replay.html");
  cmd->add_option(
         "--replay-meshes", a->replay_meshes,
         "the robot's visual meshes: embed | files (beside the page; `nullspace view` serves it) | auto "
         "(embedded up to 16 MiB; default)")
      ->check(CLI::IsMember({"auto", "embed", "files"}));
  return [a] { return run(*a); };
}

}  // namespace nullspace::apps
