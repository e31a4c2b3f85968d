// Whole episodes as `nullspace study` runs them (episode::run_episode in this process): a
// generated Panda problem, exact sensing, the simulated time limited to 2 s. items_per_second
// is runs per second on one core (the study's budget: ≥ 20, docs/DESIGN.md). The problem is
// generated once, outside the timing; each iteration builds the simulation and the controller
// and runs the episode, as the study does for every run of a problem.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>
#include <string>

#include "nullspace/episode/episode.hpp"
#include "nullspace/planning/problem_generator.hpp"

namespace nullspace {
namespace {

const GeneratedProblem& problem(ProblemFamily family) {
  static std::map<ProblemFamily, GeneratedProblem> cache;
  auto it = cache.find(family);
  if (it == cache.end()) {
    ProblemSpec spec;
    spec.urdf = std::string(NULLSPACE_SOURCE_DIR) + "/models/urdf/panda.urdf";
    spec.tip = "panda_link8";
    spec.scene_dir = std::filesystem::temp_directory_path().string();
    spec.family = family;
    it = cache.emplace(family, generate_problem(spec, 1)).first;
  }
  return it->second;
}

void run(benchmark::State& state, ProblemFamily family, const char* strategy, const char* controller,
         const char* avoidance) {
  const GeneratedProblem& g = problem(family);
  episode::RunOverrides o;
  o.strategy = strategy;
  o.controller = controller;
  o.avoidance = avoidance;
  o.time_limit = 2.0;
  const episode::RunSettings s = episode::resolve_settings(g.scene, o);
  const bool planned = std::string(strategy) != "local";
  double simulated = 0.0;
  for (auto _ : state) {
    const episode::Episode e =
        planned ? episode::run_episode(g.scene, s, &g.plan, g.plan_time_s) : episode::run_episode(g.scene, s);
    simulated += e.metrics["duration_s"].get<double>();
    benchmark::DoNotOptimize(e.metrics);
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["simulated_s_per_run"] = simulated / static_cast<double>(state.iterations());
}

void BM_EpisodeHybridExactSurprise(benchmark::State& s) {
  run(s, ProblemFamily::Surprise, "hybrid", "kinematic", "exact");
}
void BM_EpisodeLocalExactSurprise(benchmark::State& s) {
  run(s, ProblemFamily::Surprise, "local", "kinematic", "exact");
}
void BM_EpisodeGlobalSurprise(benchmark::State& s) {
  run(s, ProblemFamily::Surprise, "global", "kinematic", "none");
}
void BM_EpisodeHybridVirtualForceSurprise(benchmark::State& s) {
  run(s, ProblemFamily::Surprise, "hybrid", "dynamic", "virtual-force");
}
void BM_EpisodeHybridExactCrossing(benchmark::State& s) {
  run(s, ProblemFamily::Crossing, "hybrid", "kinematic", "exact");
}

BENCHMARK(BM_EpisodeHybridExactSurprise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeLocalExactSurprise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeGlobalSurprise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeHybridVirtualForceSurprise)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EpisodeHybridExactCrossing)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace nullspace

BENCHMARK_MAIN();
