// State validity of the MotionBenchMaker Panda (59 spheres) against FCL doing MoveIt's checks on
// the same states, in one run:
//   - default (exact) mode vs FCL spheres against the same primitives (broadphase managers);
//   - octomap mode vs FCL spheres against the same octree (fcl::OcTree of the scene's map).
// The states: every problem's start and goal and random states around them (each joint moved
// by up to ±0.15 rad, fixed seed). Robot–world only (self-collision is MoveIt's separate
// check); forward kinematics is inside every timed call. Also: distance-field build time
// against map volume. The agreement of the verdicts is printed before the timings. The same
// states and worlds with the real Panda's collision meshes (convex hulls): ours against FCL's
// convex shapes.
#include <benchmark/benchmark.h>
#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/broadphase/default_broadphase_callbacks.h>
#include <fcl/geometry/octree/octree.h>
#include <fcl/narrowphase/collision.h>
#include <octomap/OcTree.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <random>
#include <stdexcept>

#include "fcl_shapes.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/world/collision_checker.hpp"
#include "nullspace/world/collision_space.hpp"
#include "nullspace/world/scene.hpp"
#include "nullspace/world/sphere_batch.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

using test::fcl_geometry;
using test::to_fcl;

/// MoveIt's way: one FCL object per robot collision shape and per obstacle, two broadphase
/// managers, collide robot against world, stop at the first contact.
class FclWorld {
 public:
  FclWorld(const RobotModel& model,
           const std::vector<std::shared_ptr<fcl::CollisionGeometryd>>& world_geometry,
           const std::vector<fcl::Transform3d>& world_poses)
      : model_(model), data_(model) {
    for (std::size_t i = 0; i < world_geometry.size(); ++i) {
      world_objects_.push_back(std::make_unique<fcl::CollisionObjectd>(world_geometry[i], world_poses[i]));
      world_objects_.back()->computeAABB();
      world_.registerObject(world_objects_.back().get());
    }
    world_.setup();
    for (const CollisionShape& s : model.collision_shapes()) {
      robot_objects_.push_back(std::make_unique<fcl::CollisionObjectd>(fcl_geometry(s)));
      robot_.registerObject(robot_objects_.back().get());
    }
    robot_.setup();
  }

  /// True if no robot shape touches the world.
  bool is_free(const Eigen::VectorXd& q) {
    forward_kinematics(model_, data_, q);
    const auto& shapes = model_.collision_shapes();
    for (std::size_t i = 0; i < shapes.size(); ++i) {
      robot_objects_[i]->setTransform(to_fcl(data_.X_WB[shapes[i].body] * shapes[i].X_BS));
      robot_objects_[i]->computeAABB();
    }
    robot_.update();
    fcl::DefaultCollisionData<double> cd;
    robot_.collide(&world_, &cd, fcl::DefaultCollisionFunction<double>);
    return !cd.result.isCollision();
  }

 private:
  const RobotModel& model_;
  RobotData data_;
  std::vector<std::unique_ptr<fcl::CollisionObjectd>> world_objects_, robot_objects_;
  fcl::DynamicAABBTreeCollisionManagerd world_, robot_;
};

std::vector<std::shared_ptr<fcl::CollisionGeometryd>> primitive_geometry(
    const CollisionSpace& space, std::vector<fcl::Transform3d>& poses) {
  std::vector<std::shared_ptr<fcl::CollisionGeometryd>> out;
  for (const PrimitiveObstacle& p : space.primitives()) {
    const ConvexShape& s = p.shape;
    out.push_back(fcl_geometry(s));
    poses.push_back(to_fcl(s.X_WS));
  }
  return out;
}

struct Problem {
  std::string name;
  std::unique_ptr<Scene> scene;
  std::unique_ptr<CollisionSpace> exact_space, octo_space;
  std::unique_ptr<CollisionChecker> exact, octo, octo_field_only;
  std::unique_ptr<FclWorld> fcl_primitives, fcl_octree;
  // The real Panda with its collision meshes (convex hulls) in the same world.
  std::unique_ptr<CollisionChecker> mesh;
  std::unique_ptr<FclWorld> fcl_mesh;
  std::vector<Eigen::VectorXd> states;
  // The batch path of `exact` (the spherized Panda among primitives), and the states as it
  // takes them: the pool's states one after another, then as many uniform random ones.
  std::unique_ptr<SphereBatchChecker> batch;
  std::vector<double> flat, uniform;
};

const RobotModel& mesh_panda() {
  static const RobotModel model = RobotModel::from_urdf_file(test::real_robot_path("panda_arm.urdf"));
  return model;
}

