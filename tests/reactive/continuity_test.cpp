// Continuity of every resolution scheme in the activations and the distances (docs/theory.md,
// "Activation", continuity): at random states of the Panda and the planar 4R, with random
// proximity pairs, a tracking task, a posture task below (as the hybrid strategy runs it) and a
// null-space velocity q̇_n, the command q̇ = q̇_task + q̇_null of TaskSolver must move by no more
// than a documented constant times the change of the activations λ_i and the distances d_i:
//
//   activations:  ‖q̇(λ') − q̇(λ)‖ ≤ C_λ ‖λ' − λ‖₁,   C_λ = 2 max_S ‖q̇_S‖,
//   distances:    ‖q̇(d') − q̇(d)‖ ≤ C_λ ‖λ(d') − λ(d)‖₁ + max_S ‖q̇_S(v(d')) − q̇_S(v(d))‖,
//
// with q̇_S the command of the binary task set S (the tasks of S at full activation, the others
// left out) over the threshold sets S(u) = {i : λ_i ≥ u} of λ and λ'. The solver's command is
// the average of q̇_{S(u)} over u ∈ (0, 1] (Petrič & Žlajpah's blend of the solutions with and
// without a task, for many tasks at once), and the bounds follow from that form. Each case
// also checks a fixed constant (kMaxActivationGain, kMaxDistanceGain below) that holds for the
// damped inverses the controller uses, and λ: 0 → ε, where the command must move by O(ε).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <ostream>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/activation.hpp"
#include "nullspace/reactive/task_solver.hpp"
#include "nullspace/reactive/tasks.hpp"
#include "nullspace/reactive/velocity_strategy.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

// Fixed bounds over all cases with damped inverses (adaptive DLS, ε = λ_max =
// 0.04): ‖Δq̇‖ per unit of ‖Δλ‖₁ (rad/s), and per metre of distance change (rad/s/m). The
// largest values measured over the 200 cases per scheme are printed by the tests.
constexpr double kMaxActivationGain = 200.0;
constexpr double kMaxDistanceGain = 3e3;

struct SchemeCase {
  std::string name;
  Scheme scheme;
  AvoidanceMethod method;
  AvoidancePriority priority;
  InverseKind task_inverse = InverseKind::DampedAdaptive;
  double blend_alpha = 1.0;
};

void PrintTo(const SchemeCase& c, std::ostream* os) {
  *os << c.name;
}

// Exact inverses (Moore–Penrose task terms, the extended scheme) have no fixed bound: their
// gain grows as 1/σ near algorithmic singularities; only the derived bound C_λ applies.
bool exact_inverse(const SchemeCase& c) {
  return c.task_inverse == InverseKind::MoorePenrose || c.scheme == Scheme::Extended;
}

std::vector<SchemeCase> scheme_cases() {
  using M = AvoidanceMethod;
  using P = AvoidancePriority;
  return {
      {"successive", Scheme::Successive, M::Approximate, P::Lower},
      {"successive_higher", Scheme::Successive, M::Redefined, P::Higher},
      {"augmented_exact", Scheme::Augmented, M::Exact, P::Lower},
      {"augmented_exact_moore_penrose", Scheme::Augmented, M::Exact, P::Lower, InverseKind::MoorePenrose},
      {"augmented_redefined_higher", Scheme::Augmented, M::Redefined, P::Higher},
      {"extended", Scheme::Extended, M::Exact, P::Lower},
      {"dls_extended", Scheme::DlsExtended, M::Redefined, P::Lower},
      {"extended_priority_dls", Scheme::ExtendedPriorityDls, M::Redefined, P::Lower},
      {"extended_priority_dls_higher", Scheme::ExtendedPriorityDls, M::Exact, P::Higher},
      {"blended", Scheme::Blended, M::Exact, P::Blended, InverseKind::DampedAdaptive, 0.5},
      {"blended_full", Scheme::Blended, M::Redefined, P::Blended, InverseKind::DampedAdaptive, 1.0},
  };
}

// One random problem: a stack built by VelocityStrategy with every pair in it (λ set afterwards).
struct Problem {
  Eigen::VectorXd q, qd_n;
  PoseReference ref;
  std::vector<ProximityPair> pairs;
  bool posture = false;
  Eigen::VectorXd q_posture;
};

