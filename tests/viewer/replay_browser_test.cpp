// The replay pages in a real browser: headless Chromium driven by puppeteer-core (browser.cjs).
// Each page loads from file:// (or from `nullspace view` over HTTP) with no console error and no
// failed request; seeking to several times, the viewer's link frames equal forward kinematics of
// the run's q at the sample it shows (1e-6), moving obstacles are where the scene puts them, the
// pixel a link origin projects to changes when the robot is hidden (the robot is drawn there),
// and two times give different pictures. For primitives, a URDF with STL and OBJ meshes the test
// writes, the real-world Panda with its DAE meshes (embedded, and as files served by `view`), and
// compare's side-by-side page.
#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "apps/replay.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/scene.hpp"
#include "run_command.hpp"
#include "temp_dir.hpp"

namespace nullspace {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSource = NULLSPACE_SOURCE_DIR;

std::string scene_file(const std::string& name) {
  return kSource + "/world/scenes/" + name + ".yaml";
}

bool have_browser() {
  const char* c = std::getenv("CHROMIUM");
  return fs::exists(c ? c : "/usr/bin/chromium");
}

/// Drives `url` in the browser; returns browser.cjs's result.
json drive(const test::TempDir& dir, const std::string& url, const json& request) {
  const std::string req = dir.write("request.json", request.dump());
  const std::string res = dir.file("result.json");
  fs::remove(res);
  const auto r = test::run_shell("NODE_PATH='" + std::string(NULLSPACE_NODE_MODULES) + "' node '" + kSource +
                                 "/tests/viewer/browser.cjs' '" + url + "' '" + req + "' '" + res + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  if (r.status != 0) return json::object();
  return json::parse(test::read_file(res));
}

struct Page {
  json doc;
  std::vector<std::vector<double>> t;  // per run
  std::vector<std::vector<double>> q;  // per run, row-major n × dof
};

Page read_page(const std::string& path) {
  Page p;
  p.doc = apps::read_replay_page(test::read_file(path));
  for (const json& run : p.doc["runs"]) {
    p.t.push_back(apps::decode_replay_array(run["series"]["t"]).values);
    p.q.push_back(apps::decode_replay_array(run["series"]["q"]).values);
  }
  return p;
}

/// The sample a time shows: the last at or before it (the first before the first).
std::size_t expected_index(const std::vector<double>& t, double time) {
  std::size_t k = 0;
  while (k + 1 < t.size() && t[k + 1] <= time) ++k;
  return k;
}

/// Checks the frames, obstacles and probes of a browser result against the scene and the page.
void check_views(const json& result, const Page& page, const Scene& scene, int min_probes) {
  ASSERT_TRUE(result.contains("times"));
  EXPECT_TRUE(result["console_errors"].empty()) << result["console_errors"].dump();
  EXPECT_TRUE(result["page_errors"].empty()) << result["page_errors"].dump();
  EXPECT_TRUE(result["failed_requests"].empty()) << result["failed_requests"].dump();
  EXPECT_TRUE(result["error"].is_null()) << result["error"].dump();
  EXPECT_TRUE(result["notices"].empty()) << result["notices"].dump();
  const int dof = scene.model.dof();
  RobotData data(scene.model);
  for (const json& at : result["times"]) {
    const double time = at["t"].get<double>();
    ASSERT_EQ(at["runs"].size(), page.t.size());
    for (std::size_t r = 0; r < page.t.size(); ++r) {
      const json& view = at["runs"][r];
      const std::size_t k = expected_index(page.t[r], time);
      ASSERT_EQ(view["index"].get<std::size_t>(), k) << "run " << r << " at t = " << time;
      const Eigen::Map<const Eigen::VectorXd> q(page.q[r].data() + k * dof, dof);
      forward_kinematics(scene.model, data, q);
      int compared = 0;
      for (const auto& [link, m] : view["frames"].items()) {
        const int f = scene.model.frame_index(link);
        if (f < 0) continue;
        const Transform X = frame_pose(scene.model, data, f);
        for (int row = 0; row < 3; ++row) {
          EXPECT_NEAR(m[12 + row].get<double>(), X.p[row], 1e-6) << link << " at t = " << time;
          for (int col = 0; col < 3; ++col)
            EXPECT_NEAR(m[4 * col + row].get<double>(), X.R(row, col), 1e-6) << link << " at t = " << time;
        }
        ++compared;
      }
      EXPECT_EQ(compared, static_cast<int>(scene.model.frames().size()))
          << "every link has a frame in the viewer";
      for (const Obstacle& o : scene.world.obstacles) {
        ASSERT_TRUE(view["obstacles"].contains(o.name)) << o.name;
        const Eigen::Vector3d p = o.pose_at(page.t[r][k]).p;
        for (int i = 0; i < 3; ++i)
          EXPECT_NEAR(view["obstacles"][o.name][i].get<double>(), p[i], 1e-9) << o.name << " at t = " << time;
      }
      int drawn = 0;
      for (const json& probe : view["probes"]) {
        if (!probe["shown"].is_null() && probe["shown"] != probe["hidden"]) ++drawn;
      }
      EXPECT_GE(drawn, min_probes) << "robot pixels at t = " << time << ": " << view["probes"].dump();
    }
  }
  // Different times, different pictures.
  const auto& times = result["times"];
  ASSERT_GE(times.size(), 2u);
  int differ = 0;
  for (std::size_t i = 0; i < times.front()["grid"].size(); ++i)
    differ += times.front()["grid"][i] != times.back()["grid"][i];
  EXPECT_GT(differ, 3) << "the first and the last time look alike";
}

json request_for(const Page& page, const std::vector<std::string>& probes,
                 const json& screenshots = json::array()) {
  double duration = 0.0;
  for (const auto& t : page.t) duration = std::max(duration, t.back());
  // Times between samples, on samples, and past the end.
  return {{"times", {0.0, 0.2 * duration + 0.0004, 0.5 * duration, 0.8 * duration - 0.0007, duration + 1.0}},
          {"probe_links", probes},
          {"screenshots", screenshots}};
}

class ReplayBrowserTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!have_browser()) GTEST_SKIP() << "no Chromium (/usr/bin/chromium or $CHROMIUM)";
  }
  test::TempDir dir;
};

