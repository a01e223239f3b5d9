// sinCos (the forward kinematics' sin and cos of all coordinates at once) against the C
// library: units in the last place over the range the model uses and far beyond it, the C
// library's own values outside the range and for NaN and infinities, and the vector kernel
// equal bit for bit to the scalar reference.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>

#include "rhid/model/sincos.hpp"

using namespace rhid;

namespace {

// |a - b| in units of the last place of b (the C library's value); 0 when equal.
double ulps(double a, double b) {
  if (a == b) return 0.0;
  const double ulp = std::nextafter(std::abs(b), std::numeric_limits<double>::infinity()) - std::abs(b);
  return std::abs(a - b) / ulp;
}

struct Errors {
  double max_ulps = 0.0, max_abs = 0.0;
  double worst_x = 0.0;
  void add(double x, double got, double want) {
    max_abs = std::max(max_abs, std::abs(got - want));
    if (std::abs(want) >= std::numeric_limits<double>::min() || got != want) {
      const double u = ulps(got, want);
      if (u > max_ulps) {
        max_ulps = u;
        worst_x = x;
      }
    }
  }
};

void check(const VecN& x, Errors& es, Errors& ec) {
  VecN s, c;
  sinCos(x, s, c);
  for (int i = 0; i < kNv; ++i) {
    es.add(x[i], s[i], std::sin(x[i]));
    ec.add(x[i], c[i], std::cos(x[i]));
  }
}

TEST(SinCos, WithinTwoUlpsOfTheCLibraryOverTheJointRange) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> joint(-7.0, 7.0);
  Errors es, ec;
  for (int k = 0; k < 200000; ++k) {
    VecN x;
    for (int i = 0; i < kNv; ++i) x[i] = joint(rng);
    check(x, es, ec);
  }
  std::printf("|x| <= 7: sin %.2f ulp (abs %.3g), cos %.2f ulp (abs %.3g)\n", es.max_ulps, es.max_abs, ec.max_ulps,
              ec.max_abs);
  EXPECT_LE(es.max_ulps, 2.0) << "at x = " << es.worst_x;
  EXPECT_LE(ec.max_ulps, 2.0) << "at x = " << ec.worst_x;
}

TEST(SinCos, WithinTwoUlpsUpToTheRangeLimitAndNextToTheZeros) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> exponent(-8.0, std::log10(kSinCosMaxArgument));
  std::bernoulli_distribution negative(0.5);
  Errors es, ec;
  for (int k = 0; k < 200000; ++k) {
    VecN x;
    for (int i = 0; i < kNv; ++i) x[i] = (negative(rng) ? -1.0 : 1.0) * std::pow(10.0, exponent(rng));
    check(x, es, ec);
  }
  // The zeros of sin and cos: the doubles at and next to j pi/2, for every j in the range, where
  // the reduction cancels all but the last bits (a missing third part of pi/2 shows here as
  // errors of ~1000 ulp).
  const double limit_j = kSinCosMaxArgument / (M_PI / 2);
  for (int j = -static_cast<int>(limit_j); j <= static_cast<int>(limit_j); ++j) {
    const double at = j * (M_PI / 2);
    VecN x;
    x << at, std::nextafter(at, 1e300), std::nextafter(at, -1e300), std::nextafter(std::nextafter(at, 1e300), 1e300),
        at + 1e-9, at - 1e-9, at * (1 + 1e-15), at * (1 - 1e-15);
    check(x, es, ec);
  }
  std::printf("|x| <= %g: sin %.2f ulp (abs %.3g), cos %.2f ulp (abs %.3g)\n", kSinCosMaxArgument, es.max_ulps,
              es.max_abs, ec.max_ulps, ec.max_abs);
  EXPECT_LE(es.max_ulps, 2.0) << "at x = " << es.worst_x;
  EXPECT_LE(ec.max_ulps, 2.0) << "at x = " << ec.worst_x;
}

TEST(SinCos, SignedZerosAndAliasing) {
  VecN x;
  x << -0.0, 0.0, -1e-300, 1e-300, -M_PI, M_PI, -1e-8, 2.0;
  VecN s, c;
  sinCos(x, s, c);
  for (int i = 0; i < kNv; ++i) {
    EXPECT_EQ(std::signbit(s[i]), std::signbit(std::sin(x[i]))) << "sin(" << x[i] << ")";
    if (std::abs(x[i]) <= 1e-8) {
      EXPECT_EQ(s[i], std::sin(x[i])) << "sin(" << x[i] << ")";  // sin x = x in doubles
    }
    EXPECT_LE(ulps(s[i], std::sin(x[i])), 2.0) << "sin(" << x[i] << ")";
  }
  VecN y = x, cy;
  sinCos(y, y, cy);  // the result over its argument
  EXPECT_TRUE((y.array() == s.array()).all());
  EXPECT_TRUE((cy.array() == c.array()).all());
}

TEST(SinCos, OutsideTheRangeAndNonFiniteAreTheCLibrarys) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  VecN x;
  x << nan, inf, -inf, 1.0000001 * kSinCosMaxArgument, -3e7, 1e300, 0.5, std::nextafter(kSinCosMaxArgument, inf);
  VecN s, c;
  sinCos(x, s, c);
  for (int i = 0; i < kNv; ++i) {
    if (i == 6) continue;  // in range
    const double ws = std::sin(x[i]), wc = std::cos(x[i]);
    if (std::isnan(ws)) {
      EXPECT_TRUE(std::isnan(s[i])) << "x = " << x[i];
      EXPECT_TRUE(std::isnan(c[i])) << "x = " << x[i];
    } else {
      EXPECT_EQ(s[i], ws) << "x = " << x[i];
      EXPECT_EQ(c[i], wc) << "x = " << x[i];
    }
  }
  EXPECT_NEAR(s[6], std::sin(0.5), 1e-16);  // the in-range lane is not disturbed by the others
  VecN edge = VecN::Constant(kSinCosMaxArgument);
  sinCos(edge, s, c);
  EXPECT_NEAR(s[0], std::sin(kSinCosMaxArgument), 1e-15);
}

TEST(SinCos, VectorKernelEqualsTheReferenceBitForBit) {
  if (!sinCosIsVectorized()) GTEST_SKIP() << "this build has no AVX2/FMA kernel: sinCos is the reference";
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> wide(-2e5, 2e5), joint(-7.0, 7.0);
  for (int k = 0; k < 100000; ++k) {
    VecN x;
    for (int i = 0; i < kNv; ++i) x[i] = i % 3 ? joint(rng) : wide(rng);
    if (k % 1000 == 0) x[k / 1000 % kNv] = std::numeric_limits<double>::quiet_NaN();
    VecN s, c, rs, rc;
    sinCos(x, s, c);
    sinCosReference(x, rs, rc);
    for (int i = 0; i < kNv; ++i) {
      if (std::isnan(rs[i])) {
        ASSERT_TRUE(std::isnan(s[i]) && std::isnan(c[i]));
        continue;
      }
      ASSERT_EQ(s[i], rs[i]) << "sin(" << x[i] << ")";
      ASSERT_EQ(c[i], rc[i]) << "cos(" << x[i] << ")";
    }
  }
}

}  // namespace
