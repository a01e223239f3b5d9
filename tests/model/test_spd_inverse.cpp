// inverseSpd (the sweep operator): A^-1 of the inertia matrix to the accuracy a Cholesky-based
// inverse has, exactly symmetric, NaN and false for a matrix that is not positive definite,
// and the vector kernel equal bit for bit to the scalar reference.

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <limits>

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

TEST(SpdInverse, InertiaMatrixInverseIsAsAccurateAsCholesky) {
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "nominal");
  Data data(model);
  std::mt19937 rng(7);
  double worst_ratio = 0.0, worst = 0.0;
  for (int k = 0; k < 500; ++k) {
    const auto s = test::randomState(model, rng);
    computeAllTerms(model, data, s.q, s.qd);
    MatN X;
    ASSERT_TRUE(inverseSpd(data.A, X));
    const MatN Y = data.A.llt().solve(MatN::Identity());
    const double r = residual(data.A, X), r_llt = residual(data.A, Y);
    worst = std::max(worst, r);
    worst_ratio = std::max(worst_ratio, r / std::max(r_llt, 1e-16));
    ASSERT_TRUE(exactlySymmetric(X)) << "state " << k;
  }
  std::printf("youBot: worst residual %.3g, worst ratio to LLT %.3g\n", worst, worst_ratio);
  EXPECT_LT(worst, 1e-10) << "max |A A^-1 - I| over 500 youBot states";
  EXPECT_LT(worst_ratio, 10.0) << "residual against Eigen's LLT inverse's";
}

TEST(SpdInverse, IllConditionedMatricesKeepTheCholeskyAccuracy) {
  std::mt19937 rng(11);
  for (const double log10_cond : {2.0, 5.0, 8.0}) {
    double worst_ratio = 0.0;
    for (int k = 0; k < 200; ++k) {
      const MatN A = randomSpd(rng, log10_cond);
      MatN X;
      ASSERT_TRUE(inverseSpd(A, X));
      ASSERT_TRUE(exactlySymmetric(X));
      const MatN Y = A.llt().solve(MatN::Identity());
      worst_ratio = std::max(worst_ratio, residual(A, X) / std::max(residual(A, Y), 1e-16));
    }
    std::printf("cond 1e%.0f: worst ratio to LLT %.3g\n", log10_cond, worst_ratio);
    EXPECT_LT(worst_ratio, 30.0) << "condition number 1e" << log10_cond;
  }
}

TEST(SpdInverse, NotPositiveDefiniteGivesNaNAndFalse) {
  std::mt19937 rng(3);
  MatN indefinite = randomSpd(rng, 1.0);
  indefinite(5, 5) -= 10.0;  // a negative eigenvalue, found at a later pivot
  MatN singular = MatN::Zero();
  singular(0, 0) = 1.0;
  MatN with_nan = randomSpd(rng, 1.0);
  with_nan(6, 2) = with_nan(2, 6) = std::numeric_limits<double>::quiet_NaN();
  MatN with_inf = randomSpd(rng, 1.0);
  with_inf(3, 3) = std::numeric_limits<double>::infinity();
  for (const MatN* A : {&indefinite, &singular, &with_nan, &with_inf}) {
    MatN X = MatN::Identity();
    const bool ok = inverseSpd(*A, X);
    if (ok) {
      EXPECT_TRUE(X.allFinite()) << "a true result must be finite";
    } else {
      EXPECT_TRUE(X.array().isNaN().all());
    }
    MatN R = MatN::Identity();
    EXPECT_EQ(inverseSpdReference(*A, R), ok);
  }
  MatN X;
  EXPECT_FALSE(inverseSpd(indefinite, X));
  EXPECT_FALSE(inverseSpd(singular, X));
  EXPECT_FALSE(inverseSpd(with_nan, X));
  MatN minus_identity = -MatN::Identity();
  EXPECT_FALSE(inverseSpd(minus_identity, X));
}

TEST(SpdInverse, VectorKernelEqualsTheReferenceBitForBit) {
  if (!inverseSpdIsVectorized()) GTEST_SKIP() << "this build has no AVX2/FMA kernel: inverseSpd is the reference";
  std::mt19937 rng(5);
  const Model model = loadModel(test::sourcePath("configs/robots/youbot.urdf"), "true");
  Data data(model);
  for (int k = 0; k < 300; ++k) {
    MatN A;
    if (k % 2) {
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
