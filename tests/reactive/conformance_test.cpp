// The conformance suite of reactive/: ONE parameterized fixture run over every generalized
// inverse, every resolution scheme and every velocity-strategy avoidance variant, on random
// states of every shipped robot (Tesseract's collision test suite, Crocoddyl's test_actions).
//
// Every method is seen the same way: a list of tasks (J_i, ẋ_i, level, activation) and a
// null-space velocity q̇_n go in; q̇ = q̇_task + q̇_null comes out. The properties:
//  1. a null-space velocity changes no velocity of the tasks the method protects;
//  2. the null-space map q̇_n ↦ q̇_null annihilates them (J N = 0) and, where the method uses
//     one orthogonal projector, is symmetric and idempotent;
//  3. the method's defining optimality: Moore–Penrose identities and minimum norm, the DLS
//     normal equations, strict priority (a lower-priority task never disturbs a feasible
//     higher-priority one), least squares of the extended Jacobian, the priority order of the
//     extended-priority DLS, the obstacle velocity of the exact and redefined strategies;
//  4. through a singularity: damped methods stay bounded, exact ones blow up as 1/σ_min.
// And the two kinematic controllers agree (MultiTaskConformance, below): the multi-task
// controller with the tracking task alone commands what KinematicController commands, and an
// extra task below the tracking task leaves the tracking task's velocity as it was.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <tuple>

#include "nullspace/models/dynamics.hpp"
#include "nullspace/models/kinematics.hpp"
#include "nullspace/reactive/generalized_inverse.hpp"
#include "nullspace/reactive/kinematic_controller.hpp"
#include "nullspace/reactive/multi_task_controller.hpp"
#include "nullspace/reactive/objective.hpp"
#include "nullspace/reactive/task_solver.hpp"
#include "nullspace/reactive/tasks.hpp"
#include "nullspace/reactive/velocity_strategy.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

// ---------------------------------------------------------------------------------------------
// The methods.

enum class Family { Inverse, Scheme, Avoidance };

struct Method {
  std::string name;
  Family family = Family::Inverse;
  InverseOptions inverse;  // Inverse: the inverse; Scheme/Avoidance: the task-term inverse
  bool weighted = false;   // Inverse: weighted by the mass matrix H(q)
  Scheme scheme = Scheme::Augmented;
  InverseOptions damping{InverseKind::DampedAdaptive};  // extended DLS schemes
  AvoidanceOptions avoidance;
  bool conflicting = false;  // Scheme: tasks that cannot all be met

  bool damped() const {
    if (family == Family::Scheme && (scheme == Scheme::DlsExtended || scheme == Scheme::ExtendedPriorityDls))
      return true;
    if (family == Family::Scheme && scheme == Scheme::Extended) return false;
    return inverse.kind != InverseKind::MoorePenrose;
  }
  SolverOptions solver_options() const {
    SolverOptions o;
    o.inverse = inverse;
    o.damping = damping;
    return o;
  }
};

InverseOptions dls_constant() {
  InverseOptions o;
  o.kind = InverseKind::DampedConstant;
  o.damping = 0.03;
  return o;
}
InverseOptions dls_adaptive() {
  InverseOptions o;
  o.kind = InverseKind::DampedAdaptive;
  o.epsilon = 0.05;
  o.max_damping = 0.04;
  return o;
}

std::vector<Method> all_methods() {
  std::vector<Method> ms;
  auto inverse = [&](std::string name, InverseOptions o, bool weighted) {
    Method m;
    m.name = std::move(name);
    m.family = Family::Inverse;
    m.inverse = o;
    m.weighted = weighted;
    ms.push_back(m);
  };
  inverse("moore_penrose", {}, false);
  inverse("weighted_moore_penrose", {}, true);
  inverse("dls_constant", dls_constant(), false);
  inverse("dls_adaptive", dls_adaptive(), false);
  inverse("weighted_dls_adaptive", dls_adaptive(), true);
  auto scheme = [&](std::string name, Scheme s, InverseOptions task_inverse, bool conflicting) {
    Method m;
    m.name = std::move(name);
    m.family = Family::Scheme;
    m.scheme = s;
    m.inverse = task_inverse;
    m.damping = s == Scheme::ExtendedPriorityDls ? dls_constant() : dls_adaptive();
    m.conflicting = conflicting;
    ms.push_back(m);
  };
  for (bool conflicting : {false, true}) {
    const std::string suffix = conflicting ? "_conflicting" : "";
    scheme("successive" + suffix, Scheme::Successive, {}, conflicting);
    scheme("blended" + suffix, Scheme::Blended, {}, conflicting);
    scheme("augmented" + suffix, Scheme::Augmented, {}, conflicting);
    scheme("augmented_dls" + suffix, Scheme::Augmented, dls_adaptive(), conflicting);
    scheme("extended" + suffix, Scheme::Extended, {}, conflicting);
    scheme("dls_extended" + suffix, Scheme::DlsExtended, {}, conflicting);
    scheme("extended_priority_dls" + suffix, Scheme::ExtendedPriorityDls, {}, conflicting);
    // As apps/ runs it: adaptive damping with the controller's defaults (ε = λ_max = 0.04).
    scheme("extended_priority_dls_adaptive" + suffix, Scheme::ExtendedPriorityDls, {}, conflicting);
    ms.back().damping = InverseOptions{InverseKind::DampedAdaptive};
  }
  auto avoid = [&](std::string name, AvoidanceMethod am, AvoidancePriority pr) {
    Method m;
    m.name = std::move(name);
    m.family = Family::Avoidance;
    m.avoidance.method = am;
    m.avoidance.priority = pr;
    m.scheme = default_scheme(am, pr);
    ms.push_back(m);
  };
  avoid("exact", AvoidanceMethod::Exact, AvoidancePriority::Lower);
  avoid("redefined", AvoidanceMethod::Redefined, AvoidancePriority::Lower);
  avoid("approximate", AvoidanceMethod::Approximate, AvoidancePriority::Lower);
  avoid("exact_higher", AvoidanceMethod::Exact, AvoidancePriority::Higher);
  avoid("redefined_higher", AvoidanceMethod::Redefined, AvoidancePriority::Higher);
  avoid("approximate_higher", AvoidanceMethod::Approximate, AvoidancePriority::Higher);
  avoid("exact_blended", AvoidanceMethod::Exact, AvoidancePriority::Blended);
  avoid("redefined_blended", AvoidanceMethod::Redefined, AvoidancePriority::Blended);
  return ms;
}