class Continuity : public ::testing::TestWithParam<std::tuple<std::string, SchemeCase>> {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(RobotModel::from_urdf_file(std::get<0>(GetParam())));
    data_ = std::make_unique<RobotData>(*model_);
    case_ = std::get<1>(GetParam());
    n_ = model_->dof();
    planar_ = model_->name() == "planar4r";
    PoseTaskOptions po;
    po.frame = test::tip_frame_of(*model_);
    if (planar_) po.axes = {true, false, true, false, false, false};
    pose_ = std::make_unique<PoseTask>(*model_, po);
    obstacles_ = std::make_unique<ObstacleTasks>(*model_, kMaxPairs);
    posture_ = std::make_unique<PostureTask>(*model_, 2.0);
    strategy_ = std::make_unique<VelocityStrategy>(n_, 6, kMaxPairs, n_);
    solver_ = std::make_unique<TaskSolver>(n_, 6 + 3 * kMaxPairs + n_);
    params_.influence_distance = 0.15;
    params_.unity_gain_distance = 0.07;
    params_.nominal_speed = 0.15;
    params_.max_speed = 1.0;
    options_.inverse.kind = case_.task_inverse;
    options_.damping.kind = InverseKind::DampedAdaptive;
    avoidance_.method = case_.method;
    avoidance_.priority = case_.priority;
    avoidance_.blend_alpha = case_.blend_alpha;
    avoidance_.activation = params_;
  }

  Problem random_problem(std::mt19937& rng) {
    Problem pb;
    pb.q = test::random_configuration(*model_, rng, 0.8);
    pb.qd_n = test::random_vector(n_, rng, 0.5);
    forward_kinematics(*model_, *data_, pb.q);
    pb.ref.X_WD = frame_pose(*model_, *data_, pose_->frame());
    pb.ref.X_WD.p += test::random_vector(3, rng, 0.03);
    pb.ref.V_WD = Vector6d(test::random_vector(6, rng, 0.2));
    if (planar_) pb.ref.X_WD.p.y() = data_->X_WB[0].p.y();
    const int count = 1 + static_cast<int>(rng() % 6);
    std::uniform_real_distribution<double> dist(0.0, 0.17);
    for (int k = 0; k < count; ++k) {
      ProximityPair pr;
      pr.body = 1 + static_cast<int>(rng() % static_cast<unsigned>(model_->num_bodies() - 1));
      pr.obstacle = k;
      pr.p_robot = data_->X_WB[pr.body].p + test::random_vector(3, rng, 0.04);
      Eigen::Vector3d nrm = test::random_vector(3, rng);
      if (planar_) {
        nrm.y() = 0.0;
        pr.p_robot.y() = data_->X_WB[pr.body].p.y();
      }
      pr.normal = nrm.normalized();
      pr.distance = dist(rng);
      pr.p_obstacle = pr.p_robot - pr.distance * pr.normal;
      pb.pairs.push_back(pr);
    }
    pb.posture = rng() % 2 == 0;
    pb.q_posture = pb.q + test::random_vector(n_, rng, 0.2);
    return pb;
  }

  // The stack of the problem with every pair in it; obstacle task i carries pair order i.
  TaskStack build(const Problem& pb) {
    forward_kinematics(*model_, *data_, pb.q);
    pose_->update(*model_, *data_, pb.ref);
    ActivationParams everyone = params_;
    everyone.influence_distance = 1e3;  // every pair gets a task; λ is set by the caller
    obstacles_->update(*model_, *data_, pb.pairs, everyone);
    ExtraTasks extra;
    if (pb.posture) {
      posture_->update(pb.q, pb.q_posture);
      extra.posture = posture_.get();
    }
    const Scheme scheme = case_.scheme;
    strategy_->build(*pose_, *obstacles_, avoidance_, extra, &scheme);
    return strategy_->stack();
  }

  // Obstacle task indices in the stack, in pair order (after ObstacleTasks' sort by distance).
  std::vector<int> obstacle_tasks(const TaskStack& st) const {
    std::vector<int> out;
    for (int i = 0; i < st.size(); ++i) {
      if (st.info(i).kind == TaskKind::Obstacle) out.push_back(i);
    }
    return out;
  }

  Eigen::VectorXd command(const TaskStack& st, const Eigen::VectorXd& qd_n) {
    Eigen::VectorXd t(n_), u(n_);
    solver_->solve(case_.scheme, st, qd_n, t, u, options_);
    return t + u;
  }

  // The command with obstacle activations `a` (pair order).
  Eigen::VectorXd command(TaskStack st, const std::vector<int>& obs, const std::vector<double>& a,
                          const Eigen::VectorXd& qd_n) {
    for (size_t k = 0; k < obs.size(); ++k) st.info(obs[k]).activation = a[k];
    return command(st, qd_n);
  }

  // max over the threshold sets S(u) of `a` (and of `b`) of ‖q̇_S‖.
  double largest_binary_command(const TaskStack& st, const std::vector<int>& obs,
                                const std::vector<double>& a, const std::vector<double>& b,
                                const Eigen::VectorXd& qd_n) {
    std::vector<double> thresholds = {1.0};
    for (double x : a) thresholds.push_back(x);
    for (double x : b) thresholds.push_back(x);
    double out = 0.0;
    for (double u : thresholds) {
      if (!(u > 0.0)) continue;
      for (const std::vector<double>* src : {&a, &b}) {
        std::vector<double> s(src->size());
        for (size_t k = 0; k < s.size(); ++k) s[k] = (*src)[k] >= u && (*src)[k] > 0.0 ? 1.0 : 0.0;
        out = std::max(out, command(st, obs, s, qd_n).norm());
      }
    }
    // The empty set (u above every activation below 1) and the set of the fully active ones.
    std::vector<double> none(a.size(), 0.0);
    out = std::max(out, command(st, obs, none, qd_n).norm());
    return out;
  }

  static constexpr int kMaxPairs = 8;
  static constexpr int kCases = 200;
  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<RobotData> data_;
  std::unique_ptr<PoseTask> pose_;
  std::unique_ptr<ObstacleTasks> obstacles_;
  std::unique_ptr<PostureTask> posture_;
  std::unique_ptr<VelocityStrategy> strategy_;
  std::unique_ptr<TaskSolver> solver_;
  ActivationParams params_;
  AvoidanceOptions avoidance_;
  SolverOptions options_;
  SchemeCase case_;
  int n_ = 0;
  bool planar_ = false;
};

