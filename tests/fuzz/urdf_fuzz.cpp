// Fuzz target: a robot description (URDF) as every command loads it, with its meshes resolved
// against robots/real/ (where the shipped real-robot URDFs and their meshes are).
#include <string>

#include "fuzz_contract.hpp"
#include "nullspace/models/robot_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string xml(reinterpret_cast<const char*>(data), size);
  const std::string source = (nullspace::fuzz::source_dir() / "robots/real/fuzz-input.urdf").string();
  nullspace::ModelOptions options;
  options.missing_meshes_as_skeleton = (size % 2) == 1;  // both ways of treating a missing mesh
  nullspace::fuzz::expect_accepted_or_refused(
      [&] { nullspace::RobotModel::from_urdf_string(xml, source, options); });
  return 0;
}
