#include "nullspace/reactive/svd.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

namespace nullspace::reactive {

JacobiSvd::JacobiSvd(int max_rows, int max_cols)
    : W_(Eigen::MatrixXd::Zero(max_rows, max_cols)),
      Vw_(Eigen::MatrixXd::Zero(max_cols, max_cols)),
      U_(Eigen::MatrixXd::Zero(max_rows, std::min(max_rows, max_cols))),
      V_(Eigen::MatrixXd::Zero(max_cols, max_cols)),
      sigma_(Eigen::VectorXd::Zero(std::max(1, std::min(max_rows, max_cols)))),
      norms_(Eigen::VectorXd::Zero(std::max(1, max_cols))),
      order_(Eigen::VectorXi::Zero(std::max(1, max_cols))) {}

void JacobiSvd::compute(const Eigen::Ref<const Eigen::MatrixXd>& A) {
  assert(A.rows() <= W_.rows() && A.cols() <= W_.cols());
  m_ = static_cast<int>(std::min<Eigen::Index>(A.rows(), W_.rows()));
  n_ = static_cast<int>(std::min<Eigen::Index>(A.cols(), W_.cols()));
  k_ = std::min(m_, n_);
  const int m = m_;
  const int n = n_;
  const Eigen::Index ld = W_.rows();
  const Eigen::Index ldv = Vw_.rows();
  double* W = W_.data();
  double* V = Vw_.data();
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < m; ++i) W[i + j * ld] = A(i, j);
    for (int i = 0; i < n; ++i) V[i + j * ldv] = (i == j) ? 1.0 : 0.0;
  }

  // Column norms (squared), refreshed at every sweep to stop drift.
  constexpr double kEps = std::numeric_limits<double>::epsilon();
  constexpr int kMaxSweeps = 60;
  double scale = 0.0;
  for (int j = 0; j < n; ++j) {
    double s = 0.0;
    for (int i = 0; i < m; ++i) s += W[i + j * ld] * W[i + j * ld];
    norms_[j] = s;
    scale = std::max(scale, s);
  }
  // Columns whose norm is this small are zero for the purpose of rotating them.
  const double tiny = scale * kEps * kEps;
  sweeps_ = 0;
  if (scale > 0.0) {
    for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
      ++sweeps_;
      bool rotated = false;
      double largest = 0.0;  // largest tan² of a rotation angle in this sweep
      for (int p = 0; p < n - 1; ++p) {
        double* wp = W + p * ld;
        double* vp = V + p * ldv;
        for (int q = p + 1; q < n; ++q) {
          double* wq = W + q * ld;
          double* vq = V + q * ldv;
          const double alpha = norms_[p];
          const double beta = norms_[q];
          if (alpha <= tiny || beta <= tiny) continue;
          double gamma = 0.0;
          for (int i = 0; i < m; ++i) gamma += wp[i] * wq[i];
          const double g2 = gamma * gamma;
          const double ab = alpha * beta;
          if (g2 <= kEps * kEps * ab) continue;
          rotated = true;
          const double zeta = (beta - alpha) / (2.0 * gamma);
          const double t = std::copysign(1.0, zeta) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
          const double c = 1.0 / std::sqrt(1.0 + t * t);
          const double s = c * t;
          largest = std::max(largest, t * t);
          for (int i = 0; i < m; ++i) {
            const double a = wp[i];
            const double b = wq[i];
            wp[i] = c * a - s * b;
            wq[i] = s * a + c * b;
          }
          for (int i = 0; i < n; ++i) {
            const double a = vp[i];
            const double b = vq[i];
            vp[i] = c * a - s * b;
            vq[i] = s * a + c * b;
          }
          norms_[p] = alpha - t * gamma;
          norms_[q] = beta + t * gamma;
        }
      }
      // Recompute the norms exactly; they steer the next sweep and the final values.
      for (int j = 0; j < n; ++j) {
        double s = 0.0;
        for (int i = 0; i < m; ++i) s += W[i + j * ld] * W[i + j * ld];
        norms_[j] = s;
      }
      // Cyclic Jacobi converges quadratically: once every rotation of a sweep was by an angle
      // below 1e-7, what is left after it is of order 1e-14, and a further sweep would
      // only confirm that (it is skipped).
      if (!rotated || largest < 1e-14) break;
    }
  }

  // Sort columns by norm, descending (insertion sort: n is small and this never allocates).
  for (int j = 0; j < n; ++j) order_[j] = j;
  for (int j = 1; j < n; ++j) {
    const int key = order_[j];
    int i = j - 1;
    while (i >= 0 && norms_[order_[i]] < norms_[key]) {
      order_[i + 1] = order_[i];
      --i;
    }
    order_[i + 1] = key;
  }
  for (int j = 0; j < n; ++j) {
    const int src = order_[j];
    V_.col(j).head(n) = Vw_.col(src).head(n);
    if (j < k_) {
      const double sigma = std::sqrt(std::max(0.0, norms_[src]));
      sigma_[j] = sigma;
      if (sigma > 0.0 && norms_[src] > tiny) {
        U_.col(j).head(m) = W_.col(src).head(m) / sigma;
      } else {
        U_.col(j).head(m).setZero();
      }
    }
  }
}

int JacobiSvd::rank(double tolerance) const {
  int r = 0;
  while (r < k_ && sigma_[r] > tolerance) ++r;
  return r;
}

}  // namespace nullspace::reactive
