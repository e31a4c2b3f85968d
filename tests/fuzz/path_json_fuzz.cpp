// Fuzz target: a PATH.json handed to `nullspace run --path`, read for the shipped planar 4R scene
// (its robot and start), as the run command reads it.
#include <string>

#include "apps/path_json.hpp"
#include "fuzz_contract.hpp"
#include "nullspace/world/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const nullspace::Scene scene =
      nullspace::load_scene((nullspace::fuzz::source_dir() / "world/scenes/planar4r_wall.yaml").string());
  const std::string text(reinterpret_cast<const char*>(data), size);
  nullspace::fuzz::expect_accepted_or_refused(
      [&] { nullspace::apps::parse_path_json(text, "PATH.json", scene.model, scene.robot.start); });
  return 0;
}