// ‖q̇(λ') − q̇(λ)‖ ≤ C_λ ‖λ' − λ‖₁ at random λ (0, 1 and fractional values) and random steps
// of 10⁻⁶ of every λ_i, leaving 0 and reaching 1 included.
TEST_P(Continuity, CommandIsLipschitzInTheActivations) {
  std::mt19937 rng(2013);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const double delta = 1e-6;
  double worst_ratio = 0.0, worst_gain = 0.0;
  for (int c = 0; c < kCases; ++c) {
    const Problem pb = random_problem(rng);
    const TaskStack st = build(pb);
    const std::vector<int> obs = obstacle_tasks(st);
    ASSERT_EQ(obs.size(), pb.pairs.size());
    std::vector<double> a(obs.size()), b(obs.size());
    double step = 0.0;
    for (size_t k = 0; k < obs.size(); ++k) {
      const unsigned kind = rng() % 4;
      a[k] = kind == 0 ? 0.0 : kind == 1 ? 1.0 : unit(rng);
      const double s = (rng() % 3 == 0) ? 0.0 : (rng() % 2 == 0 ? delta : -delta);
      b[k] = std::clamp(a[k] + s, 0.0, 1.0);
      step += std::abs(b[k] - a[k]);
    }
    if (step == 0.0) {
      b[0] = a[0] > 0.5 ? a[0] - delta : a[0] + delta;
      step = delta;
    }
    const Eigen::VectorXd qa = command(st, obs, a, pb.qd_n);
    const Eigen::VectorXd qb = command(st, obs, b, pb.qd_n);
    const double change = (qb - qa).norm();
    const double c_lambda = 2.0 * largest_binary_command(st, obs, a, b, pb.qd_n);
    EXPECT_LE(change, c_lambda * step * (1.0 + 1e-6) + 1e-12)
        << "case " << c << ": ‖Δq̇‖ = " << change << " for ‖Δλ‖₁ = " << step << ", C_λ = " << c_lambda;
    if (!exact_inverse(case_)) {
      EXPECT_LE(change / step, kMaxActivationGain) << "case " << c;
    }
    worst_ratio = std::max(worst_ratio, change / (c_lambda * step));
    worst_gain = std::max(worst_gain, change / step);
  }
  std::printf("[ %s ] max ‖Δq̇‖/‖Δλ‖₁ = %.3g rad/s, max ‖Δq̇‖/(C_λ‖Δλ‖₁) = %.3g\n", case_.name.c_str(),
              worst_gain, worst_ratio);
}

