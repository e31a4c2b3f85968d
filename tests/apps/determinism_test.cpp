// Same seed, same bytes (docs/reliability.md): `plan`'s PATH.json, `run`'s metrics.json,
// timeseries.csv and path.json, and `compare`'s runs whatever --jobs, with the wall-clock figures
// (plan_time_s, wall_time_s, control_step_us, timing.csv) the only thing that may differ.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "run_command.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

std::string scene(const std::string& name) {
  return std::string("'") + test::source_path("world/scenes/" + name + ".yaml") + "'";
}

/// The file's JSON without its wall-clock keys (wall_time_s, control_step_us, and the planner's
/// plan_time_s, solve_time_s, simplify_time_s, parameterize_time_s), as text.
std::string without_wall_clock(const std::string& path) {
  nlohmann::json j = nlohmann::json::parse(test::read_file(path));
  for (const char* k : {"plan_time_s", "solve_time_s", "simplify_time_s", "parameterize_time_s",
                        "wall_time_s", "control_step_us"})
    j.erase(k);
  return j.dump(1);
}

TEST(Determinism, PlanWritesTheSamePathForTheSameSeed) {
  const std::string base = testing::TempDir() + "/determinism-plan";
  std::filesystem::remove_all(base);
  std::filesystem::create_directories(base);
  std::vector<std::string> paths;
  for (const char* name : {"a", "b"}) {
    const std::string out = base + "/" + name + ".json";
    const auto r = test::run_nullspace("plan " + scene("shelf") + " --seed 5 -o '" + out + "'");
    ASSERT_EQ(r.status, 0) << r.err;
    paths.push_back(out);
  }
  // Not EXPECT_EQ on the texts: a difference would print two whole paths.
  EXPECT_TRUE(without_wall_clock(paths[0]) == without_wall_clock(paths[1]));
}

TEST(Determinism, RunWritesTheSameBytesForTheSameSeedAtBothLevels) {
  // A moving unknown obstacle (crossing) and a static one (surprise), hybrid, both controllers.
  for (const char* args : {"crossing --strategy hybrid --controller kinematic",
                           "surprise --strategy hybrid --controller dynamic --avoidance virtual-force"}) {
    const std::string text(args);
    const std::string name = text.substr(0, text.find(' '));
    const std::string rest = text.substr(text.find(' '));
    std::vector<std::string> dirs;
    for (const char* k : {"1", "2"}) {
      const std::string dir = testing::TempDir() + "/determinism-run-" + name + "-" + k;
      std::filesystem::remove_all(dir);
      const auto r = test::run_nullspace("run " + scene(name) + rest + " --seed 3 -o '" + dir + "'");
      ASSERT_TRUE(r.status == 0 || r.status == 3) << r.err;
      dirs.push_back(dir);
    }
    EXPECT_TRUE(test::read_file(dirs[0] + "/timeseries.csv") == test::read_file(dirs[1] + "/timeseries.csv"))
        << args;
    EXPECT_EQ(without_wall_clock(dirs[0] + "/metrics.json"), without_wall_clock(dirs[1] + "/metrics.json"))
        << args;
    EXPECT_TRUE(without_wall_clock(dirs[0] + "/path.json") == without_wall_clock(dirs[1] + "/path.json"))
        << args;
    // The wall clock is there, apart, one row per step.
    const std::string timing = test::read_file(dirs[0] + "/timing.csv");
    EXPECT_EQ(timing.rfind("t,tick_us\n", 0), 0u) << args;
    const std::string series = test::read_file(dirs[0] + "/timeseries.csv");
    EXPECT_EQ(std::count(timing.begin(), timing.end(), '\n'), std::count(series.begin(), series.end(), '\n'));
    EXPECT_EQ(series.find("tick_us"), std::string::npos);
  }
}

TEST(Determinism, CompareRunsAreTheSameBytesWhateverTheJobs) {
  const std::string base = testing::TempDir() + "/determinism-compare";
  std::filesystem::remove_all(base);
  std::vector<nlohmann::json> all;
  for (const char* jobs : {"1", "2"}) {
    const std::string dir = base + "/j" + jobs;
    const auto r = test::run_nullspace("compare " + scene("crossing") +
                                       " --strategies local,hybrid --avoidance exact,redefined --jobs " +
                                       jobs + " -o '" + dir + "'");
    ASSERT_EQ(r.status, 0) << r.err;
    all.push_back(nlohmann::json::parse(test::read_file(dir + "/compare.json")));
  }
  ASSERT_EQ(all[0].size(), all[1].size());
  ASSERT_EQ(all[0].size(), 4u);
  for (std::size_t i = 0; i < all[0].size(); ++i) {
    const std::string a = all[0][i]["dir"], b = all[1][i]["dir"];
    EXPECT_TRUE(test::read_file(a + "/timeseries.csv") == test::read_file(b + "/timeseries.csv")) << a;
    EXPECT_EQ(without_wall_clock(a + "/metrics.json"), without_wall_clock(b + "/metrics.json")) << a;
  }
}

}  // namespace
}  // namespace nullspace
