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
    : inv_(std::max(max_rows, dof), dof),
      G_(Eigen::MatrixXd::Zero(max_rows, dof)),
      M_(Eigen::MatrixXd::Zero(std::max(max_rows, dof), dof)),
      Z_(Eigen::MatrixXd::Zero(dof, dof)),
      Zn_(Eigen::MatrixXd::Zero(dof, dof)),
      P_(Eigen::MatrixXd::Zero(dof, dof)),
      g_(Eigen::VectorXd::Zero(max_rows)),
      e_(Eigen::VectorXd::Zero(max_rows)),
      y_(Eigen::VectorXd::Zero(dof)),
      qn_(Eigen::VectorXd::Zero(dof)),
      t_(Eigen::VectorXd::Zero(dof)),
      u_(Eigen::VectorXd::Zero(dof)),
      first_part_(Eigen::VectorXd::Zero(dof)),
      Z0_(Eigen::MatrixXd::Zero(dof, dof)),
      P0_(Eigen::MatrixXd::Zero(dof, dof)),
      t0_(Eigen::VectorXd::Zero(dof)),
      u0_(Eigen::VectorXd::Zero(dof)),
      thresholds_(Eigen::VectorXd::Zero(std::max(1, max_rows))),
      BfT_(Eigen::MatrixXd::Zero(dof, std::max(1, max_rows))),
      EfT_(Eigen::MatrixXd::Zero(2, std::max(1, max_rows))),
      R_(Eigen::MatrixXd::Zero(dof, dof)),
      C_(Eigen::MatrixXd::Zero(dof, 2)),
      E_(Eigen::MatrixXd::Zero(std::max(max_rows, dof), 2)),
      brow_(Eigen::VectorXd::Zero(dof)),
      erow_(Eigen::VectorXd::Zero(2)),
      yt_(Eigen::VectorXd::Zero(dof)),
      yu_(Eigen::VectorXd::Zero(dof)),
      Yt_(Eigen::VectorXd::Zero(dof)),
      Yu_(Eigen::VectorXd::Zero(dof)),
      order_(Eigen::VectorXi::Zero(std::max(1, max_rows))),
      n_(dof) {}

namespace {

// The levels of tasks [from, to): [first, last) ranges with one level value, in stack order.
template <typename F>
int for_each_level(const TaskStack& stack, int from, int to, F&& f) {
  int count = 0;
  for (int i = from; i < to;) {
    int j = i + 1;
    while (j < to && stack.info(j).level == stack.info(i).level) ++j;
    f(i, j);
    ++count;
    i = j;
  }
  return count;
}

bool included(const TaskInfo& t, double threshold) {
  return t.rows > 0 && t.activation > 0.0 && t.activation >= threshold;
}

}  // namespace

int TaskSolver::gather(const TaskStack& stack, int first, int last, double threshold, bool priority_scale) {
  const auto J = stack.jacobian_all();
  const auto x = stack.velocity_all();
  int m = 0;
  for (int i = first; i < last; ++i) {
    const TaskInfo& ti = stack.info(i);
    if (!included(ti, threshold)) continue;
    if (priority_scale) {
      const double s = 1.0 / std::sqrt(std::max(ti.priority_weight, 1e-12));
      G_.middleRows(m, ti.rows) = s * J.middleRows(ti.row, ti.rows);
      g_.segment(m, ti.rows) = s * x.segment(ti.row, ti.rows);
    } else {
      G_.middleRows(m, ti.rows) = J.middleRows(ti.row, ti.rows);
      g_.segment(m, ti.rows) = x.segment(ti.row, ti.rows);
    }
    m += ti.rows;
  }
  return m;
}

void TaskSolver::successive_level(const TaskStack& stack, int first, int last, double threshold, bool blended,
                                  const SolverOptions& o, SolveReport& report) {
  const int m = gather(stack, first, last, threshold, false);
  if (m == 0) return;
  double alpha = 1.0;
  if (blended) {
    alpha = 0.0;
    for (int i = first; i < last; ++i) {
      if (included(stack.info(i), threshold)) alpha = std::max(alpha, stack.info(i).alpha);
    }
  }
  inv_.compute(G_.topRows(m), o.inverse);
  report.min_singular_value = std::min(report.min_singular_value, inv_.sigma_min());
  report.max_damping = std::max(report.max_damping, inv_.damping());
  serve_level(g_.head(m), alpha);
}

