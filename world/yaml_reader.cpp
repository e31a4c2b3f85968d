#include "nullspace/world/yaml_reader.hpp"

#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "nullspace/models/error.hpp"
#include "nullspace/models/file_bytes.hpp"
#include "nullspace/models/utf8.hpp"

namespace nullspace {

YAML::Node YamlReader::load_file() const {
  std::error_code ec;
  if (std::filesystem::is_directory(file_, ec)) {
    throw InputError(fmt::format("{}: is a directory, not a scene file (expected a YAML scene file)", file_));
  }
  const std::optional<std::string> text = read_file_bytes(file_);
  if (!text)
    throw InputError(fmt::format("{}: cannot read the file (expected a readable YAML scene file)", file_));
  return load_string(*text);
}

YAML::Node YamlReader::load_string(const std::string& text) const {
  // YAML is Unicode text, and every name it gives us may end up in a JSON output, which must be
  // UTF-8: a byte that is not is refused here, where its line and column are known, rather than
  // by the JSON writer at the end of a run. (yaml-cpp would also read UTF-16 and UTF-32 files; we
  // take UTF-8 only.)
  if (const std::size_t bad = invalid_utf8(text); bad != std::string::npos) {
    int line = 1;
    std::size_t line_start = 0;
    for (std::size_t i = 0; i < bad; ++i) {
      if (text[i] == '\n') {
        ++line;
        line_start = i + 1;
      }
    }
    const auto byte = static_cast<unsigned char>(text[bad]);
    throw InputError(fmt::format("{}:{}:{}: byte 0x{:02x} is not UTF-8 text (expected a UTF-8 YAML file)",
                                 file_, line, bad - line_start + 1, byte));
  }
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    // e.msg is the bare message; e.mark its 0-based position.
    throw InputError(
        fmt::format("{}:{}:{}: YAML syntax error: {}", file_, e.mark.line + 1, e.mark.column + 1, e.msg));
  } catch (const YAML::Exception& e) {
    throw InputError(fmt::format("{}: YAML error: {}", file_, e.msg));
  }
}

SourceMark YamlReader::mark(const YAML::Node& node) {
  if (!node.IsDefined()) return {};
  const YAML::Mark m = node.Mark();
  if (m.is_null() || m.line < 0) return {};
  return {m.line + 1, m.column + 1};
}

std::string YamlReader::where(const SourceMark& m) const {
  if (m.line <= 0) return file_;
  return fmt::format("{}:{}:{}", file_, m.line, m.column);
}

std::string YamlReader::where(const YAML::Node& node) const {
  return where(mark(node));
}

void YamlReader::fail(const SourceMark& m, const std::string& context, const std::string& what) const {
  if (context.empty()) throw InputError(fmt::format("{}: {}", where(m), what));
  throw InputError(fmt::format("{}: {}: {}", where(m), context, what));
}

void YamlReader::fail(const YAML::Node& node, const std::string& context, const std::string& what) const {
  fail(mark(node), context, what);
}

std::string YamlReader::kind(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Map:
      return "a map";
    case YAML::NodeType::Sequence:
      return "a sequence";
    case YAML::NodeType::Scalar:
      return fmt::format("'{}'", node.Scalar());
    case YAML::NodeType::Null:
      return "nothing";
    default:
      return "an undefined value";
  }
}

std::string YamlReader::join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

void YamlReader::expect_map(const YAML::Node& node, const std::string& context,
                            std::initializer_list<std::string_view> allowed) const {
  std::vector<std::string> names;
  for (auto a : allowed) names.emplace_back(a);
  expect_map(node, context, names);
}

void YamlReader::expect_map(const YAML::Node& node, const std::string& context,
                            const std::vector<std::string>& allowed) const {
  if (!node.IsMap())
    fail(node, context, fmt::format("expected a map with keys {}, got {}", join(allowed), kind(node)));
  std::set<std::string> seen;
  for (auto it = node.begin(); it != node.end(); ++it) {
    const YAML::Node key = it->first;
    if (!key.IsScalar())
      fail(key, context, fmt::format("a key is {} (expected one of: {})", kind(key), join(allowed)));
    const std::string& name = key.Scalar();
    bool known = false;
    for (const auto& a : allowed) known = known || a == name;
    if (!known)
      fail(key, context, fmt::format("unknown key '{}' (expected one of: {})", name, join(allowed)));
    if (!seen.insert(name).second) fail(key, context, fmt::format("key '{}' given twice", name));
  }
}

