#include "apps/replay.hpp"

#include <fmt/format.h>
#include <octomap/OcTree.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "apps/cli_util.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/models/srdf.hpp"
#include "viewer/bundle.hpp"

namespace nullspace::apps {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

template <typename T>
json typed_array(const std::vector<T>& values, std::vector<std::size_t> shape, const char* dtype) {
  static_assert(sizeof(T) == 4 || sizeof(T) == 8);
  std::vector<unsigned char> bytes(values.size() * sizeof(T));
  // Little-endian on every machine we build for (x86-64, aarch64); the viewer reads it so.
  if (!values.empty()) std::memcpy(bytes.data(), values.data(), bytes.size());
  return {{"dtype", dtype}, {"shape", shape}, {"base64", base64_encode(bytes)}};
}

json f64(const std::vector<double>& v, std::vector<std::size_t> shape) {
  return typed_array(v, shape, "float64");
}
json f32(const std::vector<float>& v, std::vector<std::size_t> shape) {
  return typed_array(v, shape, "float32");
}
json i32(const std::vector<std::int32_t>& v, std::vector<std::size_t> shape) {
  return typed_array(v, shape, "int32");
}

json pose_json(const Transform& X) {
  const Eigen::Quaterniond q(X.R);
  return {{"xyz", {X.p.x(), X.p.y(), X.p.z()}}, {"quat", {q.x(), q.y(), q.z(), q.w()}}};
}

json point_json(const Eigen::Vector3d& p) {
  return {p.x(), p.y(), p.z()};
}

std::string read_bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("cannot read '{}'", path));
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string_view shape_name(ObstacleShape s) {
  return to_string(s);
}

// Occupied voxels of a voxel source in its file frame: centres and edge lengths.
void add_voxels(json& o, const Obstacle& obstacle, double resolution) {
  std::vector<float> centres, sizes;
  if (obstacle.shape == ObstacleShape::Octomap && obstacle.octree) {
    for (auto it = obstacle.octree->begin_leafs(); it != obstacle.octree->end_leafs(); ++it) {
      if (!obstacle.octree->isNodeOccupied(*it)) continue;
      const octomap::point3d c = it.getCoordinate();
      centres.insert(centres.end(), {c.x(), c.y(), c.z()});
      sizes.push_back(static_cast<float>(it.getSize()));
    }
  } else if (obstacle.shape == ObstacleShape::Points && obstacle.points) {
    std::map<std::array<long, 3>, bool> seen;
    for (const Eigen::Vector3d& p : *obstacle.points) {
      const std::array<long, 3> key = {std::lround(std::floor(p.x() / resolution)),
                                       std::lround(std::floor(p.y() / resolution)),
                                       std::lround(std::floor(p.z() / resolution))};
      if (!seen.emplace(key, true).second) continue;
      for (long k : key) centres.push_back(static_cast<float>((k + 0.5) * resolution));
      sizes.push_back(static_cast<float>(resolution));
    }
  }
  o["voxels"] = {{"centres", f32(centres, {sizes.size(), 3})}, {"sizes", f32(sizes, {sizes.size()})}};
}

json obstacles_json(const Scene& scene) {
  json out = json::array();
  for (const Obstacle& obstacle : scene.world.obstacles) {
    json o = {{"name", obstacle.name},
              {"shape", shape_name(obstacle.shape)},
              {"known", obstacle.known},
              {"pose", pose_json(obstacle.X_WO)}};
    switch (obstacle.shape) {
      case ObstacleShape::Box:
        o["size"] = point_json(obstacle.size);
        break;
      case ObstacleShape::Sphere:
        o["radius"] = obstacle.radius;
        break;
      case ObstacleShape::Cylinder:
      case ObstacleShape::Capsule:
        o["radius"] = obstacle.radius;
        o["length"] = obstacle.length;
        break;
      case ObstacleShape::Octomap:
      case ObstacleShape::Points:
        add_voxels(o, obstacle, scene.world.resolution);
        break;
    }
    json motion = json::array();
    for (const MotionWaypoint& w : obstacle.motion)
      motion.push_back({{"t", w.t}, {"xyz", point_json(w.xyz)}});
    o["motion"] = motion;
    out.push_back(o);
  }
  return out;
}