const Method& method_named(const std::string& name) {
  static const std::vector<Method> methods = all_methods();
  for (const auto& m : methods) {
    if (m.name == name) return m;
  }
  throw std::runtime_error("unknown method " + name);
}

// The exact pseudo-inverse by Eigen's complete orthogonal decomposition (independent of ours).
Eigen::MatrixXd pinv(const Eigen::MatrixXd& A) {
  Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(A);
  cod.setThreshold(1e-10);
  return cod.pseudoInverse();
}

// ---------------------------------------------------------------------------------------------
// Problems: tasks in priority order.

struct Task {
  Eigen::MatrixXd J;
  Eigen::VectorXd xd;
  int level = 0;
  double activation = 1.0;
  double p = 1.0;
  double alpha = 1.0;
  TaskKind kind = TaskKind::Custom;
};

struct Problem {
  std::vector<Task> tasks;
  Eigen::MatrixXd W;  // weight of the weighted inverses (identity otherwise)
  int levels() const { return tasks.empty() ? 0 : tasks.back().level + 1; }
  Eigen::MatrixXd rows(int level) const {  // stacked Jacobian of one level
    Eigen::MatrixXd out(0, tasks.front().J.cols());
    for (const Task& t : tasks) {
      if (t.level != level) continue;
      Eigen::MatrixXd next(out.rows() + t.J.rows(), out.cols());
      next << out, t.J;
      out = next;
    }
    return out;
  }
  Eigen::VectorXd velocity(int level) const {
    Eigen::VectorXd out(0);
    for (const Task& t : tasks) {
      if (t.level != level) continue;
      Eigen::VectorXd next(out.size() + t.xd.size());
      next << out, t.xd;
      out = next;
    }
    return out;
  }
};

