// nullspace study SPEC.yaml -o DIR [--shard K/N] [--jobs N] [--keep none|failures|all]
// nullspace study merge DIR... -o DIR
//
// The folder of a study:
//   study_spec.json      the resolved spec (what merge checks the shards against)
//   problems/<id>.yaml   each generated problem's scene file (`nullspace run` replays it)
//   results/<id>.json    each problem's generation record and runs, written once all its runs
//                        ended: a re-run skips the problems whose results exist (resume)
//   runs/<id>/<method>/  with --keep: that run's metrics.json, timeseries.csv and plots
//   study.json, study.csv, timing.json, report.md, success.svg, clearance.svg
//                        the outputs, from every problem's results (an unsharded run, or merge)
// Episodes run in this process (episode::run_episode), --jobs threads at a time, each problem on
// one thread; the outputs are ordered by problem and method, so they do not depend on --jobs,
// on the shards, or on the order the problems finished in.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "apps/cli_util.hpp"
#include "apps/commands.hpp"
#include "apps/replay.hpp"
#include "apps/run_outputs.hpp"
#include "apps/svg_plot.hpp"
#include "nullspace/episode/episode.hpp"
#include "nullspace/episode/faults.hpp"
#include "nullspace/episode/run_settings.hpp"
#include "nullspace/episode/study.hpp"
#include "nullspace/models/error.hpp"
#include "nullspace/planning/problem_generator.hpp"

namespace nullspace::apps {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using episode::StudyMethod;
using episode::StudyProblem;
using episode::StudySpec;

struct StudyArgs {
  std::string spec;
  std::string out;
  std::string shard;
  int jobs = 1;
  std::string keep = "none";
};

struct MergeArgs {
  std::vector<std::string> dirs;
  std::string out;
};

struct Shard {
  int k = 0, n = 1;
  std::string source = "";  // where it came from: "--shard", "SLURM_ARRAY_TASK_ID", ...
};

int env_int(const char* name, int fallback = -1) {
  const char* v = std::getenv(name);
  if (!v || !*v) return fallback;
  char* end = nullptr;
  const long x = std::strtol(v, &end, 10);
  if (*end != '\0' || x < 0 || x > 1000000)
    throw InputError(fmt::format("{}='{}': expected a whole number ≥ 0", name, v));
  return static_cast<int>(x);
}

// --shard K/N, else a Slurm array task, else a Kubernetes Indexed Job (JOB_COMPLETION_INDEX with
// the count in NULLSPACE_SHARDS), else the whole study.
Shard resolve_shard(const std::string& flag) {
  Shard s;
  if (!flag.empty()) {
    const auto slash = flag.find('/');
    int k = -1, n = -1;
    if (slash != std::string::npos) {
      try {
        std::size_t a = 0, b = 0;
        k = std::stoi(flag.substr(0, slash), &a);
        n = std::stoi(flag.substr(slash + 1), &b);
        if (a != slash || b != flag.size() - slash - 1) k = -1;
      } catch (const std::exception&) {
        k = -1;
      }
    }
    if (k < 0 || n < 1 || k >= n) {
      throw InputError(fmt::format("--shard '{}': expected K/N with 0 ≤ K < N (0-based K), e.g. 0/4", flag));
    }
    return {k, n, "--shard"};
  }
  if (const int id = env_int("SLURM_ARRAY_TASK_ID"); id >= 0) {
    // K is the task's own index; N the study's shard count: NULLSPACE_SHARDS (scripts/slurm/submit
    // sets it, so that a resubmitted task, --array=3,7, still runs its own shard), else the array
    // itself when it is a plain 0..N−1 range.
    const int shards = env_int("NULLSPACE_SHARDS");
    const int count = env_int("SLURM_ARRAY_TASK_COUNT");
    const int lo = env_int("SLURM_ARRAY_TASK_MIN"), hi = env_int("SLURM_ARRAY_TASK_MAX");
    if (shards > 0) {
      s = {id, shards, "SLURM_ARRAY_TASK_ID"};
    } else if (lo == 0 && hi >= 0 && (count < 0 || count == hi + 1)) {
      s = {id, hi + 1, "SLURM_ARRAY_TASK_ID"};
    } else {
      throw InputError(
          fmt::format("SLURM_ARRAY_TASK_ID {}: the array is not 0..N−1 (MIN {}, MAX {}, COUNT {}); set "
                      "NULLSPACE_SHARDS to the "
                      "study's shard count",
                      id, lo, hi, count));
    }
    if (s.k >= s.n) throw InputError(fmt::format("SLURM_ARRAY_TASK_ID {} ≥ the shard count {}", id, s.n));
    return s;
  }
  if (const int id = env_int("JOB_COMPLETION_INDEX"); id >= 0) {
    const int count = env_int("NULLSPACE_SHARDS");
    if (count < 1)
      throw InputError("JOB_COMPLETION_INDEX is set without NULLSPACE_SHARDS (the Job's completions)");
    if (id >= count)
      throw InputError(fmt::format("JOB_COMPLETION_INDEX {} ≥ NULLSPACE_SHARDS {}", id, count));
    return {id, count, "JOB_COMPLETION_INDEX"};
  }
  return s;
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw InputError(fmt::format("{}: cannot read", file.string()));
  try {
    return nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: not JSON ({})", file.string(), e.what()));
  }
}

nlohmann::json spec_json(const StudySpec& spec) {
  nlohmann::json j = {{"file", fs::absolute(spec.file).lexically_normal().string()},
                      {"name", spec.name},
                      {"digest", spec.digest}};
  return j;
}

// ---------------------------------------------------------------------------------------------
// Progress on standard error: a bar with ETA on a terminal, else a line per percent.

class Progress {
 public:
  Progress(int total, int already)
      : total_(total), done_(already), start_done_(already), tty_(isatty(2) != 0) {}
  void step(int runs) {
    std::lock_guard<std::mutex> lock(mutex_);
    done_ += runs;
    const double elapsed = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = (done_ - start_done_) / std::max(elapsed, 1e-9);
    const double eta = rate > 0.0 ? (total_ - done_) / rate : 0.0;
    const int percent = total_ > 0 ? 100 * done_ / total_ : 100;
    if (tty_) {
      const int width = 30, fill = total_ > 0 ? width * done_ / total_ : width;
      std::cerr << fmt::format("\rstudy [{}{}] {}/{} runs, {:.1f} runs/s, ETA {}   ", std::string(fill, '#'),
                               std::string(width - fill, '.'), done_, total_, rate, duration(eta))
                << std::flush;
      if (done_ >= total_) std::cerr << "\n";
    } else if (percent > last_percent_) {
      last_percent_ = percent;
      std::cerr << fmt::format("study: {}% ({}/{} runs), {:.1f} runs/s, ETA {}\n", percent, done_, total_,
                               rate, duration(eta));
    }
  }

