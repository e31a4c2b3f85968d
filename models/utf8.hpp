// Well-formed UTF-8, checked before an XML parser sees a text: TinyXML (ours, and urdfdom's) reads a
// multi-byte character whole from its first byte, so one cut short by the end of the text makes it
// read past its buffer.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace nullspace {

// The offset of the first byte that does not begin or continue a well-formed UTF-8 character
// (RFC 3629: no overlong forms, no surrogates, nothing above U+10FFFF), npos if there is none.
inline std::size_t invalid_utf8(std::string_view text) {
  const auto* b = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned c = b[i];
    int len = 0;
    unsigned lo = 0x80, hi = 0xBF;  // the allowed range of the second byte
    if (c < 0x80) {
      ++i;
      continue;
    } else if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;
      if (c == 0xED) hi = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;
      if (c == 0xF4) hi = 0x8F;
    } else {
      return i;
    }
    if (i + len > n || b[i + 1] < lo || b[i + 1] > hi) return i;
    for (int k = 2; k < len; ++k) {
      if (b[i + k] < 0x80 || b[i + k] > 0xBF) return i;
    }
    i += len;
  }
  return std::string_view::npos;
}

/// "" for well-formed UTF-8, else "byte N is not UTF-8 text (0xHH; expected EXPECTED in UTF-8)".
inline std::string not_utf8_message(std::string_view text, std::string_view expected) {
  const std::size_t bad = invalid_utf8(text);
  if (bad == std::string_view::npos) return {};
  static constexpr char kHex[] = "0123456789abcdef";
  const auto u = static_cast<unsigned char>(text[bad]);
  return "byte " + std::to_string(bad) + " is not UTF-8 text (0x" + kHex[u >> 4] + kHex[u & 15] +
         "; expected " + std::string(expected) + " in UTF-8)";
}

}  // namespace nullspace
