#include "apps/cli_util.hpp"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "nullspace/models/error.hpp"

namespace nullspace::apps {
namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : text) {
    if (c == sep) {
      parts.push_back(cur);
      cur.clear();
    } else if (c != ' ') {
      cur.push_back(c);
    }
  }
  parts.push_back(cur);
  return parts;
}

}  // namespace

Eigen::VectorXd parse_configuration(const std::string& text, const RobotModel& model,
                                    const std::string& what) {
  const auto parts = split(text, ',');
  if (static_cast<int>(parts.size()) != model.dof()) {
    throw InputError(fmt::format("{} '{}': {} value(s), expected {} (one per actuated joint of '{}')", what,
                                 text, parts.size(), model.dof(), model.name()));
  }
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    char* end = nullptr;
    const double x = std::strtod(parts[i].c_str(), &end);
    // The scene's convention: WHAT[i] (joint 'NAME'), i counting from 0 in URDF order.
    const Joint& j = model.joints()[i];
    if (parts[i].empty() || *end != '\0' || !std::isfinite(x)) {
      throw InputError(fmt::format("{}[{}] (joint '{}'): '{}' is not a finite number (in {} '{}')", what, i,
                                   j.name, parts[i], what, text));
    }
    if (x < j.lower || x > j.upper) {
      throw InputError(fmt::format("{}[{}] (joint '{}') = {} is outside the limits [{}, {}]", what, i, j.name,
                                   x, j.lower, j.upper));
    }
    q[i] = x;
  }
  return q;
}

std::vector<int> parse_axes(const std::string& text, const std::string& what) {
  static const char* kNames[6] = {"x", "y", "z", "rx", "ry", "rz"};
  std::vector<int> axes;
  for (const auto& part : split(text, ',')) {
    int found = -1;
    for (int k = 0; k < 6; ++k) {
      if (part == kNames[k]) found = k;
    }
    if (found < 0) {
      throw InputError(
          fmt::format("{} '{}': unknown axis '{}' (expected x, y, z, rx, ry, rz)", what, text, part));
    }
    for (int a : axes) {
      if (a == found) throw InputError(fmt::format("{} '{}': axis '{}' given twice", what, text, part));
    }
    axes.push_back(found);
  }
  return axes;
}

std::string link_names(const RobotModel& model) {
  std::string out;
  for (const Frame& f : model.frames()) out += (out.empty() ? "" : ", ") + f.name;
  return out;
}

CLI::Validator positive_number(const std::string& unit) {
  return CLI::Validator(
      [unit](std::string& text) -> std::string {
        char* end = nullptr;
        const double x = std::strtod(text.c_str(), &end);
        if (text.empty() || *end != '\0' || !std::isfinite(x) || !(x > 0.0)) {
          return fmt::format("expected a positive finite number ({}), got '{}'", unit, text);
        }
        return {};
      },
      "POSITIVE");
}

CLI::Validator whole_number(long long min, long long max) {
  return CLI::Validator(
      [min, max](std::string& text) -> std::string {
        const std::string expected =
            fmt::format("expected a whole number from {} to {}, got '{}'", min, max, text);
        const std::size_t digits = text.size() - (!text.empty() && text[0] == '-' ? 1 : 0);
        if (digits == 0 || digits > 18 ||
            text.find_first_not_of("0123456789", text.size() - digits) != std::string::npos) {
          return expected;
        }
        const long long v = std::strtoll(text.c_str(), nullptr, 10);
        if (v < min || v > max) return expected;
        return {};
      },
      fmt::format("INT in [{}, {}]", min, max));
}

CLI::Validator seed_number() {
  return whole_number(0, 4294967295LL);
}

namespace {

// Optimal string alignment distance: insertions, deletions, substitutions and transpositions of
// neighbours cost 1 each.
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t cost = a[i - 1] == b[j - 1] ? 0 : 1;
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + cost});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  }
  return d[a.size()][b.size()];
}

std::string strip_dashes(const std::string& s) {
  return s.substr(std::min(s.find_first_not_of('-'), s.size()));
}

// The probe file FILE.partial, written and removed; false if it cannot be created.
bool probe_write(const std::string& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec)) return false;
  {
    std::ofstream out(file, std::ios::app);
    if (!out) return false;
    out.flush();
    if (!out) return false;
  }
  std::filesystem::remove(file, ec);
  return true;
}

}  // namespace

std::string nearest_name(const std::string& word, const std::vector<std::string>& candidates) {
  const std::string w = strip_dashes(word);
  const std::size_t allowed = w.size() < 3 ? 0 : std::max<std::size_t>(1, w.size() / 3);
  std::string best;
  std::size_t best_distance = allowed + 1;
  for (const std::string& c : candidates) {
    const std::size_t d = edit_distance(w, strip_dashes(c));
    if (d < best_distance) {
      best_distance = d;
      best = c;
    }
  }
  return best;
}

void check_output_file(const std::string& file, const std::string& flag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path parent = fs::path(file).parent_path();
  const std::string problem = fs::is_directory(file, ec) ? "it is a folder"
                              : !parent.empty() && !fs::is_directory(parent, ec)
                                  ? fmt::format("'{}' is not a folder", parent.string())
                              : !probe_write(file + ".partial") ? "a file cannot be created there"
                                                                : "";
  if (!problem.empty()) {
    throw InputError(
        fmt::format("{} {}: cannot write the file: {} (expected a writable file path)", flag, file, problem));
  }
}

void write_file_atomically(const std::string& file, const std::string& flag, const std::string& text) {
  // A name of this writer's own: processes (a study's shards) may write the same file at once.
  static std::atomic<unsigned> counter{0};
  const std::string tmp = fmt::format("{}.partial.{}.{}", file, static_cast<long>(getpid()), counter++);
  bool written = false;
  {
    std::ofstream out(tmp, std::ios::binary);
    written = out && (out << text, out.flush(), out.good());
    out.close();
    written = written && !out.fail();
  }
  std::error_code ec;
  if (!written || (std::filesystem::rename(tmp, file, ec), ec)) {
    std::filesystem::remove(tmp, ec);
    throw InputError(fmt::format("{} {}: cannot write the file (expected a writable path)", flag, file));
  }
}

OutputFolder::OutputFolder(const std::string& dir, const std::string& flag) {
  namespace fs = std::filesystem;
  std::error_code ec;
  // The missing folders, deepest first: they are ours to remove again.
  for (fs::path p = fs::path(dir).lexically_normal(); !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
    created_.push_back(p.string());
    if (p == p.parent_path()) break;
  }
  auto refuse = [&](const std::string& why) {
    for (const auto& c : created_) fs::remove(c, ec);  // only the empty ones go
    created_.clear();
    throw InputError(
        fmt::format("{} {}: cannot write to the folder: {} (expected a writable folder)", flag, dir, why));
  };
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir, ec)) {
    refuse(ec ? ec.message() : std::string("it is not a folder"));
  }
  if (!probe_write((fs::path(dir) / ".nullspace-write-probe").string()))
    refuse("a file cannot be created there");
}

OutputFolder::~OutputFolder() {
  std::error_code ec;
  for (const auto& c : created_) {
    if (!std::filesystem::remove(c, ec)) break;  // not empty: the command wrote into it
  }
}

}  // namespace nullspace::apps
