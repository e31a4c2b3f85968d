// Planning on the 300 MotionBenchMaker problems (benchmarks/mbm-panda/) and on the
// shipped scenes (world/scenes/): per planner and collision backend, the success rate and the
// solve, simplification, timing and total times (median, p95; wall clock and thread CPU), with
// the same OMPL planner on FCL (the same robot spheres against the same primitives, the same
// self pairs, the same certified motion validator) in the same run.
//
//   planning_benchmark [--planners=rrtconnect,prm,...] [--backends=ours,fcl] [--per_family=N]
//                      [--time=S] [--optimizing_time=S] [--scenes=0|1]
//
// Each (backend, planner) is one Google Benchmark entry of one iteration over every problem;
// a table follows. Planning wall times are sensitive to other load on the machine: the CPU
// columns are the calling thread's own time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../planning/fcl_checker.hpp"
#include "nullspace/planning/collision_space_checker.hpp"
#include "nullspace/planning/planner.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

struct Problem {
  std::string family;
  Scene scene;
  std::unique_ptr<CollisionSpace> space;
  std::unique_ptr<CollisionChecker> collision;
};

struct Settings {
  std::vector<std::string> planners{"rrtconnect"};
  std::vector<std::string> backends{"ours", "scalar", "fcl"};
  int per_family = 100;
  double time = 10.0;
  double optimizing_time = 1.0;
  bool scenes = true;
};

struct Sample {
  bool valid = false, solved = false, refused = false;
  double plan = 0, plan_cpu = 0, simplify = 0, param = 0, total = 0, total_cpu = 0;
  double checks = 0, plan_checks = 0, simplify_checks = 0, batch = 0, plan_batch = 0, undecided = 0,
         decided = 0;
};

struct Row {
  std::string backend, planner;
  std::vector<Sample> samples;
};

std::vector<std::unique_ptr<Problem>> g_problems;
std::vector<Row> g_rows;

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(q * static_cast<double>(v.size() - 1) + 0.5)];
}

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream in(s);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void load_problems(const Settings& settings) {
  auto add = [](const std::string& family, const std::string& file) {
    auto p = std::make_unique<Problem>();
    p->family = family;
    p->scene = load_scene(file);
    p->space = std::make_unique<CollisionSpace>(CollisionSpace::build(p->scene));
    p->collision = std::make_unique<CollisionChecker>(CollisionChecker::for_scene(p->scene, *p->space));
    g_problems.push_back(std::move(p));
  };
  for (const char* family : {"table_pick", "box", "bookshelf_small"}) {
    const std::vector<std::string> files = test::files_in(test::mbm_path(family), ".yaml");
    if (files.empty()) throw std::runtime_error(test::missing_data(test::mbm_path(family)));
    for (int i = 0; i < std::min<int>(settings.per_family, static_cast<int>(files.size())); ++i)
      add(family, files[i]);
  }
  if (settings.scenes) {
    std::vector<std::string> files;
    const std::string dir = std::string(NULLSPACE_SOURCE_DIR) + "/world/scenes";
    if (std::filesystem::is_directory(dir)) {
      for (const auto& e : std::filesystem::directory_iterator(dir)) {
        if (e.path().extension() == ".yaml") files.push_back(e.path().string());
      }
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files) {
      try {
        Scene s = load_scene(f);
        if (s.goal.kind != GoalKind::Joints) continue;  // pose goals: IK first, not part of this table
        add("shipped", f);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "skipping %s: %s\n", f.c_str(), e.what());
      }
    }
  }
}