class Conformance : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(RobotModel::from_urdf_file(std::get<0>(GetParam())));
    data_ = std::make_unique<RobotData>(*model_);
    method_ = method_named(std::get<1>(GetParam()));
    n_ = model_->dof();
    tip_ = test::tip_frame_of(*model_);
    planar_ = model_->name() == "planar4r";
    const int tip_body = model_->frames()[tip_].body;
    mid_body_ = std::max(1, model_->bodies()[std::max(1, model_->bodies()[tip_body].parent)].parent);
  }

  // A problem at q for the method's family.
  // singular_top: the scheme's top task is the full tip task (singular at q = 0 on every robot).
  Problem make_problem(const Eigen::VectorXd& q, std::mt19937& rng, bool singular_top = false) {
    Problem pb;
    pb.W = Eigen::MatrixXd::Identity(n_, n_);
    forward_kinematics(*model_, *data_, q);
    if (method_.family == Family::Inverse) {
      Task t;
      t.J = test::task_jacobian(*model_, *data_, q, test::task_rows_of(*model_));
      t.xd = test::random_vector(static_cast<int>(t.J.rows()), rng);
      pb.tasks.push_back(t);
      if (method_.weighted) pb.W = mass_matrix(*model_, *data_, q);
    } else if (method_.family == Family::Scheme) {
      pb.tasks = scheme_tasks(q, rng, singular_top);
    } else {
      pb.tasks = avoidance_tasks(q, rng, pairs_);
    }
    return pb;
  }

  // Three levels: the tip position, a point of a middle link along some directions, the COM.
  std::vector<Task> scheme_tasks(const Eigen::VectorXd& q, std::mt19937& rng, bool singular_top) {
    forward_kinematics(*model_, *data_, q);
    Matrix6Xd J6(6, n_);
    std::vector<Task> tasks;
    Task t1;
    frame_jacobian(*model_, *data_, tip_, J6);
    if (singular_top) {
      t1.J = test::task_jacobian(*model_, *data_, q, test::task_rows_of(*model_));
    } else if (planar_) {
      t1.J.resize(2, n_);
      t1.J << J6.row(0), J6.row(2);
    } else {
      t1.J = J6.topRows<3>();
    }
    const bool c = method_.conflicting && !singular_top;
    Task t2;
    point_jacobian(*model_, *data_, mid_body_, data_->X_WB[mid_body_] * Eigen::Vector3d(0.05, 0.02, 0.03),
                   J6);
    const int m2 = singular_top ? 1 : planar_ ? (c ? 2 : 1) : (c ? 3 : 2);
    Eigen::MatrixXd dirs(m2, 3);
    for (int i = 0; i < m2; ++i) {
      Eigen::Vector3d d = test::random_vector(3, rng);
      if (planar_) d.y() = 0.0;
      dirs.row(i) = d.normalized().transpose();
    }
    t2.J = dirs * J6.topRows<3>();
    Task t3;
    Matrix3Xd Jc(3, n_);
    center_of_mass(*model_, *data_);
    com_jacobian(*model_, *data_, Jc);
    if (c) {
      if (planar_) {
        t3.J.resize(2, n_);
        t3.J << Jc.row(0), Jc.row(2);
      } else {
        t3.J = Jc;
      }
    } else {
      t3.J = Jc.row(0);
    }
    t1.level = 0;
    t2.level = 1;
    t3.level = 2;
    t1.p = 1.0;
    t2.p = 30.0;
    t3.p = 900.0;
    t2.alpha = 0.5;  // the blended scheme's softened priority of level 1 over level 2
    for (Task* t : {&t1, &t2, &t3}) {
      t->xd = test::random_vector(static_cast<int>(t->J.rows()), rng);
      tasks.push_back(*t);
    }
    return tasks;
  }

  // The tracking task of the tip and proximity pairs on links of its chain, all closer than the
  // unity-gain distance (λ = 1), built by VelocityStrategy.
  std::vector<Task> avoidance_tasks(const Eigen::VectorXd& q, std::mt19937& rng, int pairs = 1) {
    forward_kinematics(*model_, *data_, q);
    PoseTaskOptions po;
    po.frame = tip_;
    if (planar_) po.axes = {true, false, true, false, false, false};
    PoseTask pose(*model_, po);
    PoseReference ref;
    ref.X_WD = frame_pose(*model_, *data_, tip_);
    ref.X_WD.p += 0.05 * test::random_vector(3, rng);
    ref.V_WD = 0.2 * Vector6d(test::random_vector(6, rng));
    if (planar_) ref.V_WD[1] = ref.X_WD.p.y() = 0.0;
    pose.update(*model_, *data_, ref);
    std::vector<ProximityPair> prs;
    for (int i = 0; i < pairs; ++i) {
      ProximityPair pr;
      pr.body = i % 2 == 0 ? mid_body_ : model_->bodies()[model_->frames()[tip_].body].parent;
      pr.body = std::max(1, pr.body);
      pr.p_robot = data_->X_WB[pr.body] * Eigen::Vector3d(0.03, 0.02, 0.04);
      Eigen::Vector3d nrm = test::random_vector(3, rng);
      if (planar_) nrm.y() = 0.0;
      pr.normal = nrm.normalized();
      pr.distance = 0.03 + 0.01 * i;
      pr.p_obstacle = pr.p_robot - pr.distance * pr.normal;
      prs.push_back(pr);
    }
    ObstacleTasks obstacles(*model_, 16);
    obstacles.update(*model_, *data_, prs, method_.avoidance.activation);
    VelocityStrategy vs(n_, 6, 16);
    vs.build(pose, obstacles, method_.avoidance);
    std::vector<Task> tasks;
    const TaskStack& st = vs.stack();
    for (int i = 0; i < st.size(); ++i) {
      Task t;
      t.J = st.jacobian(i);
      t.xd = st.velocity(i);
      t.level = st.info(i).level;
      t.activation = st.info(i).activation;
      t.p = st.info(i).priority_weight;
      t.alpha = st.info(i).alpha;
      t.kind = st.info(i).kind;
      tasks.push_back(t);
    }
    // The strategy's own solve must equal the generic one on the same rows (checked once here).
    Eigen::VectorXd qn = test::random_vector(n_, rng), t1(n_), u1(n_), t2(n_), u2(n_);
    vs.solve(qn, t1, u1, method_.solver_options());
    Problem pb;
    pb.tasks = tasks;
    pb.W = Eigen::MatrixXd::Identity(n_, n_);
    solve(pb, pb.levels(), qn, t2, u2);
    EXPECT_LT((t1 - t2).norm() + (u1 - u2).norm(), 1e-12);
    return tasks;
  }

  // Solves the top `levels` levels of the problem.
  void solve(const Problem& pb, int levels, const Eigen::VectorXd& qd_n, Eigen::VectorXd& t,
             Eigen::VectorXd& u) {
    t.resize(n_);
    u.resize(n_);
    if (method_.family == Family::Inverse) {
      GeneralizedInverse inv(static_cast<int>(pb.tasks[0].J.rows()), n_);
      if (method_.weighted) {
        ASSERT_TRUE(inv.set_weight(pb.W));
      }
      inv.compute(pb.tasks[0].J, method_.inverse);
      inv.solve(pb.tasks[0].xd, t);
      inv.project_null(qd_n, u);
      return;
    }
    int rows = 0;
    for (const Task& tk : pb.tasks) rows += static_cast<int>(tk.J.rows());
    TaskStack stack(n_, static_cast<int>(pb.tasks.size()), rows);
    for (const Task& tk : pb.tasks) {
      if (tk.level >= levels) break;
      const int i =
          stack.add(tk.kind, static_cast<int>(tk.J.rows()), tk.level, tk.activation, tk.p, tk.alpha);
      ASSERT_GE(i, 0);
      stack.jacobian(i) = tk.J;
      stack.velocity(i) = tk.xd;
    }
    TaskSolver solver(n_, rows);
    solver.solve(method_.scheme, stack, qd_n, t, u, method_.solver_options());
  }

  // The null-space map q̇_n ↦ q̇_null as a matrix.
  Eigen::MatrixXd null_map(const Problem& pb) {
    Eigen::MatrixXd N(n_, n_);
    Eigen::VectorXd t, u;
    for (int j = 0; j < n_; ++j) {
      solve(pb, pb.levels(), Eigen::VectorXd::Unit(n_, j), t, u);
      N.col(j) = u;
    }
    return N;
  }

  // The levels whose velocity a null-space velocity must not change.
  int protected_levels(const Problem& pb) const {
    switch (method_.family) {
      case Family::Inverse:
        return 1;
      case Family::Scheme:
        if (method_.scheme == Scheme::Successive || method_.scheme == Scheme::Blended) return 1;
        return pb.levels();
      case Family::Avoidance:
        if (method_.scheme == Scheme::Successive || method_.scheme == Scheme::Blended) return 1;
        return pb.levels();
    }
    return 0;
  }

  bool exact_inverse_kind() const { return method_.inverse.kind == InverseKind::MoorePenrose; }

  bool single_projector() const {
    if (method_.family == Family::Inverse) return !method_.weighted;
    return method_.scheme != Scheme::Successive && method_.scheme != Scheme::Blended;
  }

  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<RobotData> data_;
  Method method_;
  int n_ = 0, tip_ = -1, mid_body_ = 1;
  int pairs_ = 3;  // avoidance problems: several critical points at once
  bool planar_ = false;
};

// 1. A null-space velocity changes no velocity of a protected task.
TEST_P(Conformance, NullSpaceVelocityChangesNoTaskVelocity) {
  std::mt19937 rng(41);
  Eigen::VectorXd t0, u0, t1, u1;
  for (int trial = 0; trial < 10; ++trial) {
    const Problem pb = make_problem(test::random_configuration(*model_, rng), rng);
    solve(pb, pb.levels(), Eigen::VectorXd::Zero(n_), t0, u0);
    solve(pb, pb.levels(), test::random_vector(n_, rng, 3.0), t1, u1);
    EXPECT_LT((t1 - t0).norm(), 1e-12) << "the task part must not depend on q̇_n";
    EXPECT_LT(u0.norm(), 1e-12);
    for (int L = 0; L < protected_levels(pb); ++L) {
      const Eigen::MatrixXd J = pb.rows(L);
      EXPECT_LT((J * (t1 + u1) - J * (t0 + u0)).cwiseAbs().maxCoeff(), 1e-9) << "level " << L;
    }
  }
}