 private:
  static std::string duration(double s) {
    const long t = std::lround(s);
    return t >= 60 ? fmt::format("{}m{:02d}s", t / 60, t % 60) : fmt::format("{}s", t);
  }
  std::mutex mutex_;
  int total_, done_, start_done_;
  bool tty_;
  int last_percent_ = -1;
  Clock::time_point start_ = Clock::now();
};

// ---------------------------------------------------------------------------------------------
// One problem: generate, write its scene, run every method, write its results.

nlohmann::json failed_run(const std::string& reason, const std::string& detail) {
  return {{"success", false},
          {"collided", false},
          {"protective_stop", false},
          {"end_reason", reason},
          {"end_detail", detail}};
}

nlohmann::json run_problem(const StudySpec& spec, const StudyProblem& p,
                           const std::vector<StudyMethod>& methods, const fs::path& dir,
                           const std::string& keep) {
  const fs::path problems = dir / "problems";
  const std::string scene_file = fmt::format("problems/{}.yaml", p.id);
  nlohmann::json result = {{"spec_digest", spec.digest}};
  nlohmann::json problem = {{"id", p.id},
                            {"index", p.index},
                            {"family", std::string(to_string(p.family))},
                            {"seed", p.seed},
                            {"scene_file", scene_file}};
  GeneratedProblem g;
  try {
    g = generate_problem(episode::problem_spec(spec, p.family, problems.string()), p.seed);
  } catch (const std::exception& e) {
    problem["generated"] = false;
    problem["error"] = e.what();
    result["problem"] = problem;
    result["runs"] = nlohmann::json::array();
    result["timing"] = nlohmann::json::array();
    return result;
  }
  problem["generated"] = true;
  problem["draw_seed"] = g.draw_seed;
  problem["rejected"] = g.rejected();
  problem["rejections"] = g.rejections;
  problem["scene"] = g.scene.name;
  if (g.unknown_obstacle >= 0) {
    problem["meet_link"] = g.meet_link;
    problem["meet_time_s"] = g.meet_time;
    problem["radius_m"] = g.radius;
    problem["speed_m_s"] = g.speed;
  }
  result["problem"] = problem;
  const std::string scene_path = (dir / scene_file).string();
  write_file_atomically(scene_path, "-o", episode::study_scene_yaml(spec, g));
  const Scene scene = load_scene(scene_path);  // what `nullspace run` reads

  nlohmann::json runs = nlohmann::json::array(), timing = nlohmann::json::array();
  for (const StudyMethod& m : methods) {
    nlohmann::json run = {{"problem", p.id},          {"family", std::string(to_string(p.family))},
                          {"strategy", m.strategy},   {"controller", m.controller},
                          {"avoidance", m.avoidance}, {"scene_file", scene_file}};
    if (!m.fault.empty()) run["fault"] = m.fault;
    nlohmann::json t = {{"problem", p.id}, {"method", m.id()}};
    nlohmann::json metrics;
    try {
      episode::RunOverrides o;
      o.strategy = m.strategy;
      o.controller = m.controller;
      o.avoidance = m.avoidance;
      // The set's faults that this run has the part for (a sensing fault does nothing to the
      // global strategy's joint tracker, velocity-limit to torque drives: docs/faults.md).
      for (const episode::Fault& f : episode::parse_faults(m.faults, scene, "faults." + m.fault)) {
        if (episode::fault_applies(f.kind, m.controller, m.strategy != "global")) o.faults.push_back(f.text);
      }
      const episode::RunSettings settings = episode::resolve_settings(scene, o);
      // The generator's plan is the one this scene's plan: section gives (planning/problem_generator.hpp;
      // tests/apps/study_test.cpp replays runs with `nullspace run`, which plans): one plan per problem.
      const bool planned = m.strategy != "local";
      const episode::Episode e = planned ? episode::run_episode(scene, settings, &g.plan, g.plan_time_s)
                                         : episode::run_episode(scene, settings);
      if (e.status == episode::EpisodeStatus::NoPlan) {
        metrics = failed_run("no plan", e.message);
      } else {
        metrics = e.metrics;
        const bool failed = !e.success();
        if (keep == "all" || (keep == "failures" && failed)) {
          const fs::path run_dir = dir / "runs" / p.id / m.id();
          fs::create_directories(run_dir);
          write_run_outputs(run_dir.string(), scene, e);
        }
      }
    } catch (const InputError& e) {
      metrics = failed_run("invalid", e.what());
    }
    for (const std::string& key : episode::wall_clock_keys()) {
      if (metrics.contains(key)) {
        t[key] = metrics[key];
        metrics.erase(key);
      }
    }
    if (metrics.contains("replan_events")) {  // each replan's planning time is wall-clock too
      nlohmann::json times = nlohmann::json::array();
      for (nlohmann::json& event : metrics["replan_events"]) {
        times.push_back(event.value("plan_time_s", 0.0));
        event.erase("plan_time_s");
      }
      t["replan_plan_time_s"] = times;
    }
    for (auto it = metrics.begin(); it != metrics.end(); ++it) {
      if (!run.contains(it.key())) run[it.key()] = it.value();
    }
    runs.push_back(run);
    timing.push_back(t);
  }
  result["runs"] = runs;
  result["timing"] = timing;
  return result;
}

// ---------------------------------------------------------------------------------------------
// The outputs, from the results of every problem.

std::string csv_cell(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) return fmt::format("{:.9g}", v.get<double>());
  std::string s = v.is_string() ? v.get<std::string>() : episode::json_text(v);
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// Where a failed run failed, for the report: (cause, detail).
std::pair<std::string, std::string> failure_cause(const nlohmann::json& run) {
  const std::string reason = run.value("end_reason", std::string("?"));
  const nlohmann::json& d = run.contains("end_detail") ? run["end_detail"] : nlohmann::json();
  auto str = [](const nlohmann::json& j, const char* key) {
    return j.is_object() && j.contains(key) && j[key].is_string() ? j[key].get<std::string>()
                                                                  : std::string("?");
  };
  if (reason == "collision" && d.is_object() && d.contains("first_contact")) {
    const nlohmann::json& c = d["first_contact"];
    return {"collided", fmt::format("{} hit {}", str(c, "link"),
                                    c.contains("obstacle") ? str(c, "obstacle") : str(c, "other_link"))};
  }
  if (reason == "protective stop" && d.is_object() && d.contains("protective_stop")) {
    const nlohmann::json& s = d["protective_stop"];
    return {"protective stop",
            fmt::format("{} near {}", str(s, "link"),
                        s.contains("other_link") ? str(s, "other_link") : str(s, "obstacle"))};
  }
  if (reason == "time limit") {
    const bool stalled = d.is_object() && d.contains("time_limit") && d["time_limit"].is_object() &&
                         d["time_limit"].value("stalled", false);
    return {stalled ? "stalled" : "time limit", stalled ? "no progress in the last second" : "still moving"};
  }
  if (reason == "limit exceeded")
    return {"limit exceeded",
            run.contains("limits_exceeded") ? episode::json_text(run["limits_exceeded"]) : ""};
  if (reason == "no plan" || reason == "invalid") return {reason, d.is_string() ? d.get<std::string>() : ""};
  if (reason == "goal reached") return {"other", "goal reached but not a success"};
  return {reason, ""};
}

std::string percent(double x) {
  return fmt::format("{:.1f} %", 100.0 * x);
}

// wall_s, jobs, runs_run: this invocation's wall time, threads and the runs it ran itself (0 for
// merge, or a re-run that found every result).
void write_outputs(const fs::path& dir, const StudySpec& spec, const std::vector<StudyProblem>& problems,
                   double wall_s, int jobs, std::size_t runs_run) {
  const std::vector<StudyMethod> methods = episode::study_methods(spec);
  nlohmann::json runs = nlohmann::json::array(), timing_runs = nlohmann::json::array();
  nlohmann::json problem_list = nlohmann::json::array();
  std::map<std::string, int> rejections;
  std::vector<std::string> missing;
  int rejected = 0, not_generated = 0;
  for (const StudyProblem& p : problems) {
    const fs::path file = dir / "results" / (p.id + ".json");
    if (!fs::exists(file)) {
      missing.push_back(p.id);
      continue;
    }
    const nlohmann::json r = read_json(file);
    const nlohmann::json& pr = r["problem"];
    problem_list.push_back(pr);
    if (!pr.value("generated", false)) ++not_generated;
    rejected += pr.value("rejected", 0);
    if (pr.contains("rejections"))
      for (auto it = pr["rejections"].begin(); it != pr["rejections"].end(); ++it)
        rejections[it.key()] += it.value().get<int>();
    for (const auto& run : r["runs"]) runs.push_back(run);
    for (const auto& t : r["timing"]) timing_runs.push_back(t);
  }
  const nlohmann::json aggregates = episode::study_aggregates(runs, spec);
  nlohmann::json study = {{"name", spec.name},
                          {"spec_digest", spec.digest},
                          {"seed", spec.seed},
                          {"sensing", spec.sensing},
                          {"problems_planned", problems.size()},
                          {"problems", problem_list},
                          {"problems_missing", missing},
                          {"problems_not_generated", not_generated},
                          {"rejected_draws", rejected},
                          {"rejections", rejections},
                          {"runs", runs},
                          {"aggregates", aggregates}};
  write_file_atomically((dir / "study.json").string(), "-o", episode::json_text(study, 2) + "\n");

  // timing.json: the wall-clock figures, apart (they differ from one run of the study to the next).
  std::map<std::string, std::vector<double>> plan_times;
  for (const auto& t : timing_runs) {
    if (t.contains("plan_time_s") && t["plan_time_s"].is_number())
      plan_times[t["method"].get<std::string>()].push_back(t["plan_time_s"].get<double>());
  }
  nlohmann::json timing_agg = nlohmann::json::array();
  for (const StudyMethod& m : methods) {
    const auto it = plan_times.find(m.id());
    nlohmann::json a = {
        {"strategy", m.strategy},
        {"controller", m.controller},
        {"avoidance", m.avoidance},
        {"plan_time_median_s",
         it == plan_times.end() ? nlohmann::json() : nlohmann::json(episode::quantile(it->second, 0.5))}};
    if (!m.fault.empty()) a["fault"] = m.fault;
    timing_agg.push_back(std::move(a));
  }
  nlohmann::json timing = {{"wall_time_s", wall_s},
                           {"jobs", jobs},
                           {"runs_run", runs_run},
                           {"runs", timing_runs},
                           {"aggregates", timing_agg}};
  if (wall_s > 0.0 && runs_run > 0) timing["runs_per_second"] = static_cast<double>(runs_run) / wall_s;
  write_file_atomically((dir / "timing.json").string(), "-o", episode::json_text(timing, 2) + "\n");

  // study.csv: one row per run; the columns every run has, then the wall-clock ones.
  {
    std::vector<std::string> cols{"problem",
                                  "family",
                                  "strategy",
                                  "controller",
                                  "avoidance",
                                  "scene_file",
                                  "success",
                                  "end_reason",
                                  "collided",
                                  "contact_steps",
                                  "protective_stop",
                                  "min_clearance_m",
                                  "final_position_error_m",
                                  "final_orientation_error_rad",
                                  "duration_s",
                                  "path_length_ee_m",
                                  "tracking_error_rms_m",
                                  "joint_limit_violations",
                                  "max_joint_velocity_ratio",
                                  "max_joint_acceleration_ratio",
                                  "seed",
                                  "planner",
                                  "sensing"};
    if (!spec.faults.empty()) cols.insert(cols.begin() + 5, "fault");  // after avoidance
    std::string csv;
    for (std::size_t i = 0; i < cols.size(); ++i) csv += (i ? "," : "") + cols[i];
    csv += ",plan_time_s,wall_time_s\n";
    for (std::size_t r = 0; r < runs.size(); ++r) {
      for (std::size_t i = 0; i < cols.size(); ++i)
        csv += (i ? "," : "") + csv_cell(runs[r].contains(cols[i]) ? runs[r][cols[i]] : nlohmann::json());
      const nlohmann::json& t = timing_runs[r];
      csv += "," + csv_cell(t.contains("plan_time_s") ? t["plan_time_s"] : nlohmann::json()) + "," +
             csv_cell(t.contains("wall_time_s") ? t["wall_time_s"] : nlohmann::json()) + "\n";
    }
    write_file_atomically((dir / "study.csv").string(), "-o", csv);
  }

  // Plots: success per family and method with the Wilson intervals; clearance distributions.
  std::vector<std::string> families;
  for (const auto& [f, n] : spec.families) families.emplace_back(to_string(f));
  {
    BarChart chart;
    chart.title = fmt::format("{}: success rate per family (95 % Wilson intervals)", spec.name);
    chart.y_label = "success rate";
    chart.categories = families;
    for (const StudyMethod& m : methods) {
      BarChart::BarSeries s;
      s.label = m.id();
      for (const std::string& f : families) {
        double v = std::nan(""), lo = v, hi = v;
        for (const auto& a : aggregates) {
          if (a["family"] == f && m.matches(a)) {
            v = a["success_rate"].get<double>();
            lo = a["ci_low"].get<double>();
            hi = a["ci_high"].get<double>();
          }
        }
        s.value.push_back(v);
        s.low.push_back(lo);
        s.high.push_back(hi);
      }
      chart.series.push_back(s);
    }
    write_file_atomically((dir / "success.svg").string(), "-o", render_bar_chart(chart));
  }
  {
    LinePlot plot;
    plot.title = fmt::format("{}: minimum clearance over each run (all families)", spec.name);
    plot.x_label = "minimum clearance [m] (≤ 0: contact)";
    plot.y_label = "fraction of runs";
    for (const StudyMethod& m : methods) {
      std::vector<double> c;
      for (const auto& r : runs) {
        if (m.matches(r) && r.contains("min_clearance_m") && r["min_clearance_m"].is_number())
          c.push_back(r["min_clearance_m"].get<double>());
      }
      std::sort(c.begin(), c.end());
      Series s;
      s.label = m.id();
      s.dashed = plot.series.size() >= 10;  // past the palette's ten colours
      for (std::size_t i = 0; i < c.size(); ++i) {
        s.x.push_back(c[i]);
        s.y.push_back(static_cast<double>(i + 1) / static_cast<double>(c.size()));
      }
      plot.series.push_back(s);
    }
    plot.y_min = 0.0;
    plot.y_max = 1.0;
    write_file_atomically((dir / "clearance.svg").string(), "-o", render_line_plot(plot, 860, 380));
  }

  // report.md
  std::string md = fmt::format("# Study {}\n\n", spec.name);
  md += fmt::format(
      "{} problems ({}), {} runs; {} rejected draws redrawn{}. Sensing: {}. Spec digest {}.\n\n",
      problem_list.size(),
      [&] {
        std::string s;
        for (const auto& [f, n] : spec.families)
          s += fmt::format("{}{} {}", s.empty() ? "" : ", ", n, to_string(f));
        return s;
      }(),
      runs.size(), rejected,
      not_generated ? fmt::format(", {} problems could not be generated", not_generated) : "", spec.sensing,
      spec.digest);
  if (!missing.empty())
    md += fmt::format(
        "**Incomplete:** {} of {} problems have no results yet (a shard not merged, or still running).\n\n",
        missing.size(), problems.size());
  md +=
      "How to read it: docs/study.md. Success = goal reached within tolerance, no contact, no protective "
      "stop, "
      "no limit exceeded. Intervals are Wilson 95 % score intervals.\n\n";
  md +=
      "## Success rate per family\n\n![success](success.svg)\n\n| family | strategy | controller | method | "
      "n | "
      "success | 95 % CI | collisions | stops | time limits | clearance p5 | median "
      "|\n|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& a : aggregates) {
    auto mm = [&](const char* key) {
      return a[key].is_number() ? fmt::format("{:.1f} mm", 1000.0 * a[key].get<double>()) : std::string("–");
    };
    md += fmt::format(
        "| {} | {} | {} | {} | {} | {} | {}–{} | {} | {} | {} | {} | {} |\n", a["family"].get<std::string>(),
        a["strategy"].get<std::string>(), a["controller"].get<std::string>(),
        a["avoidance"].get<std::string>() +
            (a.contains("fault") ? " (faults: " + a["fault"].get<std::string>() + ")" : ""),
        a["n"].get<int>(), percent(a["success_rate"].get<double>()), percent(a["ci_low"].get<double>()),
        percent(a["ci_high"].get<double>()), a["collisions"].get<int>(), a["protective_stops"].get<int>(),
        a["time_limits"].get<int>(), mm("min_clearance_p5_m"), mm("min_clearance_median_m"));
  }
  md += "\n## Clearance\n\n![clearance](clearance.svg)\n\n";
  md += "## Failures by cause\n\n";
  std::map<std::string, std::map<std::string, std::vector<std::string>>> causes;  // method → cause → entries
  std::map<std::string, std::map<std::string, int>> details;  // cause → detail → count
  for (const auto& r : runs) {
    if (r.value("success", false)) continue;
    const auto [cause, detail] = failure_cause(r);
    const std::string m = episode::method_id(r);
    // The scene file, and the replay of the run where --keep kept it.
    const std::string replay = fmt::format("runs/{}/{}/replay.html", r["problem"].get<std::string>(), m);
    std::error_code ec;
    causes[m][cause].push_back(fmt::format("`{}`", r["scene_file"].get<std::string>()) +
                               (fs::exists(dir / replay, ec) ? fmt::format(" ([replay]({}))", replay) : ""));
    details[cause][detail] += 1;
  }
  if (causes.empty()) md += "No run failed.\n";
  for (const StudyMethod& m : methods) {
    const auto it = causes.find(m.id());
    if (it == causes.end()) continue;
    md += fmt::format("**{}**\n\n", m.id());
    for (const auto& [cause, files] : it->second) {
      std::string list;
      for (std::size_t i = 0; i < files.size() && i < 12; ++i)
        list += fmt::format("{}{}", i ? ", " : "", files[i]);
      if (files.size() > 12) list += fmt::format(" and {} more", files.size() - 12);
      md += fmt::format("- {} ({}): {}\n", cause, files.size(), list);
    }
    md += "\n";
  }
  if (!details.empty()) {
    md += "Where (all methods):\n\n| cause | detail | runs |\n|---|---|---|\n";
    for (const auto& [cause, by] : details)
      for (const auto& [detail, n] : by) md += fmt::format("| {} | {} | {} |\n", cause, detail, n);
    md += "\n";
  }
  // Replans (the replan strategy): per method, how many, by trigger and by outcome.
  std::map<std::string, std::map<std::string, int>> triggers, outcomes;  // method → name → count
  std::map<std::string, int> replanned_runs;
  for (const auto& r : runs) {
    const nlohmann::json events = r.value("replan_events", nlohmann::json::array());
    if (events.empty()) continue;
    const std::string m = episode::method_id(r);
    replanned_runs[m] += 1;
    for (const auto& e : events) {
      triggers[m][e.value("trigger", std::string())] += 1;
      outcomes[m][e.value("status", std::string())] += 1;
    }
  }
  if (!replanned_runs.empty()) {
    md +=
        "## Replans\n\n| method | runs that replanned | replans by trigger | by outcome "
        "|\n|---|---|---|---|\n";
    auto list = [](const std::map<std::string, int>& counts) {
      std::string text;
      int total = 0;
      for (const auto& [name, n] : counts) {
        text += fmt::format("{}{} {}", text.empty() ? "" : ", ", name, n);
        total += n;
      }
      return fmt::format("{} ({})", total, text);
    };
    for (const StudyMethod& m : methods) {
      if (!replanned_runs.count(m.id())) continue;
      md += fmt::format("| {} | {} | {} | {} |\n", m.id(), replanned_runs[m.id()], list(triggers[m.id()]),
                        list(outcomes[m.id()]));
    }
    md += "\n";
  }
  md += fmt::format(
      "Replay any run: `nullspace run DIR/problems/ID.yaml --strategy S --controller C --avoidance M`{}.\n\n",
      spec.faults.empty() ? ""
                          : ", with a `--fault` for each fault of its set that its run lists in `faults`");
  if (wall_s > 0.0 && runs_run > 0)
    md += fmt::format(
        "Wall time: {:.1f} s for {} runs with {} jobs ({:.1f} runs/s); timing.json has each run's.\n", wall_s,
        runs_run, jobs, static_cast<double>(runs_run) / wall_s);
  write_file_atomically((dir / "report.md").string(), "-o", md);
}

