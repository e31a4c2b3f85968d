// The one-sided Jacobi SVD against Eigen's two-sided JacobiSVD, on fat, tall, square and
// rank-deficient matrices: reconstruction, orthogonality, the null-space block of V.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <random>

#include "nullspace/reactive/svd.hpp"
#include "reactive_test_util.hpp"

namespace nullspace::reactive {
namespace {

Eigen::MatrixXd random_matrix(int m, int n, int rank, std::mt19937& rng) {
  const Eigen::MatrixXd A = test::random_vector(m * rank, rng).reshaped(m, rank);
  const Eigen::MatrixXd B = test::random_vector(rank * n, rng).reshaped(rank, n);
  return A * B;
}

struct Shape {
  int m, n, rank;
};

TEST(JacobiSvd, MatchesEigenAndReconstructs) {
  std::mt19937 rng(3);
  const std::vector<Shape> shapes = {{6, 7, 6},  {6, 7, 5},  {3, 7, 3},  {2, 4, 2}, {7, 6, 6},
                                     {48, 1, 1}, {16, 7, 7}, {16, 7, 1}, {1, 7, 1}, {5, 5, 5},
                                     {6, 14, 6}, {54, 7, 7}, {4, 4, 0},  {9, 3, 2}};
  JacobiSvd svd(64, 16);
  for (const Shape& s : shapes) {
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::MatrixXd A =
          s.rank > 0 ? random_matrix(s.m, s.n, s.rank, rng) : Eigen::MatrixXd::Zero(s.m, s.n);
      svd.compute(A);
      const int k = std::min(s.m, s.n);
      ASSERT_EQ(svd.size(), k);
      Eigen::JacobiSVD<Eigen::MatrixXd> ref(A);
      const double scale = std::max(1.0, ref.singularValues().size() ? ref.singularValues()[0] : 0.0);
      EXPECT_LT((svd.singular_values() - ref.singularValues()).cwiseAbs().maxCoeff(), 1e-12 * scale)
          << s.m << "x" << s.n << " rank " << s.rank;
      for (int i = 1; i < k; ++i) EXPECT_GE(svd.singular_values()[i - 1], svd.singular_values()[i]);
      const auto V = svd.matrix_v();
      EXPECT_LT((V.transpose() * V - Eigen::MatrixXd::Identity(s.n, s.n)).cwiseAbs().maxCoeff(), 1e-13);
      const Eigen::MatrixXd US = svd.matrix_u() * svd.singular_values().asDiagonal();
      EXPECT_LT((US * V.leftCols(k).transpose() - A).cwiseAbs().maxCoeff(), 1e-12 * scale);
      const int r = svd.rank(1e-9 * scale);
      EXPECT_EQ(r, s.rank);
      // U's columns for nonzero singular values are orthonormal.
      const auto Ur = svd.matrix_u().leftCols(r);
      EXPECT_LT(test::max_abs(Ur.transpose() * Ur - Eigen::MatrixXd::Identity(r, r)), 1e-12);
      // V's columns beyond the rank span the null space.
      EXPECT_LT(test::max_abs(A * V.rightCols(s.n - r)), 1e-12 * scale);
    }
  }
}

TEST(JacobiSvd, ReusesBuffersAcrossSizes) {
  std::mt19937 rng(5);
  JacobiSvd svd(8, 8);
  for (int m = 1; m <= 8; ++m) {
    for (int n = 1; n <= 8; ++n) {
      const Eigen::MatrixXd A = test::random_vector(m * n, rng).reshaped(m, n);
      svd.compute(A);
      const int k = std::min(m, n);
      Eigen::JacobiSVD<Eigen::MatrixXd> ref(A);
      EXPECT_LT((svd.singular_values() - ref.singularValues()).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LT(
          (svd.matrix_u() * svd.singular_values().asDiagonal() * svd.matrix_v().leftCols(k).transpose() - A)
              .cwiseAbs()
              .maxCoeff(),
          1e-12);
    }
  }
}

}  // namespace
}  // namespace nullspace::reactive
