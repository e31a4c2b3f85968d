// Real-time factor of the simulation with a controller in the loop: a 10 s, 1 kHz run of a
// 7-DOF arm among a dozen obstacles, ground-truth monitoring on, with exact sensing and with
// octomap sensing (a depth sensor scanning the obstacles into an online OctoMap at 20 Hz); and the
// control tick of `run` (exact sensing + the kinematic controller) with primitive and mesh robots.
#include <benchmark/benchmark.h>

#include <chrono>
#include <random>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/world/simulation.hpp"
#include "tick_timing.hpp"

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

// read_field: also bring the perceived distance field up to date at every step (its
// incremental update; the proximity pairs do not need it).
void run_real_time_factor(benchmark::State& state, const SimulationOptions& options,
                          const std::string& urdf = "models/urdf/panda.urdf", bool read_field = false) {
  const RobotModel model = RobotModel::from_urdf_file(std::string(NULLSPACE_SOURCE_DIR) + "/" + urdf);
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
      if (read_field) benchmark::DoNotOptimize(sim.perceived_field());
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

void BM_SimulationRealTimeFactor(benchmark::State& state) {
  run_real_time_factor(state, {});
}
BENCHMARK(BM_SimulationRealTimeFactor)->Unit(benchmark::kMillisecond)->Iterations(3);

// The same with the real Panda's collision meshes: Bullet convex hulls of 102–154 vertices.
void BM_SimulationRealTimeFactorMeshPanda(benchmark::State& state) {
  run_real_time_factor(state, {}, "robots/real/panda_arm.urdf");
}
BENCHMARK(BM_SimulationRealTimeFactorMeshPanda)->Unit(benchmark::kMillisecond)->Iterations(3);

// The control tick of `run`'s loop: exact sensing (Simulation::sense, every robot piece against
// every obstacle within the influence distance, 0.15 m) and one tick of the kinematic controller
// (exact velocity strategy, manipulability and joint-limit objective) tracking a pose that moves
// the arm past the dozen obstacles. Only sense + update are timed (tick_*); the physics step is
// not (the benchmark's own Time column includes it).
void control_tick(benchmark::State& state, const std::string& urdf) {
  const RobotModel model = RobotModel::from_urdf_file(std::string(NULLSPACE_SOURCE_DIR) + "/" + urdf);
  SimulationOptions options;
  options.influence_distance = 0.15;
  Simulation sim(model, dozen_obstacles(), options);
  reactive::KinematicControllerOptions o;
  o.avoidance.method = reactive::AvoidanceMethod::Exact;
  o.avoidance.activation.influence_distance = 0.15;
  o.avoidance.activation.unity_gain_distance = 0.08;
  o.objective.manipulability = 1.0;
  o.objective.joint_limits = 1.0;
  o.safety_distance = -1.0;  // time the full tick: never latch the protective stop
  reactive::KinematicController controller(model, o);
  const int tip = model.default_tip_frame();
  RobotData data(model);
  std::vector<ProximityPair> pairs;
  pairs.reserve(256);
  Eigen::VectorXd q0(7);
  q0 << 0, -0.3, 0, -2.2, 0, 2.0, 0.8;
  forward_kinematics(model, data, q0);
  const Transform X0 = frame_pose(model, data, tip);
  sim.reset(q0, Eigen::VectorXd::Zero(7));
  std::vector<double> tick_us, sense_us;
  tick_us.reserve(1 << 20);
  sense_us.reserve(1 << 20);
  long sensed = 0;
  int k = 0;
  for (auto _ : state) {
    // The pose reference circles 0.25 m about the start pose at 0.3 rad/s.
    const double t = sim.time();
    reactive::PoseReference ref;
    ref.X_WD.R = X0.R;
    ref.X_WD.p = X0.p + 0.25 * Eigen::Vector3d(std::sin(0.3 * t), 1.0 - std::cos(0.3 * t), 0.0);
    ref.V_WD.head<3>() = 0.25 * 0.3 * Eigen::Vector3d(std::cos(0.3 * t), std::sin(0.3 * t), 0.0);
    const auto t0 = std::chrono::steady_clock::now();
    sim.sense(pairs);
    const auto t1 = std::chrono::steady_clock::now();
    const reactive::ControlOutput& out = controller.update(sim.state(), ref, pairs);
    benchmark::DoNotOptimize(out.qd.data());
    const auto t2 = std::chrono::steady_clock::now();
    if (tick_us.size() < tick_us.capacity()) {
      sense_us.push_back(std::chrono::duration<double, std::micro>(t1 - t0).count());
      tick_us.push_back(std::chrono::duration<double, std::micro>(t2 - t0).count());
    }
    sensed += static_cast<long>(pairs.size());
    sim.set_command(out.qd);  // not timed: the command and the physics step
    sim.step();
    if (++k == 20000) {  // 20 s: start the lap again
      k = 0;
      sim.reset(q0, Eigen::VectorXd::Zero(7));
    }
  }
  const bench::Stats tick = bench::percentiles(tick_us), sense = bench::percentiles(sense_us);
  state.counters["tick_median_us"] = tick.median;
  state.counters["tick_p99_us"] = tick.p99;
  state.counters["tick_p99.9_us"] = tick.p999;
  state.counters["sense_median_us"] = sense.median;
  state.counters["sense_p99_us"] = sense.p99;
  state.counters["pairs_per_tick"] = static_cast<double>(sensed) / std::max<double>(1.0, tick_us.size());
}

void BM_ControlTickPrimitivePanda(benchmark::State& state) {
  control_tick(state, "models/urdf/panda.urdf");
}
void BM_ControlTickMeshPanda(benchmark::State& state) {
  control_tick(state, "robots/real/panda_arm.urdf");
}
BENCHMARK(BM_ControlTickPrimitivePanda)->Iterations(20000);
BENCHMARK(BM_ControlTickMeshPanda)->Iterations(20000);

// The same run with octomap sensing: a sensor 1.6 m in front of the arm, looking back at it
// and down, over 70° × 55°, 20 scans per second. Arguments: rays per image row (rows: 3/4 of
// it), the voxel edge in mm, and 1 to keep the perceived distance field current at every step.
void BM_SimulationRealTimeFactorOctomapSensing(benchmark::State& state) {
  SimulationOptions options;
  options.sensing.mode = SensingMode::Octomap;
  options.sensing.X_WS =
      Transform::from_xyz_rpy(Eigen::Vector3d(1.6, 0.0, 1.2), Eigen::Vector3d(0.0, 0.45, M_PI));
  options.sensing.fov_h_deg = 70.0;
  options.sensing.fov_v_deg = 55.0;
  options.sensing.width_px = static_cast<int>(state.range(0));
  options.sensing.height_px = static_cast<int>(state.range(0)) * 3 / 4;
  options.sensing.range = 3.0;
  options.sensing.rate_hz = 20.0;
  options.sensing.voxel = 1e-3 * static_cast<double>(state.range(1));
  run_real_time_factor(state, options, "models/urdf/panda.urdf", state.range(2) != 0);
}
BENCHMARK(BM_SimulationRealTimeFactorOctomapSensing)
    ->Args({80, 20, 0})
    ->Args({80, 40, 0})
    ->Args({80, 20, 1})
    ->Args({80, 40, 1})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace
}  // namespace nullspace

BENCHMARK_MAIN();