// ---------------------------------------------------------------------------------------------

int run_study(const StudyArgs& args) {
  const StudySpec spec = episode::load_study_spec(args.spec);
  const Shard shard = resolve_shard(args.shard);
  if (args.keep != "none" && args.keep != "failures" && args.keep != "all")
    throw InputError(fmt::format("--keep '{}': expected none, failures or all", args.keep));
  const fs::path dir = args.out;
  const OutputFolder folder(args.out, "-o");
  const fs::path spec_file = dir / "study_spec.json";
  if (fs::exists(spec_file)) {
    const nlohmann::json old = read_json(spec_file);
    if (old.value("digest", std::string()) != spec.digest) {
      throw InputError(
          fmt::format("-o {}: holds another study (spec digest {}, this spec's {}); use another folder",
                      args.out, old.value("digest", std::string("?")), spec.digest));
    }
  }
  fs::create_directories(dir / "problems");
  fs::create_directories(dir / "results");
  write_file_atomically(spec_file.string(), "-o", episode::json_text(spec_json(spec), 2) + "\n");

  const std::vector<StudyProblem> problems = episode::study_problems(spec);
  const std::vector<StudyMethod> methods = episode::study_methods(spec);
  std::vector<StudyProblem> mine, todo;
  for (const StudyProblem& p : problems)
    if (p.index % shard.n == shard.k) mine.push_back(p);
  for (const StudyProblem& p : mine) {
    const fs::path file = dir / "results" / (p.id + ".json");
    bool done = false;
    if (fs::exists(file)) {
      try {
        done = read_json(file).value("spec_digest", std::string()) == spec.digest;
      } catch (const InputError&) {
        done = false;  // a damaged result is run again
      }
    }
    if (!done) todo.push_back(p);
  }
  const int runs_total = static_cast<int>(mine.size() * methods.size());
  std::cerr << fmt::format(
      "study {}: {} problems × {} methods{}; {} to run, {} done before\n", spec.name, mine.size(),
      methods.size(),
      shard.n > 1 ? fmt::format(" (shard {}/{} from {})", shard.k, shard.n, shard.source) : "", todo.size(),
      mine.size() - todo.size());
  const auto wall_start = Clock::now();
  Progress progress(runs_total, static_cast<int>((mine.size() - todo.size()) * methods.size()));
  std::atomic<std::size_t> next{0}, runs_run{0};
  std::mutex error_mutex;
  std::exception_ptr first_error;
  auto worker = [&] {
    for (std::size_t i = next++; i < todo.size(); i = next++) {
      try {
        const nlohmann::json r = run_problem(spec, todo[i], methods, dir, args.keep);
        write_file_atomically((dir / "results" / (todo[i].id + ".json")).string(), "-o",
                              episode::json_text(r, 1) + "\n");
        runs_run += r["runs"].size();
      } catch (...) {
        // The first error ends the study: no new problem is started, and it is rethrown as it
        // was (bad input exits 2, anything else is an internal error).
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!first_error) first_error = std::current_exception();
        next = todo.size();
      }
      progress.step(static_cast<int>(methods.size()));
    }
  };
  const int jobs =
      std::max(1, std::min<int>(args.jobs, static_cast<int>(std::max<std::size_t>(1, todo.size()))));
  std::vector<std::thread> threads;
  for (int j = 1; j < jobs; ++j) threads.emplace_back(worker);
  worker();
  for (auto& t : threads) t.join();
  if (first_error) std::rethrow_exception(first_error);
  const double wall = std::chrono::duration<double>(Clock::now() - wall_start).count();
  if (shard.n > 1) {
    std::cout << fmt::format(
        "study: shard {}/{}: results of {} problems in {}/results/ ({:.1f} s); join the shards with "
        "`nullspace study "
        "merge DIR... -o DIR`\n",
        shard.k, shard.n, mine.size(), args.out, wall);
    return kExitOk;
  }
  write_outputs(dir, spec, problems, wall, jobs, runs_run);
  std::cout << fmt::format(
      "study: {} problems, {} runs in {:.1f} s; report in {}/report.md (study.json, study.csv)\n",
      problems.size(), problems.size() * methods.size(), wall, args.out);
  return kExitOk;
}