struct Setup {
  std::vector<Problem> problems;
  std::vector<std::pair<int, int>> all, octo;  // (problem, state) pools
};

Setup& setup() {
  static Setup s = [] {
    Setup out;
    std::vector<std::string> files = test::mbm_problems();
    if (files.size() != 300) throw std::runtime_error(test::missing_data(test::mbm_path("")));
    std::sort(files.begin(), files.end());
    std::mt19937 rng(42);
    for (std::size_t i = 0; i < files.size(); ++i) {
      Problem p;
      p.scene = std::make_unique<Scene>(load_scene(files[i]));
      p.name = p.scene->name;
      p.exact_space = std::make_unique<CollisionSpace>(CollisionSpace::build(*p.scene));
      CollisionCheckerOptions opt = CollisionCheckerOptions::from(p.scene->collision);
      opt.self_collision = false;
      p.exact = std::make_unique<CollisionChecker>(p.scene->model, *p.exact_space, opt);
      std::vector<fcl::Transform3d> poses;
      const auto geometry = primitive_geometry(*p.exact_space, poses);
      p.fcl_primitives = std::make_unique<FclWorld>(p.scene->model, geometry, poses);
      // The arm URDF's joint limits are not the MotionBenchMaker model's: geometry only.
      CollisionCheckerOptions mesh_opt = opt;
      mesh_opt.joint_limits = false;
      p.mesh = std::make_unique<CollisionChecker>(mesh_panda(), *p.exact_space, mesh_opt);
      p.fcl_mesh = std::make_unique<FclWorld>(mesh_panda(), geometry, poses);
      p.batch = SphereBatchChecker::make(*p.exact);
      if (!p.batch) throw std::runtime_error("no batch path for " + files[i]);
      const RobotModel& m = p.scene->model;
      for (const Eigen::VectorXd& base : {p.scene->robot.start, p.scene->goal.joints}) {
        p.states.push_back(base);
        for (int k = 0; k < 4; ++k) {
          Eigen::VectorXd q = base;
          for (int j = 0; j < m.dof(); ++j) {
            q[j] = std::clamp(q[j] + std::uniform_real_distribution<double>(-0.15, 0.15)(rng),
                              m.lower_limits()[j], m.upper_limits()[j]);
          }
          p.states.push_back(q);
        }
      }
      for (const Eigen::VectorXd& q : p.states) {
        p.flat.insert(p.flat.end(), q.data(), q.data() + q.size());
        for (int j = 0; j < m.dof(); ++j) {
          p.uniform.push_back(
              std::uniform_real_distribution<double>(m.lower_limits()[j], m.upper_limits()[j])(rng));
        }
      }
      // Octomap mode on every 10th problem (building 300 distance fields takes minutes).
      if (i % 10 == 0) {
        CollisionSpace::Options oo;
        oo.mode = CollisionMode::Octomap;
        p.octo_space = std::make_unique<CollisionSpace>(CollisionSpace::build(*p.scene, oo));
        p.octo = std::make_unique<CollisionChecker>(p.scene->model, *p.octo_space, opt);
        CollisionCheckerOptions coarse = opt;
        coarse.exact_voxels = false;
        p.octo_field_only = std::make_unique<CollisionChecker>(p.scene->model, *p.octo_space, coarse);
        std::shared_ptr<const octomap::OcTree> tree(p.octo_space->make_octree().release());
        std::vector<std::shared_ptr<fcl::CollisionGeometryd>> g{std::make_shared<fcl::OcTreed>(tree)};
        p.fcl_octree = std::make_unique<FclWorld>(
            p.scene->model, g, std::vector<fcl::Transform3d>{fcl::Transform3d::Identity()});
      }
      out.problems.push_back(std::move(p));
    }
    for (std::size_t i = 0; i < out.problems.size(); ++i) {
      for (std::size_t k = 0; k < out.problems[i].states.size(); ++k) {
        out.all.emplace_back(static_cast<int>(i), static_cast<int>(k));
        if (out.problems[i].octo) out.octo.emplace_back(static_cast<int>(i), static_cast<int>(k));
      }
    }
    // Agreement of the verdicts.
    int agree = 0, free_ours = 0, free_fcl = 0;
    for (const auto& [i, k] : out.all) {
      Problem& p = out.problems[i];
      const bool a = p.exact->is_valid(p.states[k]);
      const bool b = p.fcl_primitives->is_free(p.states[k]);
      agree += a == b ? 1 : 0;
      free_ours += a ? 1 : 0;
      free_fcl += b ? 1 : 0;
    }
    std::printf("exact mode vs FCL primitives: %d states, agreement %.2f %% (free: ours %d, FCL %d)\n",
                static_cast<int>(out.all.size()), 100.0 * agree / out.all.size(), free_ours, free_fcl);
    int agree_m = 0, free_m = 0, free_mf = 0;
    for (const auto& [i, k] : out.all) {
      Problem& p = out.problems[i];
      const bool a = p.mesh->is_valid(p.states[k]);
      const bool b = p.fcl_mesh->is_free(p.states[k]);
      agree_m += a == b ? 1 : 0;
      free_m += a ? 1 : 0;
      free_mf += b ? 1 : 0;
    }
    std::printf("mesh Panda (hulls) vs FCL convex: %d states, agreement %.2f %% (free: ours %d, FCL %d)\n",
                static_cast<int>(out.all.size()), 100.0 * agree_m / out.all.size(), free_m, free_mf);
    int agree_o = 0, agree_f = 0, fo = 0, ff = 0, fcl_free = 0, ours_free_fcl_not = 0;
    for (const auto& [i, k] : out.octo) {
      Problem& p = out.problems[i];
      const bool a = p.octo->is_valid(p.states[k]);
      const bool c = p.octo_field_only->is_valid(p.states[k]);
      const bool b = p.fcl_octree->is_free(p.states[k]);
      agree_o += a == b ? 1 : 0;
      agree_f += c == b ? 1 : 0;
      fo += a ? 1 : 0;
      ff += c ? 1 : 0;
      fcl_free += b ? 1 : 0;
      ours_free_fcl_not += (a && !b) ? 1 : 0;
    }
    std::printf(
        "octomap mode vs FCL octree: %d states, agreement %.2f %% (free: ours %d, FCL %d; ours free where "
        "FCL "
        "collides: %d); field bound alone: agreement %.2f %% (free %d)\n",
        static_cast<int>(out.octo.size()), 100.0 * agree_o / out.octo.size(), fo, fcl_free, ours_free_fcl_not,
        100.0 * agree_f / out.octo.size(), ff);
    std::fflush(stdout);
    return out;
  }();
  return s;
}

