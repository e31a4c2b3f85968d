// Multi-task resolution schemes on a TaskStack (priority order = stack order), giving
// q̇ = q̇_task + q̇_null, where q̇_null is the part that comes from the null-space velocity q̇_n
// (the caller scales the two parts separately to respect joint limits).
//
// For a set S of tasks at full activation, with J_L, ẋ_L the stacked rows of priority level L
// in S and N from exact (rank-aware Moore–Penrose) inverses only:
//  - Successive (the lecture's recursion; its two-task form is Chiaverini's singularity-robust
//    scheme, IEEE Trans. Robot. Autom. 13(3), 1997):
//      q̇_S = J₁^#ẋ₁ + (I − α₁J₁⁺J₁)(J₂^#ẋ₂ + (I − α₂J₂⁺J₂)(… + q̇_n)), α_L = 1;
//  - Blended: the same with α_L the largest α of the level's tasks: the α-blended projector
//    (I − αJ⁺J) of the lecture for a smooth change of priority (Petrič & Žlajpah, RAS 61(9), 2013);
//  - Augmented (Nakamura, Hanafusa & Yoshikawa, IJRR 6(2), 1987; Siciliano & Slotine, ICAR
//    1991): q̇ starts at q̇_n and each level corrects it in the null space of all levels above,
//    q̇ ← q̇ + (J_L N_{A,L−1})^# (ẋ_L − J_L q̇); this equals the lecture's recursion plus
//    N_{A,k} q̇_n. The projector N_{A,L} is kept as an orthonormal basis Z (N = Z Zᵀ) so
//    (J_L N_A)^# = Z (J_L Z)^#: small SVDs only;
//  - Extended Jacobian: stacked rows, q̇_S = J_E⁺ẋ_E + (I − J_E⁺J_E)q̇_n;
//  - DLS extended Jacobian: q̇_S = J_E*ẋ_E + (I − J̃_E⁺J_E)q̇_n, J_E* damped, J̃_E⁺ exact;
//  - Extended-priority DLS: J_E# = J_Eᵀ(J_EJ_Eᵀ + λ²P)⁻¹, P = diag(p_i I), computed as the DLS of
//    P^{−1/2}J_E applied to P^{−1/2}ẋ_E (the lecture's extended priority damped least squares).
// The "#" inverse of the successive/blended/augmented terms is SolverOptions::inverse (exact or
// damped); the extended schemes use Moore–Penrose (Extended) or SolverOptions::damping.
//
// Activations (docs/theory.md, "Activation"): with the distinct activations 1 > a_(1) > … >
// a_(f) > 0 of the stack and S(u) = {i : a_i ≥ u}, every scheme returns
//      q̇ = ∫₀¹ q̇_{S(u)} du = (1 − a_(1)) q̇_{S(1)} + Σ_j (a_(j) − a_(j+1)) q̇_{S(a_(j))},
// the blend of the solutions with and without each task of Petrič & Žlajpah (2013), for many
// tasks at once: one binary solve per distinct fractional activation, plus one. It is a
// Lipschitz function of the activations, ‖q̇(a) − q̇(a')‖ ≤ 2 max_S ‖q̇_S‖ · ‖a − a'‖₁, it is the
// scheme itself when every activation is 0 or 1, and a task at a = 1 keeps its priority.
// The levels above the first one with a fractional task are solved once for all the runs.
#pragma once

#include <Eigen/Core>

#include "nullspace/reactive/generalized_inverse.hpp"
#include "nullspace/reactive/task_stack.hpp"

namespace nullspace::reactive {

enum class Scheme { Successive, Augmented, Extended, DlsExtended, ExtendedPriorityDls, Blended };

const char* to_string(Scheme scheme);

/// Whether the scheme solves its stack level by level (successive, blended, augmented), so that
/// a solve has a first level's part (TaskSolver::first_level_part); the extended schemes stack
/// every row into one level.
inline bool solves_by_level(Scheme scheme) {
  return scheme == Scheme::Successive || scheme == Scheme::Blended || scheme == Scheme::Augmented;
}

struct SolverOptions {
  /// Inverse of the task terms in the successive, blended and augmented schemes.
  InverseOptions inverse;
  /// Damping of the DLS extended and extended-priority DLS schemes (kind: constant or adaptive).
  InverseOptions damping{InverseKind::DampedAdaptive};
};

struct SolveReport {
  int levels = 0;                   // priority levels in the stack
  int levels_served = 0;            // levels that found freedom left (augmented); all levels otherwise
  int null_space_dim = 0;           // dimension left for q̇_n after all levels (augmented, extended)
  double min_singular_value = 0.0;  // smallest singular value among the inverted matrices
  double max_damping = 0.0;         // largest λ used
  int runs = 0;                     // binary solves averaged: 1 + distinct fractional activations
};

class TaskSolver {
 public:
  /// For stacks of up to max_rows rows on dof joints.
  TaskSolver(int dof, int max_rows);