TEST_F(ReplayBrowserTest, PrimitiveRobotWithMovingObstacleFromFile) {
  const std::string out = dir.file("crossing");
  const auto r = test::run_nullspace("run " + scene_file("crossing") + " -o '" + out + "'");
  ASSERT_EQ(r.status, 0) << r.err;
  const Scene scene = load_scene(scene_file("crossing"));
  const Page page = read_page(out + "/replay.html");
  const json result =
      drive(dir, "file://" + out + "/replay.html",
            request_for(page, {"panda_link2", "panda_link3", "panda_link4", "panda_link5", "panda_link6"}));
  check_views(result, page, scene, 3);
}

TEST_F(ReplayBrowserTest, UrdfWithStlAndObjMeshesTheTestWrites) {
  // A cube as binary-free ASCII STL, and an OBJ box, as the visuals of a two-joint arm.
  std::string stl = "solid cube\n";
  const double s = 0.05;
  const double v[8][3] = {{-s, -s, -s}, {s, -s, -s}, {s, s, -s}, {-s, s, -s},
                          {-s, -s, s},  {s, -s, s},  {s, s, s},  {-s, s, s}};
  const int faces[12][3] = {{0, 2, 1}, {0, 3, 2}, {4, 5, 6}, {4, 6, 7}, {0, 1, 5}, {0, 5, 4},
                            {1, 2, 6}, {1, 6, 5}, {2, 3, 7}, {2, 7, 6}, {3, 0, 4}, {3, 4, 7}};
  for (const auto& f : faces) {
    stl += " facet normal 0 0 0\n  outer loop\n";
    for (int i : f)
      stl += "   vertex " + std::to_string(v[i][0]) + " " + std::to_string(v[i][1]) + " " +
             std::to_string(v[i][2]) + "\n";
    stl += "  endloop\n endfacet\n";
  }
  stl += "endsolid cube\n";
  dir.write("robot/meshes/cube.stl", stl);
  std::string obj;
  for (const auto& p : v)
    obj += "v " + std::to_string(p[0] * 0.8) + " " + std::to_string(p[1] * 0.8) + " " +
           std::to_string(p[2] * 3) + "\n";
  for (const auto& f : faces)
    obj += "f " + std::to_string(f[0] + 1) + " " + std::to_string(f[1] + 1) + " " + std::to_string(f[2] + 1) +
           "\n";
  dir.write("robot/meshes/bar.obj", obj);
  const std::string link =
      R"(<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>)";
  dir.write(
      "robot/arm.urdf",
      R"(<?xml version="1.0"?>
<robot name="mesh_arm">
  <link name="base">)" +
          link +
          R"(<visual><geometry><mesh filename="package://mesh_arm/meshes/cube.stl"/></geometry></visual>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="upper">)" +
          link +
          R"(<visual><origin xyz="0 0 0.15"/><geometry><mesh filename="meshes/bar.obj"/></geometry></visual>
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.08 0.08 0.3"/></geometry></collision></link>
  <link name="fore">)" +
          link +
          R"(<visual><origin xyz="0 0 0.15"/><geometry><mesh filename="meshes/bar.obj"/></geometry></visual>
    <collision><origin xyz="0 0 0.15"/><geometry><box size="0.08 0.08 0.3"/></geometry></collision></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="upper"/><origin xyz="0 0 0.05"/>
    <axis xyz="0 1 0"/><limit lower="-2" upper="2" velocity="1.5" effort="50"/></joint>
  <joint name="j2" type="revolute"><parent link="upper"/><child link="fore"/><origin xyz="0 0 0.3"/>
    <axis xyz="0 1 0"/><limit lower="-2.5" upper="2.5" velocity="1.5" effort="50"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="fore"/><child link="tip"/><origin xyz="0 0 0.3"/></joint>
