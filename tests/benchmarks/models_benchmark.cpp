// Kinematics and dynamics of the 7-DOF arms, ours against Orocos KDL on the same URDF in the
// same run: FK to the tip, the tip Jacobian (FK included), the mass matrix, gravity and RNEA.
// Each benchmark cycles through a pool of random configurations (fixed seed). At the end a
// table gives, per robot and quantity, our time, KDL's and the ratio KDL / ours (the median
// CPU time, the minimum over the repetitions when --benchmark_repetitions is given: the least
// disturbed estimate on a machine shared with other work).
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <kdl/chaindynparam.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainidsolver_recursive_newton_euler.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "kdl_from_urdf.hpp"
#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "test_util.hpp"

namespace nullspace {
namespace {

constexpr int kPool = 256;  // power of two

const std::vector<std::string> kQuantities = {"fk", "jacobian", "mass_matrix", "gravity", "rnea"};

// One robot: our model and data, the KDL chain to the tip and its solvers, and the pools.
struct Robot {
  explicit Robot(const std::string& name_in, const std::string& path)
      : name(name_in), model(RobotModel::from_urdf_file(path)), data(model) {
    tip = model.default_tip_frame();
    if (tip < 0) throw std::runtime_error(path + ": no default tip");
    const auto urdf_model = urdf::parseURDFFile(path);
    const KDL::Tree tree = test::kdl::make_tree(*urdf_model);
    if (!test::kdl::lumped_chain(tree, model.frames()[tip].name, chain)) {
      throw std::runtime_error(path + ": the tip chain does not carry the whole robot");
    }
    const std::vector<int> map = test::kdl::chain_joint_map(model, chain);
    if (static_cast<int>(map.size()) != model.dof()) throw std::runtime_error(path + ": chain joints != dof");
    fk = std::make_unique<KDL::ChainFkSolverPos_recursive>(chain);
    jac = std::make_unique<KDL::ChainJntToJacSolver>(chain);
    dyn = std::make_unique<KDL::ChainDynParam>(chain, KDL::Vector(0.0, 0.0, -9.81));
    id = std::make_unique<KDL::ChainIdSolver_RNE>(chain, KDL::Vector(0.0, 0.0, -9.81));
    const int n = model.dof();
    J.resize(6, n);
    J_kdl.resize(n);
    H_kdl.resize(n);
    tau_kdl.resize(n);
    wrenches.assign(chain.getNrOfSegments(), KDL::Wrench::Zero());
    std::mt19937 rng(1234);
    for (int i = 0; i < kPool; ++i) {
      q.push_back(test::random_configuration(model, rng));
      qd.push_back(test::random_vector(n, rng, 2.0));
      qdd.push_back(test::random_vector(n, rng, 3.0));
      q_kdl.push_back(test::kdl::to_kdl(q.back(), map));
      qd_kdl.push_back(test::kdl::to_kdl(qd.back(), map));
      qdd_kdl.push_back(test::kdl::to_kdl(qdd.back(), map));
    }
  }

