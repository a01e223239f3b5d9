// inverseSpd (the sweep operator): A^-1 of the inertia matrix to the accuracy of a
// Cholesky-based inverse, exactly symmetric, NaN and false for a matrix that is not positive
// definite or has no representable inverse, and the vector kernel equal bit for bit to the
// scalar reference.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <limits>
#include <vector>

#include "random_state.hpp"
#include "rhid/model/algorithms.hpp"
#include "rhid/model/spd_inverse.hpp"

using namespace rhid;

namespace {

double residual(const MatN& A, const MatN& X) { return (A * X - MatN::Identity()).cwiseAbs().maxCoeff(); }

// Random SPD matrices with condition numbers up to 1e8: Q diag(10^-e) Q^T.
MatN randomSpd(std::mt19937& rng, double log10_cond) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  MatN B;
  for (int i = 0; i < kNv * kNv; ++i) B.data()[i] = u(rng);
  const Eigen::HouseholderQR<MatN> qr(B);
  const MatN Q = qr.householderQ();
  VecN d;
  for (int i = 0; i < kNv; ++i) d[i] = std::pow(10.0, -log10_cond * i / (kNv - 1));
  MatN A = Q * d.asDiagonal() * Q.transpose();
  return (A + A.transpose()) / 2;  // exactly symmetric, as the model's A is
}

bool exactlySymmetric(const MatN& X) {
  for (int i = 0; i < kNv; ++i)
    for (int j = 0; j < i; ++j)
      if (X(i, j) != X(j, i)) return false;
  return true;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// The residual |A A^-1 - I| against that of Eigen's LLT inverse of the same matrix: typically
// the same (median ratio 1.1-1.6), with a heavy tail (the worst of 5000 random matrices of
// condition 1e8 is ~70x, 1.5e-8 absolute against 2e-10), as Gauss-Jordan's error bound is of
// the order of Cholesky's but not the same.
TEST(SpdInverse, InertiaMatrixInverseIsAsAccurateAsCholesky) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  Data data(model);
  std::mt19937 rng(7);
  std::vector<double> ratios;
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const auto s = test::randomState(model, rng);
    computeAllTerms(model, data, s.q, s.qd);
    MatN X;
    ASSERT_TRUE(inverseSpd(data.A, X));
    const MatN Y = data.A.llt().solve(MatN::Identity());
    const double r = residual(data.A, X), r_llt = residual(data.A, Y);
    worst = std::max(worst, r);
    ratios.push_back(r / std::max(r_llt, 1e-16));
    ASSERT_TRUE(exactlySymmetric(X)) << "state " << k;
  }
  std::printf("youBot, 2000 states: worst residual %.3g; residual / LLT's: median %.2f, worst %.2f\n", worst,
              median(ratios), *std::max_element(ratios.begin(), ratios.end()));
  EXPECT_LT(worst, 1e-12) << "max |A A^-1 - I| over 2000 youBot states";
  EXPECT_LT(median(ratios), 3.0) << "median residual against Eigen's LLT inverse's";
}

TEST(SpdInverse, IllConditionedMatricesKeepTheCholeskyAccuracy) {
  std::mt19937 rng(11);
  for (const double log10_cond : {2.0, 5.0, 8.0}) {
    std::vector<double> ratios;
    double worst_relative = 0.0;  // residual / (eps cond)
    for (int k = 0; k < 2000; ++k) {
      const MatN A = randomSpd(rng, log10_cond);
      MatN X;
      ASSERT_TRUE(inverseSpd(A, X));
      ASSERT_TRUE(exactlySymmetric(X));
      const MatN Y = A.llt().solve(MatN::Identity());
      const double r = residual(A, X);
      ratios.push_back(r / std::max(residual(A, Y), 1e-16));
      worst_relative = std::max(worst_relative, r / (std::numeric_limits<double>::epsilon() * std::pow(10.0, log10_cond)));
    }
    std::printf("condition 1e%.0f, 2000 matrices: residual / (eps cond) worst %.3g; residual / LLT's: median %.2f, "
                "worst %.1f\n",
                log10_cond, worst_relative, median(ratios), *std::max_element(ratios.begin(), ratios.end()));
    EXPECT_LT(median(ratios), 3.0) << "condition number 1e" << log10_cond;
    EXPECT_LT(worst_relative, 100.0) << "condition number 1e" << log10_cond;
  }
}

TEST(SpdInverse, NotPositiveDefiniteOrNotRepresentableGivesNaNAndFalse) {
  std::mt19937 rng(3);
  MatN indefinite = randomSpd(rng, 1.0);
  indefinite(5, 5) -= 10.0;  // a negative eigenvalue, found at a later pivot
  MatN singular = MatN::Zero();
  singular(0, 0) = 1.0;
  MatN with_nan = randomSpd(rng, 1.0);
  with_nan(6, 2) = with_nan(2, 6) = std::numeric_limits<double>::quiet_NaN();
  MatN with_inf = randomSpd(rng, 1.0);
  with_inf(3, 3) = std::numeric_limits<double>::infinity();  // an infinite pivot: no inverse to give
  MatN subnormal = MatN::Identity();
  subnormal(7, 7) = 1e-310;  // 1 / pivot overflows
  MatN minus_identity = -MatN::Identity();
  for (const MatN* A : {&indefinite, &singular, &with_nan, &with_inf, &subnormal, &minus_identity}) {
    MatN X = MatN::Identity(), R = MatN::Identity();
    EXPECT_FALSE(inverseSpd(*A, X)) << *A;
    EXPECT_TRUE(X.array().isNaN().all());
    EXPECT_FALSE(inverseSpdReference(*A, R));
    EXPECT_TRUE(R.array().isNaN().all());
  }
}

TEST(SpdInverse, VectorKernelEqualsTheReferenceBitForBit) {
  if (!inverseSpdIsVectorized()) GTEST_SKIP() << "this build has no AVX2/FMA kernel: inverseSpd is the reference";
  std::mt19937 rng(5);
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "true");
  Data data(model);
  // Matrices whose inverses have exact zeros (the signs of zeros must agree too).
  std::vector<MatN> special{MatN::Identity(), MatN::Identity() * 3.0};
  MatN block = MatN::Zero();
  block.topLeftCorner<3, 3>() = randomSpd(rng, 1.0).topLeftCorner<3, 3>() + 3.0 * Mat3::Identity();
  block.bottomRightCorner<5, 5>() = randomSpd(rng, 2.0).bottomRightCorner<5, 5>() + 2.0 * Eigen::Matrix<double, 5, 5>::Identity();
  special.push_back(block);
  VecN d;
  for (int i = 0; i < kNv; ++i) d[i] = 0.5 + i;
  special.push_back(d.asDiagonal());
  for (int k = 0; k < 300 + static_cast<int>(special.size()); ++k) {
    MatN A;
    if (k < static_cast<int>(special.size())) {
      A = special[k];
    } else if (k % 2) {
      const auto s = test::randomState(model, rng);
      computeAllTerms(model, data, s.q, s.qd);
      A = data.A;
    } else {
      A = randomSpd(rng, 6.0);
    }
    MatN X, R;
    ASSERT_TRUE(inverseSpd(A, X));
    ASSERT_TRUE(inverseSpdReference(A, R));
    for (int i = 0; i < kNv * kNv; ++i)
      ASSERT_EQ(std::signbit(X.data()[i]), std::signbit(R.data()[i])) << "entry " << i << ", matrix " << k;
    ASSERT_TRUE((X.array() == R.array()).all()) << "matrix " << k;
  }
}

}  // namespace
