// Fuzz target: `nullspace run --fault` texts, one per line (at most 8), read for the shipped
// planar 4R scene, then a 0.1 s local run with each controller under the faults that apply to
// it (docs/faults.md): the texts are accepted or refused in one line, and an accepted set runs
// without a non-finite state whatever its values (a delay of a second, a latency of 1000
// periods, an overrun every other period).
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "fuzz_contract.hpp"
#include "nullspace/episode/episode.hpp"
#include "nullspace/episode/faults.hpp"
#include "nullspace/world/scene.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace ep = nullspace::episode;
  static const nullspace::Scene scene =
      nullspace::load_scene((nullspace::fuzz::source_dir() / "world/scenes/planar4r_wall.yaml").string());
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> lines;
  for (std::size_t begin = 0; begin <= text.size() && lines.size() < 8;) {
    const std::size_t end = std::min(text.find('\n', begin), text.size());
    if (end > begin) lines.push_back(text.substr(begin, end - begin));
    begin = end + 1;
  }
  nullspace::fuzz::expect_accepted_or_refused([&] {
    const std::vector<ep::Fault> faults = ep::parse_faults(lines, scene);
    for (const char* controller : {"kinematic", "dynamic"}) {
      ep::RunOverrides o;
      o.strategy = "local";
      o.controller = controller;
      o.time_limit = 0.1;
      for (const ep::Fault& f : faults)
        if (ep::fault_applies(f.kind, controller, true)) o.faults.push_back(f.text);
      const ep::Episode e = ep::run_episode(scene, ep::resolve_settings(scene, o));
      for (const ep::RunSample& s : e.record.samples) {
        if (!s.q.allFinite() || !s.qd.allFinite()) {
          std::fprintf(stderr, "fuzz: a non-finite state at t = %g under the faults given\n", s.t);
          std::abort();
        }
      }
    }
  });
  return 0;
}