// 2. J N = 0 for the protected tasks; a single orthogonal projector is symmetric and idempotent.
TEST_P(Conformance, NullSpaceMapAnnihilatesTheTasks) {
  std::mt19937 rng(42);
  for (int trial = 0; trial < 5; ++trial) {
    const Problem pb = make_problem(test::random_configuration(*model_, rng), rng);
    const Eigen::MatrixXd N = null_map(pb);
    for (int L = 0; L < protected_levels(pb); ++L) {
      EXPECT_LT(test::max_abs(pb.rows(L) * N), 1e-9) << "level " << L;
    }
    if (method_.family == Family::Inverse && method_.weighted) {
      // The weighted projector is W-symmetric: (W N)ᵀ = W N.
      EXPECT_LT(test::max_abs((pb.W * N).transpose() - pb.W * N), 1e-8);
    }
    if (single_projector()) {
      EXPECT_LT(test::max_abs(N * N - N), 1e-9);
      EXPECT_LT(test::max_abs(N - N.transpose()), 1e-9);
    } else if (method_.family == Family::Inverse) {
      EXPECT_LT(test::max_abs(N * N - N), 1e-8);  // weighted: idempotent, not symmetric
    }
    // The map itself, from an independent pseudo-inverse, so that a zero or rank-deficient N
    // cannot pass: the orthogonal projector on null(J_A) of every protected row (rank n − rank
    // J_A), the weighted one I − W⁻¹Jᵀ(JW⁻¹Jᵀ)⁺J, or the successive/blended product Π(I − α J⁺J).
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n_, n_);
    Eigen::MatrixXd expected = I;
    if (method_.family == Family::Inverse) {
      const Eigen::MatrixXd& J = pb.tasks[0].J;
      const Eigen::MatrixXd WiJt = pb.W.llt().solve(J.transpose());
      expected = I - WiJt * pinv(J * WiJt) * J;
    } else if (single_projector()) {
      Eigen::MatrixXd JA(0, n_);
      for (const Task& tk : pb.tasks) {
        JA.conservativeResize(JA.rows() + tk.J.rows(), n_);
        JA.bottomRows(tk.J.rows()) = tk.J;
      }
      expected = I - pinv(JA) * JA;
      // Ranks with absolute thresholds (N may be all round-off).
      const Eigen::VectorXd sJ = Eigen::JacobiSVD<Eigen::MatrixXd>(JA).singularValues();
      const Eigen::VectorXd sN = Eigen::JacobiSVD<Eigen::MatrixXd>(N).singularValues();
      const int rank_J = static_cast<int>((sJ.array() > 1e-9).count());
      const int rank_N = static_cast<int>((sN.array() > 1e-6).count());
      EXPECT_EQ(rank_N, n_ - rank_J) << "rank(N) = n − rank(J_A)";
    } else {
      for (int L = 0; L < pb.levels(); ++L) {
        const Eigen::MatrixXd J = pb.rows(L);
        double alpha = method_.scheme == Scheme::Blended ? 0.0 : 1.0;
        for (const Task& tk : pb.tasks) {
          if (tk.level == L && method_.scheme == Scheme::Blended) alpha = std::max(alpha, tk.alpha);
        }
        expected = expected * (I - alpha * pinv(J) * J);
      }
    }
    EXPECT_LT(test::max_abs(N - expected), 1e-8) << "the null-space map is not the method's projector";
    if (method_.family != Family::Inverse) {
      // N J_A⁺ = 0 for the protected rows: nothing of a task's own direction is left.
      for (int L = 0; L < protected_levels(pb); ++L) {
        EXPECT_LT(test::max_abs(N * pinv(pb.rows(L)) * pb.rows(L) * N), 1e-8) << "level " << L;
      }
    }
  }
}

