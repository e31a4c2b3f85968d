// Generalized inverses of a task Jacobian J (m × n) and the null-space projector
// N = I − J⁺J, on buffers sized once (nothing allocates after construction).
//
//  - Moore–Penrose J⁺ = V Σ⁺ Uᵀ from the SVD, rank-aware: singular values ≤ the rank
//    tolerance count as zero (Golub & Van Loan, "Matrix Computations", §5.5).
//  - Weighted J_W⁺ = W⁻¹Jᵀ(JW⁻¹Jᵀ)⁻¹ for a symmetric positive definite W (n × n), computed
//    as L⁻ᵀ(JL⁻ᵀ)⁺ with W = LLᵀ so that it stays rank-aware; W = H gives the dynamically
//    consistent inverse (Khatib 1987).
//  - Damped least squares J* = W⁻¹Jᵀ(JW⁻¹Jᵀ + λ²I)⁻¹ = Σ σ_i/(σ_i² + λ²) v_i u_iᵀ
//    (Nakamura & Hanafusa, ASME J. Dyn. Syst. Meas. Control 108, 1986; Wampler, IEEE SMC
//    16(1), 1986), with a constant λ or the adaptive rule λ² = (1 − (σ_min/ε)²) λ_max² for
//    σ_min < ε and 0 otherwise, so that the damping grows only as the smallest singular value
//    approaches zero (Maciejewski & Klein, J. Robotic Systems 5(6), 1988; Chiaverini, IEEE
//    Trans. Robot. Autom. 13(3), 1997).
//
// The null-space projector and basis always come from the exact (weighted) Moore–Penrose
// inverse: J* does not satisfy J J* J = J, so it must never be used in a projector.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "nullspace/reactive/svd.hpp"

namespace nullspace::reactive {

enum class InverseKind {
  MoorePenrose,    // exact, rank-aware
  DampedConstant,  // DLS with a constant λ
  DampedAdaptive,  // DLS with λ growing as σ_min → 0
};

const char* to_string(InverseKind kind);

struct InverseOptions {
  InverseKind kind = InverseKind::MoorePenrose;
  /// Singular values ≤ rank_tolerance (absolute, units of J) count as zero.
  double rank_tolerance = 1e-9;
  /// λ of the constant DLS (units of J).
  double damping = 0.02;
  /// Adaptive DLS: ε, the σ_min below which damping starts, and λ_max, the damping at σ_min = 0.
  double epsilon = 0.04;
  double max_damping = 0.04;
};

class GeneralizedInverse {
 public:
  /// For Jacobians up to max_rows × max_cols.
  GeneralizedInverse(int max_rows, int max_cols);

  /// Uses a weight W (cols × cols, symmetric positive definite) from now on. Returns false and
  /// keeps the previous weight if W is not positive definite. Never allocates once sized.
  bool set_weight(const Eigen::Ref<const Eigen::MatrixXd>& W);
  /// Back to the unweighted (W = I) inverses.
  void clear_weight() { weighted_ = false; }
  bool weighted() const { return weighted_; }

  /// The λ of `options` for a matrix whose smallest singular value is sigma_min.
  static double damping_for(double sigma_min, const InverseOptions& options);

  /// Decomposes J (rows ≤ max_rows, cols ≤ max_cols; with a weight, cols must equal its size).
  void compute(const Eigen::Ref<const Eigen::MatrixXd>& J, const InverseOptions& options = {});

  int rows() const { return svd_.rows(); }
  int cols() const { return svd_.cols(); }
  /// Numerical rank (singular values of J L⁻ᵀ above the tolerance).
  int rank() const { return rank_; }
  /// The λ used by the damped inverse (0 for Moore–Penrose, and for adaptive far from singularities).
  double damping() const { return lambda_; }
  /// Smallest of the min(m, n) singular values (of J L⁻ᵀ when weighted), and the largest.
  double sigma_min() const;
  double sigma_max() const;
  const JacobiSvd& svd() const { return svd_; }
  const InverseOptions& options() const { return options_; }

  /// x = J^# b with the selected inverse (dims: b rows, x cols).
  void solve(const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Ref<Eigen::VectorXd> x) const;
  /// x = J⁺ b with the exact (weighted) Moore–Penrose inverse, whatever the options.
  void solve_exact(const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Ref<Eigen::VectorXd> x) const;
  /// The selected inverse as a matrix (cols × rows).
  void inverse(Eigen::Ref<Eigen::MatrixXd> out) const;
  /// The exact Moore–Penrose inverse as a matrix (cols × rows).
  void exact_inverse(Eigen::Ref<Eigen::MatrixXd> out) const;
  /// y = N v = (I − J⁺J) v, exact inverse (dims cols).
  void project_null(const Eigen::Ref<const Eigen::VectorXd>& v, Eigen::Ref<Eigen::VectorXd> y) const;
  /// N = I − J⁺J (cols × cols), exact inverse.
  void null_projector(Eigen::Ref<Eigen::MatrixXd> out) const;
  /// A basis of null(J): cols × (cols − rank). Orthonormal when unweighted; with a weight W it is
  /// W-orthonormal (ZᵀWZ = I) and N = Z Zᵀ W.
  Eigen::Block<const Eigen::MatrixXd> null_basis() const;

 private:
  void apply(const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Ref<Eigen::VectorXd> x, bool exact) const;

  JacobiSvd svd_;
  Eigen::MatrixXd L_;          // Cholesky factor of the weight (lower triangle), wn_ × wn_ used
  Eigen::MatrixXd Jw_;         // J L⁻ᵀ
  Eigen::MatrixXd Z_;          // null-space basis
  mutable Eigen::MatrixXd S_;  // scratch (cols × max(rows, cols))
  mutable Eigen::VectorXd tmp_, tmp2_;
  InverseOptions options_;
  double lambda_ = 0.0;
  int rank_ = 0;
  int wn_ = 0;
  bool weighted_ = false;
};

}  // namespace nullspace::reactive