void run(benchmark::State& state, const std::string& backend, const std::string& planner_name,
         const Settings& settings) {
  Row row{backend, planner_name, {}};
  for (auto _ : state) {
    for (const auto& p : g_problems) {
      CollisionSpaceChecker ours(*p->collision);
      ours.set_batch(backend != "scalar");
      std::unique_ptr<test::FclChecker> fcl;
      if (backend == "fcl") {
        fcl = std::make_unique<test::FclChecker>(p->scene.model, p->scene.world.obstacles,
                                                 p->collision->margin(), p->collision->self_pairs());
      }
      StateChecker& checker = fcl ? static_cast<StateChecker&>(*fcl) : ours;
      PlannerOptions options;
      options.planner = planner_name;
      options.time = is_optimizing_planner(planner_name) ? settings.optimizing_time : settings.time;
      Planner planner(p->scene.model, checker, options);
      const PlanResult r = planner.plan(p->scene.robot.start, {p->scene.goal.joints});
      Sample s;
      s.refused = r.status == PlanStatus::InvalidGoal || r.status == PlanStatus::InvalidStart;
      s.valid = !s.refused;
      s.solved = r.status == PlanStatus::Solved;
      s.plan = r.plan_time_s;
      s.plan_cpu = r.plan_cpu_s;
      s.simplify = r.simplify_time_s;
      s.param = r.parameterize_time_s;
      s.total = r.total_time_s;
      s.total_cpu = r.total_cpu_s;
      s.checks = static_cast<double>(r.clearance_checks);
      s.plan_checks = static_cast<double>(r.plan_checks);
      s.simplify_checks = static_cast<double>(r.simplify_checks);
      s.batch = static_cast<double>(r.batch_states);
      s.plan_batch = static_cast<double>(r.plan_batch_states);
      s.undecided = static_cast<double>(r.batch_undecided);
      s.decided = static_cast<double>(r.batch_motions);
      if (s.valid && !s.solved) {
        std::fprintf(stderr, "%s/%s: %s: %s\n", backend.c_str(), planner_name.c_str(), p->scene.name.c_str(),
                     r.message.c_str());
      }
      row.samples.push_back(s);
    }
  }
  std::vector<double> plan, total;
  int solved = 0, valid = 0;
  for (const Sample& s : row.samples) {
    valid += s.valid;
    solved += s.solved;
    if (s.solved) {
      plan.push_back(s.plan);
      total.push_back(s.total);
    }
  }
  state.counters["valid"] = valid;
  state.counters["solved"] = solved;
  state.counters["plan_median_ms"] = 1e3 * quantile(plan, 0.5);
  state.counters["total_median_ms"] = 1e3 * quantile(total, 0.5);
  g_rows.push_back(std::move(row));
}

