// Fuzz target: a study spec (docs/study.md) as `nullspace study` reads it, then the list of its
// problems and methods. Read as if it were a file in world/studies/ (the shipped specs' robots).
#include <string>

#include "fuzz_contract.hpp"
#include "nullspace/episode/study.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const std::string path = (nullspace::fuzz::source_dir() / "world/studies/fuzz-input.yaml").string();
  nullspace::fuzz::expect_accepted_or_refused([&] {
    const nullspace::episode::StudySpec spec = nullspace::episode::load_study_spec_from_string(text, path);
    nullspace::episode::study_problems(spec);
    nullspace::episode::study_methods(spec);
  });
  return 0;
}