// A pair whose λ leaves 0 moves the command by O(ε): ‖q̇(ε) − q̇(0)‖/ε stays bounded as ε → 0.
TEST_P(Continuity, ActivationLeavingZeroMovesTheCommandByOrderEpsilon) {
  std::mt19937 rng(2009);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double worst_gain = 0.0;
  for (int c = 0; c < kCases; ++c) {
    const Problem pb = random_problem(rng);
    const TaskStack st = build(pb);
    const std::vector<int> obs = obstacle_tasks(st);
    std::vector<double> a(obs.size());
    for (size_t k = 0; k < obs.size(); ++k) {
      const unsigned kind = rng() % 3;
      a[k] = kind == 0 ? 1.0 : kind == 1 ? 0.0 : unit(rng);
    }
    const size_t entering = rng() % obs.size();
    a[entering] = 0.0;
    const Eigen::VectorXd q0 = command(st, obs, a, pb.qd_n);
    std::vector<double> e = a;
    e[entering] = 1.0;
    const double c_lambda = 2.0 * largest_binary_command(st, obs, a, e, pb.qd_n);
    for (double eps : {1e-3, 1e-5, 1e-7}) {
      e[entering] = eps;
      const double change = (command(st, obs, e, pb.qd_n) - q0).norm();
      EXPECT_LE(change, c_lambda * eps * (1.0 + 1e-6) + 1e-12)
          << "case " << c << ", ε = " << eps << ": ‖q̇(ε) − q̇(0)‖ = " << change << ", C_λ = " << c_lambda;
      if (!exact_inverse(case_)) {
        EXPECT_LE(change / eps, kMaxActivationGain) << "case " << c << ", ε = " << eps;
      }
      worst_gain = std::max(worst_gain, change / eps);
    }
  }
  std::printf("[ %s ] max ‖q̇(ε) − q̇(0)‖/ε = %.3g rad/s\n", case_.name.c_str(), worst_gain);
}

// ‖q̇(d') − q̇(d)‖ for a step of one distance: λ(d) and v(d) both move.
TEST_P(Continuity, CommandIsLipschitzInTheDistances) {
  std::mt19937 rng(61);
  const double delta = 1e-7;
  double worst_gain = 0.0;
  for (int c = 0; c < kCases; ++c) {
    Problem pb = random_problem(rng);
    const size_t k = rng() % pb.pairs.size();
    // Distances where λ or v move: the transition zone, below d_m, and the two ends.
    const double picks[] = {std::uniform_real_distribution<double>(0.005, 0.16)(rng), 0.07,
                            0.15 - 0.5 * delta, 0.0225};
    pb.pairs[k].distance = picks[rng() % 4];
    std::vector<double> lam(pb.pairs.size()), lam2(pb.pairs.size());
    const TaskStack st = build(pb);
    const std::vector<int> obs = obstacle_tasks(st);
    // The stack sorts the pairs by distance: map each obstacle task to its pair.
    std::vector<int> pair_of(obs.size());
    for (size_t i = 0; i < obs.size(); ++i) pair_of[i] = obstacles_->point(st.info(obs[i]).source).source;
    for (size_t i = 0; i < obs.size(); ++i) lam[i] = activation(pb.pairs[pair_of[i]].distance, params_);
    Problem pb2 = pb;
    pb2.pairs[k].distance += delta;
    const TaskStack st2 = build(pb2);
    const std::vector<int> obs2 = obstacle_tasks(st2);
    std::vector<int> pair_of2(obs2.size());
    for (size_t i = 0; i < obs2.size(); ++i) pair_of2[i] = obstacles_->point(st2.info(obs2[i]).source).source;
    if (pair_of2 != pair_of) continue;  // the step reordered two equal distances: rare, skip
    for (size_t i = 0; i < obs2.size(); ++i) lam2[i] = activation(pb2.pairs[pair_of2[i]].distance, params_);
    const Eigen::VectorXd qa = command(st, obs, lam, pb.qd_n);
    const Eigen::VectorXd qb = command(st2, obs2, lam2, pb.qd_n);
    const double change = (qb - qa).norm();
    double dlam = 0.0;
    for (size_t i = 0; i < lam.size(); ++i) dlam += std::abs(lam2[i] - lam[i]);
    // C_λ over both sets' commands at the new speeds, and the speeds' own effect per set.
    const double c_lambda = 2.0 * std::max(largest_binary_command(st2, obs2, lam, lam2, pb.qd_n),
                                           largest_binary_command(st, obs, lam, lam2, pb.qd_n));
    double speed_part = 0.0;
    std::vector<double> thresholds = {1.0};
    for (double x : lam) thresholds.push_back(x);
    for (double u : thresholds) {
      if (!(u > 0.0)) continue;
      std::vector<double> s(lam.size());
      for (size_t i = 0; i < s.size(); ++i) s[i] = lam[i] >= u && lam[i] > 0.0 ? 1.0 : 0.0;
      speed_part =
          std::max(speed_part, (command(st2, obs2, s, pb.qd_n) - command(st, obs, s, pb.qd_n)).norm());
    }
    EXPECT_LE(change, c_lambda * dlam + speed_part + 1e-12)
        << "case " << c << ": d = " << pb.pairs[k].distance << ", ‖Δq̇‖ = " << change;
    if (!exact_inverse(case_)) {
      EXPECT_LE(change / delta, kMaxDistanceGain) << "case " << c << ": d = " << pb.pairs[k].distance;
    }
    worst_gain = std::max(worst_gain, change / delta);
  }
  std::printf("[ %s ] max ‖Δq̇‖/Δd = %.3g rad/s/m\n", case_.name.c_str(), worst_gain);
}