// The scene file of a shard's problem, with robot.urdf made relative to the merged folder.
std::string rebase_scene(const std::string& text, const fs::path& from_dir, const fs::path& to_dir) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line)) {
    const std::string key = "  urdf: ";
    if (line.rfind(key, 0) == 0) {
      const fs::path urdf = line.substr(key.size());
      const fs::path abs = (urdf.is_absolute() ? urdf : from_dir / urdf).lexically_normal();
      const fs::path rel = abs.lexically_relative(fs::absolute(to_dir).lexically_normal());
      line = key + (rel.empty() ? abs : rel).generic_string();
    }
    out += line + "\n";
  }
  return out;
}

int run_merge(const MergeArgs& args) {
  if (args.dirs.empty()) throw InputError("study merge: expected the shards' folders");
  std::optional<std::string> spec_path;
  std::string digest;
  for (const std::string& d : args.dirs) {
    const fs::path f = fs::path(d) / "study_spec.json";
    if (!fs::exists(f)) throw InputError(fmt::format("{}: not a study folder (no study_spec.json)", d));
    const nlohmann::json j = read_json(f);
    if (!spec_path) {
      spec_path = j.value("file", std::string());
      digest = j.value("digest", std::string());
    } else if (j.value("digest", std::string()) != digest) {
      throw InputError(fmt::format("{}: a shard of another study (spec digest {}, expected {})", d,
                                   j.value("digest", std::string("?")), digest));
    }
  }
  const StudySpec spec = episode::load_study_spec(*spec_path);
  if (spec.digest != digest) {
    throw InputError(fmt::format("{}: the spec changed since the shards ran (digest {}, the shards' {})",
                                 *spec_path, spec.digest, digest));
  }
  // Every shard's results read and checked before anything is written.
  struct ShardFolder {
    fs::path dir;
    std::vector<std::string> ids;
  };
  std::vector<ShardFolder> shards;
  const fs::path out = args.out;
  const fs::path out_abs = fs::absolute(out).lexically_normal();
  for (const std::string& d : args.dirs) {
    ShardFolder s{fs::absolute(d).lexically_normal(), {}};
    const fs::path results = s.dir / "results";
    if (!fs::is_directory(results))
      throw InputError(fmt::format("{}: no results/ folder (not a study folder)", d));
    for (const auto& e : fs::directory_iterator(results)) {
      if (e.path().extension() != ".json") continue;
      const nlohmann::json r = read_json(e.path());
      if (r.value("spec_digest", std::string()) != digest || !r.contains("problem") || !r.contains("runs")) {
        throw InputError(
            fmt::format("{}: not a result of this study (spec digest {})", e.path().string(), digest));
      }
      s.ids.push_back(e.path().stem().string());
    }
    std::sort(s.ids.begin(), s.ids.end());
    shards.push_back(std::move(s));
  }
  const OutputFolder folder(args.out, "-o");
  fs::create_directories(out / "problems");
  fs::create_directories(out / "results");
  for (const ShardFolder& s : shards) {
    if (s.dir == out_abs) continue;
    for (const std::string& id : s.ids) {
      fs::copy_file(s.dir / "results" / (id + ".json"), out / "results" / (id + ".json"),
                    fs::copy_options::overwrite_existing);
      const fs::path scene = s.dir / "problems" / (id + ".yaml");
      if (fs::exists(scene)) {
        std::ifstream in(scene);
        std::stringstream text;
        text << in.rdbuf();
        write_file_atomically((out / "problems" / (id + ".yaml")).string(), "-o",
                              rebase_scene(text.str(), s.dir / "problems", out / "problems"));
      }
      if (fs::exists(s.dir / "runs" / id)) {
        fs::create_directories(out / "runs");
        fs::copy(s.dir / "runs" / id, out / "runs" / id,
                 fs::copy_options::recursive | fs::copy_options::overwrite_existing);
      }
    }
  }
  write_file_atomically((out / "study_spec.json").string(), "-o",
                        episode::json_text(spec_json(spec), 2) + "\n");
  const std::vector<StudyProblem> problems = episode::study_problems(spec);
  write_outputs(out, spec, problems, 0.0, 0, 0);
  const nlohmann::json study = read_json(out / "study.json");
  const std::size_t missing = study["problems_missing"].size();
  std::cout << fmt::format("study merge: {} shard folders, {} of {} problems; report in {}/report.md\n",
                           args.dirs.size(), problems.size() - missing, problems.size(), args.out);
  if (missing > 0)
    std::cerr << fmt::format("warning: {} problems have no results (listed in study.json)\n", missing);
  return kExitOk;
}

}  // namespace