void print_table() {
  std::printf("\n%-8s %-16s %-9s %7s %7s | %-23s | %-17s | %9s %9s | %-19s | %-19s | %-23s | %s\n", "backend",
              "planner", "family", "solved", "refused", "solve us med/p95", "solve cpu us", "simp us",
              "time us", "total us med/p95", "total cpu us", "checks: solve/simp/time",
              "batch: solve/all, motions decided/not");
  std::map<std::string, double> ours_plan, ours_total;
  for (const Row& row : g_rows) {
    for (const std::string family : {"all", "table_pick", "box", "bookshelf_small", "shipped"}) {
      std::vector<double> plan, plan_cpu, simp, param, total, total_cpu, checks, plan_checks, simp_checks,
          batch, plan_batch, undecided, decided;
      int solved = 0, valid = 0, refused = 0;
      for (std::size_t i = 0; i < row.samples.size(); ++i) {
        if (family != "all" && g_problems[i]->family != family) continue;
        if (family == "all" && g_problems[i]->family == "shipped") continue;
        const Sample& s = row.samples[i];
        valid += s.valid;
        refused += s.refused;
        if (!s.solved) continue;
        ++solved;
        plan.push_back(1e6 * s.plan);
        plan_cpu.push_back(1e6 * s.plan_cpu);
        simp.push_back(1e6 * s.simplify);
        param.push_back(1e6 * s.param);
        total.push_back(1e6 * s.total);
        total_cpu.push_back(1e6 * s.total_cpu);
        checks.push_back(s.checks - s.plan_checks - s.simplify_checks);
        plan_checks.push_back(s.plan_checks);
        simp_checks.push_back(s.simplify_checks);
        batch.push_back(s.batch);
        plan_batch.push_back(s.plan_batch);
        undecided.push_back(s.undecided);
        decided.push_back(s.decided);
      }
      if (valid + refused == 0) continue;
      std::printf(
          "%-8s %-16s %-9.9s %3d/%-3d %7d | %9.0f / %-11.0f | %7.0f / %-7.0f | %9.0f %9.0f | %8.0f / %-8.0f "
          "| %8.0f / %-8.0f | %6.0f / %6.0f / %6.0f | %6.0f / %6.0f, %5.0f / %-5.0f\n",
          row.backend.c_str(), row.planner.c_str(), family.c_str(), solved, valid, refused,
          quantile(plan, 0.5), quantile(plan, 0.95), quantile(plan_cpu, 0.5), quantile(plan_cpu, 0.95),
          quantile(simp, 0.5), quantile(param, 0.5), quantile(total, 0.5), quantile(total, 0.95),
          quantile(total_cpu, 0.5), quantile(total_cpu, 0.95), quantile(plan_checks, 0.5),
          quantile(simp_checks, 0.5), quantile(checks, 0.5), quantile(plan_batch, 0.5), quantile(batch, 0.5),
          quantile(decided, 0.5), quantile(undecided, 0.5));
      if (family == "all" && row.backend == "ours") {
        ours_plan[row.planner] = quantile(plan_cpu, 0.5);
        ours_total[row.planner] = quantile(total_cpu, 0.5);
      }
      if (family == "all" && row.backend != "ours" && ours_plan.count(row.planner) &&
          ours_plan[row.planner] > 0) {
        std::printf("%-8s %-16s %s / ours (median CPU): solve %.1fx, total %.1fx\n", "", row.planner.c_str(),
                    row.backend.c_str(), quantile(plan_cpu, 0.5) / ours_plan[row.planner],
                    quantile(total_cpu, 0.5) / ours_total[row.planner]);
      }
    }
  }
  std::printf(
      "\nVAMP (its resources/README.md, Ryzen 9 7950X, SIMD RRT-Connect, all 7 Panda families): planning "
      "median 35 us, planning + simplification median 99 us, p95 442 us. VAMP on the 2-core development "
      "machine (AVX2, 700 problems, docs/benchmarks.md): planning median 50.6 us, p95 475 us, with "
      "simplification 187 us.\n");
}

}  // namespace
}  // namespace nullspace

int main(int argc, char** argv) {
  using namespace nullspace;
  benchmark::Initialize(&argc, argv);
  Settings settings;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const std::string& key) {
      return a.rfind(key, 0) == 0 ? a.substr(key.size()) : std::string();
    };
    if (const auto v = value("--planners="); !v.empty())
      settings.planners = split(v);
    else if (const auto v2 = value("--backends="); !v2.empty())
      settings.backends = split(v2);
    else if (const auto v3 = value("--per_family="); !v3.empty())
      settings.per_family = std::stoi(v3);
    else if (const auto v4 = value("--time="); !v4.empty())
      settings.time = std::stod(v4);
    else if (const auto v5 = value("--optimizing_time="); !v5.empty())
      settings.optimizing_time = std::stod(v5);
    else if (const auto v6 = value("--scenes="); !v6.empty())
      settings.scenes = v6 != "0";
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  seed_ompl(1);
  try {
    load_problems(settings);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  for (const auto& backend : settings.backends) {
    for (const auto& planner : settings.planners) {
      benchmark::RegisterBenchmark(
          ("plan/" + backend + "/" + planner).c_str(),
          [backend, planner, settings](benchmark::State& s) { run(s, backend, planner, settings); })
          ->Iterations(1)
          ->Unit(benchmark::kMillisecond);
    }
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  print_table();
  return 0;
}
