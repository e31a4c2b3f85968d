// The driver of a fuzz target outside libFuzzer (the ordinary and the sanitizer test trees):
//   fuzz_TARGET [--mutants N] [--slow-dir DIR] SEED... [--any INPUT...]
// runs LLVMFuzzerTestOneInput on every file given and every file under every folder given (in
// name order), and with --mutants on N deterministic mutants of each (a byte changed, inserted
// or removed, a truncation, a span duplicated; the same every run). A SEED must be accepted (a
// shipped file, or one made for the corpus); an INPUT after --any may be refused too. The corpus of seeds and
// the reproducers of every finding (tests/fuzz/regressions/TARGET/) run this way in ctest, so a fixed crash
// stays fixed in both trees. A crash aborts the program, which fails the test.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "fuzz_contract.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

namespace {

std::vector<std::uint8_t> read_bytes(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Runs one input; names it on standard error when it took more than a second (a slow input is a
// finding in the making: libFuzzer's campaigns stop at 10 s).
// With --slow-dir, the input is written there (FILE-NAME.mutant-K) before it runs, and removed
// again if it was fast: what is left is a reproducer, even of an input that never returns.
std::filesystem::path slow_dir;

void run(const std::vector<std::uint8_t>& bytes, const std::filesystem::path& file, int mutant) {
  std::filesystem::path kept;
  if (!slow_dir.empty()) {
    kept = slow_dir / (file.filename().string() + ".mutant-" + std::to_string(mutant));
    std::ofstream(kept, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  }
  const auto start = std::chrono::steady_clock::now();
  LLVMFuzzerTestOneInput(bytes.data(), bytes.size());
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (s > 1.0) {
    std::fprintf(stderr, "slow input: %s, mutant %d: %.1f s\n", file.c_str(), mutant, s);
  } else if (!kept.empty()) {
    std::filesystem::remove(kept);
  }
}

std::vector<std::uint8_t> mutant(std::vector<std::uint8_t> b, std::mt19937_64& rng) {
  auto at = [&](std::size_t n) { return n == 0 ? std::size_t{0} : static_cast<std::size_t>(rng() % n); };
  switch (rng() % 5) {
    case 0:  // a byte changed
      if (!b.empty()) b[at(b.size())] = static_cast<std::uint8_t>(rng());
      break;
    case 1:  // a byte inserted
      b.insert(b.begin() + static_cast<std::ptrdiff_t>(at(b.size() + 1)), static_cast<std::uint8_t>(rng()));
      break;
    case 2:  // a byte removed
      if (!b.empty()) b.erase(b.begin() + static_cast<std::ptrdiff_t>(at(b.size())));
      break;
    case 3:  // truncated
      b.resize(at(b.size() + 1));
      break;
    default: {  // a span duplicated in place
      if (b.empty()) break;
      const std::size_t from = at(b.size());
      const std::size_t len = std::min<std::size_t>(1 + at(64), b.size() - from);
      const std::vector<std::uint8_t> span(b.begin() + static_cast<std::ptrdiff_t>(from),
                                           b.begin() + static_cast<std::ptrdiff_t>(from + len));
      b.insert(b.begin() + static_cast<std::ptrdiff_t>(from), span.begin(), span.end());
    }
  }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  int mutants = 0;
  std::vector<std::filesystem::path> files;
  std::size_t seeds = 0;  // the first `seeds` files (in argument order) must be accepted
  bool any = false;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--mutants" && i + 1 < argc) {
      mutants = std::atoi(argv[++i]);
      continue;
    }
    if (arg == "--slow-dir" && i + 1 < argc) {
      slow_dir = argv[++i];
      std::filesystem::create_directories(slow_dir);
      continue;
    }
    if (arg == "--any") {
      any = true;
      continue;
    }
    const std::filesystem::path p(arg);
    const std::size_t before = files.size();
    if (std::filesystem::is_directory(p)) {
      for (const auto& e : std::filesystem::recursive_directory_iterator(p))
        if (e.is_regular_file()) files.push_back(e.path());
    } else if (std::filesystem::is_regular_file(p)) {
      files.push_back(p);
    } else {
      std::fprintf(stderr, "error: %s: no such file or folder (expected inputs for the fuzz target)\n",
                   arg.c_str());
      return 2;
    }
    std::sort(files.begin() + static_cast<std::ptrdiff_t>(before), files.end());
    if (!any) seeds = files.size();
  }
  std::mt19937_64 rng(20261218);
  int refused_seeds = 0;
  for (std::size_t i = 0; i < files.size(); ++i) {
    const std::filesystem::path& f = files[i];
    const std::vector<std::uint8_t> bytes = read_bytes(f);
    run(bytes, f, 0);
    if (i < seeds && !nullspace::fuzz::last_refusal().empty()) {
      std::fprintf(stderr, "seed refused: %s: %s\n", f.c_str(), nullspace::fuzz::last_refusal().c_str());
      ++refused_seeds;
    }
    for (int k = 1; k <= mutants; ++k) run(mutant(bytes, rng), f, k);
  }
  std::printf(
      "%zu inputs (%zu seeds, all accepted), %d mutants each: all accepted or refused with one line\n",
      files.size(), seeds, mutants);
  return refused_seeds == 0 ? 0 : 1;
}
