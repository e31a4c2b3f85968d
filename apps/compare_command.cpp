// nullspace compare SCENE... [--strategies ...] [--avoidance ...] [--controller ...] [-o DIR]
//                            [--jobs N] [--seed N]
// Every combination runs in this process (episode::run_episode, as `nullspace run` does, the same
// files in its folder), --jobs at a time on threads; the metrics are gathered into compare.json
// and report.md.
#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "apps/cli_util.hpp"
#include "apps/commands.hpp"
#include "apps/replay.hpp"
#include "apps/run_outputs.hpp"
#include "nullspace/episode/episode.hpp"
#include "nullspace/episode/run_record.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/world/scene.hpp"

namespace nullspace::apps {
namespace {

struct CompareArgs {
  std::vector<std::string> scenes;
  std::vector<std::string> strategies{"global", "local", "hybrid"};
  std::vector<std::string> avoidance;  // empty: each controller's own methods (none excluded)
  std::vector<std::string> controllers{"kinematic"};
  std::string out = "out/compare";
  int jobs = 2;
  std::uint32_t seed = 1;
};

struct Job {
  std::string scene_path, scene_name, strategy, controller, avoidance, dir;
  int status = -1;
};

// One run, in this process: the episode and its files, as `nullspace run` makes them. Its exit
// status (0 success, 3 not achieved, 2 bad input); run.log gets the summary `run` prints, run.err
// the error line.
int run_job(const Job& job, std::uint32_t seed) {
  std::string log, err;
  int status = kExitBadInput;
  try {
    const Scene scene = load_scene(job.scene_path);
    episode::RunOverrides o;
    o.strategy = job.strategy;
    o.controller = job.controller;
    o.avoidance = job.avoidance;
    o.seed = seed;
    const episode::RunSettings settings = episode::resolve_settings(scene, o);
    const episode::Episode e = episode::run_episode(scene, settings);
    if (e.status == episode::EpisodeStatus::NoPlan) {
      err = fmt::format("run: no plan found ({}); nothing executed\n", e.message);
      status = kExitNotAchieved;
    } else {
      write_run_outputs(job.dir, scene, e);
      log = episode::run_summary(e.metrics) + "\n";
      status = e.success() ? kExitOk : kExitNotAchieved;
    }
  } catch (const std::exception& ex) {
    err = fmt::format("error: {}\n", ex.what());
  }
  write_file_atomically(job.dir + "/run.log", "-o", log);
  write_file_atomically(job.dir + "/run.err", "-o", err);
  return status;
}

// The first section of report.md: what the strategies are, and what verdicts and columns mean.
constexpr const char* kReadingGuide = R"(
## How to read this report

- **global** plans a path around the known obstacles (OMPL) and tracks its joints without online
  avoidance: it does not see unknown or moving obstacles.
- **local** has no plan: the operational point follows a straight line to the goal and the
  controller avoids, online, every obstacle it senses.
- **hybrid** plans like global, then tracks the plan's operational-point path with online
  avoidance, which takes care of what the plan did not know.
- **replan** is hybrid that plans again, from rest, over what it has perceived when the plan is
  blocked, progress stalls or a protective stop halts it (at most `plan.replans` times, 5 by
  default, with back-off).

Verdicts: **success** (goal reached within tolerance, no contact, no protective stop),
**collided (D deep)** (the robot touched an obstacle; D is the deepest penetration over the run),
**stopped** (the controller's protective stop: it could not keep the safety distance, so it
braked to rest), **not reached** (no contact and no stop, but the time limit came first),
**error** (the run did not complete; see run.err in its folder).

| column | meaning |
|---|---|
| strategy | global, local, hybrid or replan (above); links to the run's folder |
| controller | kinematic (joint velocities) or dynamic (joint torques) |
| avoidance | the online avoidance method (none for global) |
| success | the verdict success |
| collided | any robot–obstacle contact in the simulation, with the deepest penetration |
| protective stop | the controller latched a protective stop |
| min clearance [m] | the smallest true robot–obstacle distance over the run (negative: penetration) |
| final error [m] | the operational point's distance to the goal, over the controlled axes, at the end |
| duration [s] | simulated time until the run ended |
| plan time [s] | planning time (– without a plan) |
| tick mean, tick p99 [µs] | the controller's compute time per 1 ms control step |
| why it ended | the cause, named: the first contact (time, link, obstacle) and the deepest one, the pair that latched the protective stop, or the final error at the time limit and whether progress had stalled; then, for replan, each replan's trigger, time and outcome |
)";

// The deepest penetration of a collided run (end_detail; older metrics: −min_clearance_m).
double deepest_depth(const nlohmann::json& m) {
  if (m.contains("end_detail") && m["end_detail"].is_object()) {
    const auto& d = m["end_detail"];
    if (d.contains("deepest_contact") && d["deepest_contact"].is_object())
      return d["deepest_contact"].value("depth_m", 0.0);
  }
  return m.contains("min_clearance_m") && m["min_clearance_m"].is_number()
             ? -m["min_clearance_m"].get<double>()
             : 0.0;
}

std::string verdict(const nlohmann::json& m) {
  if (m.contains("error")) return "error";
  if (m.value("collided", false))
    return fmt::format("collided ({} deep)", episode::depth_text(deepest_depth(m)));
  if (m.value("protective_stop", false)) return "stopped";
  if (m.value("success", false)) return "success";
  return "not reached";
}

// Four decimals, but a distance too small for them keeps its sign and digits (never -0.0000).
std::string clearance_cell(const nlohmann::json& m) {
  if (!m.contains("min_clearance_m") || !m["min_clearance_m"].is_number()) return "–";
  const double v = m["min_clearance_m"].get<double>();
  return v != 0.0 && std::abs(v) < 5e-5 ? fmt::format("{:.1e}", v) : fmt::format("{:.4f}", v);
}

// Text for a table cell: no column separators or line breaks.
std::string table_text(std::string s) {
  for (char& c : s) {
    if (c == '|' || c == '\n') c = ' ';
  }
  return s;
}

// A scene's section header: its description (the scene's `description:`) and its obstacles.
std::string scene_description(const std::string& path) {
  const Scene scene = load_scene(path);
  std::string text;
  if (!scene.description.empty()) text += table_text(scene.description) + "\n\n";
  std::string obstacles;
  for (const Obstacle& o : scene.world.obstacles) {
    std::string kind = o.known ? "known" : "unknown";
    if (o.moving()) kind += ", moving";
    obstacles += fmt::format("{}`{}` ({})", obstacles.empty() ? "" : ", ", o.name, kind);
  }
  text += fmt::format("Robot `{}`; obstacles: {}.\n\n", scene.model.name(),
                      obstacles.empty() ? "none" : obstacles);
  return text;
}

std::string cell(const nlohmann::json& m, const char* key, const char* format) {
  if (!m.contains(key) || m[key].is_null()) return "–";
  if (m[key].is_boolean()) return m[key].get<bool>() ? "yes" : "no";
  return fmt::format(fmt::runtime(format), m[key].get<double>());
}

int run_compare(const CompareArgs& a) {
  std::vector<Job> jobs;
  // Validate every scene first: nothing runs, nothing is written, if one is bad.
  std::vector<std::string> names;
  for (const auto& path : a.scenes) names.push_back(load_scene(path).name);
  for (const auto& s : a.strategies) {
    const auto& known = episode::strategy_names();
    if (std::find(known.begin(), known.end(), s) == known.end()) {
      throw InputError(
          fmt::format("--strategies: unknown strategy '{}' (expected global, local, hybrid, replan)", s));
    }
  }
  for (const auto& c : a.controllers) {
    if (c != "kinematic" && c != "dynamic") {
      throw InputError(fmt::format("--controller: unknown controller '{}' (expected kinematic, dynamic)", c));
    }
  }
  const std::set<std::string> known_avoidance = {"exact",         "redefined", "approximate",
                                                 "virtual-force", "impedance", "none"};
  for (const auto& m : a.avoidance) {
    if (!known_avoidance.count(m)) {
      throw InputError(
          fmt::format("--avoidance: unknown method '{}' (expected exact, redefined, approximate, "
                      "virtual-force, impedance, none)",
                      m));
    }
  }
  if (a.jobs < 1) throw InputError("--jobs must be at least 1");
  // The methods of each controller: its own (without none) by default, else those of --avoidance
  // that belong to it. A controller left without a method for local or hybrid is an error.
  std::map<std::string, std::vector<std::string>> methods_of;
  const bool reactive_strategy =
      std::find_if(a.strategies.begin(), a.strategies.end(),
                   [](const std::string& s) { return s != "global"; }) != a.strategies.end();
  for (const auto& controller : a.controllers) {
    const std::vector<std::string>& own = episode::avoidance_methods(controller);
    std::vector<std::string>& methods = methods_of[controller];
    if (a.avoidance.empty()) {
      methods.assign(own.begin(), own.end() - 1);  // "none" is last
    } else {
      for (const auto& m : a.avoidance) {
        if (std::find(own.begin(), own.end(), m) != own.end()) methods.push_back(m);
      }
    }
    if (methods.empty() && reactive_strategy) {
      std::string list;
      for (const auto& m : own) list += (list.empty() ? "" : ", ") + m;
      throw InputError(fmt::format("--avoidance: no method of the {} controller given (its methods: {})",
                                   controller, list));
    }
  }
  for (std::size_t i = 0; i < a.scenes.size(); ++i) {
    for (const auto& controller : a.controllers) {
      for (const auto& strategy : a.strategies) {
        const std::vector<std::string> methods =
            strategy == "global" ? std::vector<std::string>{"none"} : methods_of[controller];
        for (const auto& m : methods) {
          Job j{a.scenes[i], names[i], strategy, controller, m, "", -1};
          j.dir = fmt::format("{}/{}/{}-{}-{}", a.out, names[i], strategy, controller, m);
          jobs.push_back(j);
        }
      }
    }
  }
  const OutputFolder output_folder(a.out, "-o");  // checked before any run starts
  // --jobs threads take the runs in order; every run is deterministic whatever thread it is on.
  for (const Job& j : jobs) std::filesystem::create_directories(j.dir);
  std::atomic<std::size_t> next{0};
  std::size_t done = 0;
  std::mutex progress;
  auto worker = [&] {
    for (std::size_t k = next++; k < jobs.size(); k = next++) {
      Job& j = jobs[k];
      j.status = run_job(j, a.seed);
      const std::lock_guard<std::mutex> lock(progress);
      ++done;
      std::cerr << fmt::format("compare: [{}/{}] {} {} {} {}: {}\n", done, jobs.size(), j.scene_name,
                               j.strategy, j.controller, j.avoidance,
                               j.status == 0   ? "success"
                               : j.status == 3 ? "not achieved"
                                               : "error");
    }
  };
  std::vector<std::thread> threads;
  const std::size_t n_threads = std::min<std::size_t>(static_cast<std::size_t>(a.jobs), jobs.size());
  for (std::size_t i = 1; i < n_threads; ++i) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();

  nlohmann::json all = nlohmann::json::array();
  std::vector<nlohmann::json> metrics_of(jobs.size());
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const Job& j = jobs[k];
    nlohmann::json m;
    std::ifstream in(j.dir + "/metrics.json");
    if (in) {
      m = nlohmann::json::parse(in, nullptr, false);
    }
    if (m.is_discarded() || !m.is_object()) {
      m = nlohmann::json::object();
      std::ifstream err(j.dir + "/run.err");
      std::string line;
      std::getline(err, line);
      m["error"] = line;
    }
    m["scene"] = j.scene_name;
    m["strategy"] = j.strategy;
    m["controller"] = j.controller;
    m["avoidance"] = j.avoidance;
    m["exit_status"] = j.status;
    m["dir"] = j.dir;
    all.push_back(m);
    metrics_of[k] = m;
  }