// The part of q̇_task that the stack's first level contributed (TaskSolver::first_level_part,
// what the controller fits first with the avoidance above tracking) is that level solved alone:
// the same stack with every task below it left out, at random (fractional) activations. The
// extended schemes, one level of stacked rows, report none.
TEST_P(Continuity, FirstLevelPartIsTheFirstLevelSolvedAlone) {
  std::mt19937 rng(1987);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const bool levels = case_.scheme == Scheme::Augmented || case_.scheme == Scheme::Successive ||
                      case_.scheme == Scheme::Blended;
  Eigen::VectorXd part(n_), t(n_), u(n_), alone(n_);
  int fractional_first = 0;
  for (int c = 0; c < kCases; ++c) {
    const Problem pb = random_problem(rng);
    TaskStack st = build(pb);
    const std::vector<int> obs = obstacle_tasks(st);
    for (int k : obs) {
      const unsigned kind = rng() % 3;
      st.info(k).activation = kind == 0 ? 1.0 : kind == 1 ? 0.0 : unit(rng);
    }
    solver_->solve(case_.scheme, st, pb.qd_n, t, u, options_);
    if (!levels) {
      EXPECT_FALSE(solver_->first_level_part(part));
      continue;
    }
    ASSERT_TRUE(solver_->first_level_part(part));
    const int first_level = st.info(0).level;
    bool fractional = false;
    TaskStack only = st;
    for (int i = 0; i < only.size(); ++i) {
      if (only.info(i).level != first_level) {
        only.info(i).activation = 0.0;
      } else {
        fractional |= only.info(i).activation > 0.0 && only.info(i).activation < 1.0;
      }
    }
    fractional_first += fractional;
    solver_->solve(case_.scheme, only, pb.qd_n, alone, u, options_);
    EXPECT_LE((part - alone).norm(), 1e-9 * (1.0 + alone.norm())) << "case " << c;
  }
  if (levels && case_.priority == AvoidancePriority::Higher) {
    EXPECT_GT(fractional_first, kCases / 4);  // obstacle rows on top, fractional λ exercised
  }
}

std::vector<std::string> robots() {
  return {test::source_path("models/urdf/panda.urdf"), test::source_path("models/urdf/planar4r.urdf")};
}

std::string case_name(const ::testing::TestParamInfo<std::tuple<std::string, SchemeCase>>& info) {
  std::string robot = std::get<0>(info.param);
  robot = robot.substr(robot.find_last_of('/') + 1);
  robot = robot.substr(0, robot.find('.'));
  return robot + "_" + std::get<1>(info.param).name;
}

INSTANTIATE_TEST_SUITE_P(EverySchemeOnPandaAndPlanar4R, Continuity,
                         ::testing::Combine(::testing::ValuesIn(robots()),
                                            ::testing::ValuesIn(scheme_cases())),
                         case_name);

}  // namespace
}  // namespace nullspace::reactive
