// Fuzz target: the files behind a scene's voxel-source obstacles (docs/scenes.md): an OctoMap
// tree (.bt binary, .ot full) or an ASCII point file. The first byte picks the reader ('B' .bt,
// 'T' .ot, 'P' points; any other byte by its value), the rest is the file.
#include <fmt/format.h>

#include <string>

#include "fuzz_contract.hpp"
#include "nullspace/world/voxel_files.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const int kind = data[0] == 'B' ? 0 : data[0] == 'T' ? 1 : data[0] == 'P' ? 2 : data[0] % 3;
  const char* ext = kind == 0 ? "bt" : kind == 1 ? "ot" : "xyz";
  const std::string file = nullspace::fuzz::write_scratch(fmt::format("voxels.{}", ext), data + 1, size - 1);
  nullspace::fuzz::expect_accepted_or_refused([&] {
    if (kind == 2) {
      nullspace::read_point_file(file);
    } else {
      nullspace::read_octomap_file(file);
    }
  });
  return 0;
}
