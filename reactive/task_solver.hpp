// Multi-task resolution schemes on a TaskStack (priority order = stack order), giving
// q̇ = q̇_task + q̇_null, where q̇_null is the part that comes from the null-space velocity q̇_n
// (the caller scales the two parts separately to respect joint limits).
//
// With J_L, ẋ_L the stacked rows of priority level L, D_L = diag(activation of each row) and
// N from exact (rank-aware Moore–Penrose) inverses only:
//  - Successive (the lecture's recursion; its two-task form is Chiaverini's singularity-robust
//    scheme, IEEE Trans. Robot. Autom. 13(3), 1997):
//      q̇ = J₁^#ẋ₁ + (I − α₁J₁⁺J₁)(J₂^#ẋ₂ + (I − α₂J₂⁺J₂)(… + q̇_n)), α_L = max activation in L;
//  - Blended: the same with α_L scaled by the tasks' α: the α-blended projector (I − αJ⁺J) of
//    the lecture for a smooth change of priority (Petrič & Žlajpah, RAS 61(9), 2013);
//  - Augmented (Nakamura, Hanafusa & Yoshikawa, IJRR 6(2), 1987; Siciliano & Slotine, ICAR
//    1991): q̇ starts at q̇_n and each level corrects it in
//    the null space of all levels above, q̇ ← q̇ + (J_L N_{A,L−1})^# a_L(ẋ_L − J_L q̇); with full
//    activations this equals the lecture's recursion plus N_{A,k} q̇_n. The projector N_{A,L} is
//    kept as an orthonormal basis Z (N = Z Zᵀ) so (J_L N_A)^# = Z (J_L Z)^#: small SVDs only;
//  - Extended Jacobian: stacked rows, q̇ = J_E⁺ẋ_E + (I − J_E⁺J_E)q̇_n;
//  - DLS extended Jacobian: q̇ = J_E*ẋ_E + (I − J̃_E⁺J_E)q̇_n, J_E* damped, J̃_E⁺ exact;
//  - Extended-priority DLS: J_E# = J_Eᵀ(J_EJ_Eᵀ + λ²P)⁻¹, P = diag(p_i I), computed as the DLS of
//    P^{−1/2}J_E applied to P^{−1/2}ẋ_E (the lecture's extended priority damped least squares).
// The "#" inverse of the successive/blended/augmented terms is SolverOptions::inverse (exact or
// damped); the extended schemes use Moore–Penrose (Extended) or SolverOptions::damping.
// Activations: the stacked schemes weight rows by their activation; successive, blended and
// augmented blend each level between its full task and no task (docs/theory.md, "Activation").
#pragma once

#include <Eigen/Core>

#include "nullspace/reactive/generalized_inverse.hpp"
#include "nullspace/reactive/task_stack.hpp"

namespace nullspace::reactive {

enum class Scheme { Successive, Augmented, Extended, DlsExtended, ExtendedPriorityDls, Blended };

const char* to_string(Scheme scheme);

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
};

class TaskSolver {
 public:
  /// For stacks of up to max_rows rows on dof joints.
  TaskSolver(int dof, int max_rows);

  /// Solves the tasks of `stack` with `scheme`; q̇_n (dim dof) is the null-space velocity.
  /// Writes qd_task and qd_null (dim dof each). Never allocates or throws.
  SolveReport solve(Scheme scheme, const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                    Eigen::Ref<Eigen::VectorXd> qd_task, Eigen::Ref<Eigen::VectorXd> qd_null,
                    const SolverOptions& options = {});

  /// After an augmented solve: orthonormal basis of the null space left (dof × null_space_dim).
  Eigen::Block<const Eigen::MatrixXd> null_basis() const { return Z_.topLeftCorner(n_, r_); }

 private:
  SolveReport successive(const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                         Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<Eigen::VectorXd> u, const SolverOptions& o,
                         bool blended);
  SolveReport augmented(const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                        Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<Eigen::VectorXd> u, const SolverOptions& o);
  SolveReport extended(const TaskStack& stack, const Eigen::Ref<const Eigen::VectorXd>& qd_n,
                       Eigen::Ref<Eigen::VectorXd> t, Eigen::Ref<Eigen::VectorXd> u,
                       const InverseOptions& inv, bool priority);
  // Rows [row, row + rows) with their activations into a_.
  void level_activations(const TaskStack& stack, int first, int last);

  GeneralizedInverse inv_;
  Eigen::MatrixXd M_;  // the matrix to invert
  Eigen::MatrixXd Z_, Zn_;
  Eigen::VectorXd a_, e_, y_, w_, w2_;
  int n_ = 0;
  int r_ = 0;
};

}  // namespace nullspace::reactive
