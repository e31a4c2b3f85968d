// Fuzz target: the whole of `nullspace check` on a scene — the loader, the sections, then the
// collision space at the scene's resolution, the start's and the goal's validity and, for a pose
// goal, inverse kinematics. Slower per input than the `scene` target; it reaches the grids.
#include <string>

#include "apps/scene_validation.hpp"
#include "fuzz_contract.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/world/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string path = (nullspace::fuzz::source_dir() / "world/scenes/fuzz-input.yaml").string();
  nullspace::fuzz::expect_accepted_or_refused([&] {
    const nullspace::Scene scene = nullspace::load_scene_from_string(text, path);
    const std::uint32_t seed = nullspace::episode::plan_section_from_scene(scene).seed.value_or(1);
    const nullspace::apps::SceneValidation validation(scene, std::nullopt, seed);
  });
  return 0;
}
