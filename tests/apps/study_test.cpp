// `nullspace study` end to end (docs/study.md): the same spec gives byte-identical study.json
// whatever --jobs, and however it is sharded and merged; a re-run resumes; each run replays with
// `nullspace run` on the problem's scene file to the same metrics; the outputs hold what the
// contract lists; bad input is one positioned error line and exit status 2.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "run_command.hpp"
#include "temp_dir.hpp"

namespace nullspace::test {
namespace {

namespace fs = std::filesystem;

// The planar 4R (fast) over four families, kinematic and dynamic methods: 5 problems × 6 runs
// (global with each controller, local and hybrid with each method).
const char* kSpec = R"(name: planar
seed: 4
robot: {urdf: URDF}
families: {surprise: 2, crossing: 1, trap: 1, window: 1}
strategies: [global, local, hybrid]
methods: {kinematic: [exact], dynamic: [virtual-force]}
time_limit: 12
)";

class StudyCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string spec = kSpec;
    spec.replace(spec.find("URDF"), 4, std::string(NULLSPACE_SOURCE_DIR) + "/models/urdf/planar4r.urdf");
    spec_ = dir_.write("spec.yaml", spec);
  }
  CommandResult study(const std::string& out, const std::string& flags = "") {
    return run_nullspace("study '" + spec_ + "' -o '" + dir_.file(out) + "' " + flags);
  }
  std::string text(const std::string& file) { return read_file(dir_.file(file)); }
  nlohmann::json json(const std::string& file) { return nlohmann::json::parse(text(file)); }

  TempDir dir_;
  std::string spec_;
};

TEST_F(StudyCommand, WritesEveryOutputWithTheContractsKeys) {
  const CommandResult r = study("s", "--jobs 2");
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* f :
       {"study.json", "study.csv", "timing.json", "report.md", "success.svg", "clearance.svg"})
    EXPECT_TRUE(fs::exists(dir_.file(std::string("s/") + f))) << f;
  const nlohmann::json s = json("s/study.json");
  ASSERT_EQ(s["runs"].size(), 30u);
  EXPECT_TRUE(s["problems_missing"].empty());
  std::set<std::string> scene_files;
  for (const auto& run : s["runs"]) {
    for (const char* key : {"problem", "family", "strategy", "controller", "avoidance", "scene_file",
                            "success", "collided", "min_clearance_m", "end_reason",
                            "max_joint_velocity_ratio", "max_joint_acceleration_ratio", "duration_s"})
      EXPECT_TRUE(run.contains(key)) << key;
    for (const char* key : {"wall_time_s", "plan_time_s", "control_step_us"})  // wall clock: timing.json
      EXPECT_FALSE(run.contains(key)) << key;
    EXPECT_NE(run["end_reason"], "invalid") << run.dump();
    scene_files.insert(run["scene_file"].get<std::string>());
  }
  EXPECT_EQ(scene_files.size(), 5u);
  for (const std::string& f : scene_files) EXPECT_TRUE(fs::exists(dir_.file("s/" + f))) << f;
  // Aggregates: 4 families and "all", 6 methods each, counts that add up to the runs.
  ASSERT_EQ(s["aggregates"].size(), 30u);
  int n_all = 0;
  for (const auto& a : s["aggregates"]) {
    for (const char* key :
         {"n", "successes", "success_rate", "ci_low", "ci_high", "collisions", "protective_stops",
          "time_limits", "min_clearance_p5_m", "min_clearance_median_m", "duration_median_s"})
      EXPECT_TRUE(a.contains(key)) << key;
    EXPECT_LE(a["ci_low"].get<double>(), a["success_rate"].get<double>());
    EXPECT_GE(a["ci_high"].get<double>(), a["success_rate"].get<double>());
    if (a["family"] == "all") n_all += a["n"].get<int>();
  }
  EXPECT_EQ(n_all, 30);
  // Global hits the unknown ball of surprise and crossing: never a success there.
  for (const auto& a : s["aggregates"]) {
    if (a["strategy"] == "global" && (a["family"] == "surprise" || a["family"] == "crossing")) {
      EXPECT_EQ(a["successes"], 0) << a.dump();
    }
  }
  // The CSV: a header and one row per run.
  const std::string csv = text("s/study.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 31);
  EXPECT_EQ(csv.rfind("problem,family,strategy,controller,avoidance,scene_file,success", 0), 0u);
  const nlohmann::json t = json("s/timing.json");
  EXPECT_EQ(t["runs"].size(), 30u);
  const std::string report = text("s/report.md");
  EXPECT_NE(report.find("## Success rate per family"), std::string::npos);
  EXPECT_NE(report.find("## Failures by cause"), std::string::npos);
  EXPECT_NE(report.find("problems/"), std::string::npos);  // failures name their scene files
  const std::string svg = text("s/success.svg");
  EXPECT_NE(svg.find("class=\"error-bar\""), std::string::npos);
}

