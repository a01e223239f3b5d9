#pragma once
// The inverse of a symmetric positive-definite n x n matrix (the joint-space inertia A), by the
// sweep operator (Gauss-Jordan elimination on the diagonal pivots in order, no pivoting, which
// SPD matrices do not need). Sweeping pivot k of a symmetric X (p = X_kk, h = column k):
//   X_ij <- X_ij - (h_i h_j) / p  (i, j != k),   X_ik = X_ki <- h_i / p,   X_kk <- -1 / p,
// and after all n pivots X = -A^-1. Each entry (i, j) is formed by the same operations as
// (j, i) (h_i h_j is the same product, then one fused multiply-add by 1/p), so the result is
// exactly symmetric, which the hierarchy relies on (it reads A^-1's rows as its columns).
//
// Pivot k is the k-th pivot of the Cholesky factorization (a Schur complement of A), so a
// matrix that is not positive definite (a pivot <= 0 or NaN) is found on the way, and so is one
// no double inverse represents (an infinite pivot, or a subnormal one whose reciprocal
// overflows): the result is then all NaN and the function returns false.
//
// A is taken as exactly symmetric: only its columns are read as the sweep goes (the model's
// CRBA writes each entry and its mirror as one value).
//
// inverseSpd is the AVX2/FMA kernel when the build has them (the matrix as 16 four-lane
// vectors, column halves) and inverseSpdReference otherwise; the two perform the same
// floating-point operations in the same order and agree bit for bit, signs of zeros included
// (tests/model/test_spd_inverse.cpp). Neither allocates.

#include "rhid/model/types.hpp"

namespace rhid {

bool inverseSpd(const MatN& A, MatN& Ainv);
// Scalar loops, the same operations: the definition inverseSpd is tested against.
bool inverseSpdReference(const MatN& A, MatN& Ainv);
// Whether inverseSpd is the vector kernel in this build.
bool inverseSpdIsVectorized();

}  // namespace rhid