  // Per scene, one page that plays its runs side by side (from the runs' own pages).
  std::map<std::string, std::string> side_by_side;  // scene name → page, relative to a.out
  // The scenes in the order of their first run.
  std::vector<std::string> scene_order;
  for (const Job& j : jobs) {
    if (std::find(scene_order.begin(), scene_order.end(), j.scene_name) == scene_order.end())
      scene_order.push_back(j.scene_name);
  }
  for (const std::string& scene_name : scene_order) {
    nlohmann::json merged;
    for (const Job& j : jobs) {
      if (j.scene_name != scene_name) continue;
      std::ifstream in(j.dir + "/replay.html", std::ios::binary);
      if (!in) continue;
      const std::string html((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      nlohmann::json doc;
      try {
        doc = read_replay_page(html);
      } catch (const std::exception&) {
        continue;
      }
      const std::string rel = std::filesystem::relative(j.dir, a.out + "/" + scene_name).string();
      if (merged.is_null()) {
        merged = doc;
        merged["runs"] = nlohmann::json::array();
        merged["title"] = scene_name + ": the strategies side by side";
        for (auto& [uri, file] : merged["robot"]["mesh_files"].items())
          file = rel + "/" + file.get<std::string>();
      }
      for (const nlohmann::json& run : doc["runs"]) merged["runs"].push_back(run);
    }
    if (merged.is_null()) continue;
    const std::string page = scene_name + "/replay.html";
    write_replay_page(a.out + "/" + page, merged, "-o");
    side_by_side[scene_name] = page;
  }

  std::string report = fmt::format(
      "# nullspace compare\n\nEvery strategy, controller and avoidance method on every scene, same seed "
      "({}). "
      "Each row of a scene's table links to its run folder (metrics.json, timeseries.csv, plots).\n",
      a.seed);
  report += kReadingGuide;
  // The verdicts first: scene × strategy.
  report += "\n## Verdicts\n\n| scene |";
  for (const auto& strategy : a.strategies) report += fmt::format(" {} |", strategy);
  report += "\n|---|";
  for (std::size_t i = 0; i < a.strategies.size(); ++i) report += "---|";
  report += "\n";
  const bool several_controllers = a.controllers.size() > 1;
  for (const auto& scene_name : scene_order) {
    report += fmt::format("| {} |", scene_name);
    for (const auto& strategy : a.strategies) {
      std::vector<std::string> entries;
      for (std::size_t k = 0; k < jobs.size(); ++k) {
        const Job& j = jobs[k];
        if (j.scene_name != scene_name || j.strategy != strategy) continue;
        std::string who = strategy == "global" ? std::string() : j.avoidance;
        if (several_controllers) who = who.empty() ? j.controller : j.controller + "/" + who;
        entries.push_back(who.empty() ? verdict(metrics_of[k]) : who + ": " + verdict(metrics_of[k]));
      }
      std::string text;
      for (const auto& e : entries) text += (text.empty() ? "" : "<br>") + e;
      report += fmt::format(" {} |", text.empty() ? "–" : text);
    }
    report += "\n";
  }

  std::string current;
  for (std::size_t k = 0; k < jobs.size(); ++k) {
    const Job& j = jobs[k];
    const nlohmann::json& m = metrics_of[k];
    if (j.scene_name != current) {
      current = j.scene_name;
      report += fmt::format("\n## {}\n\n", current);
      report += scene_description(j.scene_path);
      if (side_by_side.count(current))
        report += fmt::format(
            "3-D replay of every run side by side: [{}]({}); each run's own: its `replay` link.\n\n",
            side_by_side[current], side_by_side[current]);
      report +=
          "| strategy | controller | avoidance | success | collided | protective stop | min clearance [m] | "
          "final error [m] | duration [s] | plan time [s] | tick mean [µs] | tick p99 [µs] | why it ended "
          "| replay |\n";
      report += "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    }
    const std::string rel = std::filesystem::relative(j.dir, a.out).string();
    if (m.contains("error")) {
      report += fmt::format("| [{}]({}) | {} | {} | error: {} | | | | | | | | | | |\n", j.strategy, rel,
                            j.controller, j.avoidance, m["error"].get<std::string>());
      continue;
    }
    const bool collided = m.value("collided", false);
    report += fmt::format(
        "| [{}]({}) | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1f} | {:.1f} | {} | {} |\n", j.strategy,
        rel, j.controller, j.avoidance, cell(m, "success", ""),
        collided ? fmt::format("yes ({} deep)", episode::depth_text(deepest_depth(m)))
                 : cell(m, "collided", ""),
        cell(m, "protective_stop", ""), clearance_cell(m), cell(m, "final_position_error_m", "{:.4f}"),
        cell(m, "duration_s", "{:.2f}"), cell(m, "plan_time_s", "{:.3f}"),
        m["control_step_us"]["mean"].get<double>(), m["control_step_us"]["p99"].get<double>(),
        table_text(episode::end_cause(m) +
                   (episode::replan_summary(m).empty() ? std::string() : "; " + episode::replan_summary(m))),
        std::filesystem::exists(j.dir + "/replay.html") ? fmt::format("[replay]({}/replay.html)", rel)
                                                        : std::string("–"));
  }
  // Plots side by side, per scene.
  current.clear();
  for (const Job& j : jobs) {
    if (j.scene_name != current) {
      current = j.scene_name;
      report += fmt::format("\n### {}: top views and clearance\n\n", current);
    }
    const std::string rel = std::filesystem::relative(j.dir, a.out).string();
    report += fmt::format("**{} / {} / {}**\n\n![top]({}/top_view.svg) ![clearance]({}/clearance.svg)\n\n",
                          j.strategy, j.controller, j.avoidance, rel, rel);
  }
  {
    std::ofstream f(a.out + "/compare.json");
    f << episode::json_text(all, 2) << "\n";
    std::ofstream r(a.out + "/report.md");
    r << report;
  }
  // The verdicts and the tables on standard output.
  const std::size_t verdicts = report.find("\n## Verdicts");
  std::cout << report.substr(verdicts + 1, report.find("\n### ") - verdicts - 1) << "\n";
  std::cout << fmt::format("compare: {} runs; report in {}/report.md, metrics in {}/compare.json\n",
                           jobs.size(), a.out, a.out);
  return kExitOk;
}

}  // namespace

Command add_compare_command(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand("compare",
                                     "Run every strategy and avoidance method on every scene; write a "
                                     "table (report.md), compare.json and the per-run folders");
  cmd->add_option("scenes", a->scenes, "scene files")->required();
  cmd->add_option("--strategies", a->strategies, "strategies to run (default: global local hybrid)")
      ->delimiter(',');
  cmd->add_option("--avoidance", a->avoidance,
                  "avoidance methods for local, hybrid and replan, each run with the controllers it belongs "
                  "to (default: "
                  "exact,redefined,approximate for kinematic; virtual-force,impedance for dynamic)")
      ->delimiter(',');
  cmd->add_option("--controller", a->controllers, "controllers: kinematic, dynamic (default: kinematic)")
      ->delimiter(',');
  cmd->add_option("-o,--output", a->out, "output folder (default out/compare)");
  cmd->add_option("--jobs", a->jobs, "runs at a time (default 2)")->check(whole_number(1, 256));
  cmd->add_option("--seed", a->seed, "seed of every run (default 1)")->check(seed_number());
  return [a] { return run_compare(*a); };
}

}  // namespace nullspace::apps