void TaskSolver::serve_level(const Eigen::Ref<const Eigen::VectorXd>& rhs, double alpha) {
  // The level's own term J^#ẋ (from inv_), under the projectors of the levels above: t += P J^#ẋ.
  auto y = y_.head(n_);
  inv_.solve(rhs, y);
  if (identity_) {
    t_ += y;
  } else {
    t_.noalias() += P_ * y;
  }
  if (alpha <= 0.0) return;
  // P ← P (I − α J⁺J) = (1 − α) P + α (P Z) Zᵀ, Z the basis of null(J).
  const auto B = inv_.null_basis();
  const int nz = static_cast<int>(B.cols());
  auto PB = Zn_.leftCols(nz);
  if (identity_) {
    PB = B;
    P_.setIdentity();
  } else {
    PB.noalias() = P_ * B;
  }
  P_ *= 1.0 - alpha;
  P_.noalias() += alpha * PB * B.transpose();
  identity_ = false;
}

void TaskSolver::augmented_level(const TaskStack& stack, int first, int last, double threshold,
                                 const SolverOptions& o, SolveReport& report) {
  const int n = n_;
  if (r_ == 0) return;
  const int m = gather(stack, first, last, threshold, false);
  if (m == 0) return;
  const auto JL = G_.topRows(m);
  auto M = M_.topLeftCorner(m, r_);
  if (identity_) {
    M = JL;
  } else {
    M.noalias() = JL * Z_.topLeftCorner(n, r_);
  }
  inv_.compute(M, o.inverse);
  ++report.levels_served;
  report.min_singular_value = std::min(report.min_singular_value, inv_.sigma_min());
  report.max_damping = std::max(report.max_damping, inv_.damping());
  auto e = e_.head(m);
  auto y = y_.head(r_);
  // Task part: t += Z (J Z)^# (ẋ − J t).
  e = g_.head(m);
  e.noalias() -= JL * t_;
  inv_.solve(e, y);
  if (identity_) {
    t_ += y;
  } else {
    t_.noalias() += Z_.topLeftCorner(n, r_) * y;
  }
  // Null part: u += Z (J Z)⁺ (−J u), with the EXACT inverse: this is the projection u ← N_A u,
  // and a damped inverse must never build a projector.
  e.noalias() = JL * u_;
  e = -e;
  inv_.solve_exact(e, y);
  if (identity_) {
    u_ += y;
  } else {
    u_.noalias() += Z_.topLeftCorner(n, r_) * y;
  }
  // Z ← Z · null(J Z).
  const auto B = inv_.null_basis();
  const int r_new = static_cast<int>(B.cols());
  if (identity_) {
    Z_.topLeftCorner(n, r_new) = B;
  } else {
    Zn_.topLeftCorner(n, r_new).noalias() = Z_.topLeftCorner(n, r_) * B;
    Z_.topLeftCorner(n, r_new) = Zn_.topLeftCorner(n, r_new);
  }
  identity_ = false;
  r_ = r_new;
}

void TaskSolver::prepare_first_level(const TaskStack& stack, int first, int last, Kind kind,
                                     bool priority_scale) {
  const int n = n_;
  row0_ = stack.info(first).row;
  const int m = stack.info(last - 1).row + stack.info(last - 1).rows - row0_;
  cols_ = kind == Kind::Augmented ? r_ : n;
  rhs_ = kind == Kind::Augmented ? 2 : 1;
  const auto J = stack.jacobian_all().middleRows(row0_, m);
  const auto x = stack.velocity_all().segment(row0_, m);
  auto B = BfT_.topLeftCorner(cols_, m);
  if (kind == Kind::Augmented) {
    // Rows J Z, right-hand sides ẋ − J t (task) and −J u (null part) at the shared state.
    if (identity_) {
      B = J.transpose();
    } else {
      B.noalias() = Z_.topLeftCorner(n, cols_).transpose() * J.transpose();
    }
    auto e = e_.head(m);
    e = x;
    e.noalias() -= J * t_;
    EfT_.row(0).head(m) = e.transpose();
    e.noalias() = J * u_;
    EfT_.row(1).head(m) = -e.transpose();
  } else {
    B = J.transpose();
    EfT_.row(0).head(m) = x.transpose();
    if (priority_scale) {
      for (int i = first; i < last; ++i) {
        const TaskInfo& ti = stack.info(i);
        const double s = 1.0 / std::sqrt(std::max(ti.priority_weight, 1e-12));
        BfT_.block(0, ti.row - row0_, n, ti.rows) *= s;
        EfT_.block(0, ti.row - row0_, 1, ti.rows) *= s;
      }
    }
  }
  // Tasks with a > 0 by decreasing activation (stable insertion: no allocation).
  order_count_ = 0;
  for (int i = first; i < last; ++i) {
    const TaskInfo& ti = stack.info(i);
    if (!included(ti, 0.0)) continue;
    int k = order_count_++;
    while (k > 0 && stack.info(order_[k - 1]).activation < ti.activation) {
      order_[k] = order_[k - 1];
      --k;
    }
    order_[k] = i;
  }
  R_.topLeftCorner(cols_, cols_).setZero();
  C_.topLeftCorner(cols_, rhs_).setZero();
  added_ = 0;
  rows_in_ = 0;
  alpha_in_ = 0.0;
}