// 3. The method's defining property.
TEST_P(Conformance, DefiningOptimality) {
  std::mt19937 rng(43);
  Eigen::VectorXd t, u, tk, uk;
  for (int trial = 0; trial < 10; ++trial) {
    pairs_ = trial % 2 == 0 ? 1 : 3;  // one critical point (feasible) or several
    const Problem pb = make_problem(test::random_configuration(*model_, rng), rng);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n_);
    solve(pb, pb.levels(), zero, t, u);
    ASSERT_TRUE(t.allFinite());
    const int L = pb.levels();
    Eigen::MatrixXd JE(0, n_);
    Eigen::VectorXd xE(0), pE(0);
    for (const Task& tk_ : pb.tasks) {
      JE.conservativeResize(JE.rows() + tk_.J.rows(), n_);
      JE.bottomRows(tk_.J.rows()) = tk_.J;
      xE.conservativeResize(xE.size() + tk_.xd.size());
      xE.tail(tk_.xd.size()) = tk_.xd;
      pE.conservativeResize(pE.size() + tk_.xd.size());
      pE.tail(tk_.xd.size()).setConstant(tk_.p);
    }
    switch (method_.family) {
      case Family::Inverse: {
        const Eigen::MatrixXd& J = pb.tasks[0].J;
        const Eigen::VectorXd& xd = pb.tasks[0].xd;
        GeneralizedInverse inv(static_cast<int>(J.rows()), n_);
        if (method_.weighted) {
          ASSERT_TRUE(inv.set_weight(pb.W));
        }
        inv.compute(J, method_.inverse);
        // Moore–Penrose identities of the exact inverse (W-symmetric form with a weight).
        Eigen::MatrixXd Jp(n_, J.rows());
        inv.exact_inverse(Jp);
        EXPECT_LT(test::max_abs(J * Jp * J - J), 1e-10);
        EXPECT_LT(test::max_abs(Jp * J * Jp - Jp), 1e-8 * std::max(1.0, test::max_abs(Jp)));
        EXPECT_LT(test::max_abs(J * Jp - (J * Jp).transpose()), 1e-10);
        EXPECT_LT(test::max_abs(pb.W * Jp * J - (pb.W * Jp * J).transpose()),
                  1e-8 * std::max(1.0, test::max_abs(pb.W)));
        if (!method_.weighted) {
          Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(J);
          cod.setThreshold(1e-12);
          EXPECT_LT(test::max_abs(Jp - cod.pseudoInverse()), 1e-8 * std::max(1.0, test::max_abs(Jp)));
        }
        // Selected inverse: J^# = W⁻¹Jᵀ(JW⁻¹Jᵀ + λ²I)⁻¹, i.e. (JW⁻¹Jᵀ + λ²I) y = ẋ with q̇ = W⁻¹Jᵀ y.
        const double l2 = inv.damping() * inv.damping();
        const Eigen::MatrixXd WJt = pb.W.llt().solve(J.transpose());
        const Eigen::MatrixXd G = J * WJt + l2 * Eigen::MatrixXd::Identity(J.rows(), J.rows());
        EXPECT_LT(test::rel_error(t, WJt * G.ldlt().solve(xd)), 1e-8);
        if (method_.inverse.kind == InverseKind::MoorePenrose) {
          EXPECT_EQ(inv.damping(), 0.0);
          EXPECT_LT(test::max_abs(J * t - xd), 1e-9);  // feasible: met exactly
        } else if (method_.inverse.kind == InverseKind::DampedConstant) {
          EXPECT_EQ(inv.damping(), method_.inverse.damping);
        } else if (inv.sigma_min() >= method_.inverse.epsilon) {
          EXPECT_EQ(inv.damping(), 0.0);  // adaptive: no damping away from singularities
        } else {
          EXPECT_GT(inv.damping(), 0.0);
        }
        break;
      }
      case Family::Scheme:
      case Family::Avoidance: {
        const bool strict = method_.scheme == Scheme::Augmented;
        if (strict || method_.scheme == Scheme::Successive) {
          // A lower-priority level never disturbs a higher one: solving only the top k levels
          // gives the same velocity of those levels (augmented: every k; successive: the top).
          for (int k = 1; k < L; ++k) {
            solve(pb, k, zero, tk, uk);
            for (int l = 0; l < (strict ? k : 1); ++l) {
              EXPECT_LT(test::max_abs(pb.rows(l) * (t - tk)), 1e-8)
                  << "levels " << k << " disturb level " << l;
            }
          }
        }
        if (method_.scheme == Scheme::Successive || method_.scheme == Scheme::Blended) {
          // The recursion at EVERY level, against an independent evaluation: with s_L the
          // solution of levels L, L+1, … alone, s_L = J_L^#ẋ_L + (I − α_L J_L⁺J_L) s_{L+1}
          // (α_L = 1 successive; the level's α blended, so that the lower solution is added
          // in part along J_L⁺J_L: J_L s_L = J_L J_L^#ẋ_L + (1 − α_L) J_L s_{L+1}).
          Eigen::VectorXd s_next = Eigen::VectorXd::Zero(n_);
          for (int l = L - 1; l >= 0; --l) {
            const Eigen::MatrixXd J = pb.rows(l);
            double alpha = method_.scheme == Scheme::Blended ? 0.0 : 1.0;
            for (const Task& tk_ : pb.tasks) {
              if (tk_.level == l && method_.scheme == Scheme::Blended) alpha = std::max(alpha, tk_.alpha);
            }
            Eigen::VectorXd term(n_);
            if (exact_inverse_kind()) {
              term = pinv(J) * pb.velocity(l);
            } else {
              GeneralizedInverse gi(static_cast<int>(J.rows()), n_);
              gi.compute(J, method_.inverse);
              gi.solve(pb.velocity(l), term);
            }
            const Eigen::VectorXd s_l =
                term + (Eigen::MatrixXd::Identity(n_, n_) - alpha * pinv(J) * J) * s_next;
            // The solver on levels l… alone.
            Problem sub;
            sub.W = pb.W;
            for (const Task& tk_ : pb.tasks) {
              if (tk_.level < l) continue;
              Task c = tk_;
              c.level -= l;
              sub.tasks.push_back(c);
            }
            solve(sub, sub.levels(), zero, tk, uk);
            EXPECT_LT(test::max_abs(tk - s_l), 1e-8 * std::max(1.0, s_l.norm())) << "level " << l;
            if (alpha < 1.0 && exact_inverse_kind()) {
              // The α-blend: level l keeps (1 − α) of the lower solution's velocity along its rows.
              EXPECT_LT(test::max_abs(J * tk - J * term - (1.0 - alpha) * J * s_next),
                        1e-8 * std::max(1.0, s_l.norm()))
                  << "level " << l;
            }
            s_next = s_l;
          }
        }
        const bool exact_inverse = method_.inverse.kind == InverseKind::MoorePenrose;
        Eigen::JacobiSVD<Eigen::MatrixXd> svdE(JE);
        svdE.setThreshold(1e-6);
        const bool compatible = svdE.rank() == JE.rows();
        Eigen::JacobiSVD<Eigen::MatrixXd> svd0(pb.rows(0));
        svd0.setThreshold(1e-6);
        const bool top_feasible = svd0.rank() == pb.rows(0).rows();
        if (method_.scheme != Scheme::Blended && method_.scheme != Scheme::DlsExtended &&
            method_.scheme != Scheme::ExtendedPriorityDls && exact_inverse && top_feasible &&
            (method_.scheme != Scheme::Extended || compatible)) {
          // A feasible top level is met exactly (by the extended Jacobian only if all are).
          EXPECT_LT(test::max_abs(pb.rows(0) * t - pb.velocity(0)), 1e-8);
        }
        if (method_.scheme == Scheme::Augmented && exact_inverse && compatible) {
          // All tasks compatible: the augmented scheme meets every one (incl. the exact and
          // redefined obstacle velocities of a single critical point).
          EXPECT_LT(test::max_abs(JE * t - xE), 1e-7);
        }
        if (method_.scheme == Scheme::Extended) {
          EXPECT_LT(test::max_abs(JE.transpose() * (JE * t - xE)), 1e-8);  // least squares
        }
        if (method_.scheme == Scheme::DlsExtended || method_.scheme == Scheme::ExtendedPriorityDls) {
          // Normal equations of min ‖J_E q̇ − ẋ_E‖²_{P⁻¹} + λ²‖q̇‖² with the λ the solver used.
          TaskStack st(n_, static_cast<int>(pb.tasks.size()), static_cast<int>(JE.rows()));
          for (const Task& tk_ : pb.tasks) {
            const int i = st.add(tk_.kind, static_cast<int>(tk_.J.rows()), tk_.level, 1.0, tk_.p);
            st.jacobian(i) = tk_.J;
            st.velocity(i) = tk_.xd;
          }
          TaskSolver solver(n_, static_cast<int>(JE.rows()));
          tk.resize(n_);
          uk.resize(n_);
          const SolveReport rep = solver.solve(method_.scheme, st, zero, tk, uk, method_.solver_options());
          const Eigen::VectorXd Pinv = method_.scheme == Scheme::ExtendedPriorityDls
                                           ? Eigen::VectorXd(pE.cwiseInverse())
                                           : Eigen::VectorXd::Ones(JE.rows());
          const double l2 = rep.max_damping * rep.max_damping;
          EXPECT_LT(test::max_abs(JE.transpose() * Pinv.asDiagonal() * (JE * t - xE) + l2 * t), 1e-8);
        }
        if (method_.scheme == Scheme::ExtendedPriorityDls && method_.conflicting) {
          // Priority order: a level's error grows when its p grows relative to the others, at
          // the damping the solver used (with the adaptive rule, the weights themselves change
          // λ: P^{-1/2}J_E is worse conditioned than J_E). The flat problem in closed form,
          // (J_EᵀJ_E + λ²I) q̇ = J_Eᵀẋ_E.
          const double e_top = (pb.rows(0) * t - pb.velocity(0)).norm();
          TaskStack st(n_, static_cast<int>(pb.tasks.size()), static_cast<int>(JE.rows()));
          for (const Task& tk_ : pb.tasks) {
            const int i = st.add(tk_.kind, static_cast<int>(tk_.J.rows()), tk_.level, 1.0, tk_.p);
            st.jacobian(i) = tk_.J;
            st.velocity(i) = tk_.xd;
          }
          TaskSolver solver(n_, static_cast<int>(JE.rows()));
          const SolveReport rep = solver.solve(method_.scheme, st, zero, tk, uk, method_.solver_options());
          const double l2 = rep.max_damping * rep.max_damping;
          const Eigen::VectorXd flat = (JE.transpose() * JE + l2 * Eigen::MatrixXd::Identity(n_, n_))
                                           .ldlt()
                                           .solve(JE.transpose() * xE);
          EXPECT_LE(e_top, (pb.rows(0) * flat - pb.velocity(0)).norm() + 1e-12);
        }
        break;
      }
    }
  }
}