// The robot: its URDF text, where its root sits, the joints in q's order, and its visual meshes
// (embedded or as files to write beside the page).
json robot_json(const Scene& scene, ReplayMeshes meshes) {
  const std::string urdf = read_bytes(scene.robot.urdf);
  json names = json::array();
  for (const Joint& j : scene.model.joints()) names.push_back(j.name);
  json robot = {{"urdf", urdf}, {"base", pose_json(scene.robot.X_WR)}, {"joint_names", names}};
  const std::string base_dir = fs::path(scene.robot.urdf).parent_path().string();
  std::vector<std::pair<std::string, std::string>> found;  // uri, resolved path
  std::uintmax_t total = 0;
  for (const std::string& uri : drawn_mesh_uris(urdf)) {
    const std::string path = resolve_mesh_uri(uri, base_dir, scene.robot.options);
    if (path.empty()) continue;  // the viewer says the link is drawn without it
    std::error_code ec;
    total += fs::file_size(path, ec);
    found.emplace_back(uri, path);
  }
  const bool embed =
      meshes == ReplayMeshes::Embed || (meshes == ReplayMeshes::Auto && total <= kEmbedMeshBytes);
  json embedded = json::object(), files = json::object(), sources = json::object();
  int index = 0;
  for (const auto& [uri, path] : found) {
    if (embed) {
      const std::string bytes = read_bytes(path);
      embedded[uri] = base64_encode({reinterpret_cast<const unsigned char*>(bytes.data()), bytes.size()});
    } else {
      // Unique names that keep the extension the viewer picks its loader by.
      const std::string name = fmt::format("meshes/{:03d}-{}", index++, fs::path(path).filename().string());
      files[uri] = name;
      sources[uri] = path;
    }
  }
  robot["meshes"] = embedded;
  robot["mesh_files"] = files;
  robot["mesh_sources"] = sources;  // read by write_replay_page, removed from the page
  return robot;
}

