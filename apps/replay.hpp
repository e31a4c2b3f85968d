// The 3-D replay page of runs (`replay.html`, docs/replay.md): one self-contained HTML file with
// the viewer (three.js and urdf-loader, bundled at build time from viewer/) and the replay data
// embedded as JSON with its series as little-endian typed arrays in base64. Also the reader of
// that data, for tests and other tools.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "nullspace/episode/run_record.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace::apps {

/// One run of a page: its record, its metrics (metrics.json) and the label the page shows.
struct ReplayRun {
  std::string label;
  const episode::RunRecord* record = nullptr;
  const nlohmann::json* metrics = nullptr;
};

/// How the robot's visual meshes go with the page: `embed` in it, as `files` beside it (the page
/// then needs serving: `nullspace view`), or `auto`: embedded while they total at most
/// kEmbedMeshBytes.
enum class ReplayMeshes { Auto, Embed, Files };
inline constexpr std::size_t kEmbedMeshBytes = 16u << 20;

/// ReplayMeshes from "auto", "embed" or "files".
ReplayMeshes replay_meshes(const std::string& name);
/// "hybrid · kinematic · exact": how a page names a run.
std::string run_label(const episode::RunRecord& record);

/// The replay document of runs of one scene (docs/replay.md). `page_dir` is the folder the page
/// will be written to (mesh files go to page_dir/meshes/ when not embedded; they are written by
/// write_replay_page).
nlohmann::json replay_document(const Scene& scene, std::span<const ReplayRun> runs, const std::string& title,
                               ReplayMeshes meshes);

/// Writes `page` (an .html file): the viewer with `doc` embedded, and the mesh files `doc`
/// lists as files beside it. Atomic per file; `flag` names the option in error messages.
void write_replay_page(const std::string& page, const nlohmann::json& doc, const std::string& flag);

/// The HTML text of a page for `doc` (nothing written).
std::string replay_page_html(const nlohmann::json& doc);

/// The replay document embedded in a page's HTML. Throws std::runtime_error with one line
/// saying what is wrong when the text holds none or it does not parse.
nlohmann::json read_replay_page(std::string_view html);

/// An embedded array ({dtype, shape, base64}) as doubles, row-major, with its shape. Throws
/// std::runtime_error when the dtype is unknown or the byte count does not match the shape.
struct ReplayArray {
  std::vector<double> values;
  std::vector<std::size_t> shape;
};
ReplayArray decode_replay_array(const nlohmann::json& array);

/// Base64 (RFC 4648, with padding) of bytes, and back (throws std::runtime_error on bad text).
std::string base64_encode(std::span<const unsigned char> bytes);
std::vector<unsigned char> base64_decode(std::string_view text);

}  // namespace nullspace::apps
