// The replay data a page embeds (apps/replay.hpp, docs/replay.md): base64 against RFC 4648's test
// vectors, the series read back from a page equal to the episode's record (q and t bit for bit),
// the events and obstacle motions of the scene, the page's <script> element never closed early,
// meshes embedded or written beside the page byte for byte, and bad pages refused with a message.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include "apps/replay.hpp"
#include "nullspace/episode/episode.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSource = NULLSPACE_SOURCE_DIR;

std::vector<unsigned char> bytes_of(const std::string& s) {
  return {s.begin(), s.end()};
}

TEST(ReplayBase64, Rfc4648Vectors) {
  const std::pair<const char*, const char*> vectors[] = {{"", ""},
                                                         {"f", "Zg=="},
                                                         {"fo", "Zm8="},
                                                         {"foo", "Zm9v"},
                                                         {"foob", "Zm9vYg=="},
                                                         {"fooba", "Zm9vYmE="},
                                                         {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : vectors) {
    EXPECT_EQ(apps::base64_encode(bytes_of(plain)), coded);
    EXPECT_EQ(apps::base64_decode(coded), bytes_of(plain));
  }
}

TEST(ReplayBase64, RandomBytesRoundTripAndBadTextIsRefused) {
  std::mt19937 rng(7);
  for (int n = 0; n < 64; ++n) {
    std::vector<unsigned char> b(static_cast<std::size_t>(n));
    for (auto& x : b) x = static_cast<unsigned char>(rng());
    EXPECT_EQ(apps::base64_decode(apps::base64_encode(b)), b);
  }
  EXPECT_THROW(apps::base64_decode("Zm9"), std::runtime_error);
  EXPECT_THROW(apps::base64_decode("Zm9*"), std::runtime_error);
  EXPECT_THROW(apps::base64_decode("Z=9v"), std::runtime_error);
}

struct SceneRun {
  Scene scene;
  episode::Episode e;
};

SceneRun run_scene(const std::string& name, double time_limit) {
  SceneRun r{load_scene(kSource + "/world/scenes/" + name + ".yaml"), {}};
  episode::RunOverrides o;
  o.time_limit = time_limit;
  r.e = episode::run_episode(r.scene, episode::resolve_settings(r.scene, o));
  return r;
}

TEST(ReplayDocument, SeriesReadBackEqualTheRecord) {
  const SceneRun r = run_scene("crossing", 14);
  ASSERT_EQ(r.e.status, episode::EpisodeStatus::Finished);
  const apps::ReplayRun run{apps::run_label(r.e.record), &r.e.record, &r.e.metrics};
  const std::string html =
      apps::replay_page_html(apps::replay_document(r.scene, {&run, 1}, "t", apps::ReplayMeshes::Auto));
  // The URDF's closing tags are escaped inside the data: the element ends only where it should.
  const std::size_t open = html.find("id=\"nullspace-replay\">");
  ASSERT_NE(open, std::string::npos);
  const std::size_t close = html.find("</", open);
  EXPECT_EQ(html.compare(close, 9, "</script>"), 0);
  const json doc = apps::read_replay_page(html);
  EXPECT_EQ(doc["version"], 1);
  EXPECT_EQ(doc["robot"]["urdf"].get<std::string>(), test::read_file(r.scene.robot.urdf));
  EXPECT_FALSE(doc["robot"].contains("mesh_sources"));
  ASSERT_EQ(doc["runs"].size(), 1u);
  const json& s = doc["runs"][0]["series"];
  const auto t = apps::decode_replay_array(s["t"]);
  const auto q = apps::decode_replay_array(s["q"]);
  const auto p = apps::decode_replay_array(s["p_op"]);
  const auto c = apps::decode_replay_array(s["clearance"]);
  const auto a = apps::decode_replay_array(s["activation"]);
  const auto body = apps::decode_replay_array(s["closest_body"]);
  const auto& samples = r.e.record.samples;
  const int dof = r.scene.model.dof();
  ASSERT_EQ(t.values.size(), samples.size());
  ASSERT_EQ(q.shape.size(), 2u);
  EXPECT_EQ(q.shape[0], samples.size());
  EXPECT_EQ(q.shape[1], static_cast<std::size_t>(dof));
  bool avoided = false;
  for (std::size_t k = 0; k < samples.size(); ++k) {
    ASSERT_EQ(std::memcmp(&t.values[k], &samples[k].t, sizeof(double)), 0) << k;
    for (int j = 0; j < dof; ++j) ASSERT_EQ(q.values[k * dof + j], samples[k].q[j]) << k;
    for (int i = 0; i < 3; ++i) ASSERT_EQ(p.values[k * 3 + i], static_cast<float>(samples[k].p_op[i]));
    ASSERT_EQ(c.values[k], static_cast<float>(samples[k].min_clearance));
    ASSERT_EQ(body.values[k], samples[k].closest_body);
    ASSERT_EQ(a.values[k], static_cast<float>(samples[k].activations.at(1)));  // "avoidance"
    avoided = avoided || a.values[k] > 0.0;
  }
  EXPECT_TRUE(avoided) << "the crossing ball activates avoidance";
  // The closest pair's points are as far apart as the clearance says.
  const auto cp = apps::decode_replay_array(s["closest"]);
  for (std::size_t k = 0; k < samples.size(); k += 97) {
    if (samples[k].closest_body < 0 || samples[k].min_clearance <= 0.0) continue;
    const Eigen::Vector3d a0(cp.values[k * 6], cp.values[k * 6 + 1], cp.values[k * 6 + 2]);
    const Eigen::Vector3d b0(cp.values[k * 6 + 3], cp.values[k * 6 + 4], cp.values[k * 6 + 5]);
    EXPECT_NEAR((a0 - b0).norm(), samples[k].min_clearance, 1e-5) << k;
  }
  // Obstacles: the moving ball's waypoints as in the scene.
  ASSERT_EQ(doc["obstacles"].size(), r.scene.world.obstacles.size());
  for (std::size_t i = 0; i < r.scene.world.obstacles.size(); ++i) {
    const Obstacle& o = r.scene.world.obstacles[i];
    const json& d = doc["obstacles"][i];
    EXPECT_EQ(d["name"], o.name);
    EXPECT_EQ(d["known"], o.known);
    ASSERT_EQ(d["motion"].size(), o.motion.size());
    for (std::size_t w = 0; w < o.motion.size(); ++w) {
      EXPECT_EQ(d["motion"][w]["t"].get<double>(), o.motion[w].t);
      for (int k = 0; k < 3; ++k) EXPECT_EQ(d["motion"][w]["xyz"][k].get<double>(), o.motion[w].xyz[k]);
    }
  }
  EXPECT_TRUE(doc["runs"][0]["planned_path"].is_object()) << "hybrid has a plan";
  EXPECT_EQ(doc["runs"][0]["metrics"], r.e.metrics);
}

TEST(ReplayDocument, EventsNameTheContactTheStopAndTheReplans) {
  const SceneRun r = run_scene("crossing", 14);
  episode::RunRecord rec = r.e.record;
  rec.first_contact = episode::ContactEvent{0.5, 3, 1, -1, 0.002, Eigen::Vector3d(0.1, 0.2, 0.3)};
  rec.stop =
      episode::StopEvent{0.25, 4, 1, -1, 0.004, Eigen::Vector3d(0.3, 0.2, 0.1), Eigen::Vector3d::Zero(), {}};
  episode::ReplanEvent replan;
  replan.t = 0.4;
  replan.trigger = "plan blocked";
  replan.planned_at = 0.45;
  replan.status = "solved";
  replan.p_op = Eigen::Vector3d(0.5, 0.0, 0.4);
  rec.replans = {replan};
  const apps::ReplayRun run{"x", &rec, &r.e.metrics};
  const json doc = apps::replay_document(r.scene, {&run, 1}, "t", apps::ReplayMeshes::Auto);
  const json& events = doc["runs"][0]["events"];
  ASSERT_EQ(events.size(), 3u);
  EXPECT_EQ(events[0]["type"], "protective_stop");  // by time
  EXPECT_EQ(events[0]["link"], r.scene.model.bodies()[4].name);
  EXPECT_EQ(events[0]["obstacle"], r.scene.world.obstacles[1].name);
  EXPECT_EQ(events[1]["type"], "replan");
  EXPECT_EQ(events[1]["trigger"], "plan blocked");
  EXPECT_EQ(events[1]["status"], "solved");
  EXPECT_EQ(events[1]["planned_at"], 0.45);
  EXPECT_EQ(events[1]["point"], json({0.5, 0.0, 0.4}));
  EXPECT_EQ(events[2]["type"], "first_contact");
  EXPECT_EQ(events[2]["point"], json({0.1, 0.2, 0.3}));
}

TEST(ReplayDocument, MeshesEmbeddedOrWrittenBesideThePageByteForByte) {
  const SceneRun r = run_scene("panda_meshes", 0.05);
  const apps::ReplayRun run{"x", &r.e.record, &r.e.metrics};
  const json embedded = apps::replay_document(r.scene, {&run, 1}, "t", apps::ReplayMeshes::Auto);
  ASSERT_EQ(embedded["robot"]["meshes"].size(), 8u);
  for (const auto& [uri, data] : embedded["robot"]["meshes"].items()) {
    const std::string file = kSource + "/robots/real/" + uri;
    const std::vector<unsigned char> bytes = apps::base64_decode(data.get<std::string>());
    EXPECT_EQ(std::string(bytes.begin(), bytes.end()), test::read_file(file)) << uri;
  }
  test::TempDir dir;
  const json files = apps::replay_document(r.scene, {&run, 1}, "t", apps::ReplayMeshes::Files);
  EXPECT_TRUE(files["robot"]["meshes"].empty());
  apps::write_replay_page(dir.file("replay.html"), files, "-o");
  ASSERT_EQ(files["robot"]["mesh_files"].size(), 8u);
  for (const auto& [uri, name] : files["robot"]["mesh_files"].items()) {
    EXPECT_EQ(test::read_file(dir.file(name.get<std::string>())),
              test::read_file(kSource + "/robots/real/" + uri));
  }
  const json page = apps::read_replay_page(test::read_file(dir.file("replay.html")));
  EXPECT_FALSE(page["robot"].contains("mesh_sources")) << "no local paths in the page";
}

TEST(ReplayDocument, BadPagesAreRefusedWithAMessage) {
  EXPECT_THROW(apps::read_replay_page("<html></html>"), std::runtime_error);
  EXPECT_THROW(
      apps::read_replay_page(R"(<script type="application/json" id="nullspace-replay">{"a": </script>)"),
      std::runtime_error);
  EXPECT_THROW(apps::read_replay_page(
                   R"(<script type="application/json" id="nullspace-replay">{"format": "x"}</script>)"),
               std::runtime_error);
  EXPECT_THROW(apps::decode_replay_array(json{{"dtype", "float64"}, {"shape", {2}}, {"base64", "AAAA"}}),
               std::runtime_error);
  EXPECT_THROW(apps::decode_replay_array(json{{"dtype", "int8"}, {"shape", {3}}, {"base64", "AAAA"}}),
               std::runtime_error);
}

}  // namespace
}  // namespace nullspace
