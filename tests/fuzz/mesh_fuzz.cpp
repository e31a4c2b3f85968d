// Fuzz target: a collision mesh file, through what a URDF's <mesh> makes of it — Assimp's reader,
// the convex hull, the decomposition of a concave mesh and the sphere cover. The first byte picks
// the format ('S' STL, 'O' OBJ, 'D' COLLADA; any other byte by its value), the rest is the file.
#include <fmt/format.h>

#include <string>

#include "fuzz_contract.hpp"
#include "nullspace/models/robot_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const char* ext = data[0] == 'S'     ? "stl"
                    : data[0] == 'O'   ? "obj"
                    : data[0] == 'D'   ? "dae"
                    : data[0] % 3 == 0 ? "stl"
                    : data[0] % 3 == 1 ? "obj"
                                       : "dae";
  const std::string mesh = nullspace::fuzz::write_scratch(fmt::format("mesh.{}", ext), data + 1, size - 1);
  const std::string urdf = fmt::format(R"(<robot name="fuzz">
  <link name="base"/>
  <link name="body">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="{}"/></geometry></collision>
  </link>
  <joint name="j" type="revolute"><parent link="base"/><child link="body"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
</robot>)",
                                       mesh);
  nullspace::fuzz::expect_accepted_or_refused([&] {
    nullspace::RobotModel::from_urdf_string(urdf, (nullspace::fuzz::scratch_dir() / "robot.urdf").string());
  });
  return 0;
}
