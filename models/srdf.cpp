#include "nullspace/models/srdf.hpp"

#include <fmt/format.h>
#include <tinyxml.h>

#include <fstream>
#include <sstream>

#include "nullspace/models/error.hpp"
#include "nullspace/models/file_bytes.hpp"
#include "nullspace/models/utf8.hpp"

namespace nullspace {

std::vector<std::pair<std::string, std::string>> read_srdf_disabled_collisions(const std::string& path) {
  const std::optional<std::string> text = read_file_bytes(path);
  if (!text) throw ModelError(fmt::format("{}: cannot read the file (expected a readable SRDF file)", path));
  const std::string& xml = *text;
  if (const std::string what = not_utf8_message(xml, "an SRDF <robot> document"); !what.empty())
    throw ModelError(fmt::format("{}: {}", path, what));
  TiXmlDocument doc;
  doc.Parse(xml.c_str(), nullptr, TIXML_ENCODING_UTF8);
  if (doc.Error()) {
    throw ModelError(fmt::format("{}:{}:{}: malformed XML: {} (expected an SRDF <robot> document)", path,
                                 doc.ErrorRow(), doc.ErrorCol(), doc.ErrorDesc()));
  }
  const TiXmlElement* robot = doc.RootElement();
  if (robot == nullptr || std::string(robot->Value()) != "robot") {
    throw ModelError(fmt::format("{}: the root element is not <robot> (expected an SRDF file)", path));
  }
  std::vector<std::pair<std::string, std::string>> out;
  for (const TiXmlElement* e = robot->FirstChildElement("disable_collisions"); e;
       e = e->NextSiblingElement("disable_collisions")) {
    const char* a = e->Attribute("link1");
    const char* b = e->Attribute("link2");
    if (a == nullptr || b == nullptr || *a == '\0' || *b == '\0') {
      throw ModelError(fmt::format("{}:{}:{}: <disable_collisions> needs link1=\"...\" and link2=\"...\"",
                                   path, e->Row(), e->Column()));
    }
    out.emplace_back(a, b);
  }
  return out;
}

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

}  // namespace nullspace