// 4. Through the singular configuration q = 0 of every shipped robot (links aligned), with the
// worst task velocity: the left singular vector of the smallest singular value of the matrix
// the method inverts first (the tracking or top task; J_E for the stacked schemes).
TEST_P(Conformance, BehaviourThroughASingularity) {
  std::mt19937 rng(44);
  const Eigen::VectorXd dir = test::random_vector(n_, rng).normalized();
  const bool stacked = method_.family == Family::Scheme &&
                       (method_.scheme == Scheme::Extended || method_.scheme == Scheme::DlsExtended ||
                        method_.scheme == Scheme::ExtendedPriorityDls);
  double peak = 0.0;
  double smallest = INFINITY;
  bool fat = true;
  Eigen::VectorXd t, u;
  for (int k = -6; k <= 6; ++k) {
    const double s = k == 0 ? 0.0 : std::copysign(std::pow(10.0, -std::abs(k)), k);
    std::mt19937 task_rng(45);  // the same problem along the path
    Problem pb = make_problem(s * dir, task_rng, true);
    // Target rows: every task (stacked), the tracking task, or the top level.
    std::vector<bool> target(pb.tasks.size(), false);
    bool has_pose = false;
    for (const Task& tk : pb.tasks) has_pose = has_pose || tk.kind == TaskKind::Pose;
    Eigen::MatrixXd A(0, n_);
    for (size_t i = 0; i < pb.tasks.size(); ++i) {
      const Task& tk = pb.tasks[i];
      target[i] = stacked || (has_pose ? tk.kind == TaskKind::Pose : tk.level == 0);
      if (!target[i]) continue;
      A.conservativeResize(A.rows() + tk.J.rows(), n_);
      A.bottomRows(tk.J.rows()) = tk.J;
    }
    fat = fat && A.rows() <= n_;
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(A, Eigen::ComputeThinU);
    // The smallest singular value that is not structurally zero (a task with more rows than the
    // joints that move it, e.g. on the dual arm, is rank-deficient at every q).
    Eigen::Index kk = std::min(A.rows(), A.cols());
    while (kk > 1 && svd.singularValues()[kk - 1] < 1e-12) --kk;
    const Eigen::VectorXd worst = svd.matrixU().col(kk - 1);
    smallest = std::min(smallest, svd.singularValues()[kk - 1]);
    Eigen::Index row = 0;
    for (size_t i = 0; i < pb.tasks.size(); ++i) {
      Task& tk = pb.tasks[i];
      if (target[i]) {
        tk.xd = worst.segment(row, tk.xd.size());
        row += tk.xd.size();
      } else {
        tk.xd.setZero();
      }
    }
    solve(pb, pb.levels(), Eigen::VectorXd::Zero(n_), t, u);
    ASSERT_TRUE(t.allFinite()) << "s = " << s;
    const double norm_w = (pb.W.llt().matrixL().transpose() * t).norm();  // ‖q̇‖_W, ‖ẋ‖ = 1
    peak = std::max(peak, norm_w);
    if (!method_.damped()) continue;
    if (method_.family == Family::Inverse || (stacked && method_.scheme == Scheme::DlsExtended)) {
      // The analytic bounds of the damped inverse (docs/theory.md).
      const InverseOptions& o = method_.family == Family::Inverse ? method_.inverse : method_.damping;
      const double bound = o.kind == InverseKind::DampedConstant
                               ? 1.0 / (2.0 * o.damping)
                               : std::max(1.0 / o.epsilon, 1.0 / (std::sqrt(2.0) * o.max_damping));
      EXPECT_LE(norm_w, bound * (1 + 1e-9)) << "s = " << s;
    } else if (stacked) {
      // Extended-priority DLS: the DLS bound of P^{-1/2} J_E on P^{-1/2} ẋ_E (p ≥ 1 here).
      EXPECT_LE(norm_w, 1.0 / (2.0 * method_.damping.damping) * (1 + 1e-9)) << "s = " << s;
    } else {
      EXPECT_LT(norm_w, 1e3) << "s = " << s;
    }
  }
  ASSERT_LT(smallest, 1e-5) << "the path must pass close to a singularity";
  // An exact method inverting the target first blows up. (With avoidance on top, tracking is
  // inverted inside the obstacles' null space, where the singular direction may be cut off.)
  const bool inverted_first =
      !(method_.family == Family::Avoidance && method_.avoidance.priority != AvoidancePriority::Lower);
  if (!method_.damped() && (!stacked || fat) && inverted_first) {
    EXPECT_GT(peak, 0.1 / std::sqrt(smallest)) << "an exact inverse blows up near the singularity";
  }
}