TEST_F(StudyCommand, SameBytesWhateverTheJobsAndTheShards) {
  ASSERT_EQ(study("one", "--jobs 1").status, 0);
  ASSERT_EQ(study("two", "--jobs 2").status, 0);
  EXPECT_EQ(text("one/study.json"), text("two/study.json"));
  // Three shards: one by flag, one as a Slurm array task, one as a Kubernetes indexed job.
  ASSERT_EQ(study("k0", "--shard 0/3").status, 0);
  const CommandResult slurm =
      run_shell("SLURM_ARRAY_TASK_ID=1 SLURM_ARRAY_TASK_MIN=0 SLURM_ARRAY_TASK_MAX=2 '" +
                std::string(NULLSPACE_BINARY) + "' study '" + spec_ + "' -o '" + dir_.file("k1") + "'");
  ASSERT_EQ(slurm.status, 0) << slurm.err;
  EXPECT_NE(slurm.err.find("shard 1/3 from SLURM_ARRAY_TASK_ID"), std::string::npos) << slurm.err;
  const CommandResult k8s =
      run_shell("JOB_COMPLETION_INDEX=2 NULLSPACE_SHARDS=3 '" + std::string(NULLSPACE_BINARY) + "' study '" +
                spec_ + "' -o '" + dir_.file("k2") + "'");
  ASSERT_EQ(k8s.status, 0) << k8s.err;
  // A resubmitted array task (--array=2 of a 3-shard study) keeps its shard with NULLSPACE_SHARDS, and
  // finds its results there: nothing to run.
  const CommandResult again = run_shell(
      "SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_MIN=2 SLURM_ARRAY_TASK_MAX=2 SLURM_ARRAY_TASK_COUNT=1 "
      "NULLSPACE_SHARDS=3 '" +
      std::string(NULLSPACE_BINARY) + "' study '" + spec_ + "' -o '" + dir_.file("k2") + "'");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_NE(again.err.find("shard 2/3"), std::string::npos) << again.err;
  EXPECT_NE(again.err.find("0 to run"), std::string::npos) << again.err;
  // Without the count, an array that is not 0..N−1 is refused: its bounds do not give the shards.
  const CommandResult unknown =
      run_shell("SLURM_ARRAY_TASK_ID=2 SLURM_ARRAY_TASK_MIN=2 SLURM_ARRAY_TASK_MAX=2 '" +
                std::string(NULLSPACE_BINARY) + "' study '" + spec_ + "' -o '" + dir_.file("k3") + "'");
  EXPECT_EQ(unknown.status, 2);
  EXPECT_NE(unknown.err.find("set NULLSPACE_SHARDS"), std::string::npos) << unknown.err;
  EXPECT_FALSE(fs::exists(dir_.file("k0/study.json")));  // a shard writes its results only
  const CommandResult merged =
      run_nullspace("study merge '" + dir_.file("k0") + "' '" + dir_.file("k1") + "' '" + dir_.file("k2") +
                    "' -o '" + dir_.file("merged/deeper") + "'");
  ASSERT_EQ(merged.status, 0) << merged.err;
  EXPECT_EQ(text("merged/deeper/study.json"), text("one/study.json"));
  // The merged folder's scene files still find the URDF (their paths are rebased).
  const CommandResult check =
      run_nullspace("check '" + dir_.file("merged/deeper/problems/trap-0000.yaml") + "'");
  EXPECT_EQ(check.status, 0) << check.err;
}

