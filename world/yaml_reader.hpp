// Reading YAML with positioned, one-line errors: every failure throws InputError
// "FILE:LINE:COL: CONTEXT: what is wrong (expected ...)", where LINE:COL is the 1-based
// position of the offending node (yaml-cpp marks are 0-based). Used by the scene loader and
// by any module that validates its own optional scene section.
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

#include "nullspace/models/spatial.hpp"

namespace nullspace {

/// 1-based line and column of a node in its file; 0 when unknown.
struct SourceMark {
  int line = 0;
  int column = 0;
};

class YamlReader {
 public:
  /// file: the name used in messages (as the user gave it).
  explicit YamlReader(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }

  /// Parses a whole file. Syntax errors and unreadable files throw InputError with a position.
  YAML::Node load_file() const;
  /// Parses text as if it were the file's content.
  YAML::Node load_string(const std::string& text) const;

  static SourceMark mark(const YAML::Node& node);
  /// "FILE:LINE:COL" (or "FILE" when the node has no position).
  std::string where(const YAML::Node& node) const;
  std::string where(const SourceMark& mark) const;

  [[noreturn]] void fail(const YAML::Node& node, const std::string& context, const std::string& what) const;
  [[noreturn]] void fail(const SourceMark& mark, const std::string& context, const std::string& what) const;

  /// Requires a map whose keys are all scalars from `allowed`, each at most once.
  void expect_map(const YAML::Node& node, const std::string& context,
                  std::initializer_list<std::string_view> allowed) const;
  void expect_map(const YAML::Node& node, const std::string& context,
                  const std::vector<std::string>& allowed) const;
  /// The value of a key of a map that expect_map accepted; throws if missing.
  YAML::Node required(const YAML::Node& map, const std::string& key, const std::string& context) const;
  /// The value of a key, or an undefined node (test with `if (node)`) if missing.
  static YAML::Node optional(const YAML::Node& map, const std::string& key);

  std::string string(const YAML::Node& node, const std::string& context) const;
  bool boolean(const YAML::Node& node, const std::string& context) const;
  /// A finite number.
  double number(const YAML::Node& node, const std::string& context) const;
  /// A finite number > 0.
  double positive(const YAML::Node& node, const std::string& context) const;
  /// A finite number >= 0.
  double non_negative(const YAML::Node& node, const std::string& context) const;
  /// A sequence of finite numbers; exactly `size` of them unless size < 0.
  Eigen::VectorXd numbers(const YAML::Node& node, const std::string& context, int size = -1) const;
  Eigen::Vector3d vector3(const YAML::Node& node, const std::string& context) const;
  /// A pose {xyz: [x, y, z], rpy: [r, p, y]}, both optional (default zero); rpy as in URDF.
  Transform pose(const YAML::Node& node, const std::string& context) const;
  /// A sequence; an empty or null node gives an empty list.
  std::vector<YAML::Node> sequence(const YAML::Node& node, const std::string& context) const;

  /// "a, b, c".
  static std::string join(const std::vector<std::string>& names);

 private:
  static std::string kind(const YAML::Node& node);
  std::string file_;
};

}  // namespace nullspace
