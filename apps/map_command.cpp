// nullspace map SCENE -o MAP.bt [--collision exact|octomap]
#include <fcntl.h>
#include <fmt/format.h>
#include <octomap/OcTree.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>

#include "apps/cli_util.hpp"
#include "apps/commands.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/scene_states.hpp"

namespace nullspace::apps {
namespace {

// Standard error sent to /dev/null for the scope: liboctomap's binary writer prints its progress
// there with fprintf (OCTOMAP_DEBUG, compiled into the library), whichever overload is called.
class QuietStderr {
 public:
  QuietStderr() {
    std::fflush(stderr);
    saved_ = ::dup(STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY);
    if (saved_ >= 0 && null >= 0) ::dup2(null, STDERR_FILENO);
    if (null >= 0) ::close(null);
  }
  ~QuietStderr() {
    std::fflush(stderr);
    if (saved_ >= 0) {
      ::dup2(saved_, STDERR_FILENO);
      ::close(saved_);
    }
  }
  QuietStderr(const QuietStderr&) = delete;
  QuietStderr& operator=(const QuietStderr&) = delete;

 private:
  int saved_ = -1;
};

struct MapOptions {
  std::string scene;
  std::string output;
  std::string collision;
};

int run_map(const MapOptions& opt) {
  const bool full = opt.output.size() >= 3 && opt.output.compare(opt.output.size() - 3, 3, ".ot") == 0;
  const bool binary = opt.output.size() >= 3 && opt.output.compare(opt.output.size() - 3, 3, ".bt") == 0;
  if (!full && !binary) {
    throw InputError(fmt::format("-o {}: unknown map file extension (expected .bt or .ot)", opt.output));
  }
  const Scene scene = load_scene(opt.scene);
  check_output_file(opt.output, "-o");
  CollisionSpace::Options space_options;
  space_options.mode = opt.collision.empty()        ? scene.collision.mode
                       : opt.collision == "octomap" ? CollisionMode::Octomap
                                                    : CollisionMode::Exact;
  space_options.build_map = true;
  const CollisionSpace space = CollisionSpace::build(scene, space_options);
  CollisionChecker checker = CollisionChecker::for_scene(scene, space);
  check_scene_states(scene, checker);  // an invalid scene writes nothing

  const std::unique_ptr<octomap::OcTree> tree = space.make_octree();
  const std::string tmp = opt.output + ".partial";
  bool written = false;
  {
    std::ofstream out(tmp, std::ios::binary);
    const QuietStderr quiet;  // OctoMap's own progress message, " done."
    written = out && (full ? tree->write(out) : tree->writeBinary(out)) && (out.flush(), out.good());
  }
  std::error_code ec;
  if (!written || (std::filesystem::rename(tmp, opt.output, ec), ec)) {
    std::filesystem::remove(tmp, ec);
    throw InputError(fmt::format("-o {}: cannot write the file (expected a writable path)", opt.output));
  }
  std::cout << fmt::format(
      "wrote {}: {} occupied voxels of {} m from {} known obstacles, bounds [{}, {}, {}] to [{}, {}, {}] m\n",
      opt.output, space.map()->count(), scene.world.resolution, space.known_count(),
      scene.world.bounds_min.x(), scene.world.bounds_min.y(), scene.world.bounds_min.z(),
      scene.world.bounds_max.x(), scene.world.bounds_max.y(), scene.world.bounds_max.z());
  for (const auto& w : scene.model.warnings()) std::cerr << "warning: " << w << "\n";
  for (const auto& w : space.warnings()) std::cerr << "warning: " << w << "\n";
  return kExitOk;
}

}  // namespace

Command add_map_command(CLI::App& app) {
  auto opt = std::make_shared<MapOptions>();
  CLI::App* cmd = app.add_subcommand("map", "Write the OctoMap of a scene's known obstacles (.bt or .ot)");
  cmd->add_option("scene", opt->scene, "scene file (YAML, see docs/scenes.md)")->required();
  cmd->add_option("-o,--output", opt->output, "map file to write: .bt (binary) or .ot (full)")->required();
  cmd->add_option("--collision", opt->collision,
                  "collision mode for validating the start and goal: exact or octomap (default: the scene's)")
      ->check(CLI::IsMember({"exact", "octomap"}));
  return [opt] { return run_map(*opt); };
}

}  // namespace nullspace::apps
