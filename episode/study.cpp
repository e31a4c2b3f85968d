#include "nullspace/episode/study.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "nullspace/episode/faults.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/world/collision_checker.hpp"  // reference_configuration
#include "nullspace/world/scene.hpp"
#include "nullspace/world/sensing.hpp"
#include "nullspace/world/yaml_reader.hpp"

namespace nullspace::episode {
namespace {

namespace fs = std::filesystem;

int count_value(const YamlReader& r, const YAML::Node& node, const std::string& context) {
  const double x = r.number(node, context);
  if (x < 0.0 || x != std::floor(x) || x > 100000.0)
    r.fail(node, context, "expected a whole number 0–100000");
  return static_cast<int>(x);
}

std::vector<std::string> names(const YamlReader& r, const YAML::Node& node, const std::string& context,
                               const std::vector<std::string>& allowed) {
  std::vector<std::string> out;
  for (const YAML::Node& item : r.sequence(node, context)) {
    const std::string v = r.string(item, context);
    if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
      r.fail(item, context,
             fmt::format("unknown value '{}' (expected one of: {})", v, YamlReader::join(allowed)));
    }
    if (std::find(out.begin(), out.end(), v) != out.end())
      r.fail(item, context, fmt::format("'{}' twice", v));
    out.push_back(v);
  }
  if (out.empty()) r.fail(node, context, "expected a list of at least one name");
  return out;
}

// A default depth sensor for `sensing: octomap` without a pose: in front of the robot at twice
// its reach ρ (bounded by the sum of its joint offsets), at the height of that reach, looking back
// at the base. It must see the whole ball the robot can reach: the base is √5·ρ away, so the
// range is (√5 + 1)·ρ plus 5 %, and the ball subtends 2·asin(1/√5) = 53.1° (the field of view:
// 60° × 56°). The sensing section's own default range (2 m) is shorter than that for an arm
// like the Panda (ρ ≈ 1.2 m: 3.9 m), which left what the robot met near its base unseen.
std::string default_octomap_sensing(const RobotModel& model) {
  double reach = 0.0;
  for (const auto& b : model.bodies()) reach += b.X_PJ.p.norm();
  reach = std::max(0.5, reach);
  const double d = 2.0 * reach, h = reach;
  const double range = 1.05 * (std::sqrt(5.0) + 1.0) * reach;
  return fmt::format(
      "sensing:\n  mode: octomap\n  sensor: {{xyz: [{:.3f}, 0, {:.3f}], rpy: [0, {:.4f}, 3.14159]}}\n"
      "  fov_deg: [60, 56]\n  range_m: {:.3f}\n",
      d, h, std::atan2(h, d), range);
}

// A `sensing:` section given as a map is checked now, as a scene would check it (world/sensing),
// not when the first problem loads: its error is the spec's, at the section's position.
void check_sensing_section(const YamlReader& r, const YAML::Node& node, const RobotModel& model,
                           const std::string& urdf, const std::string& section) {
  const Eigen::VectorXd q = reference_configuration(model);
  std::string joints = "[";
  for (int i = 0; i < q.size(); ++i) joints += fmt::format("{}{:.17g}", i ? ", " : "", q[i]);
  joints += "]";
  const std::string stub = "(the spec's sensing section)";
  const std::string text = fmt::format(
      "name: sensing-check\nrobot: {{urdf: '{}', start: {}}}\ngoal: {{joints: {}}}\n"
      "world: {{bounds: {{min: [-2, -2, -2], max: [2, 2, 2]}}, obstacles: []}}\n{}",
      urdf, joints, joints, section);
  try {
    const Scene scene = load_scene_from_string(text, stub);
    sensing_from_scene(scene);
  } catch (const InputError& e) {
    std::string what = e.what();
    // "STUB:LINE:COL: what" → "what".
    if (what.rfind(stub, 0) == 0) {
      std::size_t at = stub.size();
      for (int colons = 1; colons < 3 && at != std::string::npos; ++colons) at = what.find(':', at + 1);
      if (at != std::string::npos) what = what.substr(at + 1 + (at + 1 < what.size() && what[at + 1] == ' '));
    }
    // The inner message names its own key (sensing, sensing.sensor, ...): only the position is the spec's.
    if (what.rfind("sensing", 0) == 0) throw InputError(r.where(node) + ": " + what);
    r.fail(node, "sensing", what);
  }
}

StudySpec spec_from_yaml(const YAML::Node& root, const std::string& path) {
  const YamlReader r(path);
  r.expect_map(
      root, "study spec",
      {"name", "seed", "robot", "families", "strategies", "methods", "sensing", "time_limit", "faults"});
  StudySpec s;
  s.file = path;
  const YAML::Node name = r.required(root, "name", "study spec");
  s.name = r.string(name, "name");
  if (s.name.empty() ||
      s.name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-") !=
          std::string::npos) {
    r.fail(name, "name", "expected letters, digits, '_', '.' or '-' (it names the problem files)");
  }
  if (const YAML::Node seed = YamlReader::optional(root, "seed")) {
    const double x = r.number(seed, "seed");
    if (x < 0.0 || x != std::floor(x) || x > 4294967295.0)
      r.fail(seed, "seed", "expected a whole number 0–4294967295");
    s.seed = static_cast<std::uint64_t>(x);
  }
  const YAML::Node robot = r.required(root, "robot", "study spec");
  r.expect_map(robot, "robot", {"urdf", "tip"});
  const YAML::Node urdf = r.required(robot, "urdf", "robot");
  const fs::path spec_dir = fs::absolute(fs::path(path)).parent_path();
  s.urdf = (spec_dir / r.string(urdf, "robot.urdf")).lexically_normal().string();
  RobotModel model;
  try {
    model = RobotModel::from_urdf_file(s.urdf);
  } catch (const std::exception& e) {
    r.fail(urdf, "robot.urdf", fmt::format("cannot load '{}': {}", s.urdf, e.what()));
  }
  if (const YAML::Node tip = YamlReader::optional(robot, "tip")) {
    s.tip = r.string(tip, "robot.tip");
    if (model.frame_index(s.tip) < 0)
      r.fail(tip, "robot.tip", fmt::format("no link '{}' in the URDF", s.tip));
  } else if (model.default_tip_frame() < 0) {
    r.fail(robot, "robot", "the robot has no unique end link: name one with tip");
  }

  const YAML::Node families = r.required(root, "families", "study spec");
  r.expect_map(families, "families", problem_family_names());
  for (const std::string& f : problem_family_names()) {
    if (const YAML::Node n = YamlReader::optional(families, f)) {
      const int count = count_value(r, n, "families." + f);
      if (count > 0) s.families.emplace_back(problem_family(f), count);
    }
  }
  if (s.families.empty()) r.fail(families, "families", "expected at least one family with a count above 0");

  if (const YAML::Node st = YamlReader::optional(root, "strategies"))
    s.strategies = names(r, st, "strategies", {"global", "local", "hybrid", "replan"});
  if (const YAML::Node m = YamlReader::optional(root, "methods")) {
    r.expect_map(m, "methods", {"kinematic", "dynamic"});
    s.methods.clear();
    for (const std::string controller : {"kinematic", "dynamic"}) {
      const YAML::Node list = YamlReader::optional(m, controller);
      if (!list) continue;
      std::vector<std::string> allowed = avoidance_methods(controller);
      std::erase(allowed, std::string("none"));
      s.methods.emplace_back(controller, names(r, list, "methods." + controller, allowed));
    }
    if (s.methods.empty()) r.fail(m, "methods", "expected kinematic, dynamic or both");
  }
  if (const YAML::Node sensing = YamlReader::optional(root, "sensing")) {
    if (sensing.IsScalar()) {
      s.sensing = r.string(sensing, "sensing");
      if (s.sensing == "octomap") {
        s.sensing_yaml = default_octomap_sensing(model);
      } else if (s.sensing != "exact") {
        r.fail(sensing, "sensing",
               fmt::format("unknown value '{}' (expected exact, octomap or a sensing: section)", s.sensing));
      }
    } else if (sensing.IsMap()) {
      // A whole `sensing:` section (docs/simulation.md); each problem's scene checks it on load.
      const YAML::Node mode = YamlReader::optional(sensing, "mode");
      s.sensing = mode ? r.string(mode, "sensing.mode") : "exact";
      YAML::Emitter out;
      out << YAML::Flow << sensing;
      s.sensing_yaml = fmt::format("sensing: {}\n", out.c_str());
      check_sensing_section(r, sensing, model, s.urdf, s.sensing_yaml);
    } else {
      r.fail(sensing, "sensing", "expected exact, octomap or a map (a scene's sensing: section)");
    }
  }
  if (const YAML::Node t = YamlReader::optional(root, "time_limit"))
    s.time_limit = r.positive(t, "time_limit");
  if (const YAML::Node faults = YamlReader::optional(root, "faults")) {
    // name: [fault, ...]; each fault checked as `run --fault` checks it, against the robot (a
    // missed-obstacle's obstacle is checked in each problem's run: an unknown one makes it invalid).
    if (!faults.IsMap() || faults.size() == 0)
      r.fail(faults, "faults", "expected a map of fault-set names to lists of faults (docs/faults.md)");
    Scene robot_only;
    robot_only.model = model;
    std::set<std::string> seen;
    for (const auto& entry : faults) {
      const std::string set = r.string(entry.first, "faults");
      if (!seen.insert(set).second)
        r.fail(entry.first, "faults", fmt::format("'{}' given twice (expected each set once)", set));
      if (set.empty() ||
          set.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_.-") !=
              std::string::npos)
        r.fail(entry.first, "faults",
               fmt::format("'{}': expected letters, digits, '_', '.' or '-' (it names runs)", set));
      if (!entry.second.IsSequence())
        r.fail(entry.second, "faults." + set, "expected a list of faults ([] for none)");
      std::vector<std::string> texts;
      for (const auto& item : entry.second) {
        const std::string text = r.string(item, "faults." + set);
        try {
          parse_faults(std::vector<std::string>{text}, robot_only, "fault");
        } catch (const InputError& e) {
          const std::string what = e.what();
          if (what.find(": no such obstacle") == std::string::npos) r.fail(item, "faults." + set, what);
        }
        texts.push_back(text);
      }
      s.faults.emplace_back(set, std::move(texts));
    }
  }

  nlohmann::json canonical = {
      {"name", s.name},
      {"seed", s.seed},
      {"urdf", s.urdf},
      {"tip", s.tip},
      {"strategies", s.strategies},
      {"sensing", s.sensing_yaml},
      {"time_limit", s.time_limit ? nlohmann::json(*s.time_limit) : nlohmann::json()}};
  for (const auto& [f, n] : s.families) canonical["families"][std::string(to_string(f))] = n;
  for (const auto& [c, m] : s.methods) canonical["methods"][c] = m;
  for (const auto& [set, texts] : s.faults) canonical["faults"].push_back({set, texts});  // absent without
  s.digest = settings_digest(canonical);
  return s;
}

}  // namespace

