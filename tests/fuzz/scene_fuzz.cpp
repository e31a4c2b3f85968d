// Fuzz target: a scene file (docs/scenes.md), as `nullspace check/plan/run` read it before any
// work: the loader (YAML, robot, obstacles, goal) and the optional sections (control:, plan:,
// sensing:), then a pose goal's reach. The input is read as if it were a file in world/scenes/,
// so that the shipped scenes used as seeds find their robots and point clouds.
#include <string>

#include "apps/scene_validation.hpp"
#include "fuzz_contract.hpp"
#include "nullspace/world/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string path = (nullspace::fuzz::source_dir() / "world/scenes/fuzz-input.yaml").string();
  nullspace::fuzz::expect_accepted_or_refused([&] {
    const nullspace::Scene scene = nullspace::load_scene_from_string(text, path);
    nullspace::apps::validate_scene_sections(scene);
    nullspace::apps::check_goal_within_reach(scene);
  });
  return 0;
}