json run_json(const Scene& scene, const ReplayRun& run) {
  const episode::RunRecord& rec = *run.record;
  const std::size_t n = rec.samples.size();
  const std::size_t dof = static_cast<std::size_t>(scene.model.dof());
  std::vector<double> t(n), q(n * dof);
  std::vector<float> p_op(n * 3), clearance(n), closest(n * 6), activation(n);
  std::vector<std::int32_t> body(n), obstacle(n);
  const auto avoidance = std::find(rec.task_names.begin(), rec.task_names.end(), "avoidance");
  const std::size_t a_index = static_cast<std::size_t>(avoidance - rec.task_names.begin());
  for (std::size_t k = 0; k < n; ++k) {
    const episode::RunSample& s = rec.samples[k];
    t[k] = s.t;
    for (std::size_t j = 0; j < dof; ++j) q[k * dof + j] = s.q[static_cast<Eigen::Index>(j)];
    for (int i = 0; i < 3; ++i) {
      p_op[k * 3 + i] = static_cast<float>(s.p_op[i]);
      closest[k * 6 + i] = static_cast<float>(s.closest_point_robot[i]);
      closest[k * 6 + 3 + i] = static_cast<float>(s.closest_point_obstacle[i]);
    }
    clearance[k] = static_cast<float>(s.min_clearance);
    body[k] = s.closest_body;
    obstacle[k] = s.closest_obstacle;
    activation[k] = a_index < s.activations.size() ? static_cast<float>(s.activations[a_index]) : 0.0f;
  }
  json events = json::array();
  auto contact = [&](const char* type, const std::optional<episode::ContactEvent>& e) {
    if (!e) return;
    json j = {{"type", type},
              {"t", e->t},
              {"link", episode::link_name(scene, e->body)},
              {"depth_m", e->depth},
              {"point", point_json(e->point)}};
    if (e->obstacle >= 0) j["obstacle"] = episode::obstacle_name(scene, e->obstacle);
    if (e->other_body >= 0) j["other_link"] = episode::link_name(scene, e->other_body);
    events.push_back(j);
  };
  contact("first_contact", rec.first_contact);
  contact("deepest_contact", rec.deepest_contact);
  contact("first_self_contact", rec.first_self_contact);
  if (rec.stop) {
    json j = {{"type", "protective_stop"},
              {"t", rec.stop->t},
              {"link", episode::link_name(scene, rec.stop->body)},
              {"distance_m", rec.stop->distance},
              {"point", point_json(rec.stop->point)}};
    if (rec.stop->obstacle >= 0) j["obstacle"] = episode::obstacle_name(scene, rec.stop->obstacle);
    if (rec.stop->other_body >= 0) j["other_link"] = episode::link_name(scene, rec.stop->other_body);
    events.push_back(j);
  }
  for (const episode::ReplanEvent& e : rec.replans) {
    events.push_back({{"type", "replan"},
                      {"t", e.t},
                      {"trigger", e.trigger},
                      {"status", e.status},
                      {"planned_at", e.planned_at},
                      {"point", point_json(e.p_op)}});
  }
  std::sort(events.begin(), events.end(), [](const json& a, const json& b) { return a["t"] < b["t"]; });
  json out = {{"label", run.label},
              {"strategy", rec.strategy},
              {"controller", rec.controller},
              {"avoidance", rec.avoidance},
              {"metrics", run.metrics ? *run.metrics : json::object()},
              {"events", events},
              {"series",
               {{"t", f64(t, {n})},
                {"q", f64(q, {n, dof})},
                {"p_op", f32(p_op, {n, 3})},
                {"clearance", f32(clearance, {n})},
                {"closest", f32(closest, {n, 6})},
                {"closest_body", i32(body, {n})},
                {"closest_obstacle", i32(obstacle, {n})},
                {"activation", f32(activation, {n})}}}};
  if (!rec.planned_op_path.empty()) {
    std::vector<float> path;
    for (const Eigen::Vector3d& p : rec.planned_op_path)
      path.insert(path.end(),
                  {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
    out["planned_path"] = f32(path, {rec.planned_op_path.size(), 3});
  } else {
    out["planned_path"] = nullptr;
  }
  return out;
}

constexpr std::string_view kDataOpen = R"(<script type="application/json" id="nullspace-replay">)";

}  // namespace

std::string base64_encode(std::span<const unsigned char> bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int s = 18; s >= 0; s -= 6) out += kAlphabet[(v >> s) & 63];
  }
  if (i < bytes.size()) {
    const std::uint32_t v = (bytes[i] << 16) | (i + 1 < bytes.size() ? bytes[i + 1] << 8 : 0);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::vector<unsigned char> base64_decode(std::string_view text) {
  if (text.size() % 4 != 0) throw std::runtime_error("base64: length is not a multiple of 4");
  std::array<int, 256> value;
  value.fill(-1);
  for (int i = 0; i < 64; ++i) value[static_cast<unsigned char>(kAlphabet[i])] = i;
  std::vector<unsigned char> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    int v[4];
    int pad = 0;
    for (int k = 0; k < 4; ++k) {
      const char c = text[i + k];
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        v[k] = 0;
        ++pad;
        continue;
      }
      if (pad > 0 || (v[k] = value[static_cast<unsigned char>(c)]) < 0)
        throw std::runtime_error(fmt::format("base64: bad character at {}", i + k));
    }
    const std::uint32_t x = (v[0] << 18) | (v[1] << 12) | (v[2] << 6) | v[3];
    out.push_back(static_cast<unsigned char>(x >> 16));
    if (pad < 2) out.push_back(static_cast<unsigned char>((x >> 8) & 255));
    if (pad < 1) out.push_back(static_cast<unsigned char>(x & 255));
  }
  return out;
}

ReplayMeshes replay_meshes(const std::string& name) {
  return name == "embed" ? ReplayMeshes::Embed : name == "files" ? ReplayMeshes::Files : ReplayMeshes::Auto;
}

std::string run_label(const episode::RunRecord& record) {
  std::string label = record.strategy + " · " + record.controller;
  if (!record.avoidance.empty()) label += " · " + record.avoidance;
  return label;
}

json replay_document(const Scene& scene, std::span<const ReplayRun> runs, const std::string& title,
                     ReplayMeshes meshes) {
  json doc = {{"format", "nullspace-replay"},
              {"version", 1},
              {"title", title},
              {"scene", scene.name},
              {"robot", robot_json(scene, meshes)},
              {"obstacles", obstacles_json(scene)},
              {"goal", pose_json(scene.goal.X_WG)},
              {"safety_distance", runs.empty() ? 0.0 : runs.front().record->safety_distance},
              {"influence_distance", runs.empty() ? 0.0 : runs.front().record->influence_distance}};
  json list = json::array();
  for (const ReplayRun& run : runs) list.push_back(run_json(scene, run));
  doc["runs"] = list;
  return doc;
}