StudySpec load_study_spec(const std::string& path) {
  return spec_from_yaml(YamlReader(path).load_file(), path);
}

StudySpec load_study_spec_from_string(const std::string& text, const std::string& path) {
  return spec_from_yaml(YamlReader(path).load_string(text), path);
}

std::vector<StudyProblem> study_problems(const StudySpec& spec) {
  std::vector<StudyProblem> out;
  for (const auto& [family, count] : spec.families) {
    for (int k = 0; k < count; ++k) {
      StudyProblem p;
      p.index = static_cast<int>(out.size());
      p.family = family;
      p.k = k;
      p.id = fmt::format("{}-{:04d}", to_string(family), k);
      p.seed = (spec.seed << 32) + (static_cast<std::uint64_t>(k) << 16);
      out.push_back(p);
    }
  }
  return out;
}

namespace {
std::string method_id(const std::string& strategy, const std::string& controller,
                      const std::string& avoidance, const std::string& fault) {
  return fmt::format("{}-{}-{}{}{}", strategy, controller, avoidance, fault.empty() ? "" : "+", fault);
}
}  // namespace

std::string StudyMethod::id() const {
  return method_id(strategy, controller, avoidance, fault);
}

bool StudyMethod::matches(const nlohmann::json& run) const {
  return method_id(run) == id();
}

