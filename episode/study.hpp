// The study (docs/study.md): generated problems × strategies × controllers × methods, and what
// is computed from their runs. The spec file (strictly validated, one-line positioned errors), the
// list of problems and their seeds, the runs of a problem, the aggregates with Wilson intervals.
// `nullspace study` (apps/study_command.cpp) runs it and writes its files.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "nullspace/planning/problem_generator.hpp"

namespace nullspace::episode {

struct StudySpec {
  std::string file;  // the spec file, as given
  std::string name;  // [A-Za-z0-9_.-]+: the prefix of every problem's scene name
  std::uint64_t seed = 1;
  std::string urdf;  // absolute (the spec's path is relative to the spec file)
  std::string tip;   // empty: the robot's unique end link
  /// Problem counts per family, in the families' own order (surprise, crossing, trap, shelf,
  /// window, clutter), whatever order the file lists them in.
  std::vector<std::pair<ProblemFamily, int>> families;
  std::vector<std::string> strategies{"global", "local", "hybrid"};  // in the order given
  /// Methods per controller (kinematic first, then dynamic), each list in the order given.
  std::vector<std::pair<std::string, std::vector<std::string>>> methods{
      {"kinematic", {"exact", "redefined", "approximate"}}};
  /// `sensing:` of every problem's scene: empty for exact, else the section's YAML text.
  std::string sensing_yaml;
  std::string sensing = "exact";     // exact | octomap
  std::optional<double> time_limit;  // s of simulated time per run (default: the run's own)
  /// `faults:` (docs/faults.md): named fault sets, each run under every one, in the order given;
  /// empty without the key (the runs then carry no `fault`).
  std::vector<std::pair<std::string, std::vector<std::string>>> faults;
  std::string digest;  // FNV-1a 64 of the canonical spec, hex: results of another spec are not reused
};

/// Reads and checks a spec (docs/study.md). Any unknown key, wrong type, unknown family,
/// strategy, controller or method, a count below 0, an unreadable URDF or tip: InputError
/// "FILE:LINE:COL: ...".
StudySpec load_study_spec(const std::string& path);
/// The same from text; `path` names the file in messages and anchors the robot's relative path.
StudySpec load_study_spec_from_string(const std::string& text, const std::string& path);

/// One problem of the study: its place in the order of all of them (the families in order,
/// then k), its family, k, its id (`surprise-0007`) and the seed it is generated from.
struct StudyProblem {
  int index = 0;
  ProblemFamily family = ProblemFamily::Surprise;
  int k = 0;
  std::string id;
  std::uint64_t seed = 0;
};

/// Every problem. Problem k of every family has the same seed, seed·2³² + k·2¹⁶ (so the families
/// of one k share their start, goal and random known boxes: paired problems; rejected draws take
/// the next seeds, at most 1000 of the 65 536 between two problems).
std::vector<StudyProblem> study_problems(const StudySpec& spec);

/// One run configuration: `global` once per controller (no avoidance), `local` and `hybrid` with
/// each of the controller's methods; each under every fault set of the spec, if it has any.
struct StudyMethod {
  std::string strategy, controller, avoidance;
  std::string fault;                // the fault set's name (spec faults:), empty without
  std::vector<std::string> faults;  // its faults, `run --fault` texts
  /// "hybrid-kinematic-exact", "global-dynamic-none", "hybrid-kinematic-exact+dropout".
  std::string id() const;
  /// Whether a run or an aggregate of study.json (strategy, controller, avoidance, fault) is of it.
  bool matches(const nlohmann::json& run) const;
};
/// The id of the method of a run or aggregate of study.json (StudyMethod::id).
std::string method_id(const nlohmann::json& run);
std::vector<StudyMethod> study_methods(const StudySpec& spec);

/// The generator's spec for one family, scenes meant for `scene_dir` (robot.urdf relative to it).
ProblemSpec problem_spec(const StudySpec& spec, ProblemFamily family, const std::string& scene_dir);

/// The problem's scene file text: the generator's YAML with the spec's time limit (`control:`)
/// and `sensing:` section, so that `nullspace run` on it replays the study's runs.
std::string study_scene_yaml(const StudySpec& spec, const GeneratedProblem& problem);

/// Wilson's score interval for a binomial proportion (z = 1.96: 95 %); [0, 1] for n = 0.
struct Interval {
  double low = 0.0, high = 1.0;
};
Interval wilson_interval(int successes, int n, double z = 1.959963984540054);

/// The metrics.json keys that are wall-clock measurements (kept out of study.json: timing.json).
const std::vector<std::string>& wall_clock_keys();

/// One aggregate per family × strategy × controller × method present in `runs` (study.json's
/// runs), then one per strategy × controller × method over every family (family "all"), in the
/// order of `problems` families and `methods`: n, successes, success_rate, ci_low, ci_high,
/// collisions, protective_stops, time_limits, no_plan, min_clearance_p5_m,
/// min_clearance_median_m, duration_median_s.
nlohmann::json study_aggregates(const nlohmann::json& runs, const StudySpec& spec);

/// The p-quantile (0..1) of v by linear interpolation between order statistics; 0 for none.
double quantile(std::vector<double> v, double p);

}  // namespace nullspace::episode
