// The study's library part (episode/study.hpp): the spec's validation, the problems and their
// seeds, the run configurations, Wilson's interval and the aggregates.
#include "nullspace/episode/study.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>
#include <string>

#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/planning/problem_generator.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/sensing.hpp"
#include "temp_dir.hpp"

namespace nullspace::episode {
namespace {

const std::string kPanda = std::string(NULLSPACE_SOURCE_DIR) + "/models/urdf/panda.urdf";

// A folder of this test process's own (ctest runs each test as a process of its own).
const test::TempDir& temp() {
  static const test::TempDir dir;
  return dir;
}

std::string write_spec(const std::string& name, const std::string& text) {
  return temp().write(name, text);
}

std::string minimal(const std::string& extra = "") {
  return "name: t\nrobot: {urdf: " + kPanda + ", tip: panda_link8}\nfamilies: {crossing: 2, surprise: 3}\n" +
         extra;
}

// The message of the InputError that loading `text` throws ("" if none).
std::string error_of(const std::string& text) {
  try {
    load_study_spec(write_spec("bad_spec.yaml", text));
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(WilsonInterval, MatchesTheScoreIntervalAtKnownValues) {
  // Wilson (1927); the same values as statsmodels' proportion_confint(method="wilson").
  const Interval a = wilson_interval(0, 10), b = wilson_interval(5, 10), c = wilson_interval(10, 10),
                 d = wilson_interval(18, 30);
  EXPECT_NEAR(a.low, 0.0, 1e-12);
  EXPECT_NEAR(a.high, 0.2775328, 1e-7);
  EXPECT_NEAR(b.low, 0.2365931, 1e-7);
  EXPECT_NEAR(b.high, 0.7634069, 1e-7);
  EXPECT_NEAR(c.low, 0.7224672, 1e-7);
  EXPECT_NEAR(c.high, 1.0, 1e-12);
  EXPECT_NEAR(d.low, 0.4232036, 1e-7);
  EXPECT_NEAR(d.high, 0.7540937, 1e-7);
  const Interval none = wilson_interval(0, 0);
  EXPECT_EQ(none.low, 0.0);
  EXPECT_EQ(none.high, 1.0);
}

TEST(WilsonInterval, CoversTheTrueRateAboutNinetyFivePercentOfTheTime) {
  // Binomial draws at p = 0.3, n = 100: the 95 % interval holds p in 93–97 % of 4000 studies
  // (the Wilson interval's coverage at this n and p is 94.6 %, Brown, Cai & DasGupta 2001).
  std::mt19937_64 rng(7);
  std::binomial_distribution<int> draw(100, 0.3);
  int covered = 0;
  const int studies = 4000;
  for (int i = 0; i < studies; ++i) {
    const Interval ci = wilson_interval(draw(rng), 100);
    covered += ci.low <= 0.3 && 0.3 <= ci.high;
  }
  EXPECT_GT(covered, 0.93 * studies);
  EXPECT_LT(covered, 0.97 * studies);
}

TEST(Quantile, InterpolatesBetweenOrderStatistics) {
  EXPECT_DOUBLE_EQ(quantile({3.0, 1.0, 2.0}, 0.5), 2.0);
  EXPECT_DOUBLE_EQ(quantile({1.0, 2.0, 3.0, 4.0}, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(quantile({1.0, 2.0, 3.0, 4.0, 5.0}, 0.05), 1.2);
  EXPECT_DOUBLE_EQ(quantile({}, 0.5), 0.0);
}

TEST(StudySpec, ReadsTheFileWithItsDefaults) {
  const StudySpec s = load_study_spec(write_spec("spec.yaml", minimal()));
  EXPECT_EQ(s.name, "t");
  EXPECT_EQ(s.seed, 1u);
  ASSERT_EQ(s.families.size(), 2u);  // in the families' order, not the file's
  EXPECT_EQ(s.families[0].first, ProblemFamily::Surprise);
  EXPECT_EQ(s.families[0].second, 3);
  EXPECT_EQ(s.families[1].first, ProblemFamily::Crossing);
  EXPECT_EQ(s.strategies, (std::vector<std::string>{"global", "local", "hybrid"}));
  ASSERT_EQ(s.methods.size(), 1u);
  EXPECT_EQ(s.methods[0].first, "kinematic");
  EXPECT_EQ(s.sensing, "exact");
  EXPECT_TRUE(s.sensing_yaml.empty());
  EXPECT_EQ(s.digest.size(), 16u);
  // Another seed, another digest (results of one are never reused for the other).
  EXPECT_NE(load_study_spec(write_spec("spec2.yaml", minimal("seed: 2\n"))).digest, s.digest);
}

TEST(StudySpec, FaultSetsAreReadCheckedAndMultiplyTheMethods) {
  const StudySpec none = load_study_spec(write_spec("spec.yaml", minimal()));
  const StudySpec s = load_study_spec(
      write_spec("faults.yaml", minimal("methods: {kinematic: [exact]}\nfaults:\n  nominal: []\n"
                                        "  drop: [\"sensor-dropout:at=1,for=0.2\", \"latency:ticks=2\"]\n"
                                        "  miss: [\"missed-obstacle:obstacle=surprise\"]\n")));
  ASSERT_EQ(s.faults.size(), 3u);
  EXPECT_EQ(s.faults[1].first, "drop");
  EXPECT_EQ(s.faults[1].second, (std::vector<std::string>{"sensor-dropout:at=1,for=0.2", "latency:ticks=2"}));
  EXPECT_NE(s.digest,
            load_study_spec(write_spec("s2.yaml", minimal("methods: {kinematic: [exact]}\n"))).digest);
  const std::vector<StudyMethod> methods = study_methods(s);
  ASSERT_EQ(methods.size(), 3u * 3u);  // global, local, hybrid × three sets
  EXPECT_EQ(methods[1].id(), "global-kinematic-none+drop");
  EXPECT_TRUE(methods[1].matches(
      {{"strategy", "global"}, {"controller", "kinematic"}, {"avoidance", "none"}, {"fault", "drop"}}));
  EXPECT_FALSE(
      methods[1].matches({{"strategy", "global"}, {"controller", "kinematic"}, {"avoidance", "none"}}));
  EXPECT_EQ(study_methods(none)[0].id(), "global-kinematic-none");  // without faults: as before
  // Bad sets and bad faults: one positioned line each.
  for (const char* bad : {"faults: []\n", "faults: {}\n", "faults: {a: x}\n", "faults: {\"a b\": []}\n",
                          "faults: {a: [\"nope\"]}\n", "faults: {a: [sensor-dropout:at=1,for=0.2]}\n",
                          "faults: {a: [\"frozen-encoder:joint=elbow\"]}\n", "faults: {a: [], a: []}\n"}) {
    SCOPED_TRACE(bad);
    const std::string e = error_of(minimal(bad));
    EXPECT_NE(e.find("bad_spec.yaml:"), std::string::npos) << e;
    EXPECT_NE(e.find("faults"), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}

TEST(StudySpec, TheUrdfIsRelativeToTheSpecFile) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(temp().path()) / "a" / "b";
  fs::create_directories(dir);
  const fs::path rel = fs::path(kPanda).lexically_relative(dir);
  std::ofstream(dir / "s.yaml") << "name: t\nrobot: {urdf: " << rel.string()
                                << "}\nfamilies: {surprise: 1}\n";
  const StudySpec s = load_study_spec((dir / "s.yaml").string());
  EXPECT_TRUE(fs::equivalent(s.urdf, kPanda));
}

TEST(StudySpec, BadInputIsOnePositionedError) {
  struct Case {
    std::string text, expected;
  };
  const std::vector<Case> cases{
      {minimal("colour: red\n"), ":4:1: study spec: unknown key 'colour'"},
      {"name: t\nrobot: {urdf: " + kPanda + "}\nfamilies: {surprize: 3}\n",
       ":3:12: families: unknown key 'surprize'"},
      {"name: t\nrobot: {urdf: " + kPanda + "}\nfamilies: {surprise: -1}\n", ":3:22: families.surprise"},
      {"name: t\nrobot: {urdf: " + kPanda + "}\nfamilies: {surprise: 0}\n", "at least one family"},
      {minimal("methods: {kinematic: [exact, virtual-force]}\n"), "unknown value 'virtual-force'"},
      {minimal("strategies: [hybrid, hybrid]\n"), "'hybrid' twice"},
      {minimal("sensing: lidar\n"), ":4:10: sensing: unknown value 'lidar'"},
      {"name: a/b\nrobot: {urdf: " + kPanda + "}\nfamilies: {surprise: 1}\n", ":1:7: name"},
      {"name: t\nrobot: {urdf: nowhere.urdf}\nfamilies: {surprise: 1}\n", ":2:15: robot.urdf: cannot load"},
      {"name: t\nrobot: {urdf: " + kPanda + ", tip: hand}\nfamilies: {surprise: 1}\n", "no link 'hand'"},
      {minimal("time_limit: 0\n"), ":4:13: time_limit"},
      {"name: t\nfamilies: {surprise: 1}\n", "robot"},
      // The fuzzer's finding: a name that is not UTF-8 reached the JSON writer of the spec's digest.
      {"name: pa\xff"
       "nda\nrobot: {urdf: " +
           kPanda + "}\nfamilies: {surprise: 1}\n",
       ":1:9: byte 0xff is not UTF-8 text"},
  };
  for (const Case& c : cases) {
    const std::string e = error_of(c.text);
    EXPECT_NE(e.find("bad_spec.yaml"), std::string::npos) << c.text << "\n→ " << e;
    EXPECT_NE(e.find(c.expected), std::string::npos) << c.text << "\n→ " << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  }
}

TEST(JsonText, WritesABadByteAsTheReplacementCharacterInsteadOfThrowing) {
  const nlohmann::json j = {{"file", std::string("a\xff"
                                                 "b")},
                            {"n", 1}};
  EXPECT_THROW((void)j.dump(), nlohmann::json::type_error);
  EXPECT_EQ(episode::json_text(j),
            "{\"file\":\"a\xef\xbf\xbd"
            "b\",\"n\":1}");
  EXPECT_EQ(episode::json_text(j, 1),
            "{\n \"file\": \"a\xef\xbf\xbd"
            "b\",\n \"n\": 1\n}");
  EXPECT_EQ(episode::settings_digest(j).size(), 16u);
}

TEST(StudyProblems, EachFamilyHasItsCountAndProblemKSharesItsSeedAcrossFamilies) {
  const StudySpec s = load_study_spec(write_spec("spec.yaml", minimal("seed: 3\n")));
  const std::vector<StudyProblem> p = study_problems(s);
  ASSERT_EQ(p.size(), 5u);
  std::set<std::string> ids;
  for (std::size_t i = 0; i < p.size(); ++i) {
    EXPECT_EQ(p[i].index, static_cast<int>(i));
    ids.insert(p[i].id);
    EXPECT_EQ(p[i].seed, (3ull << 32) + (static_cast<std::uint64_t>(p[i].k) << 16));
  }
  EXPECT_EQ(ids.size(), 5u);
  EXPECT_EQ(p[0].id, "surprise-0000");
  EXPECT_EQ(p[3].id, "crossing-0000");
  EXPECT_EQ(p[3].seed, p[0].seed);  // paired: same start, goal and known boxes
  EXPECT_NE(p[1].seed, p[0].seed);
}

// `sensing: octomap` without a pose: the depth sensor the study places must see what the
// problems put near the robot. The whole ball the robot can reach (about its base, radius the
// sum of its joint offsets) lies inside the field of view and within the range, and so does
// every unknown ball of the generated surprise and crossing problems that comes within it (the
// crossing ball at each waypoint of its path).
TEST(StudyProblems, TheDefaultDepthSensorSeesEveryUnknownObstacle) {
  const StudySpec s = load_study_spec(write_spec("octomap.yaml", minimal("sensing: octomap\n")));
  int checked = 0;
  for (const StudyProblem& p : study_problems(s)) {
    const GeneratedProblem g = generate_problem(problem_spec(s, p.family, temp().path()), p.seed);
    const Scene scene = load_scene_from_string(study_scene_yaml(s, g), temp().file(p.id + ".yaml"));
    const SensingSettings sensing = sensing_from_scene(scene);
    ASSERT_EQ(sensing.mode, SensingMode::Octomap);
    const double half_h = 0.5 * sensing.fov_h_deg * M_PI / 180.0,
                 half_v = 0.5 * sensing.fov_v_deg * M_PI / 180.0;
    // A ball (centre c, radius r) wholly in view: in front, within range, inside both angles.
    auto in_view = [&](const Eigen::Vector3d& c, double r) {
      const Eigen::Vector3d v = sensing.X_WS.R.transpose() * (c - sensing.X_WS.p);  // sensor frame
      if (v.x() <= 0.0 || v.norm() + r > sensing.range || r >= v.norm()) return false;
      const double spread = std::asin(r / v.norm());
      return std::abs(std::atan2(v.y(), v.x())) + spread <= half_h &&
             std::abs(std::atan2(v.z(), v.x())) + spread <= half_v;
    };
    double reach = 0.0;
    for (const auto& b : scene.model.bodies()) reach += b.X_PJ.p.norm();
    const Eigen::Vector3d base = scene.robot.X_WR.p;
    EXPECT_TRUE(in_view(base, reach)) << p.id << ": the reachable ball is not all in view";
    for (const Obstacle& o : scene.world.obstacles) {
      if (o.known) continue;
      std::vector<Eigen::Vector3d> where = {o.X_WO.p};
      for (const MotionWaypoint& w : o.motion) where.push_back(w.xyz);
      for (const Eigen::Vector3d& c : where) {
        if ((c - base).norm() - o.radius > reach) continue;  // out of the robot's reach
        EXPECT_TRUE(in_view(c, o.radius)) << p.id << ": " << o.name << " at " << c.transpose();
        ++checked;
      }
    }
  }
  EXPECT_GE(checked, 5);  // at least one position of each problem's unknown ball
}

TEST(StudyMethods, GlobalOncePerControllerTheOthersWithEveryMethod) {
  const StudySpec s = load_study_spec(
      write_spec("spec.yaml", minimal("methods: {dynamic: [impedance], kinematic: [redefined, exact]}\n")));
  std::vector<std::string> ids;
  for (const StudyMethod& m : study_methods(s)) ids.push_back(m.id());
  EXPECT_EQ(ids, (std::vector<std::string>{"global-kinematic-none", "global-dynamic-none",
                                           "local-kinematic-redefined", "local-kinematic-exact",
                                           "local-dynamic-impedance", "hybrid-kinematic-redefined",
                                           "hybrid-kinematic-exact", "hybrid-dynamic-impedance"}));
}

TEST(StudyAggregates, CountsEachCellAndAllFamilies) {
  const StudySpec s = load_study_spec(
      write_spec("spec.yaml", minimal("strategies: [hybrid]\nmethods: {kinematic: [exact]}\n")));
  nlohmann::json runs = nlohmann::json::array();
  auto run = [&](const char* family, bool success, const char* reason, double clearance, double duration) {
    runs.push_back({{"family", family},
                    {"strategy", "hybrid"},
                    {"controller", "kinematic"},
                    {"avoidance", "exact"},
                    {"success", success},
                    {"collided", std::string(reason) == "collision"},
                    {"protective_stop", std::string(reason) == "protective stop"},
                    {"end_reason", reason},
                    {"min_clearance_m", clearance},
                    {"duration_s", duration}});
  };
  run("surprise", true, "goal reached", 0.02, 3.0);
  run("surprise", false, "collision", -0.001, 2.0);
  run("surprise", false, "time limit", 0.03, 10.0);
  run("crossing", true, "goal reached", 0.01, 4.0);
  run("crossing", false, "protective stop", 0.005, 1.0);
  const nlohmann::json a = study_aggregates(runs, s);
  ASSERT_EQ(a.size(), 3u);  // surprise, crossing, all
  EXPECT_EQ(a[0]["family"], "surprise");
  EXPECT_EQ(a[0]["n"], 3);
  EXPECT_EQ(a[0]["successes"], 1);
  EXPECT_EQ(a[0]["collisions"], 1);
  EXPECT_EQ(a[0]["time_limits"], 1);
  EXPECT_DOUBLE_EQ(a[0]["min_clearance_median_m"].get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(a[0]["duration_median_s"].get<double>(), 3.0);
  EXPECT_EQ(a[1]["family"], "crossing");
  EXPECT_EQ(a[1]["protective_stops"], 1);
  EXPECT_EQ(a[2]["family"], "all");
  EXPECT_EQ(a[2]["n"], 5);
  EXPECT_EQ(a[2]["successes"], 2);
  EXPECT_DOUBLE_EQ(a[2]["success_rate"].get<double>(), 0.4);
  const Interval ci = wilson_interval(2, 5);
  EXPECT_DOUBLE_EQ(a[2]["ci_low"].get<double>(), ci.low);
  EXPECT_DOUBLE_EQ(a[2]["ci_high"].get<double>(), ci.high);
  EXPECT_DOUBLE_EQ(a[2]["min_clearance_p5_m"].get<double>(),
                   quantile({0.02, -0.001, 0.03, 0.01, 0.005}, 0.05));
}

}  // namespace
}  // namespace nullspace::episode