template <typename F>
void run_pool(benchmark::State& state, const std::vector<std::pair<int, int>>& pool, F&& f) {
  std::size_t at = 0;
  long free_count = 0;
  for (auto _ : state) {
    const auto& [i, k] = pool[at];
    const bool ok = f(setup().problems[i], setup().problems[i].states[k]);
    free_count += ok ? 1 : 0;
    benchmark::DoNotOptimize(ok);
    if (++at == pool.size()) at = 0;
  }
  state.counters["free_fraction"] = static_cast<double>(free_count) / static_cast<double>(state.iterations());
}

// Each iteration runs `check(problem, states, n)` on one problem's n states (one after another,
// as the batch path takes them), problem after problem; items are states.
template <typename Check>
void state_pool(benchmark::State& state, bool uniform, Check&& check) {
  std::size_t at = 0;
  long states = 0;
  for (auto _ : state) {
    Problem& p = setup().problems[at];
    const std::vector<double>& q = uniform ? p.uniform : p.flat;
    const int n = static_cast<int>(q.size()) / p.scene->model.dof();
    check(p, q.data(), n);
    states += n;
    if (++at == setup().problems.size()) at = 0;
  }
  state.SetItemsProcessed(states);
  state.counters["ns_per_state"] = benchmark::Counter(
      static_cast<double>(states) * 1e-9, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
// The batch path: each problem's 10 states in groups of four (the last group is padded),
// threshold 0 (valid or not).
void batch_pool(benchmark::State& state, bool uniform) {
  state_pool(state, uniform, [](Problem& p, const double* q, int n) {
    const int dof = p.scene->model.dof();
    for (int k = 0; k < n; k += 4) {
      benchmark::DoNotOptimize(p.batch->classify(q + k * dof, std::min(4, n - k), 0.0, 0.0));
    }
  });
}
// The scalar path on the same uniform states, for the ratio.
void BM_ExactModeUniform(benchmark::State& state) {
  state_pool(state, true, [](Problem& p, const double* q, int n) {
    const int dof = p.scene->model.dof();
    for (int k = 0; k < n; ++k) {
      benchmark::DoNotOptimize(p.exact->clearance(Eigen::Map<const Eigen::VectorXd>(q + k * dof, dof), 0.0) >=
                               0.0);
    }
  });
}
void BM_BatchValidity(benchmark::State& state) {
  batch_pool(state, false);
}
void BM_BatchValidityUniform(benchmark::State& state) {
  batch_pool(state, true);
}

void BM_ExactMode(benchmark::State& state) {
  run_pool(state, setup().all, [](Problem& p, const Eigen::VectorXd& q) { return p.exact->is_valid(q); });
}
void BM_FclPrimitives(benchmark::State& state) {
  run_pool(state, setup().all,
           [](Problem& p, const Eigen::VectorXd& q) { return p.fcl_primitives->is_free(q); });
}
void BM_ExactModeClearance(benchmark::State& state) {
  run_pool(state, setup().all,
           [](Problem& p, const Eigen::VectorXd& q) { return p.exact->clearance(q) >= 0.0; });
}
void BM_OctomapMode(benchmark::State& state) {
  run_pool(state, setup().octo, [](Problem& p, const Eigen::VectorXd& q) { return p.octo->is_valid(q); });
}
void BM_OctomapModeFieldOnly(benchmark::State& state) {
  run_pool(state, setup().octo,
           [](Problem& p, const Eigen::VectorXd& q) { return p.octo_field_only->is_valid(q); });
}
void BM_FclOctree(benchmark::State& state) {
  run_pool(state, setup().octo,
           [](Problem& p, const Eigen::VectorXd& q) { return p.fcl_octree->is_free(q); });
}
void BM_ExactModeMeshPanda(benchmark::State& state) {
  run_pool(state, setup().all, [](Problem& p, const Eigen::VectorXd& q) { return p.mesh->is_valid(q); });
}
void BM_FclMeshPanda(benchmark::State& state) {
  run_pool(state, setup().all, [](Problem& p, const Eigen::VectorXd& q) { return p.fcl_mesh->is_free(q); });
}
void BM_ExactModeMeshPandaClearance(benchmark::State& state) {
  run_pool(state, setup().all,
           [](Problem& p, const Eigen::VectorXd& q) { return p.mesh->clearance(q) >= 0.0; });
}
BENCHMARK(BM_ExactMode);
BENCHMARK(BM_BatchValidity);
BENCHMARK(BM_ExactModeUniform);
BENCHMARK(BM_BatchValidityUniform);
BENCHMARK(BM_FclPrimitives);
BENCHMARK(BM_ExactModeMeshPanda);
BENCHMARK(BM_FclMeshPanda);
BENCHMARK(BM_ExactModeMeshPandaClearance);
BENCHMARK(BM_ExactModeClearance);
BENCHMARK(BM_OctomapMode);
BENCHMARK(BM_OctomapModeFieldOnly);
BENCHMARK(BM_FclOctree);

/// Distance-field build time against map volume: a cube of side `range(0)` cm at
/// `range(1)` mm voxels, with 40 random boxes and spheres in it (fixed seed).
void BM_DistanceFieldBuild(benchmark::State& state) {
  const double side = state.range(0) / 100.0;
  const double res = state.range(1) / 1000.0;
  SceneWorld w;
  w.bounds_min = Eigen::Vector3d::Constant(-0.5 * side);
  w.bounds_max = Eigen::Vector3d::Constant(0.5 * side);
  w.resolution = res;
  std::mt19937 rng(7);
  auto u = [&](double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(rng); };
  for (int i = 0; i < 40; ++i) {
    Obstacle o;
    o.name = "o";
    o.name += std::to_string(i);
    o.shape = i % 2 ? ObstacleShape::Box : ObstacleShape::Sphere;
    o.X_WO = Transform::from_xyz_rpy(Eigen::Vector3d(u(-0.4, 0.4), u(-0.4, 0.4), u(-0.4, 0.4)) * side,
                                     Eigen::Vector3d(u(-3, 3), u(-3, 3), u(-3, 3)));
    o.size = Eigen::Vector3d(u(0.02, 0.2), u(0.02, 0.2), u(0.02, 0.2));
    o.radius = u(0.02, 0.1);
    w.obstacles.push_back(o);
  }
  CollisionSpace::Options opt;
  opt.mode = CollisionMode::Octomap;
  double field = 0.0;
  long cells = 0;
  for (auto _ : state) {
    const CollisionSpace space(w, opt);
    field += space.field_build_seconds();
    cells = space.map()->num_cells();
  }
  state.counters["cells"] = static_cast<double>(cells);
  state.counters["volume_m3"] = side * side * side;
  state.counters["field_s"] = field / static_cast<double>(state.iterations());
}
BENCHMARK(BM_DistanceFieldBuild)
    ->Args({50, 20})
    ->Args({100, 20})
    ->Args({150, 20})
    ->Args({200, 20})
    ->Args({250, 20})
    ->Args({100, 10})
    ->Args({200, 10})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

}  // namespace
}  // namespace nullspace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  try {
    nullspace::setup();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