std::vector<std::string> method_names() {
  std::vector<std::string> names;
  for (const auto& m : all_methods()) names.push_back(m.name);
  return names;
}

std::string case_name(const ::testing::TestParamInfo<std::tuple<std::string, std::string>>& info) {
  std::string robot = std::get<0>(info.param);
  robot = robot.substr(robot.find_last_of('/') + 1);
  robot = robot.substr(0, robot.find('.'));
  return robot + "_" + std::get<1>(info.param);
}

INSTANTIATE_TEST_SUITE_P(AllMethods, Conformance,
                         ::testing::Combine(::testing::ValuesIn(test::shipped_robots()),
                                            ::testing::ValuesIn(method_names())),
                         case_name);

// ---------------------------------------------------------------------------------------------
// MultiTaskController against KinematicController: the same options (KinematicController
// without its yield, which the multi-task controller does not do), the same inputs tick by tick.

struct ControllerVariant {
  std::string name;
  AvoidanceMethod method = AvoidanceMethod::Exact;
  AvoidancePriority priority = AvoidancePriority::Lower;
  std::optional<Scheme> scheme;
  // KinematicController weights every group below the first with low_priority_weight, the
  // multi-task controller level L with low_priority_weight^L: the same for two levels, so the
  // extended-priority DLS is compared without the posture task (a third level).
  bool posture_task = true;
};

std::vector<ControllerVariant> controller_variants() {
  using M = AvoidanceMethod;
  using P = AvoidancePriority;
  return {{"none", M::None, P::Lower, std::nullopt},
          {"exact", M::Exact, P::Lower, std::nullopt},
          {"redefined", M::Redefined, P::Lower, std::nullopt},
          {"approximate", M::Approximate, P::Lower, std::nullopt},
          {"exact_higher", M::Exact, P::Higher, std::nullopt},
          {"redefined_higher", M::Redefined, P::Higher, std::nullopt},
          {"exact_successive", M::Exact, P::Lower, Scheme::Successive},
          {"exact_extended_priority_dls", M::Exact, P::Lower, Scheme::ExtendedPriorityDls, false}};
}

class MultiTaskConformance : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {
 protected:
  void SetUp() override {
    model_ = std::make_unique<RobotModel>(test::load_robot(std::get<0>(GetParam())));
    data_ = std::make_unique<RobotData>(*model_);
    for (const ControllerVariant& v : controller_variants()) {
      if (v.name == std::get<1>(GetParam())) variant_ = v;
    }
    ASSERT_FALSE(variant_.name.empty());
    n_ = model_->dof();
    tip_ = test::tip_frame_of(*model_);
  }

  KinematicControllerOptions options() const {
    KinematicControllerOptions o;
    o.pose.frame = tip_;
    if (model_->name() == "planar4r") o.pose.axes = {true, false, true, false, true, false};
    o.avoidance.method = variant_.method;
    o.avoidance.priority = variant_.priority;
    o.scheme = variant_.scheme;
    o.objective.joint_limits = 1.0;
    o.objective.manipulability = 0.5;
    o.objective.posture = 1.0;
    o.objective.gain = 20.0;
    o.objective.max_speed = 3.0;  // the cap is the options' (this strong objective exceeds it)
    o.posture_task = variant_.posture_task;
    o.max_pairs = 8;
    o.safety_distance = 0.002;
    o.max_acceleration = Eigen::VectorXd::Constant(n_, 40.0);  // the ramp carries over ticks
    o.yield = false;
    return o;
  }

  // Ticks of random states, references near the tip and proximity pairs (some beyond max_pairs).
  struct Tick {
    RobotState state;
    PoseReference reference;
    std::vector<ProximityPair> pairs;
  };
  std::vector<Tick> ticks(int count, std::mt19937& rng, int pairs) {
    std::vector<Tick> out(count);
    for (Tick& k : out) {
      k.state.q = test::random_configuration(*model_, rng, 0.7);
      k.state.qd = test::random_vector(n_, rng, 0.1);
      forward_kinematics(*model_, *data_, k.state.q);
      k.reference.X_WD = frame_pose(*model_, *data_, tip_);
      k.reference.X_WD.p += 0.02 * test::random_vector(3, rng);
      k.reference.V_WD = Vector6d(test::random_vector(6, rng, 0.05));
      for (int i = 0; i < pairs; ++i) {
        ProximityPair pr;
        pr.body = 1 + i % (model_->num_bodies() - 1);
        pr.p_robot = data_->X_WB[pr.body] * Eigen::Vector3d(0.01, 0.02 * i, 0.0);
        pr.normal = Eigen::Vector3d(test::random_vector(3, rng)).normalized();
        pr.distance = 0.04 + 0.012 * i;  // inside d_m, in the influence zone, beyond
        k.pairs.push_back(pr);
      }
    }
    return out;
  }

