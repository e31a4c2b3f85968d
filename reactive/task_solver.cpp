#include "nullspace/reactive/task_solver.hpp"

#include <algorithm>
#include <cmath>

namespace nullspace::reactive {

const char* to_string(Scheme scheme) {
  switch (scheme) {
    case Scheme::Successive:
      return "successive";
    case Scheme::Augmented:
      return "augmented";
    case Scheme::Extended:
      return "extended";
    case Scheme::DlsExtended:
      return "dls_extended";
    case Scheme::ExtendedPriorityDls:
      return "extended_priority_dls";
    case Scheme::Blended:
      return "blended";
  }
  return "?";
}

TaskSolver::TaskSolver(int dof, int max_rows)
    : inv_(max_rows, dof),
      M_(Eigen::MatrixXd::Zero(max_rows, dof)),
      Z_(Eigen::MatrixXd::Zero(dof, dof)),
      Zn_(Eigen::MatrixXd::Zero(dof, dof)),
      a_(Eigen::VectorXd::Zero(max_rows)),
      e_(Eigen::VectorXd::Zero(max_rows)),
      y_(Eigen::VectorXd::Zero(dof)),
      w_(Eigen::VectorXd::Zero(dof)),
      w2_(Eigen::VectorXd::Zero(dof)),
      n_(dof) {}

void TaskSolver::level_activations(const TaskStack& stack, int first, int last) {
  for (int i = first; i < last; ++i) {
    const TaskInfo& t = stack.info(i);
    a_.segment(t.row, t.rows).setConstant(t.activation);
  }
}

SolveReport TaskSolver::solve(Scheme scheme, const TaskStack& stack,
                              const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                              Eigen::Ref<Eigen::VectorXd> qd_task, Eigen::Ref<Eigen::VectorXd> qd_null,
                              const SolverOptions& options) {
  level_activations(stack, 0, stack.size());
  switch (scheme) {
    case Scheme::Successive:
      return successive(stack, qd_n, qd_task, qd_null, options, false);
    case Scheme::Blended:
      return successive(stack, qd_n, qd_task, qd_null, options, true);
    case Scheme::Augmented:
      return augmented(stack, qd_n, qd_task, qd_null, options);
    case Scheme::Extended: {
      InverseOptions mp = options.damping;
      mp.kind = InverseKind::MoorePenrose;
      return extended(stack, qd_n, qd_task, qd_null, mp, false);
    }
    case Scheme::DlsExtended:
      return extended(stack, qd_n, qd_task, qd_null, options.damping, false);
    case Scheme::ExtendedPriorityDls:
      return extended(stack, qd_n, qd_task, qd_null, options.damping, true);
  }
  return {};
}

namespace {
// The levels of a stack: [first, last) task ranges with one level value.
template <typename F>
int for_each_level(const TaskStack& stack, bool reverse, F&& f) {
  int count = 0;
  if (!reverse) {
    for (int i = 0; i < stack.size();) {
      int j = i + 1;
      while (j < stack.size() && stack.info(j).level == stack.info(i).level) ++j;
      f(i, j);
      ++count;
      i = j;
    }
  } else {
    for (int j = stack.size(); j > 0;) {
      int i = j - 1;
      while (i > 0 && stack.info(i - 1).level == stack.info(j - 1).level) --i;
      f(i, j);
      ++count;
      j = i;
    }
  }
  return count;
}
}  // namespace

SolveReport TaskSolver::successive(const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                                   Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<Eigen::VectorXd> u,
                                   const SolverOptions& o, bool blended) {
  SolveReport report;
  report.min_singular_value = INFINITY;
  t.setZero();
  u = qd_n;
  const int n = n_;
  // Inside out: the lowest level first, each wrapped by the projector of the level above.
  report.levels = for_each_level(stack, true, [&](int first, int last) {
    const int row = stack.info(first).row;
    const int m = stack.info(last - 1).row + stack.info(last - 1).rows - row;
    double amax = 0.0;
    double alpha = blended ? 0.0 : 1.0;
    for (int i = first; i < last; ++i) {
      amax = std::max(amax, stack.info(i).activation);
      if (blended) alpha = std::max(alpha, stack.info(i).alpha);
    }
    if (m == 0 || amax <= 0.0) return;
    alpha *= amax;
    auto a = a_.segment(row, m);
    auto M = M_.topLeftCorner(m, n);
    M = a.asDiagonal() * stack.jacobian_all().middleRows(row, m);
    inv_.compute(M, o.inverse);
    report.min_singular_value = std::min(report.min_singular_value, inv_.sigma_min());
    report.max_damping = std::max(report.max_damping, inv_.damping());
    // (I − αP) v = (1 − α) v + α N v, then add the level's own term (D J)^# D (a ∘ ẋ).
    auto Nv = w_.head(n);
    inv_.project_null(t, Nv);
    t = (1.0 - alpha) * t + alpha * Nv;
    inv_.project_null(u, Nv);
    u = (1.0 - alpha) * u + alpha * Nv;
    auto e = e_.head(m);
    e = a.cwiseProduct(a).cwiseProduct(stack.velocity_all().segment(row, m));
    inv_.solve(e, Nv);
    t += Nv;
  });
  report.levels_served = report.levels;
  report.null_space_dim = -1;  // not a single subspace for this scheme
  r_ = 0;
  return report;
}

SolveReport TaskSolver::augmented(const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                                  Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<Eigen::VectorXd> u,
                                  const SolverOptions& o) {
  SolveReport report;
  report.min_singular_value = INFINITY;
  const int n = n_;
  t.setZero();
  u = qd_n;
  r_ = n;
  bool identity = true;  // Z = I until the first level
  report.levels = for_each_level(stack, false, [&](int first, int last) {
    const int row = stack.info(first).row;
    const int m = stack.info(last - 1).row + stack.info(last - 1).rows - row;
    if (m == 0 || r_ == 0) return;
    auto a = a_.segment(row, m);
    if (a.maxCoeff() <= 0.0) return;
    const auto JL = stack.jacobian_all().middleRows(row, m);
    auto M = M_.topLeftCorner(m, r_);
    if (identity) {
      M = a.asDiagonal() * JL;
    } else {
      M.noalias() = JL * Z_.topLeftCorner(n, r_);
      M = a.asDiagonal() * M;
    }
    inv_.compute(M, o.inverse);
    ++report.levels_served;
    report.min_singular_value = std::min(report.min_singular_value, inv_.sigma_min());
    report.max_damping = std::max(report.max_damping, inv_.damping());
    auto e = e_.head(m);
    auto y = y_.head(r_);
    // Task part: t += Z (D J Z)^# D (a ∘ (ẋ − J t)).
    e = stack.velocity_all().segment(row, m);
    e.noalias() -= JL * t;
    e = a.cwiseProduct(a).cwiseProduct(e);
    inv_.solve(e, y);
    if (identity) {
      t += y;
    } else {
      t.noalias() += Z_.topLeftCorner(n, r_) * y;
    }
    // Null part: u += Z (D J Z)⁺ D (a ∘ (−J u)), with the EXACT inverse: at full activation this
    // is the projection u ← N_A u, and a damped inverse must never build a projector.
    e.noalias() = JL * u;
    e = -a.cwiseProduct(a).cwiseProduct(e);
    inv_.solve_exact(e, y);
    if (identity) {
      u += y;
    } else {
      u.noalias() += Z_.topLeftCorner(n, r_) * y;
    }
    // Z ← Z · null(D J Z).
    const auto B = inv_.null_basis();
    const int r_new = static_cast<int>(B.cols());
    if (identity) {
      Z_.topLeftCorner(n, r_new) = B;
    } else {
      Zn_.topLeftCorner(n, r_new).noalias() = Z_.topLeftCorner(n, r_) * B;
      Z_.topLeftCorner(n, r_new) = Zn_.topLeftCorner(n, r_new);
    }
    identity = false;
    r_ = r_new;
  });
  if (identity) Z_.topLeftCorner(n, n).setIdentity();
  report.null_space_dim = r_;
  // What is left of q̇_n lies in the null space of every level by construction.
  return report;
}

SolveReport TaskSolver::extended(const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                                 Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<Eigen::VectorXd> u,
                                 const InverseOptions& inv, bool priority) {
  SolveReport report;
  const int n = n_;
  const int m = stack.rows();
  report.levels = for_each_level(stack, false, [](int, int) {});
  report.levels_served = report.levels;
  // Row scale s = a / √p (a: activation, p: priority weight of the extended-priority DLS).
  auto s = e_.head(m);
  for (int i = 0; i < stack.size(); ++i) {
    const TaskInfo& ti = stack.info(i);
    const double p = priority ? std::max(ti.priority_weight, 1e-12) : 1.0;
    s.segment(ti.row, ti.rows).setConstant(ti.activation / std::sqrt(p));
  }
  auto M = M_.topLeftCorner(m, n);
  M = s.asDiagonal() * stack.jacobian_all();
  inv_.compute(M, inv);
  report.min_singular_value = m > 0 ? inv_.sigma_min() : 0.0;
  report.max_damping = inv_.damping();
  auto b = a_.head(m);  // activations are no longer needed
  b = s.cwiseProduct(stack.velocity_all());
  if (m > 0) {
    inv_.solve(b, t);
    inv_.project_null(qd_n, u);
    report.null_space_dim = n - inv_.rank();
  } else {
    t.setZero();
    u = qd_n;
    report.null_space_dim = n;
  }
  r_ = 0;
  return report;
}

}  // namespace nullspace::reactive
