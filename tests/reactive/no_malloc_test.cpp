// No heap allocation inside a control tick: the kinematic, multi-task and dynamic controllers, with reactive/
// and models/ compiled into this test with EIGEN_RUNTIME_NO_MALLOC (Eigen asserts on any heap allocation
// while Eigen::internal::set_is_malloc_allowed(false)), and the global operator new replaced to count every
// other allocation (std::vector, std::string, ...). Every avoidance method, priority and scheme, all
// null-space measures, the COM and posture tasks, more proximity pairs than the controller keeps, invalid
// input and a protective stop.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <new>
#include <random>
#include <string>

#include "allocation_counter.hpp"
#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/dynamic_controller.hpp"
#include "nullspace/reactive/generalized_inverse.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/reactive/measures.hpp"
#include "nullspace/reactive/multi_task_controller.hpp"
#include "reactive_test_util.hpp"

namespace {
std::atomic<long> g_eigen_failures{0};
const char* g_failure_what = nullptr;
const char* g_failure_file = nullptr;
int g_failure_line = 0;
}  // namespace

void nullspace::test::eigen_assert_failed(const char* what, const char* file, int line) {
  if (g_eigen_failures.fetch_add(1) == 0) {
    g_failure_what = what;
    g_failure_file = file;
    g_failure_line = line;
  }
}

