#include "rhid/model/sincos.hpp"

#include <cmath>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#define RHID_SINCOS_AVX2 1
#endif

namespace rhid {

namespace {

// pi/2 = kPio2Hi + kPio2Mid + kPio2Lo (each the double nearest to what is left).
constexpr double kTwoOverPi = 0.6366197723675814;
constexpr double kPio2Hi = 1.5707963267948966;
constexpr double kPio2Mid = 6.123233995736766e-17;
constexpr double kPio2Lo = -1.4973849048591698e-33;
// sin r = r + r z (s0 z^5 + ... + s5), cos r = 1 - z/2 + z^2 (c0 z^5 + ... + c5).
constexpr double kS[6] = {1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
                          -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1};
constexpr double kC[6] = {-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
                          2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2};

inline bool inRange(double x) { return std::abs(x) <= kSinCosMaxArgument; }  // false for NaN

void sinCosScalar(double x, double& s, double& c) {
  const double j = std::nearbyint(x * kTwoOverPi);  // round to nearest, ties to even
  double r = std::fma(-j, kPio2Hi, x);
  r = std::fma(-j, kPio2Mid, r);
  r = std::fma(-j, kPio2Lo, r);
  const double z = r * r;
  double ps = kS[0], pc = kC[0];
  for (int k = 1; k < 6; ++k) {
    ps = std::fma(ps, z, kS[k]);
    pc = std::fma(pc, z, kC[k]);
  }
  const double sin_r = std::fma(r * z, ps, r);
  const double cos_r = std::fma(z * z, pc, std::fma(-0.5, z, 1.0));
  const int n = static_cast<int>(j) & 3;
  const double sv = n & 1 ? cos_r : sin_r, cv = n & 1 ? sin_r : cos_r;
  s = n & 2 ? -sv : sv;
  c = (n + 1) & 2 ? -cv : cv;
  if (x == 0.0) s = x;  // sin(-0) = -0 (the polynomial gives +0)
}

}  // namespace

void sinCosReference(const VecN& x_in, VecN& s, VecN& c) {
  const VecN x = x_in;  // s or c may be x itself
  for (int i = 0; i < kNv; ++i) {
    if (inRange(x[i])) {
      sinCosScalar(x[i], s[i], c[i]);
    } else {
      s[i] = std::sin(x[i]);
      c[i] = std::cos(x[i]);
    }
  }
}

#ifdef RHID_SINCOS_AVX2
static_assert(kNv == 8, "the AVX2 kernel takes the 8 coordinates as two 4-lane halves");

namespace {

inline void sinCos4(__m256d x, __m256d& s, __m256d& c) {
  const __m256d j = _mm256_round_pd(_mm256_mul_pd(x, _mm256_set1_pd(kTwoOverPi)),
                                    _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  const __m256d minus_j = _mm256_xor_pd(j, _mm256_set1_pd(-0.0));
  __m256d r = _mm256_fmadd_pd(minus_j, _mm256_set1_pd(kPio2Hi), x);
  r = _mm256_fmadd_pd(minus_j, _mm256_set1_pd(kPio2Mid), r);
  r = _mm256_fmadd_pd(minus_j, _mm256_set1_pd(kPio2Lo), r);
  const __m256d z = _mm256_mul_pd(r, r);
  __m256d ps = _mm256_set1_pd(kS[0]), pc = _mm256_set1_pd(kC[0]);
  for (int k = 1; k < 6; ++k) {
    ps = _mm256_fmadd_pd(ps, z, _mm256_set1_pd(kS[k]));
    pc = _mm256_fmadd_pd(pc, z, _mm256_set1_pd(kC[k]));
  }
  const __m256d sin_r = _mm256_fmadd_pd(_mm256_mul_pd(r, z), ps, r);
  const __m256d cos_r = _mm256_fmadd_pd(_mm256_mul_pd(z, z), pc,
                                        _mm256_fmadd_pd(_mm256_set1_pd(-0.5), z, _mm256_set1_pd(1.0)));
  // The quadrant n = j mod 4 in each 64-bit lane (j is an integer below 2^17 in magnitude here;
  // lanes out of range are replaced by the caller).
  const __m256i n = _mm256_cvtepi32_epi64(_mm256_cvtpd_epi32(j));
  const __m256i one = _mm256_set1_epi64x(1), two = _mm256_set1_epi64x(2);
  const __m256d swap = _mm256_castsi256_pd(_mm256_cmpeq_epi64(_mm256_and_si256(n, one), one));
  const __m256i sin_neg = _mm256_slli_epi64(_mm256_and_si256(n, two), 62);  // bit 1 -> the sign bit
  const __m256i cos_neg = _mm256_slli_epi64(_mm256_and_si256(_mm256_add_epi64(n, one), two), 62);
  const __m256d sv = _mm256_blendv_pd(sin_r, cos_r, swap), cv = _mm256_blendv_pd(cos_r, sin_r, swap);
  s = _mm256_xor_pd(sv, _mm256_castsi256_pd(sin_neg));
  c = _mm256_xor_pd(cv, _mm256_castsi256_pd(cos_neg));
  s = _mm256_blendv_pd(s, x, _mm256_cmp_pd(x, _mm256_setzero_pd(), _CMP_EQ_OQ));  // sin(-0) = -0, as the reference
}

}  // namespace

void sinCos(const VecN& x_in, VecN& s, VecN& c) {
  const VecN x = x_in;  // s or c may be x itself
  const __m256d limit = _mm256_set1_pd(kSinCosMaxArgument);
  const __m256d abs_mask = _mm256_castsi256_pd(_mm256_set1_epi64x(0x7fffffffffffffffLL));
  int out_of_range = 0;
  for (int h = 0; h < kNv; h += 4) {
    __m256d xv = _mm256_loadu_pd(&x[h]);
    // Lanes beyond the range (or NaN) are computed on 0 and replaced below.
    const __m256d ok = _mm256_cmp_pd(_mm256_and_pd(xv, abs_mask), limit, _CMP_LE_OQ);
    out_of_range |= (~_mm256_movemask_pd(ok) & 0xf) << h;
    xv = _mm256_and_pd(xv, ok);
    __m256d sv, cv;
    sinCos4(xv, sv, cv);
    _mm256_storeu_pd(&s[h], sv);
    _mm256_storeu_pd(&c[h], cv);
  }
  if (out_of_range)
    for (int i = 0; i < kNv; ++i)
      if (out_of_range & (1 << i)) {
        s[i] = std::sin(x[i]);
        c[i] = std::cos(x[i]);
      }
}

bool sinCosIsVectorized() { return true; }
#else
void sinCos(const VecN& x, VecN& s, VecN& c) { sinCosReference(x, s, c); }
bool sinCosIsVectorized() { return false; }
#endif

}  // namespace rhid