  /// Solves the tasks of `stack` with `scheme`; q̇_n (dim dof) is the null-space velocity.
  /// Writes qd_task and qd_null (dim dof each). Never allocates or throws. The null-space
  /// figures of the report (levels_served, null_space_dim) are those of the run with every
  /// active task (the smallest threshold).
  SolveReport solve(Scheme scheme, const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                    Eigen::Ref<Eigen::VectorXd> qd_task, Eigen::Ref<Eigen::VectorXd> qd_null,
                    const SolverOptions& options = {});

  /// After a solve with a scheme that solves_by_level(): the part of qd_task that the stack's
  /// first priority level contributed (what its tasks ask for by themselves, blended over the
  /// activations as the whole solution is) into `part` (dim dof), true. False after an extended
  /// scheme (one level of stacked rows: no such part).
  bool first_level_part(Eigen::Ref<Eigen::VectorXd> part) const {
    if (!first_part_valid_) return false;
    part = first_part_;
    return true;
  }

  /// After an augmented solve: orthonormal basis of the null space left by every active task
  /// (dof × null_space_dim).
  Eigen::Block<const Eigen::MatrixXd> null_basis() const { return Z_.topLeftCorner(n_, r_); }

 private:
  enum class Kind { Successive, Augmented, Extended };
  // Tasks [first, last) with activation ≥ threshold (and > 0) into G_ and g_ (rows scaled by
  // 1/√p with priority_scale); returns the row count.
  int gather(const TaskStack& stack, int first, int last, double threshold, bool priority_scale);
  // One level of each recursion, tasks [first, last), the tasks at activation ≥ threshold in.
  void successive_level(const TaskStack& stack, int first, int last, double threshold, bool blended,
                        const SolverOptions& o, SolveReport& report);
  void augmented_level(const TaskStack& stack, int first, int last, double threshold, const SolverOptions& o,
                       SolveReport& report);
  // The first level with a fractional task (the whole stack for the extended schemes), whose
  // rows enter run after run in order of decreasing activation: prepare() puts them in the
  // coordinates of the shared state, run() adds those at activation ≥ threshold to the
  // triangular factor R (Givens rotations, Qᵀ[rows, rhs] = [R, C; 0, ·]) and solves.
  void prepare_first_level(const TaskStack& stack, int first, int last, Kind kind, bool priority_scale);
  void run_first_level(const TaskStack& stack, double threshold, Kind kind, bool blended,
                       const InverseOptions& inverse, SolveReport& report);
  void add_row(int cols, int rhs);
  /// t += P J^#·rhs with the inverse in inv_, then P ← (1 − α) P + α P Z Zᵀ (α ≤ 0: P kept).
  void serve_level(const Eigen::Ref<const Eigen::VectorXd>& rhs, double alpha);
  // Augmented: t += Z y_t, u += Z y_u and Z ← Z · null(first level) from the last run.
  void apply_first_level(int cols, const Eigen::VectorXd& yt, const Eigen::VectorXd& yu);

  GeneralizedInverse inv_;
  Eigen::MatrixXd G_;  // gathered rows (max_rows × dof)
  Eigen::MatrixXd M_;  // the matrix to invert
  Eigen::MatrixXd Z_, Zn_, P_;
  Eigen::VectorXd g_, e_, y_, qn_, t_, u_;
  Eigen::VectorXd first_part_;  // first_level_part()
  bool first_part_valid_ = false;
  // The state after the levels shared by all runs.
  Eigen::MatrixXd Z0_, P0_;
  Eigen::VectorXd t0_, u0_;
  Eigen::VectorXd thresholds_;  // distinct fractional activations, descending
  // The first fractional level: its rows (columns of BfT_) and right-hand sides (columns of
  // EfT_), the tasks in order of decreasing activation, R, C and the rows in so far.
  Eigen::MatrixXd BfT_, EfT_, R_, C_, E_;
  Eigen::VectorXd brow_, erow_, yt_, yu_, Yt_, Yu_;
  Eigen::VectorXi order_;
  int order_count_ = 0, added_ = 0, rows_in_ = 0, row0_ = 0, cols_ = 0, rhs_ = 0;
  double alpha_in_ = 0.0;
  int first_rank_ = 0;  // rank of the first level's rows in the last run
  bool defer_ = false;  // augmented with no level below the first fractional one: accumulate
                        // the runs' corrections y (dim cols_) and apply Z once
  int n_ = 0;
  int r_ = 0;
  bool identity_ = true;  // Z (augmented) or P (successive) is still the identity
};

}  // namespace nullspace::reactive