  std::unique_ptr<RobotModel> model_;
  std::unique_ptr<RobotData> data_;
  ControllerVariant variant_;
  int n_ = 0, tip_ = -1;
};

// With the tracking task alone (and the obstacles, the objective, with and without the posture
// task), the multi-task controller is KinematicController: every command, tick after tick.
TEST_P(MultiTaskConformance, TrackingAloneCommandsWhatKinematicControllerCommands) {
  std::mt19937 rng(91);
  const std::vector<Tick> in = ticks(15, rng, 10);
  for (bool posture_task : {false, true}) {
    if (posture_task && !variant_.posture_task) continue;
    SCOPED_TRACE(posture_task ? "with the posture task" : "without the posture task");
    KinematicControllerOptions o = options();
    o.posture_task = posture_task;
    KinematicController kc(*model_, o);
    MultiTaskControllerOptions mo;
    static_cast<KinematicControllerOptions&>(mo) = o;
    MultiTaskController mtc(*model_, mo);
    ObjectiveGradient objective(*model_, mo.objective);
    Eigen::VectorXd gradient(n_);
    int moving = 0, capped = 0;
    for (std::size_t k = 0; k < in.size(); ++k) {
      const ControlOutput& a = kc.update(in[k].state, in[k].reference, in[k].pairs);
      const ControlOutput& b = mtc.update(in[k].state, in[k].reference, in[k].pairs);
      SCOPED_TRACE("tick " + std::to_string(k));
      ASSERT_EQ(a.status, b.status);
      ASSERT_EQ(kc.protective_stop_pair(), mtc.protective_stop_pair());
      if (a.status == ControlStatus::ProtectiveStop) {  // both latched on the same pair: go on
        kc.reset();
        mtc.reset();
      }
      EXPECT_LT(test::max_abs(a.qd - b.qd), 1e-12);
      EXPECT_LT(test::max_abs(a.qd_task - b.qd_task), 1e-12);
      EXPECT_LT(test::max_abs(a.qd_null - b.qd_null), 1e-12);
      EXPECT_EQ(a.active_pairs, b.active_pairs);
      EXPECT_EQ(a.dropped_pairs, b.dropped_pairs);
      EXPECT_NEAR(a.task_scale, b.task_scale, 1e-12);
      EXPECT_NEAR(a.null_scale, b.null_scale, 1e-12);
      EXPECT_NEAR(a.avoidance_velocity_error, b.avoidance_velocity_error, 1e-12);
      moving += test::max_abs(a.qd) > 1e-3;
      // The objective beyond its cap (max_speed = 3 rad/s, not a fixed 1 rad/s).
      forward_kinematics(*model_, *data_, in[k].state.q);
      objective.gradient(*data_, in[k].state.q, kc.pose_task().jacobian_world(), kc.pose_task().row_map(),
                         gradient);
      capped += test::max_abs(gradient) > mo.objective.max_speed;
    }
    EXPECT_GE(moving, 10);
    EXPECT_GE(capped, 10);
  }
}

// A posture task one level below the tracking task works in its null space: the tracking
// task's velocity J q̇ is the single-task controller's, while the command itself changes.
// (The augmented scheme, the multi-task default: the successive one with a damped inverse lets a
// lower level leak into a higher one, docs/theory.md.) No pairs: the avoidance method is moot.
class MultiTaskNullSpace : public MultiTaskConformance {};

TEST_P(MultiTaskNullSpace, AnExtraTaskBelowTrackingLeavesTheTrackingVelocity) {
  std::mt19937 rng(92);
  const std::vector<Tick> in = ticks(10, rng, 0);  // no pairs: the tracking task and the posture
  KinematicControllerOptions base = options();
  base.max_acceleration.resize(0);  // no ramp: the command is the solved one
  base.velocity_scale = 1e3;        // and it is not scaled into the limits (J q̇ = s J q̇_task)
  base.max_deceleration = 1e3;      // nor into the braking bounds of the position limits
  base.posture_task = false;
  KinematicController single(*model_, base);
  MultiTaskControllerOptions mo;
  static_cast<KinematicControllerOptions&>(mo) = base;
  TaskSpec posture;
  posture.kind = TaskSpec::Kind::Posture;
  posture.priority = mo.tracking_priority + 1;
  posture.gain = 0.5;
  posture.q_target = test::random_configuration(*model_, rng, 0.7);
  mo.tasks.push_back(posture);
  MultiTaskController multi(*model_, mo);
  int changed = 0;
  for (std::size_t k = 0; k < in.size(); ++k) {
    SCOPED_TRACE("tick " + std::to_string(k));
    const ControlOutput& a = single.update(in[k].state, in[k].reference);
    const ControlOutput& b = multi.update(in[k].state, in[k].reference);
    ASSERT_EQ(a.status, ControlStatus::Ok);
    ASSERT_EQ(b.status, ControlStatus::Ok);
    const Eigen::MatrixXd& J = multi.pose_task().jacobian();
    const Eigen::VectorXd xa = J * a.qd, xb = J * b.qd;
    EXPECT_LT(test::max_abs(xa - xb), 1e-9 * (1.0 + test::max_abs(xa)))
        << xa.transpose() << " / " << xb.transpose();
    changed += test::max_abs(a.qd - b.qd) > 1e-6;
  }
  EXPECT_GE(changed, 8);
}

std::vector<std::string> controller_variant_names() {
  std::vector<std::string> names;
  for (const auto& v : controller_variants()) names.push_back(v.name);
  return names;
}

INSTANTIATE_TEST_SUITE_P(BothControllers, MultiTaskConformance,
                         ::testing::Combine(::testing::ValuesIn(test::shipped_robots()),
                                            ::testing::ValuesIn(controller_variant_names())),
                         case_name);
INSTANTIATE_TEST_SUITE_P(Augmented, MultiTaskNullSpace,
                         ::testing::Combine(::testing::ValuesIn(test::shipped_robots()),
                                            ::testing::Values(std::string("exact"))),
                         case_name);

}  // namespace
}  // namespace nullspace::reactive
