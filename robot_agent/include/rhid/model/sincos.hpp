#pragma once
// sin and cos of the n = 8 generalized coordinates at once, for forward kinematics (one call a
// step instead of one sincos per revolute joint). Per coordinate x:
//   j = nearest integer to x 2/pi,  r = x - j pi/2 in three fused steps (pi/2 split into three
//   doubles, Cody-Waite), |r| <= pi/4;
//   sin r = r + r z S(z), cos r = 1 - z/2 + z^2 C(z), z = r^2, with degree-5 minimax polynomials
//   S and C (Moshier's Cephes coefficients for [-pi/4, pi/4]);
//   the quadrant j mod 4 picks (+-sin r, +-cos r).
// Accuracy (tests/model/test_sincos.cpp): within 2 units in the last place of the C library's
// value for |x| <= kSinCosMaxArgument, next to the zeros of sin and cos too (the doubles nearest
// to j pi/2); signs of zeros as the C library's. Beyond that range, and for NaN and infinities,
// a coordinate goes through std::sin and std::cos. s and c may be x itself.
//
// sinCos is the AVX2/FMA kernel when the build has them and sinCosReference otherwise; the two
// perform the same floating-point operations and agree bit for bit. Neither allocates.

#include "rhid/model/types.hpp"

namespace rhid {

inline constexpr double kSinCosMaxArgument = 1e5;  // rad

void sinCos(const VecN& x, VecN& s, VecN& c);
// Scalar loops, the same operations: the definition sinCos is tested against.
void sinCosReference(const VecN& x, VecN& s, VecN& c);
// Whether sinCos is the vector kernel in this build.
bool sinCosIsVectorized();

}  // namespace rhid
