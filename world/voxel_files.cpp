#include "nullspace/world/voxel_files.hpp"

#include <fmt/format.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <octomap/OcTreeStamped.h>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>

#include "nullspace/models/error.hpp"

namespace nullspace {
namespace {

/// Captures what OctoMap reports while alive: it writes read failures to std::cerr and, through
/// OCTOMAP_ERROR, with fprintf to the standard error stream, which would put lines of its own
/// beside our one `error:` line. Both are redirected (the stream buffer, and file descriptor 2 to a
/// temporary file); one capture at a time.
class StderrCapture {
 public:
  StderrCapture() : lock_(mutex()), old_(std::cerr.rdbuf(buffer_.rdbuf())) {
    std::fflush(stderr);
    file_ = std::tmpfile();
    saved_ = file_ != nullptr ? ::dup(2) : -1;
    if (saved_ >= 0) ::dup2(::fileno(file_), 2);
  }
  ~StderrCapture() {
    restore();
    if (file_ != nullptr) std::fclose(file_);
    std::cerr.rdbuf(old_);
  }
  StderrCapture(const StderrCapture&) = delete;
  StderrCapture& operator=(const StderrCapture&) = delete;
  /// The first line reported (without OctoMap's "ERROR: "); ends the capture of the descriptor.
  std::string first_line() {
    restore();
    std::string s = buffer_.str();
    if (file_ != nullptr) {
      std::rewind(file_);
      char line[512];
      if (std::fgets(line, sizeof line, file_) != nullptr) s = line + s;
    }
    s = s.substr(0, s.find('\n'));
    if (s.rfind("ERROR: ", 0) == 0) s = s.substr(7);
    return s;
  }

 private:
  static std::mutex& mutex() {
    static std::mutex m;
    return m;
  }
  void restore() {
    if (saved_ < 0) return;
    std::fflush(stderr);
    ::dup2(saved_, 2);
    ::close(saved_);
    saved_ = -1;
  }
  std::lock_guard<std::mutex> lock_;
  std::ostringstream buffer_;
  std::streambuf* old_;
  std::FILE* file_ = nullptr;
  int saved_ = -1;
};

/// Runs OctoMap's reader with the stream throwing at its end. OctoMap reads a tree's nodes without
/// checking the stream: past the end of a truncated or corrupted file it goes on making the
/// children the last byte it read announced, to the tree's full depth (a 467-byte file made it
/// allocate more than 8 GB). Reading past the end now throws std::ios_base::failure out of it, and
/// the nodes made so far belong to the tree, which frees them.
template <class Read>
bool read_to_the_end(Read&& read, std::istream& in) {
  in.exceptions(std::ios::badbit | std::ios::failbit | std::ios::eofbit);
  const bool ok = read();
  in.exceptions(std::ios::goodbit);
  return ok;
}

/// A tree whose resolution is not a positive finite number (a header such as "res -1" or
/// "res nan" reads without complaint) cannot place a voxel.
void check_resolution(const octomap::AbstractOcTree& tree, const std::string& path) {
  const double r = tree.getResolution();
  if (!(std::isfinite(r) && r > 0.0))
    throw InputError(
        fmt::format("{}: OctoMap resolution {} (expected a positive number of metres)", path, r));
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

template <typename Tree>
std::shared_ptr<octomap::OcTree> occupied_copy(const Tree& in) {
  auto out = std::make_shared<octomap::OcTree>(in.getResolution());
  for (auto it = in.begin_leafs(), end = in.end_leafs(); it != end; ++it) {
    if (!in.isNodeOccupied(*it)) continue;
    // A pruned leaf above the finest depth covers several keys: set each of them.
    const int cube = 1 << (in.getTreeDepth() - it.getDepth());
    const octomap::OcTreeKey k = it.getIndexKey();
    for (int dx = 0; dx < cube; ++dx)
      for (int dy = 0; dy < cube; ++dy)
        for (int dz = 0; dz < cube; ++dz) {
          const octomap::OcTreeKey key(static_cast<octomap::key_type>(k[0] + dx),
                                       static_cast<octomap::key_type>(k[1] + dy),
                                       static_cast<octomap::key_type>(k[2] + dz));
          out->setNodeValue(key, out->getClampingThresMaxLog(), true);
        }
  }
  out->updateInnerOccupancy();
  return out;
}

}  // namespace

std::shared_ptr<octomap::OcTree> read_octomap_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in)
    throw InputError(
        fmt::format("{}: cannot read the file (expected a readable OctoMap .bt or .ot file)", path));
  if (ends_with(path, ".bt")) {
    auto tree = std::make_shared<octomap::OcTree>(0.1);
    StderrCapture capture;
    bool read = false;
    try {
      read = read_to_the_end([&] { return tree->readBinary(in); }, in);
    } catch (const std::ios_base::failure&) {
      throw InputError(
          fmt::format("{}: not a readable OctoMap binary tree (the file ends before its tree does)", path));
    }
    if (!read || in.bad()) {
      const std::string why = capture.first_line();
      throw InputError(
          fmt::format("{}: not a readable OctoMap binary tree{}", path, why.empty() ? "" : " (" + why + ")"));
    }
    check_resolution(*tree, path);
    return tree;
  }
  if (ends_with(path, ".ot")) {
    std::unique_ptr<octomap::AbstractOcTree> tree;
    std::string why;
    {
      StderrCapture capture;
      try {
        read_to_the_end(
            [&] {
              tree.reset(octomap::AbstractOcTree::read(in));
              return tree != nullptr;
            },
            in);
      } catch (const std::ios_base::failure&) {
        throw InputError(
            fmt::format("{}: not a readable OctoMap .ot file (the file ends before its tree does)", path));
      }
      why = capture.first_line();
    }
    if (!tree) {
      throw InputError(
          fmt::format("{}: not a readable OctoMap .ot file{}", path, why.empty() ? "" : " (" + why + ")"));
    }
    check_resolution(*tree, path);
    if (auto* t = dynamic_cast<octomap::OcTree*>(tree.get())) {
      tree.release();
      return std::shared_ptr<octomap::OcTree>(t);
    }
    if (auto* t = dynamic_cast<octomap::ColorOcTree*>(tree.get())) return occupied_copy(*t);
    if (auto* t = dynamic_cast<octomap::OcTreeStamped*>(tree.get())) return occupied_copy(*t);
    throw InputError(
        fmt::format("{}: OctoMap tree type '{}' is not an occupancy tree (expected OcTree, ColorOcTree or "
                    "OcTreeStamped)",
                    path, tree->getTreeType()));
  }
  throw InputError(fmt::format("{}: unknown OctoMap file extension (expected .bt or .ot)", path));
}

