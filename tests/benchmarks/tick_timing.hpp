// Shared by the control-tick benchmarks (kinematic and dynamic level): a pool of random Panda
// states, pose references and proximity-pair sets (fixed seed), and the timing of one tick at a
// time by the wall clock (steady_clock) and by the thread's CPU clock, which leaves out the time
// the thread was preempted: on a machine shared with other work the wall-clock tail is the
// scheduler's, not the controller's.
#pragma once

#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <ctime>
#include <random>
#include <vector>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/models/robot_data.hpp"
#include "nullspace/models/robot_model.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "test_util.hpp"

namespace nullspace::bench {

constexpr int kPool = 256;
constexpr int kPairs = 16;

/// kPool random states of the shipped Panda (joints within 80 % of their range, velocities up to
/// qd_scale), each with a pose reference 1 cm from its tip pose and kPairs proximity pairs on its
/// bodies, 4 to 14 cm from an obstacle point.
struct TickPool {
  TickPool(std::uint32_t seed, double qd_scale)
      : model(RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"))) {
    const int n = model.dof();
    RobotData data(model);
    std::mt19937 rng(seed);
    const int tip = model.default_tip_frame();
    for (int k = 0; k < kPool; ++k) {
      RobotState s;
      s.q = test::random_configuration(model, rng, 0.8);
      s.qd = test::random_vector(n, rng, qd_scale);
      forward_kinematics(model, data, s.q);
      const Transform X = frame_pose(model, data, tip);
      reactive::PoseReference r;
      r.X_WD.R = X.R;
      r.X_WD.p = X.p + test::random_vector(3, rng, 0.01);
      r.V_WD = test::random_vector(6, rng, 0.05);
      std::vector<ProximityPair> pr;
      for (int i = 0; i < kPairs; ++i) {
        ProximityPair p;
        p.body = 1 + i % (model.num_bodies() - 1);
        p.obstacle = i;
        p.p_robot = data.X_WB[p.body].p + test::random_vector(3, rng, 0.04);
        p.normal = test::random_vector(3, rng, 1.0).normalized();
        p.distance = std::uniform_real_distribution<double>(0.04, 0.14)(rng);
        p.p_obstacle = p.p_robot - p.distance * p.normal;
        pr.push_back(p);
      }
      states.push_back(s);
      refs.push_back(r);
      pairs.push_back(pr);
    }
  }
  RobotModel model;
  std::vector<RobotState> states;
  std::vector<reactive::PoseReference> refs;
  std::vector<std::vector<ProximityPair>> pairs;
};

inline double thread_cpu_us() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return 1e6 * static_cast<double>(ts.tv_sec) + 1e-3 * static_cast<double>(ts.tv_nsec);
}

struct Stats {
  double median = 0, p99 = 0, p999 = 0;
};

inline Stats percentiles(std::vector<double> v) {
  Stats s;
  if (v.empty()) return s;
  std::sort(v.begin(), v.end());
  auto at = [&](double f) {
    return v[std::min(v.size() - 1, static_cast<size_t>(f * static_cast<double>(v.size())))];
  };
  s.median = at(0.5);
  s.p99 = at(0.99);
  s.p999 = at(0.999);
  return s;
}

struct Row {
  Stats wall, cpu;
  long ticks = 0;
};

/// Times fn(i) once per benchmark iteration, i cycling through the pool, and sets the counters
/// median_us, p99_us, p99.9_us, cpu_median_us and cpu_p99.9_us. The first 2²¹ ticks are kept
/// (buffers reserved before the loop, so no tick pays for a reallocation).
template <typename F>
Row timed(benchmark::State& state, F&& fn) {
  std::vector<double> wall, cpu;
  wall.reserve(1 << 21);
  cpu.reserve(1 << 21);
  int k = 0;
  for (auto _ : state) {
    const double c0 = thread_cpu_us();
    const auto t0 = std::chrono::steady_clock::now();
    fn(k);
    const auto t1 = std::chrono::steady_clock::now();
    const double c1 = thread_cpu_us();
    if (wall.size() < wall.capacity()) {
      wall.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      cpu.push_back(c1 - c0);
    }
    k = (k + 1) % kPool;
  }
  Row row;
  row.wall = percentiles(wall);
  row.cpu = percentiles(cpu);
  row.ticks = static_cast<long>(wall.size());
  state.counters["median_us"] = row.wall.median;
  state.counters["p99_us"] = row.wall.p99;
  state.counters["p99.9_us"] = row.wall.p999;
  state.counters["cpu_median_us"] = row.cpu.median;
  state.counters["cpu_p99.9_us"] = row.cpu.p999;
  return row;
}

}  // namespace nullspace::bench