</robot>
)");
  const std::string scene_path = dir.write("scene.yaml", R"(name: mesh-arm
robot:
  urdf: robot/arm.urdf
  packages: {mesh_arm: robot}
  tip: tip
  start: [0.3, 0.6]
goal:
  joints: [-0.6, 1.1]
  axes: [x, z]
  tolerance: {position: 0.01}
world:
  bounds: {min: [-1, -1, -0.2], max: [1, 1, 1]}
  obstacles:
    - {name: post, shape: cylinder, radius: 0.03, length: 0.3, pose: {xyz: [0.45, 0.3, 0.4]}}
)");
  const std::string out = dir.file("out");
  const auto r = test::run_nullspace("run '" + scene_path + "' --strategy local -o '" + out + "'");
  ASSERT_TRUE(r.status == 0 || r.status == 3) << r.err;
  const Scene scene = load_scene(scene_path);
  const Page page = read_page(out + "/replay.html");
  ASSERT_EQ(page.doc["robot"]["meshes"].size(), 2u) << "both mesh files are embedded";
  const json result =
      drive(dir, "file://" + out + "/replay.html", request_for(page, {"base", "upper", "fore"}));
  check_views(result, page, scene, 2);
}

TEST_F(ReplayBrowserTest, RealPandaWithDaeMeshesEmbedded) {
  const std::string out = dir.file("panda");
  const auto r =
      test::run_nullspace("run " + scene_file("panda_meshes") + " --time-limit 1.5 -o '" + out + "'");
  ASSERT_TRUE(r.status == 0 || r.status == 3) << r.err;
  const Scene scene = load_scene(scene_file("panda_meshes"));
  const Page page = read_page(out + "/replay.html");
  EXPECT_EQ(page.doc["robot"]["meshes"].size(), 8u) << "the eight visual DAE files are embedded";
  const json result =
      drive(dir, "file://" + out + "/replay.html",
            request_for(page, {"panda_link1", "panda_link2", "panda_link3", "panda_link4", "panda_link5"}));
  check_views(result, page, scene, 3);
}