TEST_F(StudyCommand, AReRunSkipsTheProblemsWithResults) {
  ASSERT_EQ(study("s").status, 0);
  const std::string first = text("s/study.json");
  fs::remove(dir_.file("s/results/crossing-0000.json"));
  const CommandResult again = study("s");
  ASSERT_EQ(again.status, 0) << again.err;
  EXPECT_NE(again.err.find("1 to run, 4 done before"), std::string::npos) << again.err;
  EXPECT_EQ(text("s/study.json"), first);
  // Another spec in the same folder is refused before any work.
  std::ofstream(spec_, std::ios::app) << "seed: 5\n";
  std::string changed = text("spec.yaml");
  changed.replace(changed.find("seed: 4\n"), 8, "");
  std::ofstream(spec_) << changed;
  const CommandResult other = study("s");
  EXPECT_EQ(other.status, 2);
  EXPECT_NE(other.err.find("holds another study"), std::string::npos) << other.err;
}

TEST_F(StudyCommand, EveryRunReplaysWithNullspaceRunToTheSameMetrics) {
  ASSERT_EQ(study("s", "--jobs 2 --keep failures").status, 0);
  const nlohmann::json s = json("s/study.json");
  int replayed = 0, kept = 0;
  for (const auto& run : s["runs"]) {
    // Every hybrid run and every failure's kept folder.
    const std::string method = run["strategy"].get<std::string>() + "-" +
                               run["controller"].get<std::string>() + "-" +
                               run["avoidance"].get<std::string>();
    const fs::path kept_dir = fs::path(dir_.file("s/runs")) / run["problem"].get<std::string>() / method;
    EXPECT_EQ(fs::exists(kept_dir / "metrics.json"), !run["success"].get<bool>()) << kept_dir;
    kept += fs::exists(kept_dir / "timeseries.csv");
    if (run["strategy"] != "hybrid" && run["success"].get<bool>()) continue;
    const std::string out = dir_.file("replay-" + std::to_string(replayed));
    const CommandResult r = run_nullspace(
        "run '" + dir_.file("s/" + run["scene_file"].get<std::string>()) + "' --strategy " +
        run["strategy"].get<std::string>() + " --controller " + run["controller"].get<std::string>() +
        " --avoidance " + run["avoidance"].get<std::string>() + " -o '" + out + "'");
    ASSERT_EQ(r.status, run["success"].get<bool>() ? 0 : 3) << r.err;
    const nlohmann::json m = nlohmann::json::parse(read_file(out + "/metrics.json"));
    for (auto it = m.begin(); it != m.end(); ++it) {
      if (it.key() == "wall_time_s" || it.key() == "plan_time_s" || it.key() == "control_step_us") continue;
      EXPECT_EQ(it.value(), run[it.key()]) << method << " " << run["problem"] << ": " << it.key();
    }
    ++replayed;
  }
  EXPECT_GE(replayed, 5);
  EXPECT_GE(kept, 1);
}