Command add_study_command(CLI::App& app) {
  auto a = std::make_shared<StudyArgs>();
  auto m = std::make_shared<MergeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "study",
      "Generated problems × strategies × methods: success rates with Wilson intervals, failures explained");
  cmd->add_option("spec", a->spec, "study spec (YAML, see docs/study.md)");
  cmd->add_option("-o,--output", a->out, "output folder (required)");
  cmd->add_option("--shard", a->shard,
                  "K/N: run the problems whose index is K modulo N (default: from SLURM_ARRAY_TASK_ID, or "
                  "JOB_COMPLETION_INDEX with NULLSPACE_SHARDS, else all)");
  cmd->add_option("--jobs", a->jobs, "problems run at a time (threads, default 1)")
      ->check(whole_number(1, 256));
  cmd->add_option("--keep", a->keep,
                  "per-run files kept (metrics.json, timeseries.csv, plots): none | failures | all")
      ->check(CLI::IsMember({"none", "failures", "all"}));
  CLI::App* merge =
      cmd->add_subcommand("merge", "Join the folders of a study's shards into the outputs of one run");
  merge->add_option("dirs", m->dirs, "the shards' output folders")->required();
  merge->add_option("-o,--output", m->out, "output folder (may be one of the shards')")->required();
  cmd->require_subcommand(0, 1);
  return [a, m, merge] {
    if (merge->parsed()) return run_merge(*m);
    if (a->spec.empty()) throw InputError("study: expected a SPEC.yaml (or `study merge DIR... -o DIR`)");
    if (a->out.empty()) throw InputError("study: -o DIR is required (the study's folder)");
    return run_study(*a);
  };
}

}  // namespace nullspace::apps
