// One kinematic-level control tick (reactive/kinematic_controller.hpp) for the 7-DOF Panda
// (models/urdf/panda.urdf) with 16 proximity pairs, every pair inside the influence distance
// (all active; a third inside the unity-gain distance), a 6-D pose task and a null-space
// objective (manipulability and joint limits): per avoidance method and priority, and per
// resolution scheme. Orocos KDL's ChainIkSolverVel_wdls (a 6-D weighted DLS velocity IK, no
// obstacles, no null-space objective) on the same arm, its chain built here from the URDF with
// urdfdom, runs in the same binary for reference.
//
// Each tick is timed on its own over a pool of 256 random states, references and pair sets
// (fixed seed), by the wall clock and by the thread's CPU clock (tick_timing.hpp). Counters: median, p99 and
// p99.9 in µs of both. A table at the end repeats them. Budget (docs/benchmarks.md): exact velocity strategy
// with a null-space objective, median ≤ 15 µs, p99.9 ≤ 60 µs.
#include <benchmark/benchmark.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cstdio>
#include <kdl/chain.hpp>
#include <kdl/chainiksolvervel_wdls.hpp>
#include <kdl/frames.hpp>
#include <kdl/jntarray.hpp>
#include <map>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "nullspace/reactive/kinematic_controller.hpp"
#include "test_util.hpp"
#include "tick_timing.hpp"

namespace nullspace {
namespace {

using bench::kPool;
using bench::Row;

const bench::TickPool& pool() {
  static const bench::TickPool p(2025, 0.3);  // d_m = 0.08, d_o = 0.15: all pairs active
  return p;
}

std::map<std::string, Row>& table() {
  static std::map<std::string, Row> t;
  return t;
}

// Times fn() per call over the pool, sets the counters and records the row.
template <typename F>
void timed(benchmark::State& state, const std::string& name, F&& fn) {
  table()[name] = bench::timed(state, std::forward<F>(fn));
}

struct Config {
  std::string name;
  reactive::AvoidanceMethod method;
  reactive::AvoidancePriority priority;
  std::optional<reactive::Scheme> scheme;
  bool objective = true;
  // > 0: the yield blends in at every tick (d_s + yield_margin beyond every pair; the stop never
  // latches): the tick's cost while the tracking task yields (two solves).
  double yield_margin = 0.0;
};

void tick(benchmark::State& state, const Config& cfg) {
  const bench::TickPool& p = pool();
  reactive::KinematicControllerOptions o;
  o.avoidance.method = cfg.method;
  o.avoidance.priority = cfg.priority;
  o.avoidance.activation.influence_distance = 0.15;
  o.avoidance.activation.unity_gain_distance = 0.08;
  o.scheme = cfg.scheme;
  if (cfg.objective) {
    o.objective.manipulability = 1.0;
    o.objective.joint_limits = 1.0;
  }
  o.safety_distance = -1.0;  // time the full tick: never latch the (short) protective-stop path
  if (cfg.yield_margin > 0.0) o.yield_margin = cfg.yield_margin;
  reactive::KinematicController c(p.model, o);
  int active = 0;
  int solved = 0;
  int ticks = 0;
  timed(state, cfg.name, [&](int i) {
    const reactive::ControlOutput& out = c.update(p.states[i], p.refs[i], p.pairs[i]);
    benchmark::DoNotOptimize(out.qd.data());
    active = out.active_pairs;
    solved += out.status == reactive::ControlStatus::Ok || out.status == reactive::ControlStatus::Limited;
    ++ticks;
  });
  state.counters["active_pairs"] = active;
  if (solved != ticks)
    state.SkipWithError("a tick did not solve the tasks (protective stop or invalid input)");
}

// KDL: the chain from the URDF root to the tip link, one segment per link.
KDL::Chain kdl_chain(const std::string& path, const std::string& root, const std::string& tip) {
  const urdf::ModelInterfaceSharedPtr urdf = urdf::parseURDFFile(path);
  if (!urdf) throw std::runtime_error("cannot parse " + path);
  std::vector<urdf::LinkConstSharedPtr> links;
  for (urdf::LinkConstSharedPtr l = urdf->getLink(tip); l && l->name != root; l = l->getParent())
    links.push_back(l);
  std::reverse(links.begin(), links.end());
  KDL::Chain chain;
  for (const auto& link : links) {
    const urdf::JointConstSharedPtr& j = link->parent_joint;
    const urdf::Pose& o = j->parent_to_joint_origin_transform;
    double x = 0, y = 0, z = 0, w = 1;
    o.rotation.getQuaternion(x, y, z, w);
    const KDL::Frame F(KDL::Rotation::Quaternion(x, y, z, w),
                       KDL::Vector(o.position.x, o.position.y, o.position.z));
    const KDL::Vector axis = F.M * KDL::Vector(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint joint(j->name, KDL::Joint::Fixed);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
      joint = KDL::Joint(j->name, F.p, axis, KDL::Joint::RotAxis);
    } else if (j->type == urdf::Joint::PRISMATIC) {
      joint = KDL::Joint(j->name, F.p, axis, KDL::Joint::TransAxis);
    }
    chain.addSegment(KDL::Segment(link->name, joint, F));
  }
  return chain;
}

void kdl_wdls(benchmark::State& state) {
  const bench::TickPool& p = pool();
  const KDL::Chain chain =
      kdl_chain(test::source_path("models/urdf/panda.urdf"), "panda_link0", "panda_link8");
  if (static_cast<int>(chain.getNrOfJoints()) != p.model.dof()) {
    state.SkipWithError("KDL chain has the wrong number of joints");
    return;
  }
  KDL::ChainIkSolverVel_wdls solver(chain);
  solver.setLambda(0.04);
  const int n = p.model.dof();
  std::vector<KDL::JntArray> q(kPool, KDL::JntArray(n));
  std::vector<KDL::Twist> v(kPool);
  for (int k = 0; k < kPool; ++k) {
    for (int i = 0; i < n; ++i) q[k](i) = p.states[k].q[i];
    const auto& V = p.refs[k].V_WD;
    v[k] = KDL::Twist(KDL::Vector(V[0], V[1], V[2]), KDL::Vector(V[3], V[4], V[5]));
  }
  KDL::JntArray qd(n);
  timed(state, "kdl ChainIkSolverVel_wdls (6-D DLS IK only)", [&](int i) {
    solver.CartToJnt(q[i], v[i], qd);
    benchmark::DoNotOptimize(qd.data.data());
  });
}

using reactive::AvoidanceMethod;
using reactive::AvoidancePriority;
using reactive::Scheme;

const std::vector<Config>& configs() {
  static const std::vector<Config> c = {
      {"none, objective", AvoidanceMethod::None, AvoidancePriority::Lower, std::nullopt},
      {"none, no objective", AvoidanceMethod::None, AvoidancePriority::Lower, std::nullopt, false},
      {"exact, objective", AvoidanceMethod::Exact, AvoidancePriority::Lower, std::nullopt},
      {"redefined, objective", AvoidanceMethod::Redefined, AvoidancePriority::Lower, std::nullopt},
      {"approximate, objective", AvoidanceMethod::Approximate, AvoidancePriority::Lower, std::nullopt},
      {"exact higher, objective", AvoidanceMethod::Exact, AvoidancePriority::Higher, std::nullopt},
      {"exact blended, objective", AvoidanceMethod::Exact, AvoidancePriority::Blended, std::nullopt},
      {"redefined higher, objective", AvoidanceMethod::Redefined, AvoidancePriority::Higher, std::nullopt},
      {"exact yielding, objective", AvoidanceMethod::Exact, AvoidancePriority::Lower, std::nullopt, true,
       1.5},
      {"redefined yielding, objective", AvoidanceMethod::Redefined, AvoidancePriority::Lower, std::nullopt,
       true, 1.5},
      {"scheme successive (redefined)", AvoidanceMethod::Redefined, AvoidancePriority::Lower,
       Scheme::Successive},
      {"scheme augmented (redefined)", AvoidanceMethod::Redefined, AvoidancePriority::Lower,
       Scheme::Augmented},
      {"scheme extended (redefined)", AvoidanceMethod::Redefined, AvoidancePriority::Lower, Scheme::Extended},
      {"scheme dls_extended (redefined)", AvoidanceMethod::Redefined, AvoidancePriority::Lower,
       Scheme::DlsExtended},
      {"scheme extended_priority_dls (redefined)", AvoidanceMethod::Redefined, AvoidancePriority::Lower,
       Scheme::ExtendedPriorityDls},
      {"scheme blended (redefined)", AvoidanceMethod::Redefined, AvoidancePriority::Blended, Scheme::Blended},
      {"scheme extended (exact rows)", AvoidanceMethod::Exact, AvoidancePriority::Lower, Scheme::Extended},
  };
  return c;
}

}  // namespace
}  // namespace nullspace

