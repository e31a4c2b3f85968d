#include "nullspace/models/sincos.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>

namespace nullspace::detail {
namespace {

// π/2 = kP1 + kP2 + kP3 + kP4 + O(2⁻¹⁵⁹); kP1..kP3 have 33 significant bits, so k·kPi is
// exact for |k| < 2²⁰ (|x| ≤ kSinCosFastLimit gives |k| < 2¹⁷).
constexpr double kP1 = 0x1.921fb54400000p+0;
constexpr double kP2 = 0x1.0b4611a600000p-34;
constexpr double kP3 = 0x1.3198a2e000000p-69;
constexpr double kP4 = 0x1.b839a252049c1p-104;
constexpr double kTwoOverPi = 0x1.45f306dc9c883p-1;
// Adding and subtracting 1.5·2⁵² rounds a double of magnitude < 2⁵¹ to the nearest integer.
constexpr double kRound = 0x1.8p52;

// Taylor coefficients: sine (−1)ʲ/(2j+1)!, cosine (−1)ʲ/(2j)!.
constexpr double kS3 = -1.0 / 6.0;
constexpr double kS5 = 1.0 / 120.0;
constexpr double kS7 = -1.0 / 5040.0;
constexpr double kS9 = 1.0 / 362880.0;
constexpr double kS11 = -1.0 / 39916800.0;
constexpr double kS13 = 1.0 / 6227020800.0;
constexpr double kS15 = -1.0 / 1307674368000.0;
constexpr double kS17 = 1.0 / 355687428096000.0;
constexpr double kC4 = 1.0 / 24.0;
constexpr double kC6 = -1.0 / 720.0;
constexpr double kC8 = 1.0 / 40320.0;
constexpr double kC10 = -1.0 / 3628800.0;
constexpr double kC12 = 1.0 / 479001600.0;
constexpr double kC14 = -1.0 / 87178291200.0;
constexpr double kC16 = 1.0 / 20922789888000.0;
constexpr double kC18 = -1.0 / 6402373705728000.0;

// a + b = s + e exactly (Knuth's two-sum; no magnitude precondition).
inline void two_sum(double a, double b, double& s, double& e) {
  s = a + b;
  const double bb = s - a;
  e = (a - (s - bb)) + (b - bb);
}

// |x| up to this takes the short reduction (|k| ≤ 5: every joint angle in practice).
constexpr double kShortLimit = 8.0;

// The loop over the angles, with one of two reductions of x to k·π/2 + (hi + lo):
// Short, for |x| ≤ kShortLimit: x − k·kP1 is exact (Sterbenz when k ≠ 0), k·kP2 is exact and
// two_sum keeps the rounding error of the difference, so hi + lo is good to |k|·2⁻¹²¹ absolute,
// far below an ulp of the smallest remainder there (6·10⁻¹⁷, at x = fl(π/2)).
// Long, for |x| ≤ kSinCosFastLimit: one more exact step (k·kP3) and its two_sum, good to
// ~2⁻¹⁰⁰·|k|·2⁻⁴⁸, below an ulp of the smallest remainder of any double there (6·10⁻¹⁹,
// at x = fl(29·π/2)).
template <bool kShort>
[[gnu::always_inline]] inline void sincos_loop(const double* __restrict x, double* __restrict s,
                                               double* __restrict c, int n) {
  for (int i = 0; i < n; ++i) {
    const double xi = x[i];
    // Quadrant k: x = k·π/2 + r with |r| ≤ π/4 (a little more where x·2/π rounds). After
    // adding 1.5·2⁵², the low mantissa bits of kr hold k in two's complement.
    const double kr = xi * kTwoOverPi + kRound;
    const double k = kr - kRound;
    const double r1 = xi - k * kP1;
    double hi, lo;
    if constexpr (kShort) {
      double e1;
      two_sum(r1, -(k * kP2), hi, e1);
      lo = e1 - (k * kP3 + k * kP4);
    } else {
      double a, e1, e2;
      two_sum(r1, -(k * kP2), a, e1);
      two_sum(a, -(k * kP3), hi, e2);
      lo = (e1 + e2) - k * kP4;
    }
    // |lo| is far below |hi|: hi + lo is the remainder without renormalisation.

    // Estrin's scheme: short dependency chains.
    const double z = hi * hi;
    const double z2 = z * z;
    const double z4 = z2 * z2;
    const double ps =
        (kS3 + z * kS5) + z2 * (kS7 + z * kS9) + z4 * ((kS11 + z * kS13) + z2 * (kS15 + z * kS17));
    const double pc =
        (kC4 + z * kC6) + z2 * (kC8 + z * kC10) + z4 * ((kC12 + z * kC14) + z2 * (kC16 + z * kC18));
    // sin(hi + lo) = hi + hi³·P(z) + lo·cos(hi) + O(lo²); the correction is < 0.09·|hi|.
    const double sin_r = hi + (hi * z * ps + lo * (1.0 - 0.5 * z));
    // cos(hi + lo) = 1 − z/2 + z²·Q(z) − hi·lo; the rounding error of w = 1 − z/2 is recovered
    // exactly ((1 − w) and ((1 − w) − z/2) are exact since w ∈ [0.69, 1]).
    const double hz = 0.5 * z;
    const double w = 1.0 - hz;
    const double cos_r = w + (((1.0 - w) - hz) + (z2 * pc - hi * lo));

    // sin x = ±(k odd ? cos r : sin r), negative when bit 1 of k is set; cos x = ±(k odd ?
    // sin r : cos r), negative when bit 1 of k + 1 is set. Bit operations, so the loop has no
    // branches and vectorises.
    const std::uint64_t kb = std::bit_cast<std::uint64_t>(kr);
    const std::uint64_t odd = std::uint64_t{0} - (kb & 1u);
    const std::uint64_t sin_bits = std::bit_cast<std::uint64_t>(sin_r);
    const std::uint64_t cos_bits = std::bit_cast<std::uint64_t>(cos_r);
    s[i] = std::bit_cast<double>(((cos_bits & odd) | (sin_bits & ~odd)) ^ ((kb & 2u) << 62));
    c[i] = std::bit_cast<double>(((sin_bits & odd) | (cos_bits & ~odd)) ^ (((kb + 1u) & 2u) << 62));
  }
}

// On x86-64 the loops are also compiled for AVX2 (four lanes instead of SSE2's two), chosen at
// load time by the CPU; the binary stays portable. No FMA: both versions do the same IEEE
// operations in the same order, so the results are identical bit for bit.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__AVX2__)
#define NULLSPACE_SINCOS_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define NULLSPACE_SINCOS_CLONES
#endif

NULLSPACE_SINCOS_CLONES void sincos_short(const double* x, double* s, double* c, int n) {
  sincos_loop<true>(x, s, c, n);
}
NULLSPACE_SINCOS_CLONES void sincos_long(const double* x, double* s, double* c, int n) {
  sincos_loop<false>(x, s, c, n);
}

// 1 if some |x[i]| exceeds limit or is NaN (compares the bit patterns: a reduction with no
// branches, which vectorises).
inline bool any_above(const double* x, int n, double limit) {
  constexpr std::uint64_t kAbs = ~(std::uint64_t{1} << 63);
  const std::uint64_t limit_bits = std::bit_cast<std::uint64_t>(limit);
  std::uint64_t over = 0;
  for (int i = 0; i < n; ++i) over |= (limit_bits - (std::bit_cast<std::uint64_t>(x[i]) & kAbs)) >> 63;
  return over != 0;
}

using Loop = void (*)(const double*, double*, double*, int);

// Runs the loop on whole groups of four angles, so no lane falls into a scalar remainder
// loop: the last group overlaps the one before it (its angles are computed twice, with the
// same results); fewer than four angles go through a padded copy.
inline void run_in_fours(Loop loop, const double* x, double* s, double* c, int n) {
  if (n >= 4) {
    const int whole = n & ~3;
    loop(x, s, c, whole);
    if (whole < n) loop(x + n - 4, s + n - 4, c + n - 4, 4);
    return;
  }
  alignas(32) double xb[4] = {};
  alignas(32) double sb[4];
  alignas(32) double cb[4];
  std::copy_n(x, n, xb);
  loop(xb, sb, cb, 4);
  std::copy_n(sb, n, s);
  std::copy_n(cb, n, c);
}

}  // namespace

void sincos_batch(const double* x, double* s, double* c, int n) {
  if (n <= 0) return;
  if (!any_above(x, n, kShortLimit)) {
    run_in_fours(sincos_short, x, s, c, n);
    return;
  }
  run_in_fours(sincos_long, x, s, c, n);
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(x[i]) <= kSinCosFastLimit)) {
      s[i] = std::sin(x[i]);
      c[i] = std::cos(x[i]);
    }
  }
}

}  // namespace nullspace::detail