std::string method_id(const nlohmann::json& run) {
  return method_id(run.at("strategy").get<std::string>(), run.at("controller").get<std::string>(),
                   run.at("avoidance").get<std::string>(), run.value("fault", std::string()));
}

std::vector<StudyMethod> study_methods(const StudySpec& spec) {
  std::vector<StudyMethod> out;
  for (const std::string& strategy : spec.strategies) {
    for (const auto& [controller, methods] : spec.methods) {
      std::vector<std::string> avoidances{"none"};
      if (strategy != "global") avoidances = methods;
      for (const std::string& m : avoidances) {
        if (spec.faults.empty()) out.push_back({strategy, controller, m, {}, {}});
        for (const auto& [name, texts] : spec.faults) out.push_back({strategy, controller, m, name, texts});
      }
    }
  }
  return out;
}

ProblemSpec problem_spec(const StudySpec& spec, ProblemFamily family, const std::string& scene_dir) {
  ProblemSpec p;
  p.urdf = spec.urdf;
  p.tip = spec.tip;
  p.scene_dir = scene_dir;
  p.name = spec.name;
  p.family = family;
  return p;
}

std::string study_scene_yaml(const StudySpec& spec, const GeneratedProblem& problem) {
  std::string y = problem.yaml;
  if (spec.time_limit) {
    // In the scene, so that `nullspace run` replays the run as the study ran it.
    if (y.find("\ncontrol:") != std::string::npos)
      throw std::logic_error("study_scene_yaml: the generator wrote a control: section");
    y += fmt::format("control: {{time_limit: {}}}\n", *spec.time_limit);
  }
  return y + spec.sensing_yaml;
}