void TaskSolver::add_row(int cols, int rhs) {
  // Givens rotations of [R C; b e] that zero b: R stays upper triangular, and [R; 0], [C; ·]
  // stay Qᵀ times the stacked rows and right-hand sides.
  for (int i = 0; i < cols; ++i) {
    const double bi = brow_[i];
    if (bi == 0.0) continue;
    const double rii = R_(i, i);
    const double r = std::sqrt(rii * rii + bi * bi);
    const double c = rii / r;
    const double s = bi / r;
    R_(i, i) = r;
    for (int j = i + 1; j < cols; ++j) {
      const double a = R_(i, j);
      const double b = brow_[j];
      R_(i, j) = c * a + s * b;
      brow_[j] = c * b - s * a;
    }
    for (int j = 0; j < rhs; ++j) {
      const double a = C_(i, j);
      const double b = erow_[j];
      C_(i, j) = c * a + s * b;
      erow_[j] = c * b - s * a;
    }
  }
}

void TaskSolver::run_first_level(const TaskStack& stack, double threshold, Kind kind, bool blended,
                                 const InverseOptions& inverse, SolveReport& report) {
  const int n = n_;
  const int c = cols_;
  // The tasks that enter at this threshold.
  while (added_ < order_count_ && stack.info(order_[added_]).activation >= threshold) {
    const TaskInfo& ti = stack.info(order_[added_]);
    for (int k = 0; k < ti.rows; ++k) {
      brow_.head(c) = BfT_.col(ti.row - row0_ + k).head(c);
      erow_.head(rhs_) = EfT_.col(ti.row - row0_ + k).head(rhs_);
      add_row(c, rhs_);
    }
    rows_in_ += ti.rows;
    alpha_in_ = std::max(alpha_in_, ti.alpha);
    ++added_;
  }
  if (kind == Kind::Extended && rows_in_ == 0) {
    t_.setZero();
    u_ = qn_;
    report.null_space_dim = n;
    return;
  }
  if (rows_in_ == 0 || c == 0) return;
  if (kind == Kind::Augmented && c == 1) {
    // One free direction (a 6-D task on a 7-DOF arm): the rows in are a column b, R = ‖b‖ up to
    // sign, and every inverse is a scalar one (the same figures as GeneralizedInverse).
    const double r = R_(0, 0);
    const double sigma = std::abs(r);
    const double lambda = GeneralizedInverse::damping_for(sigma, inverse);
    first_rank_ = sigma > inverse.rank_tolerance ? 1 : 0;
    report.min_singular_value = std::min(report.min_singular_value, sigma);
    report.max_damping = std::max(report.max_damping, lambda);
    ++report.levels_served;
    const bool damped = inverse.kind != InverseKind::MoorePenrose && lambda > 0.0;
    yt_[0] = damped ? r * C_(0, 0) / (r * r + lambda * lambda) : (first_rank_ ? C_(0, 0) / r : 0.0);
    yu_[0] = first_rank_ ? C_(0, 1) / r : 0.0;
    if (!defer_) apply_first_level(c, yt_, yu_);
    return;
  }
  // Few rows: invert them as they are (R would add structural zero singular values); many:
  // invert R, which has the same singular values, null space and least-squares solutions.
  int m = 0;
  if (rows_in_ <= c) {
    for (int a = 0; a < added_; ++a) {
      const TaskInfo& ti = stack.info(order_[a]);
      for (int k = 0; k < ti.rows; ++k, ++m) {
        M_.row(m).head(c) = BfT_.col(ti.row - row0_ + k).head(c).transpose();
        E_.row(m).head(rhs_) = EfT_.col(ti.row - row0_ + k).head(rhs_).transpose();
      }
    }
    inv_.compute(M_.topLeftCorner(m, c), inverse);
  } else {
    m = c;
    E_.topLeftCorner(c, rhs_) = C_.topLeftCorner(c, rhs_);
    inv_.compute(R_.topLeftCorner(c, c), inverse);
  }
  report.min_singular_value = std::min(report.min_singular_value, inv_.sigma_min());
  report.max_damping = std::max(report.max_damping, inv_.damping());
  const auto e_task = E_.col(0).head(m);
  switch (kind) {
    case Kind::Extended:
      inv_.solve(e_task, t_);
      inv_.project_null(qn_, u_);
      report.null_space_dim = n - inv_.rank();
      return;
    case Kind::Successive:
      serve_level(e_task, blended ? alpha_in_ : 1.0);
      return;
    case Kind::Augmented: {
      ++report.levels_served;
      auto yt = yt_.head(c);
      auto yu = yu_.head(c);
      inv_.solve(e_task, yt);
      inv_.solve_exact(E_.col(1).head(m), yu);
      first_rank_ = inv_.rank();
      if (!defer_) apply_first_level(c, yt_, yu_);
      return;
    }
  }
}

