// Real-time factor of the simulation with a controller in the loop: a 10 s, 1 kHz run of a
// 7-DOF arm among a dozen obstacles, ground-truth monitoring on, with exact sensing and with
// octomap sensing (a depth sensor scanning the obstacles into an online OctoMap at 20 Hz).
#include <benchmark/benchmark.h>

#include <chrono>
#include <random>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/world/simulation.hpp"

namespace nullspace {
namespace {

std::vector<Obstacle> dozen_obstacles() {
  std::vector<Obstacle> obs;
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const ObstacleShape shapes[4] = {ObstacleShape::Box, ObstacleShape::Sphere, ObstacleShape::Cylinder,
                                   ObstacleShape::Capsule};
  for (int i = 0; i < 12; ++i) {
    Obstacle o;
    o.name = std::string("o") + std::to_string(i);
    o.shape = shapes[i % 4];
    o.size = Eigen::Vector3d(0.1, 0.2, 0.1);
    o.radius = 0.05;
    o.length = 0.2;
    // On a shell around the arm, 0.55–0.8 m from the base axis, so that the arm passes near them.
    const double a = 2.0 * M_PI * i / 12.0;
    const double r = 0.55 + 0.25 * std::abs(u(rng));
    o.X_WO.p = Eigen::Vector3d(r * std::cos(a), r * std::sin(a), 0.3 + 0.4 * std::abs(u(rng)));
    if (i % 3 == 0) o.motion = {{0.0, o.X_WO.p}, {5.0, o.X_WO.p + Eigen::Vector3d(0, 0, 0.3)}};
    obs.push_back(o);
  }
  return obs;
}

void run_real_time_factor(benchmark::State& state, const SimulationOptions& options) {
  const RobotModel model = RobotModel::from_urdf_file(std::string(NULLSPACE_SOURCE_DIR) + "/models/urdf/panda.urdf");
  Simulation sim(model, dozen_obstacles(), options);
  std::vector<ProximityPair> pairs;
  pairs.reserve(64);
  Eigen::VectorXd q0(7), qd_cmd(7);
  q0 << 0, -0.3, 0, -2.2, 0, 2.0, 0.8;
  constexpr int kSteps = 10000;  // 10 s at 1 kHz
  double wall = 0.0;
  for (auto _ : state) {
    sim.reset(q0, Eigen::VectorXd::Zero(7));
    const auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < kSteps; ++k) {
      // A joint-space PD toward a slowly moving reference (a stand-in controller).
      const double t = sim.time();
      for (int i = 0; i < 7; ++i) {
        const double ref = q0[i] + 0.4 * std::sin(0.5 * t + i);
        qd_cmd[i] = 2.0 * (ref - sim.state().q[i]);
      }
      sim.sense(pairs);
      sim.set_command(qd_cmd);
      sim.step();
    }
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    benchmark::DoNotOptimize(sim.ground_truth().min_distance);
  }
  state.counters["real_time_factor"] = benchmark::Counter(10.0 * state.iterations() / wall);
  state.counters["us_per_step"] = benchmark::Counter(1e6 * wall / (kSteps * state.iterations()));
  state.counters["scans"] = benchmark::Counter(sim.sensor_scans());
}

void BM_SimulationRealTimeFactor(benchmark::State& state) { run_real_time_factor(state, {}); }
BENCHMARK(BM_SimulationRealTimeFactor)->Unit(benchmark::kMillisecond)->Iterations(3);

// The same run with octomap sensing: a sensor 1.6 m in front of the arm, looking back at it
// and down, over 70° × 55°, 20 scans per second. Arguments: rays per image row (rows: 3/4 of
// it) and the voxel edge in mm.
void BM_SimulationRealTimeFactorOctomapSensing(benchmark::State& state) {
  SimulationOptions options;
  options.sensing.mode = SensingMode::Octomap;
  options.sensing.X_WS = Transform::from_xyz_rpy(Eigen::Vector3d(1.6, 0.0, 1.2), Eigen::Vector3d(0.0, 0.45, M_PI));
  options.sensing.fov_h_deg = 70.0;
  options.sensing.fov_v_deg = 55.0;
  options.sensing.width_px = static_cast<int>(state.range(0));
  options.sensing.height_px = static_cast<int>(state.range(0)) * 3 / 4;
  options.sensing.range = 3.0;
  options.sensing.rate_hz = 20.0;
  options.sensing.voxel = 1e-3 * static_cast<double>(state.range(1));
  run_real_time_factor(state, options);
}
BENCHMARK(BM_SimulationRealTimeFactorOctomapSensing)->Args({80, 20})->Args({80, 40})->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace nullspace

BENCHMARK_MAIN();
