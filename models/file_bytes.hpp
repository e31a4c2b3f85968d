// A whole file as bytes, for the readers that parse (and check) text they hold.
#pragma once

#include <fstream>
#include <optional>
#include <sstream>
#include <string>

namespace nullspace {

/// The file's bytes; nullopt when it cannot be opened.
inline std::optional<std::string> read_file_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return std::move(text).str();
}

}  // namespace nullspace
