// nullspace compare SCENE... [--strategies ...] [--avoidance ...] [--controller ...] [-o DIR]
//                            [--jobs N] [--seed N]
// Every combination runs as its own `nullspace run` process (OMPL's seed is per process), up to
// --jobs at a time; the metrics are gathered into compare.json and report.md.
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "apps/commands.hpp"
#include "apps/run_settings.hpp"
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

std::string self_binary() {
  std::error_code ec;
  const auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("nullspace") : p.string();
}

std::string quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

pid_t start(const Job& job, const std::string& binary, std::uint32_t seed) {
  const std::string cmd = fmt::format(
      "{} run {} --strategy {} --controller {} --avoidance {} --seed {} -o {} >{} 2>{}", quote(binary),
      quote(job.scene_path), job.strategy, job.controller, job.avoidance, seed, quote(job.dir),
      quote(job.dir + "/run.log"), quote(job.dir + "/run.err"));
  const pid_t pid = fork();
  if (pid == 0) {
    execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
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
    if (s != "global" && s != "local" && s != "hybrid") {
      throw InputError(fmt::format("--strategies: unknown strategy '{}' (expected global, local, hybrid)", s));
    }
  }
  for (const auto& c : a.controllers) {
    if (c != "kinematic" && c != "dynamic") {
      throw InputError(fmt::format("--controller: unknown controller '{}' (expected kinematic, dynamic)", c));
    }
  }
  const std::set<std::string> known_avoidance = {"exact", "redefined", "approximate", "virtual-force", "impedance", "none"};
  for (const auto& m : a.avoidance) {
    if (!known_avoidance.count(m)) {
      throw InputError(fmt::format("--avoidance: unknown method '{}' (expected exact, redefined, approximate, "
                                   "virtual-force, impedance, none)", m));
    }
  }
  if (a.jobs < 1) throw InputError("--jobs must be at least 1");
  // The methods of each controller: its own (without none) by default, else those of --avoidance
  // that belong to it. A controller left without a method for local or hybrid is an error.
  std::map<std::string, std::vector<std::string>> methods_of;
  const bool reactive_strategy =
      std::find_if(a.strategies.begin(), a.strategies.end(), [](const std::string& s) { return s != "global"; }) !=
      a.strategies.end();
  for (const auto& controller : a.controllers) {
    const std::vector<std::string>& own = avoidance_methods(controller);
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
      throw InputError(fmt::format("--avoidance: no method of the {} controller given (its methods: {})", controller,
                                   list));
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
  const std::string binary = self_binary();
  std::map<pid_t, std::size_t> running;
  std::size_t next = 0, done = 0;
  while (done < jobs.size()) {
    while (next < jobs.size() && static_cast<int>(running.size()) < a.jobs) {
      std::filesystem::create_directories(jobs[next].dir);
      running[start(jobs[next], binary, a.seed)] = next;
      ++next;
    }
    int raw = 0;
    const pid_t pid = wait(&raw);
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    Job& j = jobs[it->second];
    j.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
    running.erase(it);
    ++done;
    std::cerr << fmt::format("compare: [{}/{}] {} {} {} {}: {}\n", done, jobs.size(), j.scene_name, j.strategy,
                             j.controller, j.avoidance,
                             j.status == 0 ? "success" : j.status == 3 ? "not achieved" : "error");
  }

  nlohmann::json all = nlohmann::json::array();
  std::string report = "# nullspace compare\n\nEvery strategy, controller and avoidance method on every scene, same seed (" +
                       std::to_string(a.seed) + "). Metrics as in docs/metrics.md; each row links to its run folder.\n";
  std::string current;
  for (const Job& j : jobs) {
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
    if (j.scene_name != current) {
      current = j.scene_name;
      report += fmt::format("\n## {}\n\n", current);
      report += "| strategy | controller | avoidance | success | collided | protective stop | min clearance [m] | final error [m] | duration [s] | plan time [s] | tick mean [µs] | tick p99 [µs] |\n";
      report += "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    }
    const std::string rel = std::filesystem::relative(j.dir, a.out).string();
    if (m.contains("error")) {
      report += fmt::format("| [{}]({}) | {} | {} | error: {} | | | | | | | | |\n", j.strategy, rel, j.controller,
                            j.avoidance, m["error"].get<std::string>());
      continue;
    }
    report += fmt::format("| [{}]({}) | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.1f} | {:.1f} |\n", j.strategy,
                          rel, j.controller, j.avoidance, cell(m, "success", ""), cell(m, "collided", ""),
                          cell(m, "protective_stop", ""),
                          cell(m, "min_clearance_m", "{:.4f}"), cell(m, "final_position_error_m", "{:.4f}"),
                          cell(m, "duration_s", "{:.2f}"), cell(m, "plan_time_s", "{:.3f}"),
                          m["control_step_us"]["mean"].get<double>(), m["control_step_us"]["p99"].get<double>());
  }
  // Plots side by side, per scene.
  current.clear();
  for (const Job& j : jobs) {
    if (j.scene_name != current) {
      current = j.scene_name;
      report += fmt::format("\n### {}: top views and clearance\n\n", current);
    }
    const std::string rel = std::filesystem::relative(j.dir, a.out).string();
    report += fmt::format("**{} / {} / {}**\n\n![top]({}/top_view.svg) ![clearance]({}/clearance.svg)\n\n", j.strategy,
                          j.controller, j.avoidance, rel, rel);
  }
  {
    std::ofstream f(a.out + "/compare.json");
    f << all.dump(2) << "\n";
    std::ofstream r(a.out + "/report.md");
    r << report;
  }
  // The table on standard output.
  std::cout << report.substr(0, report.find("\n### ")) << "\n";
  std::cout << fmt::format("compare: {} runs; report in {}/report.md, metrics in {}/compare.json\n", jobs.size(), a.out,
                           a.out);
  return kExitOk;
}

}  // namespace

Command add_compare_command(CLI::App& app) {
  auto a = std::make_shared<CompareArgs>();
  CLI::App* cmd = app.add_subcommand("compare", "Run every strategy and avoidance method on every scene; write a "
                                                "table (report.md), compare.json and the per-run folders");
  cmd->add_option("scenes", a->scenes, "scene files")->required();
  cmd->add_option("--strategies", a->strategies, "strategies to run (default: global local hybrid)")->delimiter(',');
  cmd->add_option("--avoidance", a->avoidance,
                  "avoidance methods for local and hybrid, each run with the controllers it belongs to (default: "
                  "exact,redefined,approximate for kinematic; virtual-force,impedance for dynamic)")
      ->delimiter(',');
  cmd->add_option("--controller", a->controllers, "controllers: kinematic, dynamic (default: kinematic)")
      ->delimiter(',');
  cmd->add_option("-o,--output", a->out, "output folder (default out/compare)");
  cmd->add_option("--jobs", a->jobs, "runs at a time (default 2)");
  cmd->add_option("--seed", a->seed, "seed of every run (default 1)");
  return [a] { return run_compare(*a); };
}

}  // namespace nullspace::apps