  std::string name;
  RobotModel model;
  RobotData data;
  int tip = -1;
  Matrix6Xd J;
  KDL::Chain chain;
  std::unique_ptr<KDL::ChainFkSolverPos_recursive> fk;
  std::unique_ptr<KDL::ChainJntToJacSolver> jac;
  std::unique_ptr<KDL::ChainDynParam> dyn;
  std::unique_ptr<KDL::ChainIdSolver_RNE> id;
  KDL::Frame X_kdl;
  KDL::Jacobian J_kdl;
  KDL::JntSpaceInertiaMatrix H_kdl;
  KDL::JntArray tau_kdl;
  KDL::Wrenches wrenches;
  std::vector<Eigen::VectorXd> q, qd, qdd;
  std::vector<KDL::JntArray> q_kdl, qd_kdl, qdd_kdl;
};

void ours(benchmark::State& state, Robot* r, const std::string& quantity) {
  int i = 0;
  if (quantity == "fk") {
    for (auto _ : state) {
      forward_kinematics(r->model, r->data, r->q[i]);
      Transform X = frame_pose(r->model, r->data, r->tip);
      benchmark::DoNotOptimize(X);
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "jacobian") {
    for (auto _ : state) {
      forward_kinematics(r->model, r->data, r->q[i]);
      frame_jacobian(r->model, r->data, r->tip, r->J);
      benchmark::DoNotOptimize(r->J.data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "mass_matrix") {
    for (auto _ : state) {
      benchmark::DoNotOptimize(mass_matrix(r->model, r->data, r->q[i]).data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "gravity") {
    for (auto _ : state) {
      benchmark::DoNotOptimize(gravity_torque(r->model, r->data, r->q[i]).data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "rnea") {
    for (auto _ : state) {
      benchmark::DoNotOptimize(rnea(r->model, r->data, r->q[i], r->qd[i], r->qdd[i]).data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  }
}

void kdl(benchmark::State& state, Robot* r, const std::string& quantity) {
  int i = 0;
  if (quantity == "fk") {
    for (auto _ : state) {
      r->fk->JntToCart(r->q_kdl[i], r->X_kdl);
      benchmark::DoNotOptimize(r->X_kdl);
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "jacobian") {
    for (auto _ : state) {
      r->jac->JntToJac(r->q_kdl[i], r->J_kdl);
      benchmark::DoNotOptimize(r->J_kdl.data.data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "mass_matrix") {
    for (auto _ : state) {
      r->dyn->JntToMass(r->q_kdl[i], r->H_kdl);
      benchmark::DoNotOptimize(r->H_kdl.data.data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "gravity") {
    for (auto _ : state) {
      r->dyn->JntToGravity(r->q_kdl[i], r->tau_kdl);
      benchmark::DoNotOptimize(r->tau_kdl.data.data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  } else if (quantity == "rnea") {
    for (auto _ : state) {
      r->id->CartToJnt(r->q_kdl[i], r->qd_kdl[i], r->qdd_kdl[i], r->wrenches, r->tau_kdl);
      benchmark::DoNotOptimize(r->tau_kdl.data.data());
      benchmark::ClobberMemory();
      i = (i + 1) & (kPool - 1);
    }
  }
}

// The console output, plus the time of every benchmark (or of its median aggregate) by name.
class RatioReporter : public benchmark::ConsoleReporter {
 public:
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const Run& run : runs) {
      if (run.error_occurred) continue;
      const std::string name = run.run_name.function_name;
      if (run.run_type == Run::RT_Aggregate) {
        if (run.aggregate_name == "min") ns_[name] = to_ns(run);
      } else if (run.repetitions <= 1) {
        ns_[name] = to_ns(run);
      }
    }
  }

  void print_table(const std::vector<std::unique_ptr<Robot>>& robots) const {
    std::printf("\n%-12s %-12s %10s %10s %8s\n", "robot", "quantity", "ours_ns", "kdl_ns", "kdl/ours");
    for (const auto& r : robots) {
      for (const std::string& quantity : kQuantities) {
        const auto a = ns_.find(quantity + "/" + r->name + "/ours");
        const auto b = ns_.find(quantity + "/" + r->name + "/kdl");
        if (a == ns_.end() || b == ns_.end()) continue;
        std::printf("%-12s %-12s %10.1f %10.1f %8.2f\n", r->name.c_str(), quantity.c_str(), a->second,
                    b->second, b->second / a->second);
      }
    }
  }

 private:
  static double to_ns(const Run& run) {
    return run.GetAdjustedCPUTime() * 1e9 / benchmark::GetTimeUnitMultiplier(run.time_unit);
  }
  std::map<std::string, double> ns_;
};

}  // namespace
}  // namespace nullspace

int main(int argc, char** argv) {
  using namespace nullspace;
  std::vector<std::unique_ptr<Robot>> robots;
  robots.push_back(std::make_unique<Robot>("panda", test::source_path("models/urdf/panda.urdf")));
  robots.push_back(std::make_unique<Robot>("lwr4", test::source_path("models/urdf/lwr4.urdf")));
  robots.push_back(std::make_unique<Robot>("panda_arm", test::real_robot_path("panda_arm.urdf")));
  // Ours and KDL side by side, quantity by quantity.
  for (const auto& r : robots) {
    for (const std::string& quantity : kQuantities) {
      for (const char* impl : {"ours", "kdl"}) {
        benchmark::RegisterBenchmark((quantity + "/" + r->name + "/" + impl).c_str(),
                                     impl == std::string("ours") ? ours : kdl, r.get(), quantity)
            ->Unit(benchmark::kNanosecond)
            ->ComputeStatistics(
                "min", [](const std::vector<double>& v) { return *std::min_element(v.begin(), v.end()); });
      }
    }
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  RatioReporter reporter;
  benchmark::RunSpecifiedBenchmarks(&reporter);
  reporter.print_table(robots);
  benchmark::Shutdown();
  return 0;
}
