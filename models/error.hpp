// Input errors: one line that names the source (file, and line:column where known),
// says what is wrong and what was expected. Apps print "error: " + what() and exit 2.
#pragma once

#include <cstddef>
#include <stdexcept>
#include <string>

namespace nullspace {

class InputError : public std::runtime_error {
 public:
  /// The message as one line whatever it quotes from the input: control characters (a newline
  /// inside a quoted attribute, say) become escapes (\n, \t, \x01), and a message longer than
  /// kMaxLength keeps its beginning and its end (where "expected ..." is) around an ellipsis.
  explicit InputError(const std::string& what) : std::runtime_error(one_line(what)) {}
  explicit InputError(const char* what) : InputError(std::string(what)) {}

  static constexpr std::size_t kMaxLength = 1000;
  static std::string one_line(const std::string& what) {
    static constexpr char kHex[] = "0123456789abcdef";
    std::string out;
    out.reserve(what.size());
    for (const char c : what) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '\n') {
        out += "\\n";
      } else if (c == '\r') {
        out += "\\r";
      } else if (c == '\t') {
        out += "\\t";
      } else if (u < 0x20 || u == 0x7f) {
        out += "\\x";
        out += kHex[u >> 4];
        out += kHex[u & 15];
      } else {
        out += c;
      }
    }
    if (out.size() > kMaxLength) {
      // Cut between UTF-8 characters: never before a continuation byte (10xxxxxx).
      auto continuation = [&](std::size_t i) { return (static_cast<unsigned char>(out[i]) & 0xc0) == 0x80; };
      std::size_t head = kMaxLength - kMaxLength / 3 - 5, tail = out.size() - kMaxLength / 3;
      while (head > 0 && continuation(head)) --head;
      while (tail < out.size() && continuation(tail)) ++tail;
      out = out.substr(0, head) + " ... " + out.substr(tail);
    }
    return out;
  }
};

/// A URDF that cannot be loaded.
class ModelError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace nullspace