TEST_F(StudyCommand, BadInputIsOneErrorLineAndExitTwo) {
  const std::string bad =
      dir_.write("bad.yaml", "name: x\nrobot: {urdf: nowhere.urdf}\nfamilies: {surprise: 1}\n");
  const std::string bad_sensing =
      dir_.write("bad_sensing.yaml", "name: x\nrobot: {urdf: " + std::string(NULLSPACE_SOURCE_DIR) +
                                         "/models/urdf/planar4r.urdf}\nfamilies: {surprise: 1}\n"
                                         "sensing: {mode: octomap, bogus: 1}\n");
  struct Case {
    std::string args, expected;
  };
  const std::vector<Case> cases{
      {"study '" + bad + "' -o '" + dir_.file("o1") + "'", "bad.yaml:2:15: robot.urdf: cannot load"},
      {"study '" + spec_ + "' -o '" + dir_.file("o2") + "' --shard 3/3", "--shard '3/3'"},
      {"study '" + spec_ + "' -o '" + dir_.file("o3") + "' --keep some", "--keep"},
      {"study '" + spec_ + "'", "-o DIR is required"},
      {"study merge '" + dir_.path() + "' -o '" + dir_.file("o4") + "'", "not a study folder"},
      {"study '" + bad_sensing + "' -o '" + dir_.file("o5") + "'", "bad_sensing.yaml:4:10: sensing: "},
  };
  for (const Case& c : cases) {
    const CommandResult r = run_nullspace(c.args);
    EXPECT_EQ(r.status, 2) << c.args;
    EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  }
  EXPECT_FALSE(fs::exists(dir_.file("o1")));  // nothing half-written
  EXPECT_FALSE(fs::exists(dir_.file("o2")));
  EXPECT_FALSE(fs::exists(dir_.file("o5")));
}

// The replan strategy in a study: on the blocked families it replans, its events are in
// study.json without their wall-clock planning time (that is in timing.json), and the bytes are
// the same whatever --jobs.
// Writes a Panda spec (`rest` after its robot: line) in `dir`, runs it into one/ with --jobs 1 and
// two/ with --jobs 2, and checks both exit 0 with the same study.json.
void study_twice(const TempDir& dir, const std::string& rest) {
  const std::string spec =
      dir.write("spec.yaml", "name: s\nseed: 2\nrobot: {urdf: " + std::string(NULLSPACE_SOURCE_DIR) +
                                 "/models/urdf/panda.urdf, tip: panda_link8}\n" + rest);
  for (const char* jobs : {"1", "2"}) {
    const std::string out = dir.file(std::string(jobs) == "1" ? "one" : "two");
    ASSERT_EQ(run_nullspace("study '" + spec + "' -o '" + out + "' --jobs " + jobs).status, 0);
  }
  EXPECT_EQ(read_file(dir.file("one/study.json")), read_file(dir.file("two/study.json")));
}

TEST(StudyReplan, EventsWithoutWallClockAndSameBytesWhateverTheJobs) {
  TempDir dir;
  study_twice(dir,
              "families: {blocked: 2, moving-blocker: 1}\nstrategies: [hybrid, replan]\nmethods: {kinematic: "
              "[exact]}\n");
  const nlohmann::json result = nlohmann::json::parse(read_file(dir.file("one/study.json")));
  const nlohmann::json timing = nlohmann::json::parse(read_file(dir.file("one/timing.json")));
  int replans = 0;
  for (const nlohmann::json& run : result["runs"]) {
    if (run["strategy"] != "replan") {
      EXPECT_EQ(run["replans"], 0);
      continue;
    }
    replans += run["replans"].get<int>();
    ASSERT_EQ(run["replan_events"].size(), run["replans"].get<std::size_t>());
    for (const nlohmann::json& e : run["replan_events"]) {
      EXPECT_FALSE(e.contains("plan_time_s"));
      EXPECT_TRUE(e.contains("trigger"));
    }
  }
  EXPECT_GT(replans, 0);
  std::size_t timed = 0;
  for (const nlohmann::json& t : timing["runs"])
    timed += t.value("replan_plan_time_s", nlohmann::json::array()).size();
  EXPECT_EQ(timed, static_cast<std::size_t>(replans));
  // The report counts them, by trigger and outcome.
  const std::string report = read_file(dir.file("one/report.md"));
  EXPECT_NE(report.find("## Replans"), std::string::npos);
  EXPECT_NE(report.find("| replan-kinematic-exact | "), std::string::npos);
}