std::vector<Eigen::Vector3d> read_point_file(const std::string& path) {
  std::ifstream in(path);
  if (!in)
    throw InputError(fmt::format("{}: cannot read the file (expected a readable ASCII point file)", path));
  std::vector<Eigen::Vector3d> points;
  std::string line;
  int row = 0;
  while (std::getline(in, line)) {
    ++row;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::size_t first = line.find_first_not_of(" \t");
    if (first == std::string::npos || line[first] == '#') continue;
    double v[3];
    int count = 0;
    std::size_t pos = first;
    while (pos < line.size()) {
      pos = line.find_first_not_of(" \t,", pos);
      if (pos == std::string::npos) break;
      const std::size_t end = line.find_first_of(" \t,", pos);
      const std::string token = line.substr(pos, end == std::string::npos ? std::string::npos : end - pos);
      if (count == 3) {
        throw InputError(fmt::format("{}:{}:{}: more than three values (expected one point 'x y z' per line)",
                                     path, row, pos + 1));
      }
      char* stop = nullptr;
      const double x = std::strtod(token.c_str(), &stop);
      if (stop == token.c_str() || *stop != '\0' || !std::isfinite(x)) {
        throw InputError(
            fmt::format("{}:{}:{}: '{}' is not a finite number (expected one point 'x y z' per line)", path,
                        row, pos + 1, token));
      }
      v[count++] = x;
      pos = end == std::string::npos ? line.size() : end;
    }
    if (count < 3) {
      throw InputError(fmt::format("{}:{}:{}: {} value{} (expected one point 'x y z' per line)", path, row,
                                   first + 1, count, count == 1 ? "" : "s"));
    }
    points.emplace_back(v[0], v[1], v[2]);
  }
  if (in.bad()) throw InputError(fmt::format("{}: read error", path));
  return points;
}

}  // namespace nullspace