std::string replay_page_html(const json& doc) {
  json page = doc;
  if (page.contains("robot")) page["robot"].erase("mesh_sources");
  std::string data = episode::json_text(page);
  // Inside <script>, "</" could end the element: JSON allows the escape "<\/" in strings (the
  // only place a '<' can be).
  for (std::size_t at = data.find("</"); at != std::string::npos; at = data.find("</", at + 3))
    data.replace(at, 2, "<\\/");
  const std::string title = xml_escape(doc.value("title", std::string("replay")));
  std::string html;
  html.reserve(data.size() + viewer::replay_bundle().size() + 1024);
  html += "<!doctype html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  html += "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n";
  html += "<link rel=\"icon\" href=\"data:,\">\n";
  html += "<title>" + title + " — nullspace replay</title>\n";
  html +=
      "<!-- nullspace replay viewer (docs/replay.md). It bundles three.js (MIT licence, the three.js "
      "authors) and urdf-loader (Apache License 2.0, Garrett Johnson). -->\n</head>\n<body>\n";
  html += "<noscript>This replay needs JavaScript.</noscript>\n";
  html += std::string(kDataOpen) + data + "</script>\n<script>";
  html += viewer::replay_bundle();
  html += "</script>\n</body>\n</html>\n";
  return html;
}

void write_replay_page(const std::string& page, const json& doc, const std::string& flag) {
  const fs::path dir = fs::path(page).parent_path();
  if (doc.contains("robot") && doc["robot"].contains("mesh_sources")) {
    for (const auto& [uri, source] : doc["robot"]["mesh_sources"].items()) {
      const std::string target = (dir / doc["robot"]["mesh_files"][uri].get<std::string>()).string();
      std::error_code ec;
      fs::create_directories(fs::path(target).parent_path(), ec);
      write_file_atomically(target, flag, read_bytes(source.get<std::string>()));
    }
  }
  write_file_atomically(page, flag, replay_page_html(doc));
}

json read_replay_page(std::string_view html) {
  const std::size_t open = html.find(kDataOpen);
  if (open == std::string_view::npos)
    throw std::runtime_error("no replay data in the page (expected a nullspace replay.html)");
  const std::size_t from = open + kDataOpen.size();
  const std::size_t close = html.find("</script>", from);
  if (close == std::string_view::npos) throw std::runtime_error("the replay data is not closed by </script>");
  json doc = json::parse(html.substr(from, close - from), nullptr, false);
  if (doc.is_discarded()) throw std::runtime_error("the replay data is not valid JSON");
  if (!doc.is_object() || doc.value("format", std::string()) != "nullspace-replay")
    throw std::runtime_error("the replay data has no format \"nullspace-replay\"");
  return doc;
}

ReplayArray decode_replay_array(const json& a) {
  if (!a.is_object() || !a.contains("dtype") || !a.contains("shape") || !a.contains("base64"))
    throw std::runtime_error("an array needs dtype, shape and base64");
  ReplayArray out;
  std::size_t count = 1;
  for (const json& s : a["shape"]) {
    out.shape.push_back(s.get<std::size_t>());
    count *= out.shape.back();
  }
  const std::vector<unsigned char> bytes = base64_decode(a["base64"].get<std::string>());
  const std::string dtype = a["dtype"].get<std::string>();
  const std::size_t width = dtype == "float64" ? 8 : dtype == "float32" || dtype == "int32" ? 4 : 0;
  if (width == 0) throw std::runtime_error(fmt::format("unknown dtype '{}'", dtype));
  if (bytes.size() != count * width)
    throw std::runtime_error(fmt::format("{} bytes for {} values of {}", bytes.size(), count, dtype));
  out.values.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    const unsigned char* p = bytes.data() + i * width;
    if (dtype == "float64") {
      double v;
      std::memcpy(&v, p, 8);
      out.values[i] = v;
    } else if (dtype == "float32") {
      float v;
      std::memcpy(&v, p, 4);
      out.values[i] = v;
    } else {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      out.values[i] = v;
    }
  }
  return out;
}

}  // namespace nullspace::apps