void TaskSolver::apply_first_level(int c, const Eigen::VectorXd& yt, const Eigen::VectorXd& yu) {
  const int n = n_;
  if (identity_) {
    t_ += yt.head(c);
    u_ += yu.head(c);
  } else {
    t_.noalias() += Z_.topLeftCorner(n, c) * yt.head(c);
    u_.noalias() += Z_.topLeftCorner(n, c) * yu.head(c);
  }
  // Z ← Z · null(rows): from the decomposition of the last run (c == 1: nothing or all is left).
  if (c == 1) {
    if (first_rank_ > 0) r_ = 0;
    if (identity_) Z_.col(0).head(n).setConstant(1.0);  // n == 1
    identity_ = false;
    return;
  }
  const auto B = inv_.null_basis();
  const int r_new = static_cast<int>(B.cols());
  if (identity_) {
    Z_.topLeftCorner(n, r_new) = B;
  } else {
    Zn_.topLeftCorner(n, r_new).noalias() = Z_.topLeftCorner(n, c) * B;
    Z_.topLeftCorner(n, r_new) = Zn_.topLeftCorner(n, r_new);
  }
  identity_ = false;
  r_ = r_new;
}

SolveReport TaskSolver::solve(Scheme scheme, const TaskStack& stack,
                              const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                              Eigen::Ref<Eigen::VectorXd> qd_task, Eigen::Ref<Eigen::VectorXd> qd_null,
                              const SolverOptions& options) {
  const int n = n_;
  qn_ = qd_n;  // qd_null may alias qd_n
  // The distinct fractional activations, descending (insertion, no allocation).
  int f = 0;
  int first_fractional = -1;
  for (int i = 0; i < stack.size(); ++i) {
    const TaskInfo& ti = stack.info(i);
    const double a = ti.activation;
    if (ti.rows == 0 || !(a > 0.0 && a < 1.0)) continue;
    if (first_fractional < 0) first_fractional = i;
    int k = 0;
    while (k < f && thresholds_[k] > a) ++k;
    if (k < f && thresholds_[k] == a) continue;
    for (int j = f; j > k; --j) thresholds_[j] = thresholds_[j - 1];
    thresholds_[k] = a;
    ++f;
  }
  SolveReport report;
  report.min_singular_value = INFINITY;
  report.levels = for_each_level(stack, 0, stack.size(), [](int, int) {});
  report.runs = f + 1;

  const Kind kind = !solves_by_level(scheme)      ? Kind::Extended
                    : scheme == Scheme::Augmented ? Kind::Augmented
                                                  : Kind::Successive;
  const bool blended = scheme == Scheme::Blended;
  const bool priority = scheme == Scheme::ExtendedPriorityDls;
  InverseOptions extended_inverse = options.damping;
  if (scheme == Scheme::Extended) extended_inverse.kind = InverseKind::MoorePenrose;
  const InverseOptions& first_inverse = kind == Kind::Extended ? extended_inverse : options.inverse;
  auto level = [&](int first, int last, double threshold) {
    if (kind == Kind::Augmented) {
      augmented_level(stack, first, last, threshold, options, report);
    } else {
      successive_level(stack, first, last, threshold, blended, options, report);
    }
  };

  t_.setZero();
  u_ = qn_;
  r_ = n;
  identity_ = true;
  first_part_valid_ = kind != Kind::Extended;
  first_part_.setZero();
  // The first level's part: t after the stack's first level (t starts at 0).
  auto level_kept = [&](int a, int b, double threshold) {
    level(a, b, threshold);
    if (a == 0) first_part_ = t_;
  };
  bool first_fractional_level = false;  // the fractional level is the stack's first
  if (f == 0) {
    // Every activation is 0 or 1: the scheme itself, once.
    if (kind == Kind::Extended) {
      const int m = gather(stack, 0, stack.size(), 1.0, priority);
      if (m > 0) {
        inv_.compute(G_.topRows(m), extended_inverse);
        report.min_singular_value = inv_.sigma_min();
        report.max_damping = inv_.damping();
        inv_.solve(g_.head(m), t_);
        inv_.project_null(qn_, u_);
        report.null_space_dim = n - inv_.rank();
      } else {
        report.null_space_dim = n;
      }
    } else {
      for_each_level(stack, 0, stack.size(), [&](int first, int last) { level_kept(first, last, 1.0); });
    }
    if (kind == Kind::Successive) {
      if (identity_) {
        u_ = qn_;
      } else {
        u_.noalias() = P_ * qn_;
      }
    }
    qd_task = t_;
    qd_null = u_;
  } else {
    // The first level with a fractional task, [first, last) (the whole stack when extended); the
    // levels above it are the same in every run and are solved once.
    int first = 0, last = stack.size();
    if (kind != Kind::Extended) {
      first = first_fractional;
      while (first > 0 && stack.info(first - 1).level == stack.info(first_fractional).level) --first;
      last = first_fractional + 1;
      while (last < stack.size() && stack.info(last).level == stack.info(first_fractional).level) ++last;
      for_each_level(stack, 0, first, [&](int a, int b) { level_kept(a, b, 1.0); });
    }
    // The fractional level is the stack's first: its part is the runs' blend of it.
    first_fractional_level = kind != Kind::Extended && first == 0;
    prepare_first_level(stack, first, last, kind, priority);
    defer_ = kind == Kind::Augmented && last == stack.size();
    if (defer_) {
      Yt_.head(cols_).setZero();
      Yu_.head(cols_).setZero();
    }
    t0_ = t_;
    u0_ = u_;
    const bool shared_identity = identity_;
    const int shared_r = r_;
    const int served = report.levels_served;
    if (!identity_) {
      if (kind == Kind::Augmented) {
        Z0_.topLeftCorner(n, r_) = Z_.topLeftCorner(n, r_);
      } else {
        P0_ = P_;
      }
    }
    for (int j = 0; j <= f; ++j) {
      const double threshold = j == 0 ? 1.0 : thresholds_[j - 1];
      const double weight = threshold - (j < f ? thresholds_[j] : 0.0);
      if (j > 0) report.levels_served = served;
      if (j > 0 && !defer_) {
        t_ = t0_;
        u_ = u0_;
        identity_ = shared_identity;
        r_ = shared_r;
        if (!identity_) {
          if (kind == Kind::Augmented) {
            Z_.topLeftCorner(n, r_) = Z0_.topLeftCorner(n, r_);
          } else {
            P_ = P0_;
          }
        }
      }
      run_first_level(stack, threshold, kind, blended, first_inverse, report);
      if (first_fractional_level && !defer_) first_part_ += weight * t_;
      if (defer_) {
        // Only the first level's correction differs between the runs: average it.
        if (rows_in_ > 0 && cols_ > 0) {
          Yt_.head(cols_) += weight * yt_.head(cols_);
          Yu_.head(cols_) += weight * yu_.head(cols_);
        }
        continue;
      }
      if (kind != Kind::Extended) {
        for_each_level(stack, last, stack.size(), [&](int a, int b) { level(a, b, threshold); });
      }
      if (kind == Kind::Successive) {
        if (identity_) {
          u_ = qn_;
        } else {
          u_.noalias() = P_ * qn_;
        }
      }
      if (j == 0) {
        qd_task = weight * t_;
        qd_null = weight * u_;
      } else {
        qd_task += weight * t_;
        qd_null += weight * u_;
      }
    }
  }

  if (defer_) {
    // t = t₀ + Z Σ w_j y_t,j, u = u₀ + Z Σ w_j y_u,j; Z from the last run (every active task).
    // A run with no rows in adds y = 0; the last run has the most rows.
    if (rows_in_ > 0 && cols_ > 0) apply_first_level(cols_, Yt_, Yu_);
    if (first_fractional_level) first_part_ = t_;  // the only level
    qd_task = t_;
    qd_null = u_;
    defer_ = false;
  }
  if (kind == Kind::Augmented) {
    if (identity_) Z_.topLeftCorner(n, n).setIdentity();
    // What is left of q̇_n lies in the null space of every level by construction.
    report.null_space_dim = r_;
  } else {
    report.levels_served = report.levels;
    if (kind == Kind::Extended) {
      if (std::isinf(report.min_singular_value)) report.min_singular_value = 0.0;
    } else {
      report.null_space_dim = -1;  // not a single subspace for this scheme
    }
    r_ = 0;
  }
  return report;
}

}  // namespace nullspace::reactive
