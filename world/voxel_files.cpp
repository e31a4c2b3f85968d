#include "nullspace/world/voxel_files.hpp"

#include <fmt/format.h>
#include <octomap/ColorOcTree.h>
#include <octomap/OcTree.h>
#include <octomap/OcTreeStamped.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <sstream>

#include "nullspace/models/error.hpp"

namespace nullspace {
namespace {

/// An OctoMap file's header (OctoMap's format: a first line naming the kind of file, then
/// "id", "size", "res" in any order, '#' comments, and "data" before the nodes). Read here rather
/// than by OctoMap, which prints its complaints to the standard error stream (beside our one
/// `error:` line) and leaks the tree it made for a file that fails later.
struct OctomapHeader {
  std::string id;
  unsigned long long size = 0;
  double resolution = 0.0;
};

OctomapHeader read_octomap_header(std::istream& in, const std::string& first_line, const std::string& path,
                                  const std::string& what) {
  auto fail = [&](const std::string& why) {
    return InputError(fmt::format("{}: not a readable OctoMap {}: {}", path, what, why));
  };
  std::string line;
  std::getline(in, line);
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line.rfind(first_line, 0) != 0)
    throw fail(fmt::format("the first line is not '{}'", first_line.substr(0, 40)));
  OctomapHeader h;
  bool id = false, res = false, data = false;
  std::string token;
  while (!data && in >> token) {
    if (token == "data") {
      data = true;
      std::getline(in, line);  // the rest of the line; the nodes follow it
    } else if (token == "id") {
      id = static_cast<bool>(in >> h.id);
    } else if (token == "size") {
      if (!(in >> h.size)) throw fail("'size' is not a whole number");
    } else if (token == "res") {
      res = static_cast<bool>(in >> h.resolution);
      if (!res) throw fail("'res' is not a number");
    } else {
      std::getline(in, line);  // a comment, or a keyword this reader does not know: skipped, as OctoMap does
    }
  }
  if (!data) throw fail("the header has no 'data' line");
  if (!id) throw fail("the header names no tree type ('id')");
  if (!res || !(std::isfinite(h.resolution) && h.resolution > 0.0))
    throw fail(fmt::format("resolution {} (expected a positive number of metres)", h.resolution));
  return h;
}

/// Runs OctoMap's node reader with the stream throwing at its end. OctoMap reads a tree's nodes
/// without checking the stream: past the end of a truncated or corrupted file it goes on making the
/// children the last byte it read announced, to the tree's full depth (a 467-byte file made it
/// allocate more than 8 GB). Reading past the end now throws std::ios_base::failure out of it; the
/// nodes made so far hang from the tree, which the caller owns and which frees them.
template <class Read>
bool read_to_the_end(Read&& read, std::istream& in) {
  in.exceptions(std::ios::badbit | std::ios::failbit | std::ios::eofbit);
  const bool ok = read();
  in.exceptions(std::ios::goodbit);
  return ok;
}

/// The most finest-level voxels a ColorOcTree or OcTreeStamped file may expand to (each becomes a
/// node of the copy: about 1 GB of OctoMap nodes at this bound).
constexpr double kMaxExpandedVoxels = 1 << 24;

template <typename Tree>
std::shared_ptr<octomap::OcTree> occupied_copy(const Tree& in, const std::string& path) {
  // A pruned leaf high in the tree stands for a cube of finest voxels that grows eightfold per
  // level (a leaf at the root: 2^48): counted before any is made.
  double voxels = 0.0;
  for (auto it = in.begin_leafs(), end = in.end_leafs(); it != end; ++it) {
    if (in.isNodeOccupied(*it))
      voxels += std::ldexp(1.0, 3 * static_cast<int>(in.getTreeDepth() - it.getDepth()));
  }
  if (voxels > kMaxExpandedVoxels) {
    throw InputError(
        fmt::format("{}: its occupied leaves cover {:.3g} voxels of {} m (expected at most {:.3g}: a "
                    "tree pruned less coarsely, or an OcTree .bt file)",
                    path, voxels, in.getResolution(), kMaxExpandedVoxels));
  }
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
  if (path.ends_with(".bt")) {
    const OctomapHeader h = read_octomap_header(in, "# Octomap OcTree binary file", path, "binary tree");
    if (h.id != "OcTree")
      throw InputError(
          fmt::format("{}: not a readable OctoMap binary tree: its type is '{}' (expected OcTree)", path,
                      h.id.substr(0, 40)));
    auto tree = std::make_shared<octomap::OcTree>(h.resolution);
    try {
      read_to_the_end([&] { return static_cast<bool>(tree->readBinaryData(in)); }, in);
    } catch (const std::ios_base::failure&) {
      throw InputError(
          fmt::format("{}: not a readable OctoMap binary tree (the file ends before its tree does)", path));
    }
    if (tree->size() != h.size)
      throw InputError(fmt::format("{}: not a readable OctoMap binary tree: {} nodes, but its header says {}",
                                   path, tree->size(), h.size));
    return tree;
  }
  if (path.ends_with(".ot")) {
    const OctomapHeader h = read_octomap_header(in, "# Octomap OcTree file", path, ".ot file");
    if (h.id != "OcTree" && h.id != "ColorOcTree" && h.id != "OcTreeStamped") {
      throw InputError(
          fmt::format("{}: OctoMap tree type '{}' is not an occupancy tree (expected OcTree, ColorOcTree or "
                      "OcTreeStamped)",
                      path, h.id.substr(0, 40)));
    }
    std::unique_ptr<octomap::AbstractOcTree> tree(octomap::AbstractOcTree::createTree(h.id, h.resolution));
    if (!tree) throw InputError(fmt::format("{}: OctoMap cannot make a tree of type '{}'", path, h.id));
    if (h.size > 0) {
      try {
        read_to_the_end([&] { return static_cast<bool>(tree->readData(in)); }, in);
      } catch (const std::ios_base::failure&) {
        throw InputError(
            fmt::format("{}: not a readable OctoMap .ot file (the file ends before its tree does)", path));
      }
    }
    if (auto* t = dynamic_cast<octomap::OcTree*>(tree.get())) {
      tree.release();
      return std::shared_ptr<octomap::OcTree>(t);
    }
    if (auto* t = dynamic_cast<octomap::ColorOcTree*>(tree.get())) return occupied_copy(*t, path);
    if (auto* t = dynamic_cast<octomap::OcTreeStamped*>(tree.get())) return occupied_copy(*t, path);
    throw InputError(fmt::format("{}: OctoMap tree type '{}' is not an occupancy tree", path, h.id));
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