namespace nullspace::reactive {
namespace {

/// While alive, Eigen refuses heap allocation; allocations() counts every other one since the
/// window opened.
struct Window {
  Window() : start(test::allocation_count()) {
    g_eigen_failures = 0;
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~Window() { Eigen::internal::set_is_malloc_allowed(true); }
  long allocations() const { return test::allocation_count() - start; }
  long start;
};

std::string failure() {
  if (g_eigen_failures == 0) return "";
  return std::string(g_failure_what) + " at " + g_failure_file + ":" + std::to_string(g_failure_line);
}

struct Config {
  AvoidanceMethod method;
  AvoidancePriority priority;
  std::optional<Scheme> scheme;
};

class NoMalloc : public ::testing::TestWithParam<std::string> {};

TEST_P(NoMalloc, ControlTickNeverAllocates) {
  const RobotModel model = RobotModel::from_urdf_file(GetParam());
  const int n = model.dof();
  const int tip = test::tip_frame_of(model);
  std::mt19937 rng(71);
  // Inputs prepared before the window: states, references, 20 pairs per tick (16 are kept).
  constexpr int kTicks = 12;
  std::vector<RobotState> states(kTicks);
  std::vector<PoseReference> refs(kTicks);
  std::vector<std::vector<ProximityPair>> pairs(kTicks);
  RobotData data(model);
  for (int k = 0; k < kTicks; ++k) {
    states[k].q = test::random_configuration(model, rng, 0.8);
    states[k].qd = test::random_vector(n, rng, 0.2);
    forward_kinematics(model, data, states[k].q);
    refs[k].X_WD = frame_pose(model, data, tip);
    refs[k].X_WD.p += 0.02 * test::random_vector(3, rng);
    refs[k].V_WD = Vector6d(test::random_vector(6, rng, 0.1));
    refs[k].R_WT = axis_angle_rotation(Eigen::Vector3d::UnitZ(), 0.1 * k);
    for (int i = 0; i < 20; ++i) {
      ProximityPair pr;
      pr.body = 1 + i % (model.num_bodies() - 1);
      pr.p_robot = data.X_WB[pr.body] * Eigen::Vector3d(0.02, 0.01 * i, 0.03);
      pr.normal = Eigen::Vector3d(test::random_vector(3, rng)).normalized();
      pr.distance = 0.03 + 0.01 * i;  // some inside d_m, some in the influence zone, some beyond
      pairs[k].push_back(pr);
    }
  }
  RobotState bad = states[0];
  bad.q[0] = std::numeric_limits<double>::quiet_NaN();
  std::vector<ProximityPair> touching = pairs[0];
  touching[0].distance = 0.001;
  std::vector<ProximityPair> approaching = pairs[1];  // the evasive stop's ticks
  for (ProximityPair& pr : approaching) pr.v_obstacle = 0.05 * pr.normal;

  std::vector<Config> configs;
  for (AvoidanceMethod m : {AvoidanceMethod::None, AvoidanceMethod::Exact, AvoidanceMethod::Redefined,
                            AvoidanceMethod::Approximate}) {
    for (AvoidancePriority p :
         {AvoidancePriority::Lower, AvoidancePriority::Higher, AvoidancePriority::Blended}) {
      configs.push_back({m, p, std::nullopt});
    }
  }
  for (Scheme s : {Scheme::Successive, Scheme::Augmented, Scheme::Extended, Scheme::DlsExtended,
                   Scheme::ExtendedPriorityDls, Scheme::Blended}) {
    configs.push_back({AvoidanceMethod::Exact, AvoidancePriority::Lower, s});
    configs.push_back({AvoidanceMethod::Redefined, AvoidancePriority::Higher, s});
  }
  for (const Config& cfg : configs) {
    KinematicControllerOptions o;
    o.pose.frame = tip;
    o.avoidance.method = cfg.method;
    o.avoidance.priority = cfg.priority;
    o.scheme = cfg.scheme;
    o.objective.manipulability = 1.0;
    o.objective.condition_number = 0.01;
    o.objective.gravity_torque = 0.1;
    o.objective.joint_limits = 1.0;
    o.objective.posture = 0.5;
    o.com_task = true;
    o.posture_task = true;
    o.safety_distance = 0.005;
    o.max_acceleration = Eigen::VectorXd::Constant(n, 20.0);  // the acceleration ramp in every tick
    KinematicController c(model, o);
    long allocations = 0;
    std::string eigen;
    int statuses[4] = {0, 0, 0, 0}, evasive = 0;
    {
      Window w;  // from the very first tick after construction
      for (int k = 0; k < kTicks; ++k)
        statuses[static_cast<int>(c.update(states[k], refs[k], pairs[k]).status)]++;
      statuses[static_cast<int>(c.update(bad, refs[0], pairs[0]).status)]++;
      statuses[static_cast<int>(c.update(states[0], refs[0], touching).status)]++;
      statuses[static_cast<int>(c.update(states[1], refs[1], pairs[1]).status)]++;  // latched
      for (int k = 0; k < 3; ++k) evasive += c.update(states[1], refs[1], approaching).yield == 1.0;
      c.reset();
      allocations = w.allocations();
    }
    eigen = failure();
    const std::string name = std::string(to_string(cfg.method)) + "/" + to_string(cfg.priority) + "/" +
                             (cfg.scheme ? to_string(*cfg.scheme) : "default");
    EXPECT_EQ(evasive, cfg.method == AvoidanceMethod::None ? 0 : 3) << name;
    EXPECT_EQ(allocations, 0) << name;
    EXPECT_EQ(eigen, "") << name;
    EXPECT_EQ(statuses[static_cast<int>(ControlStatus::InvalidInput)], 1) << name;
    EXPECT_GE(statuses[static_cast<int>(ControlStatus::ProtectiveStop)], 2) << name;
  }
}

// The multi-task controller's tick with 40 proximity pairs (all kept: max_pairs = 40, beyond
// KinematicControllerOptions' default 16), every extra task kind, the posture task, the pose
// task's reference set each tick, through bad input and a latched protective stop, for the
// avoidance methods, both priorities, an avoidance priority of its own and every scheme it uses.
TEST_P(NoMalloc, MultiTaskControlTickNeverAllocates) {
  const RobotModel model = RobotModel::from_urdf_file(GetParam());
  const int n = model.dof();
  const int tip = test::tip_frame_of(model);
  std::mt19937 rng(73);
  constexpr int kTicks = 12, kPairs = 40;
  std::vector<RobotState> states(kTicks);
  std::vector<PoseReference> refs(kTicks), second(kTicks);
  std::vector<std::vector<ProximityPair>> pairs(kTicks);
  std::vector<Eigen::VectorXd> postures(kTicks);
  const int other = static_cast<int>(model.frames().size()) / 2;  // a second operational point
  RobotData data(model);
  for (int k = 0; k < kTicks; ++k) {
    states[k].q = test::random_configuration(model, rng, 0.8);
    states[k].qd = test::random_vector(n, rng, 0.2);
    forward_kinematics(model, data, states[k].q);
    refs[k].X_WD = frame_pose(model, data, tip);
    refs[k].X_WD.p += 0.02 * test::random_vector(3, rng);
    second[k].X_WD = frame_pose(model, data, other);
    second[k].V_WD = Vector6d(test::random_vector(6, rng, 0.1));
    postures[k] = test::random_configuration(model, rng, 0.5);
    for (int i = 0; i < kPairs; ++i) {
      ProximityPair pr;
      pr.body = 1 + i % (model.num_bodies() - 1);
      pr.p_robot = data.X_WB[pr.body] * Eigen::Vector3d(0.02, 0.005 * i, 0.03);
      pr.normal = Eigen::Vector3d(test::random_vector(3, rng)).normalized();
      pr.distance = 0.03 + 0.004 * i;  // some inside d_m, most in the influence zone, some beyond
      pairs[k].push_back(pr);
    }
  }
  RobotState bad = states[0];
  bad.q[0] = std::numeric_limits<double>::quiet_NaN();
  std::vector<ProximityPair> touching = pairs[0];
  touching[0].distance = 0.001;

  struct MultiConfig {
    AvoidanceMethod method;
    AvoidancePriority priority;
    std::optional<Scheme> scheme;
    std::optional<int> avoidance_priority;
  };
  std::vector<MultiConfig> configs;
  for (AvoidanceMethod m : {AvoidanceMethod::None, AvoidanceMethod::Exact, AvoidanceMethod::Redefined,
                            AvoidanceMethod::Approximate}) {
    for (AvoidancePriority p : {AvoidancePriority::Lower, AvoidancePriority::Higher})
      configs.push_back({m, p, std::nullopt, std::nullopt});
  }
  for (Scheme s : {Scheme::Successive, Scheme::Augmented, Scheme::Extended, Scheme::DlsExtended,
                   Scheme::ExtendedPriorityDls}) {
    configs.push_back({AvoidanceMethod::Exact, AvoidancePriority::Lower, s, std::nullopt});
    configs.push_back({AvoidanceMethod::Redefined, AvoidancePriority::Higher, s, 2});
  }
  for (const MultiConfig& cfg : configs) {
    MultiTaskControllerOptions o;
    o.pose.frame = tip;
    o.avoidance.method = cfg.method;
    o.avoidance.priority = cfg.priority;
    o.scheme = cfg.scheme;
    o.avoidance_priority = cfg.avoidance_priority;
    o.objective.manipulability = 1.0;
    o.objective.condition_number = 0.01;
    o.objective.gravity_torque = 0.1;
    o.objective.joint_limits = 1.0;
    o.posture_task = true;
    o.max_pairs = kPairs;
    o.safety_distance = 0.005;
    o.max_acceleration = Eigen::VectorXd::Constant(n, 20.0);
    TaskSpec com;  // its target: the centre of mass at the first update
    com.kind = TaskSpec::Kind::Com;
    com.priority = 0;
    TaskSpec pose;
    pose.kind = TaskSpec::Kind::Pose;
    pose.frame = other;
    pose.axes = {true, true, true, false, false, false};
    pose.priority = 1;  // shares the tracking task's level
    TaskSpec posture;   // its target: q at the first update
    posture.kind = TaskSpec::Kind::Posture;
    posture.priority = 3;
    o.tasks = {com, pose, posture};
    MultiTaskController c(model, o);
    long allocations = 0;
    int statuses[4] = {0, 0, 0, 0};
    int kept = 0;
    {
      Window w;  // from the very first tick after construction
      for (int k = 0; k < kTicks; ++k) {
        c.set_pose_reference(1, second[k]);
        c.set_posture_reference(postures[k]);
        const ControlOutput& out = c.update(states[k], refs[k], pairs[k]);
        statuses[static_cast<int>(out.status)]++;
        kept = std::max(kept, c.obstacles().size());
        if (c.protective_stop_latched()) c.reset();
      }
      statuses[static_cast<int>(c.update(bad, refs[0], pairs[0]).status)]++;
      statuses[static_cast<int>(c.update(states[0], refs[0], touching).status)]++;
      statuses[static_cast<int>(c.update(states[1], refs[1], pairs[1]).status)]++;  // latched
      c.reset();
      allocations = w.allocations();
    }
    const std::string eigen = failure();
    const std::string name = std::string(to_string(cfg.method)) + "/" + to_string(cfg.priority) + "/" +
                             (cfg.scheme ? to_string(*cfg.scheme) : "default");
    EXPECT_EQ(allocations, 0) << name;
    EXPECT_EQ(eigen, "") << name;
    EXPECT_EQ(kept, kPairs) << name;  // every pair evaluated
    EXPECT_EQ(statuses[static_cast<int>(ControlStatus::InvalidInput)], 1) << name;
    EXPECT_GE(statuses[static_cast<int>(ControlStatus::ProtectiveStop)], 2) << name;
  }
}

// The dynamic controller's tick, with every avoidance, the joint limits at the acceleration level
// (max_acceleration) and a null-space acceleration set (set_null_acceleration), through bad input
// and a latched protective stop.
TEST_P(NoMalloc, DynamicControlTickNeverAllocates) {
  const RobotModel model = RobotModel::from_urdf_file(GetParam());
  const int n = model.dof();
  const int tip = test::tip_frame_of(model);
  std::mt19937 rng(72);
  constexpr int kTicks = 12;
  std::vector<RobotState> states(kTicks);
  std::vector<PoseReference> refs(kTicks);
  std::vector<std::vector<ProximityPair>> pairs(kTicks);
  RobotData data(model);
  for (int k = 0; k < kTicks; ++k) {
    states[k].q = test::random_configuration(model, rng, 0.8);
    states[k].qd = test::random_vector(n, rng, 0.5);
    forward_kinematics(model, data, states[k].q);
    refs[k].X_WD = frame_pose(model, data, tip);
    refs[k].X_WD.p += 0.05 * test::random_vector(3, rng);
    for (int i = 0; i < 8; ++i) {
      ProximityPair pr;
      pr.body = 1 + i % (model.num_bodies() - 1);
      pr.p_robot = data.X_WB[pr.body] * Eigen::Vector3d(0.02, 0.01 * i, 0.03);
      pr.normal = Eigen::Vector3d(test::random_vector(3, rng)).normalized();
      pr.distance = 0.03 + 0.02 * i;
      pairs[k].push_back(pr);
    }
  }
  RobotState bad = states[0];
  bad.qd[0] = std::numeric_limits<double>::quiet_NaN();
  std::vector<ProximityPair> touching = pairs[0];
  touching[0].distance = 0.001;
  const Eigen::VectorXd extra = test::random_vector(n, rng, 5.0);
  for (DynamicAvoidance a :
       {DynamicAvoidance::None, DynamicAvoidance::VirtualForce, DynamicAvoidance::Impedance}) {
    DynamicControllerOptions o;
    o.pose.frame = tip;
    o.avoidance = a;
    o.null_space.manipulability = 0.5;
    o.null_space.joint_limits = 1.0;
    o.null_space.gravity_torque = 0.1;
    o.max_acceleration = Eigen::VectorXd::Constant(n, 15.0);
    o.velocity_scale = 0.8;
    o.safety_distance = 0.005;
    DynamicController c(model, o);
    long allocations = 0;
    int stops = 0, invalid = 0;
    {
      Window w;
      for (int k = 0; k < kTicks; ++k) {
        c.set_null_acceleration(extra);
        c.update(states[k], refs[k], pairs[k]);
      }
      invalid += c.update(bad, refs[0], pairs[0]).status == DynamicStatus::InvalidInput;
      stops += c.update(states[0], refs[0], touching).status == DynamicStatus::ProtectiveStop;
      stops += c.update(states[1], refs[1], pairs[1]).status == DynamicStatus::ProtectiveStop;  // latched
      c.reset();
      allocations = w.allocations();
    }
    const std::string eigen = failure();
    EXPECT_EQ(allocations, 0) << to_string(a);
    EXPECT_EQ(eigen, "") << to_string(a);
    EXPECT_EQ(invalid, 1) << to_string(a);
    EXPECT_EQ(stops, 2) << to_string(a);
  }
}

// The building blocks on their own, at sizes that change from call to call (within the
// constructed maxima): the weighted and damped inverses, the projector, the measures.
TEST(NoMallocBlocks, InversesAndMeasuresNeverAllocate) {
  const RobotModel model = RobotModel::from_urdf_file(test::source_path("models/urdf/panda.urdf"));
  const int n = model.dof();
  RobotData data(model);
  std::mt19937 rng(72);
  GeneralizedInverse inv(6, n);
  Measures measures(model, 6);
  Matrix6Xd J(6, n);
  Eigen::MatrixXd H(n, n), N(n, n), Jp(n, 6), T = Eigen::MatrixXd::Identity(6, 6),
                                              W = Eigen::MatrixXd::Identity(n, n);
  Eigen::VectorXd x(6), y(n), v(n), grad(n);
  const Eigen::VectorXd q = test::random_configuration(model, rng);
  forward_kinematics(model, data, q);
  frame_jacobian(model, data, model.default_tip_frame(), J);
  H = mass_matrix(model, data, q);
  x.setOnes();
  v.setOnes();
  long allocations = 0;
  {
    Window w;
    for (InverseKind kind :
         {InverseKind::MoorePenrose, InverseKind::DampedConstant, InverseKind::DampedAdaptive}) {
      InverseOptions o;
      o.kind = kind;
      for (int m : {6, 3, 5}) {  // changing row counts reuse the buffers
        for (bool weighted : {false, true}) {
          if (weighted) {
            inv.set_weight(H);
          } else {
            inv.clear_weight();
          }
          inv.compute(J.topRows(m), o);
          inv.solve(x.head(m), y);
          inv.solve_exact(x.head(m), y);
          inv.project_null(v, y);
          inv.null_projector(N);
          inv.exact_inverse(Jp.leftCols(m));
          inv.inverse(Jp.leftCols(m));
        }
      }
    }
    measures.manipulability(J, T, grad);
    measures.manipulability_cholesky(J, T, grad);
    measures.condition_number(J, T, grad);
    measures.gravity_torque_norm(model, data, q, W, grad);
    joint_limit_measure(model, q, grad);
    allocations = w.allocations();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(failure(), "");
}

// The counters themselves work: an allocation inside the window is seen by both.
TEST(NoMallocSelfCheck, CountersSeeAllocations) {
  long news = 0;
  std::string eigen;
  {
    Window w;
    auto* v = new std::vector<int>(100);
    Eigen::VectorXd x(50);  // an Eigen heap allocation
    x.setZero();
    delete v;
    news = w.allocations();
  }
  eigen = failure();
  EXPECT_GE(news, 2);
  EXPECT_NE(eigen, "");
}

// Every form of operator new is counted (and freed by the same replacement: under
// AddressSanitizer a form left to the runtime would be reported as an alloc-dealloc mismatch).
// std::stable_sort takes its buffer with the nothrow form.
void* volatile g_sink = nullptr;  // makes each pointer escape, so no new/delete pair is elided
template <class T>
T* escaped(T* p) {
  g_sink = p;
  return static_cast<T*>(g_sink);
}

TEST(NoMallocSelfCheck, EveryFormOfNewIsCounted) {
  struct alignas(64) Wide {
    double v[8];
  };
  const auto counted = [](auto&& allocate) {
    const long before = test::allocation_count();
    allocate();
    return test::allocation_count() - before;
  };
  EXPECT_EQ(counted([] { delete escaped(new int(1)); }), 1);
  EXPECT_EQ(counted([] { delete[] escaped(new int[4]); }), 1);
  EXPECT_EQ(counted([] { delete escaped(new (std::nothrow) int(1)); }), 1);
  EXPECT_EQ(counted([] { delete[] escaped(new (std::nothrow) int[4]); }), 1);
  EXPECT_EQ(counted([] { delete escaped(new Wide()); }), 1);
  EXPECT_EQ(counted([] { delete[] escaped(new Wide[3]); }), 1);
  EXPECT_EQ(counted([] { delete escaped(new (std::nothrow) Wide()); }), 1);
  std::vector<int> v(100);
  for (int i = 0; i < 100; ++i) v[i] = (i * 37) % 100;
  EXPECT_GE(counted([&] { std::stable_sort(v.begin(), v.end()); }), 1);
  EXPECT_TRUE(std::is_sorted(v.begin(), v.end()));
}

INSTANTIATE_TEST_SUITE_P(Robots, NoMalloc, ::testing::ValuesIn(test::shipped_robots()),
                         test::robot_test_name<::testing::TestParamInfo<std::string>>);

}  // namespace
}  // namespace nullspace::reactive
