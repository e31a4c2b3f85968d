// What every fuzz target asserts about an input a user hands us (docs/reliability.md): it is
// accepted, or refused with an InputError whose message is one non-empty line (the command line
// prints it as "error: MESSAGE" and exits 2). Any other exception, a signal, a sanitizer report,
// a hang or an allocation beyond libFuzzer's limits is a finding.
#pragma once

#include <unistd.h>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <string_view>

#include "nullspace/models/error.hpp"

namespace nullspace::fuzz {

/// The project's source folder (shipped robots, scenes and clouds that seed inputs refer to).
inline std::filesystem::path source_dir() {
  return NULLSPACE_SOURCE_DIR;
}

/// The message the last input was refused with, empty if it was accepted (the replay driver
/// checks that the seeds are accepted: a harness that refuses everything tests nothing).
inline std::string& last_refusal() {
  static std::string message;
  return message;
}

/// Runs `load`; returns normally if it returned or refused the input as the contract says, and
/// aborts with the offending message otherwise.
template <class Load>
void expect_accepted_or_refused(Load&& load) {
  last_refusal().clear();
  try {
    load();
  } catch (const InputError& e) {
    last_refusal() = e.what();
    const std::string_view message = e.what();
    if (message.empty() || message.find('\n') != std::string_view::npos ||
        message.find('\r') != std::string_view::npos) {
      std::fprintf(stderr, "fuzz: refused with a message that is not one line: '%s'\n", e.what());
      std::abort();
    }
  }
}

/// A private folder for inputs that must be files (meshes, octrees), removed at exit.
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    std::filesystem::path d = std::filesystem::temp_directory_path() /
                              ("nullspace-fuzz-" + std::to_string(static_cast<long>(::getpid())));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(scratch_dir(), ec);
    });
    return d;
  }();
  return dir;
}

/// Writes the bytes to scratch_dir()/name and returns the path.
inline std::string write_scratch(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path p = scratch_dir() / name;
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (f == nullptr) {
    std::fprintf(stderr, "fuzz: cannot write %s\n", p.c_str());
    std::abort();
  }
  if (size > 0) std::fwrite(data, 1, size, f);
  std::fclose(f);
  return p.string();
}

}  // namespace nullspace::fuzz