Interval wilson_interval(int successes, int n, double z) {
  if (n <= 0) return {0.0, 1.0};
  const double p = static_cast<double>(successes) / n, z2 = z * z, nn = static_cast<double>(n);
  const double centre = (p + z2 / (2.0 * nn)) / (1.0 + z2 / nn);
  const double half = z * std::sqrt(p * (1.0 - p) / nn + z2 / (4.0 * nn * nn)) / (1.0 + z2 / nn);
  return {std::max(0.0, centre - half), std::min(1.0, centre + half)};
}

const std::vector<std::string>& wall_clock_keys() {
  static const std::vector<std::string> keys{"plan_time_s", "wall_time_s", "control_step_us"};
  return keys;
}

double quantile(std::vector<double> v, double p) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const double idx = std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(idx));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

nlohmann::json study_aggregates(const nlohmann::json& runs, const StudySpec& spec) {
  struct Cell {
    int n = 0, successes = 0, collisions = 0, stops = 0, time_limits = 0, no_plan = 0;
    std::vector<double> clearance, duration;
  };
  const std::vector<StudyMethod> methods = study_methods(spec);
  std::map<std::pair<std::string, std::string>, Cell> cells;  // (family, method id)
  for (const nlohmann::json& run : runs) {
    const std::string method = method_id(run);
    for (const std::string& family : {run.at("family").get<std::string>(), std::string("all")}) {
      Cell& c = cells[{family, method}];
      c.n += 1;
      c.successes += run.value("success", false) ? 1 : 0;
      c.collisions += run.value("collided", false) ? 1 : 0;
      c.stops += run.value("protective_stop", false) ? 1 : 0;
      const std::string reason = run.value("end_reason", std::string());
      c.time_limits += reason == "time limit" ? 1 : 0;
      c.no_plan += reason == "no plan" ? 1 : 0;
      if (run.contains("min_clearance_m") && run["min_clearance_m"].is_number())
        c.clearance.push_back(run["min_clearance_m"].get<double>());
      if (run.contains("duration_s") && run["duration_s"].is_number())
        c.duration.push_back(run["duration_s"].get<double>());
    }
  }
  nlohmann::json out = nlohmann::json::array();
  std::vector<std::string> families;
  for (const auto& [f, n] : spec.families) families.emplace_back(to_string(f));
  families.emplace_back("all");
  for (const std::string& family : families) {
    for (const StudyMethod& m : methods) {
      const auto it = cells.find({family, m.id()});
      if (it == cells.end()) continue;
      const Cell& c = it->second;
      const Interval ci = wilson_interval(c.successes, c.n);
      nlohmann::json aggregate = {
          {"family", family},
          {"strategy", m.strategy},
          {"controller", m.controller},
          {"avoidance", m.avoidance},
          {"n", c.n},
          {"successes", c.successes},
          {"success_rate", static_cast<double>(c.successes) / c.n},
          {"ci_low", ci.low},
          {"ci_high", ci.high},
          {"collisions", c.collisions},
          {"protective_stops", c.stops},
          {"time_limits", c.time_limits},
          {"no_plan", c.no_plan},
          {"min_clearance_p5_m",
           c.clearance.empty() ? nlohmann::json() : nlohmann::json(quantile(c.clearance, 0.05))},
          {"min_clearance_median_m",
           c.clearance.empty() ? nlohmann::json() : nlohmann::json(quantile(c.clearance, 0.5))},
          {"duration_median_s",
           c.duration.empty() ? nlohmann::json() : nlohmann::json(quantile(c.duration, 0.5))}};
      if (!m.fault.empty()) aggregate["fault"] = m.fault;  // only in a study with faults:
      out.push_back(std::move(aggregate));
    }
  }
  return out;
}

}  // namespace nullspace::episode