YAML::Node YamlReader::optional(const YAML::Node& map, const std::string& key) {
  if (!map.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (it->first.IsScalar() && it->first.Scalar() == key) return it->second;
  }
  return YAML::Node(YAML::NodeType::Undefined);
}

YAML::Node YamlReader::required(const YAML::Node& map, const std::string& key,
                                const std::string& context) const {
  YAML::Node value = optional(map, key);
  if (!value.IsDefined()) fail(map, context, fmt::format("missing required key '{}'", key));
  return value;
}

std::string YamlReader::string(const YAML::Node& node, const std::string& context) const {
  if (!node.IsScalar() || node.Scalar().empty())
    fail(node, context, fmt::format("expected a name, got {}", kind(node)));
  return node.Scalar();
}

bool YamlReader::boolean(const YAML::Node& node, const std::string& context) const {
  bool value = false;
  if (!node.IsScalar() || !YAML::convert<bool>::decode(node, value)) {
    fail(node, context, fmt::format("expected true or false, got {}", kind(node)));
  }
  return value;
}

double YamlReader::number(const YAML::Node& node, const std::string& context) const {
  double value = 0.0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value)) {
    fail(node, context, fmt::format("expected a number, got {}", kind(node)));
  }
  if (!std::isfinite(value))
    fail(node, context, fmt::format("expected a finite number, got {}", node.Scalar()));
  return value;
}

double YamlReader::positive(const YAML::Node& node, const std::string& context) const {
  const double value = number(node, context);
  if (value <= 0.0) fail(node, context, fmt::format("must be positive, got {}", node.Scalar()));
  return value;
}

double YamlReader::non_negative(const YAML::Node& node, const std::string& context) const {
  const double value = number(node, context);
  if (value < 0.0) fail(node, context, fmt::format("must not be negative, got {}", node.Scalar()));
  return value;
}

Eigen::VectorXd YamlReader::numbers(const YAML::Node& node, const std::string& context, int size) const {
  const std::string expected =
      size >= 0 ? fmt::format("a sequence of {} numbers", size) : "a sequence of numbers";
  if (!node.IsSequence()) fail(node, context, fmt::format("expected {}, got {}", expected, kind(node)));
  if (size >= 0 && static_cast<int>(node.size()) != size) {
    fail(node, context,
         fmt::format("{} value{}, expected {}", node.size(), node.size() == 1 ? "" : "s", size));
  }
  Eigen::VectorXd out(static_cast<Eigen::Index>(node.size()));
  for (std::size_t i = 0; i < node.size(); ++i) {
    out[static_cast<Eigen::Index>(i)] = number(node[i], fmt::format("{}[{}]", context, i));
  }
  return out;
}

Eigen::Vector3d YamlReader::vector3(const YAML::Node& node, const std::string& context) const {
  return numbers(node, context, 3);
}

Transform YamlReader::pose(const YAML::Node& node, const std::string& context) const {
  expect_map(node, context, {"xyz", "rpy"});
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  if (const YAML::Node n = optional(node, "xyz")) xyz = vector3(n, context + ".xyz");
  if (const YAML::Node n = optional(node, "rpy")) rpy = vector3(n, context + ".rpy");
  return Transform::from_xyz_rpy(xyz, rpy);
}

std::vector<YAML::Node> YamlReader::sequence(const YAML::Node& node, const std::string& context) const {
  std::vector<YAML::Node> out;
  if (node.IsNull()) return out;
  if (!node.IsSequence()) fail(node, context, fmt::format("expected a sequence, got {}", kind(node)));
  for (std::size_t i = 0; i < node.size(); ++i) out.push_back(node[i]);
  return out;
}

}  // namespace nullspace
