#include "rhid/model/spd_inverse.hpp"

#include <cmath>
#include <limits>
#include <utility>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define RHID_SPD_INVERSE_AVX2 1
#endif

namespace rhid {

namespace {

// A usable pivot: positive and finite, with a finite reciprocal (a subnormal pivot's overflows).
inline bool usablePivot(double p, double ip) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  return p > 0.0 && p < kInf && ip < kInf;
}

}  // namespace

bool inverseSpdReference(const MatN& A, MatN& Ainv) {
  MatN X = A;
  bool positive = true;
  for (int k = 0; k < kNv; ++k) {
    const VecN h = X.col(k);
    const double p = h[k];
    const double ip = 1.0 / p;
    positive = positive && usablePivot(p, ip);
    for (int j = 0; j < kNv; ++j)
      for (int i = 0; i < kNv; ++i) {
        if (j == k)
          X(i, j) = i == k ? -ip : h[i] * ip;
        else if (i == k)
          X(i, j) = h[j] * ip;
        else
          X(i, j) = std::fma(-(h[i] * h[j]), ip, X(i, j));
      }
  }
  if (!positive) {
    Ainv.setConstant(std::numeric_limits<double>::quiet_NaN());
    return false;
  }
  // -X entry by entry: the scalar negation flips the sign bit, as the kernel does (a vectorized
  // Eigen -X may compute 0 - x, which keeps +0 where the kernel gives -0).
  for (int i = 0; i < kNv * kNv; ++i) Ainv.data()[i] = -X.data()[i];
  return true;
}

#ifdef RHID_SPD_INVERSE_AVX2
static_assert(kNv == 8, "the AVX2 kernel holds an 8 x 8 matrix as 8 columns of two 4-lane halves");

namespace {

// Lane l of a 4-lane half, in every lane.
template <int L>
inline __m256d broadcastLane(__m256d x) {
  return _mm256_permute4x64_pd(x, L * 0x55);
}

// Column J of the sweep of pivot K. h = column K before the sweep (lanes hl, hh), ipv = 1/p in
// every lane; `lane` writes element K (row K) of the column, which is in the low half for K < 4.
template <int K, int J>
inline void sweepColumn(__m256d (&lo)[kNv], __m256d (&hi)[kNv], __m256d hl, __m256d hh, __m256d ipv) {
  constexpr int lane = 1 << (K & 3);
  if constexpr (J == K) {
    const __m256d minus_ip = _mm256_xor_pd(ipv, _mm256_set1_pd(-0.0));
    const __m256d gl = _mm256_mul_pd(hl, ipv), gh = _mm256_mul_pd(hh, ipv);  // h_i / p
    lo[J] = K < 4 ? _mm256_blend_pd(gl, minus_ip, lane) : gl;
    hi[J] = K < 4 ? gh : _mm256_blend_pd(gh, minus_ip, lane);
  } else {
    const __m256d bj = J < 4 ? broadcastLane<J & 3>(hl) : broadcastLane<J & 3>(hh);  // h_j
    const __m256d nl = _mm256_fnmadd_pd(_mm256_mul_pd(hl, bj), ipv, lo[J]);      // X_ij - (h_i h_j) / p
    const __m256d nh = _mm256_fnmadd_pd(_mm256_mul_pd(hh, bj), ipv, hi[J]);
    const __m256d row_k = _mm256_mul_pd(bj, ipv);  // h_j / p
    lo[J] = K < 4 ? _mm256_blend_pd(nl, row_k, lane) : nl;
    hi[J] = K < 4 ? nh : _mm256_blend_pd(nh, row_k, lane);
  }
}

template <int K, int... J>
inline void sweep(__m256d (&lo)[kNv], __m256d (&hi)[kNv], bool& positive, std::integer_sequence<int, J...>) {
  const __m256d hl = lo[K], hh = hi[K];
  const __m256d pv = K < 4 ? broadcastLane<K & 3>(hl) : broadcastLane<K & 3>(hh);
  const __m256d ipv = _mm256_div_pd(_mm256_set1_pd(1.0), pv);
  positive = positive && usablePivot(_mm256_cvtsd_f64(pv), _mm256_cvtsd_f64(ipv));
  (sweepColumn<K, J>(lo, hi, hl, hh, ipv), ...);
}

template <int... K>
inline bool sweepAll(__m256d (&lo)[kNv], __m256d (&hi)[kNv], std::integer_sequence<int, K...>) {
  bool positive = true;
  (sweep<K>(lo, hi, positive, std::make_integer_sequence<int, kNv>{}), ...);
  return positive;
}

}  // namespace

bool inverseSpd(const MatN& A, MatN& Ainv) {
  __m256d lo[kNv], hi[kNv];
  for (int j = 0; j < kNv; ++j) {
    lo[j] = _mm256_loadu_pd(&A(0, j));
    hi[j] = _mm256_loadu_pd(&A(4, j));
  }
  if (!sweepAll(lo, hi, std::make_integer_sequence<int, kNv>{})) {
    Ainv.setConstant(std::numeric_limits<double>::quiet_NaN());
    return false;
  }
  const __m256d sign = _mm256_set1_pd(-0.0);  // -X: flip the sign bit, as the reference does
  for (int j = 0; j < kNv; ++j) {
    _mm256_storeu_pd(&Ainv(0, j), _mm256_xor_pd(lo[j], sign));
    _mm256_storeu_pd(&Ainv(4, j), _mm256_xor_pd(hi[j], sign));
  }
  return true;
}

bool inverseSpdIsVectorized() { return true; }
#else
bool inverseSpd(const MatN& A, MatN& Ainv) { return inverseSpdReference(A, Ainv); }
bool inverseSpdIsVectorized() { return false; }
#endif

}  // namespace rhid
