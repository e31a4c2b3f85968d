// One dynamic-level control tick (reactive/dynamic_controller.hpp) for the 7-DOF Panda with 16
// proximity pairs, every pair inside the influence distance (all active), a 6-D pose task and a
// null-space objective (manipulability and posture): H, h + g, J, J̇q̇, J̄ and N̄, the 16 critical
// point Jacobians and forces, the torque-limit scaling and the safety check.
// Each tick is timed on its own over a pool of random states, references and pair sets (fixed
// seed), by the wall clock and by the thread's CPU clock (tick_timing.hpp). The counters give
// the median and the 99th and 99.9th percentiles in microseconds, and a table at the end
// repeats them. Budget: median ≤ 20 µs.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <string>

#include "nullspace/reactive/dynamic_controller.hpp"
#include "tick_timing.hpp"

namespace nullspace {
namespace {

using bench::kPairs;

const bench::TickPool& pool() {
  static const bench::TickPool p(2024, 0.5);
  return p;
}

std::map<std::string, bench::Row>& results() {
  static std::map<std::string, bench::Row> r;
  return r;
}

void BM_DynamicTick(benchmark::State& state, reactive::DynamicAvoidance avoidance) {
  const bench::TickPool& p = pool();
  reactive::DynamicControllerOptions o;
  o.avoidance = avoidance;
  o.max_pairs = kPairs;
  o.safety_distance = 0.0;  // time the full law, never the braking shortcut
  o.null_space.manipulability = 1.0;
  o.null_space.posture = 0.5;
  reactive::DynamicController controller(p.model, o);
  int not_full = 0;
  const bench::Row r = bench::timed(state, [&](int k) {
    const reactive::DynamicOutput& out = controller.update(p.states[k], p.refs[k], p.pairs[k]);
    benchmark::DoNotOptimize(out.tau.data());
    not_full += out.active_pairs != kPairs;
  });
  if (not_full > 0) state.SkipWithError("not every pair was active");
  results()[std::string("panda/16 pairs/") + reactive::to_string(avoidance)] = r;
}

BENCHMARK_CAPTURE(BM_DynamicTick, none, reactive::DynamicAvoidance::None);
BENCHMARK_CAPTURE(BM_DynamicTick, virtual_force, reactive::DynamicAvoidance::VirtualForce);
BENCHMARK_CAPTURE(BM_DynamicTick, impedance, reactive::DynamicAvoidance::Impedance);

}  // namespace
}  // namespace nullspace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf(
      "\ndynamic-level tick (7-DOF Panda, 16 active proximity pairs, 6-D task, manipulability + posture)\n");
  std::printf("%-32s %12s %12s %12s %12s %9s\n", "case (last repetition)", "median [us]", "p99.9 [us]",
              "cpu median", "cpu p99.9", "ticks");
  for (const auto& [name, r] : nullspace::results()) {
    std::printf("%-32s %12.2f %12.2f %12.2f %12.2f %9ld\n", name.c_str(), r.wall.median, r.wall.p999,
                r.cpu.median, r.cpu.p999, r.ticks);
  }
  std::printf("budget: median <= 20 us\n");
  return 0;
}