// A spec with faults: every method runs under every fault set; each run names its set, the
// aggregates are per set, a fault of drives a controller does not have is left out of its runs,
// the report's table names the set, and the same spec gives the same bytes whatever --jobs.
TEST(StudyFaults, EveryMethodUnderEveryFaultSetSameBytesWhateverTheJobs) {
  TempDir dir;
  study_twice(dir,
              "families: {surprise: 2}\nstrategies: [global, hybrid]\n"
              "methods: {kinematic: [exact], dynamic: [virtual-force]}\n"
              "faults:\n  nominal: []\n  blind: [\"sensor-dropout:at=0.3,for=3\"]\n  weak: "
              "[\"velocity-limit:factor=0.5\"]\n");
  const nlohmann::json result = nlohmann::json::parse(read_file(dir.file("one/study.json")));
  // 2 problems × (global + hybrid) × 2 controllers × 3 sets.
  ASSERT_EQ(result["runs"].size(), 24u);
  std::map<std::string, int> per_set;
  for (const nlohmann::json& run : result["runs"]) {
    SCOPED_TRACE(run.dump());
    const std::string set = run["fault"];
    per_set[set] += 1;
    const bool senses = run["strategy"] != "global";
    if (set == "nominal") {
      EXPECT_FALSE(run.contains("faults"));
    }
    if (set == "blind") {
      // Hybrid goes blind and stops on the sensor's timeout; global senses nothing: no fault applies.
      if (senses) {
        EXPECT_EQ(run["end_reason"], "protective stop");
        EXPECT_EQ(run["end_detail"]["protective_stop"]["cause"], "sensor timeout");
      } else {
        EXPECT_FALSE(run.contains("faults"));
      }
    }
    if (set == "weak") {
      if (run["controller"] == "kinematic") {
        EXPECT_EQ(run["faults"], nlohmann::json::array({"velocity-limit:factor=0.5"}));
      } else {
        EXPECT_FALSE(run.contains("faults"));  // torque drives: velocity-limit does not apply
      }
    }
  }
  EXPECT_EQ(per_set, (std::map<std::string, int>{{"blind", 8}, {"nominal", 8}, {"weak", 8}}));
  int aggregates_with_set = 0;
  for (const nlohmann::json& a : result["aggregates"]) aggregates_with_set += a.contains("fault");
  EXPECT_EQ(aggregates_with_set, static_cast<int>(result["aggregates"].size()));
  EXPECT_EQ(result["aggregates"].size(), 2u * 4u * 3u);  // (surprise, all) × methods × sets
  const std::string report = read_file(dir.file("one/report.md"));
  EXPECT_NE(report.find("exact (faults: blind)"), std::string::npos);
  EXPECT_NE(read_file(dir.file("one/study.csv")).find(",fault,"), std::string::npos);
}

// compare's report names each replan in the run's "why it ended" cell; run's summary too.
TEST(CompareReplan, TheReportAndTheSummaryNameTheReplans) {
  TempDir dir;
  const std::string scene = std::string(NULLSPACE_SOURCE_DIR) + "/world/scenes/blocked_wall.yaml";
  const CommandResult c = run_nullspace(
      "compare '" + scene + "' --strategies hybrid,replan --controller kinematic --avoidance exact -o '" +
      dir.file("c") + "'");
  ASSERT_EQ(c.status, 0) << c.err;
  const std::string report = read_file(dir.file("c/report.md"));
  EXPECT_NE(report.find("1 replan (plan blocked at "), std::string::npos) << report;
  EXPECT_NE(report.find("**replan** is hybrid"), std::string::npos);
  const CommandResult r = run_nullspace("run '" + scene + "' --strategy replan -o '" + dir.file("r") + "'");
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("1 replan (plan blocked at "), std::string::npos) << r.out;
}

}  // namespace
}  // namespace nullspace::test
