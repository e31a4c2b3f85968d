#include "nullspace/reactive/generalized_inverse.hpp"

#include <algorithm>
#include <cmath>

namespace nullspace::reactive {

const char* to_string(InverseKind kind) {
  switch (kind) {
    case InverseKind::MoorePenrose:
      return "moore_penrose";
    case InverseKind::DampedConstant:
      return "dls_constant";
    case InverseKind::DampedAdaptive:
      return "dls_adaptive";
  }
  return "?";
}

GeneralizedInverse::GeneralizedInverse(int max_rows, int max_cols)
    : svd_(max_rows, max_cols),
      L_(Eigen::MatrixXd::Zero(max_cols, max_cols)),
      Jw_(Eigen::MatrixXd::Zero(max_rows, max_cols)),
      Z_(Eigen::MatrixXd::Zero(max_cols, max_cols)),
      S_(Eigen::MatrixXd::Zero(max_cols, std::max(max_rows, max_cols))),
      tmp_(Eigen::VectorXd::Zero(std::max(max_rows, max_cols))),
      tmp2_(Eigen::VectorXd::Zero(std::max(max_rows, max_cols))) {}

bool GeneralizedInverse::set_weight(const Eigen::Ref<const Eigen::MatrixXd>& W) {
  if (W.rows() != W.cols() || W.rows() > L_.rows() || !W.allFinite()) return false;
  const int n = static_cast<int>(W.rows());
  // Factor in a scratch buffer so that a failure keeps the previous weight; in place, no allocation.
  auto F = S_.topLeftCorner(n, n);
  F = W;
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(F);
  if (llt.info() != Eigen::Success) return false;
  L_.topLeftCorner(n, n).triangularView<Eigen::Lower>() = F.triangularView<Eigen::Lower>();
  L_.topLeftCorner(n, n).triangularView<Eigen::StrictlyUpper>().setZero();
  wn_ = n;
  weighted_ = true;
  return true;
}

void GeneralizedInverse::compute(const Eigen::Ref<const Eigen::MatrixXd>& J, const InverseOptions& options) {
  options_ = options;
  const int m = static_cast<int>(J.rows());
  const int n = static_cast<int>(J.cols());
  const auto L = L_.topLeftCorner(wn_, wn_).triangularView<Eigen::Lower>();
  if (weighted_ && n == wn_) {
    // Jw = J L⁻ᵀ, i.e. Jwᵀ = L⁻¹ Jᵀ.
    auto Jt = S_.topLeftCorner(n, m);
    Jt = J.transpose();
    L.solveInPlace(Jt);
    Jw_.topLeftCorner(m, n) = Jt.transpose();
    svd_.compute(Jw_.topLeftCorner(m, n));
  } else {
    weighted_ = false;
    svd_.compute(J);
  }
  rank_ = svd_.rank(options.rank_tolerance);
  lambda_ = damping_for(sigma_min(), options);
  // Null-space basis: the V columns beyond the rank (W-orthonormal with a weight: Z = L⁻ᵀ Ẑ).
  const int nz = n - rank_;
  auto Z = Z_.topLeftCorner(n, nz);
  Z = svd_.matrix_v().rightCols(nz);
  if (weighted_) L.transpose().solveInPlace(Z);
}

double GeneralizedInverse::damping_for(double smin, const InverseOptions& options) {
  switch (options.kind) {
    case InverseKind::MoorePenrose:
      return 0.0;
    case InverseKind::DampedConstant:
      return options.damping;
    case InverseKind::DampedAdaptive:
      if (smin >= options.epsilon || options.epsilon <= 0.0) return 0.0;
      {
        const double r = smin / options.epsilon;
        return options.max_damping * std::sqrt(std::max(0.0, 1.0 - r * r));
      }
  }
  return 0.0;
}

double GeneralizedInverse::sigma_min() const {
  const int k = svd_.size();
  return k > 0 ? svd_.singular_values()[k - 1] : 0.0;
}

double GeneralizedInverse::sigma_max() const {
  return svd_.size() > 0 ? svd_.singular_values()[0] : 0.0;
}

void GeneralizedInverse::apply(const Eigen::Ref<const Eigen::VectorXd>& b, Eigen::Ref<Eigen::VectorXd> x,
                               bool exact) const {
  const int k = svd_.size();
  const int n = svd_.cols();
  auto s = svd_.singular_values();
  auto c = tmp_.head(k);
  c.noalias() = svd_.matrix_u().transpose() * b;
  const bool damped = !exact && options_.kind != InverseKind::MoorePenrose && lambda_ > 0.0;
  const double l2 = lambda_ * lambda_;
  for (int i = 0; i < k; ++i) {
    if (damped) {
      c[i] *= s[i] / (s[i] * s[i] + l2);
    } else {
      c[i] = (i < rank_) ? c[i] / s[i] : 0.0;
    }
  }
  x.noalias() = svd_.matrix_v().leftCols(k) * c;
  if (weighted_) L_.topLeftCorner(n, n).triangularView<Eigen::Lower>().transpose().solveInPlace(x);  // L⁻ᵀ x̂
}

void GeneralizedInverse::solve(const Eigen::Ref<const Eigen::VectorXd>& b,
                               Eigen::Ref<Eigen::VectorXd> x) const {
  apply(b, x, false);
}

void GeneralizedInverse::solve_exact(const Eigen::Ref<const Eigen::VectorXd>& b,
                                     Eigen::Ref<Eigen::VectorXd> x) const {
  apply(b, x, true);
}

void GeneralizedInverse::inverse(Eigen::Ref<Eigen::MatrixXd> out) const {
  const int m = svd_.rows();
  auto e = tmp2_.head(m);
  for (int j = 0; j < m; ++j) {
    e.setZero();
    e[j] = 1.0;
    apply(e, out.col(j), false);
  }
}

void GeneralizedInverse::exact_inverse(Eigen::Ref<Eigen::MatrixXd> out) const {
  const int m = svd_.rows();
  auto e = tmp2_.head(m);
  for (int j = 0; j < m; ++j) {
    e.setZero();
    e[j] = 1.0;
    apply(e, out.col(j), true);
  }
}

void GeneralizedInverse::project_null(const Eigen::Ref<const Eigen::VectorXd>& v,
                                      Eigen::Ref<Eigen::VectorXd> y) const {
  const int n = svd_.cols();
  const int nz = n - rank_;
  auto c = tmp_.head(nz);
  auto Z = Z_.topLeftCorner(n, nz);
  if (weighted_) {
    // N_W v = Z Zᵀ W v = Z Ẑᵀ (Lᵀ v), with Ẑ = Lᵀ Z the orthonormal basis of null(J L⁻ᵀ).
    auto w = tmp2_.head(n);
    w.noalias() = L_.topLeftCorner(n, n).triangularView<Eigen::Lower>().transpose() * v;
    c.noalias() = svd_.matrix_v().rightCols(nz).transpose() * w;
  } else {
    c.noalias() = Z.transpose() * v;
  }
  y.noalias() = Z * c;
}

void GeneralizedInverse::null_projector(Eigen::Ref<Eigen::MatrixXd> out) const {
  const int n = svd_.cols();
  const int nz = n - rank_;
  auto Z = Z_.topLeftCorner(n, nz);
  if (weighted_) {
    // Z Zᵀ W = Z (L Ẑ)ᵀ
    auto LZ = S_.topLeftCorner(n, nz);
    LZ.noalias() = L_.topLeftCorner(n, n).triangularView<Eigen::Lower>() * svd_.matrix_v().rightCols(nz);
    out.noalias() = Z * LZ.transpose();
  } else {
    out.noalias() = Z * Z.transpose();
  }
}

Eigen::Block<const Eigen::MatrixXd> GeneralizedInverse::null_basis() const {
  const int n = svd_.cols();
  return Eigen::Block<const Eigen::MatrixXd>(Z_, 0, 0, n, n - rank_);
}

}  // namespace nullspace::reactive