TEST_F(ReplayBrowserTest, MeshFilesBesideThePageServedByView) {
  const std::string out = dir.file("panda");
  const auto r = test::run_nullspace("run " + scene_file("panda_meshes") +
                                     " --time-limit 1 --replay-meshes files -o '" + out + "'");
  ASSERT_TRUE(r.status == 0 || r.status == 3) << r.err;
  const Scene scene = load_scene(scene_file("panda_meshes"));
  const Page page = read_page(out + "/replay.html");
  EXPECT_TRUE(page.doc["robot"]["meshes"].empty());
  ASSERT_EQ(page.doc["robot"]["mesh_files"].size(), 8u);
  for (const auto& [uri, file] : page.doc["robot"]["mesh_files"].items())
    EXPECT_TRUE(fs::is_regular_file(out + "/" + file.get<std::string>())) << file;

  // From file:// the page says what it needs instead of failing silently.
  const json local = drive(dir, "file://" + out + "/replay.html", request_for(page, {}));
  ASSERT_TRUE(local.contains("notices"));
  ASSERT_FALSE(local["notices"].empty());
  EXPECT_NE(local["notices"][0].get<std::string>().find("nullspace view"), std::string::npos);

  // Served by `nullspace view`, the meshes load.
  const std::string log = dir.file("view.log");
  const auto start = test::run_shell("'" + std::string(NULLSPACE_BINARY) + "' view '" + out +
                                     "' --port 0 >'" + log + "' 2>&1 & echo $!");
  const int pid = std::stoi(start.out);
  std::string address;
  for (int i = 0; i < 200 && address.empty(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(25));
    const std::string text = test::read_file(log);
    const auto at = text.find("http://127.0.0.1:");
    if (at != std::string::npos) address = text.substr(at, text.find('/', at + 7) - at);
  }
  ASSERT_FALSE(address.empty()) << test::read_file(log);
  const json served =
      drive(dir, address + "/replay.html",
            request_for(page, {"panda_link1", "panda_link2", "panda_link3", "panda_link4", "panda_link5"}));
  // Outside the folder is refused.
  const auto escape = test::run_shell("curl -s -o /dev/null -w '%{http_code}' --path-as-is '" + address +
                                      "/../../etc/passwd'");
  kill(pid, SIGTERM);
  check_views(served, page, scene, 3);
  if (escape.status == 0) {
    EXPECT_EQ(escape.out, "400");
  }
}

TEST_F(ReplayBrowserTest, CompareSideBySidePage) {
  const std::string out = dir.file("compare");
  const auto r = test::run_nullspace("compare " + scene_file("crossing") +
                                     " --strategies global,hybrid --avoidance exact -o '" + out + "'");
  ASSERT_TRUE(r.status == 0 || r.status == 3) << r.err;
  const std::string page_path = out + "/crossing/replay.html";
  ASSERT_TRUE(fs::exists(page_path)) << r.out;
  const Scene scene = load_scene(scene_file("crossing"));
  const Page page = read_page(page_path);
  ASSERT_EQ(page.t.size(), 2u) << "one run per strategy";
  const json result =
      drive(dir, "file://" + page_path, request_for(page, {"panda_link3", "panda_link4", "panda_link5"}));
  check_views(result, page, scene, 2);
  ASSERT_EQ(result["runs"].size(), 2u);
}

}  // namespace
}  // namespace nullspace