int main(int argc, char** argv) {
  using namespace nullspace;
  for (const auto& cfg : configs()) {
    benchmark::RegisterBenchmark(("kinematic_tick/" + cfg.name).c_str(),
                                 [&cfg](benchmark::State& s) { tick(s, cfg); });
  }
  benchmark::RegisterBenchmark("kdl_wdls", kdl_wdls);
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::printf(
      "\n| configuration (Panda, 16 active pairs) | median | p99 | p99.9 | median (CPU) | p99.9 (CPU) | "
      "ticks |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (const auto& cfg : configs()) {
    const auto it = table().find(cfg.name);
    if (it == table().end()) continue;
    const auto& r = it->second;
    std::printf("| %s | %.1f µs | %.1f µs | %.1f µs | %.1f µs | %.1f µs | %ld |\n", cfg.name.c_str(),
                r.wall.median, r.wall.p99, r.wall.p999, r.cpu.median, r.cpu.p999, r.ticks);
  }
  for (const auto& [name, r] : table()) {
    if (name.rfind("kdl", 0) != 0) continue;
    std::printf("| %s | %.1f µs | %.1f µs | %.1f µs | %.1f µs | %.1f µs | %ld |\n", name.c_str(),
                r.wall.median, r.wall.p99, r.wall.p999, r.cpu.median, r.cpu.p999, r.ticks);
  }
  return 0;
}
