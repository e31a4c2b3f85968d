// The batch sine/cosine of forward kinematics against long-double references (glibc's sinl /
// cosl, 64-bit mantissa) and against std::sin / std::cos: within one ulp everywhere on the
// fast path, exactly the libm value on the fallback path.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include "nullspace/models/sincos.hpp"

namespace nullspace {
namespace {

// |a − ref| in units of the double spacing at ref (ref exact to ~2⁻⁶⁴ relative).
double ulp_error(double a, long double ref) {
  const double r = static_cast<double>(ref);
  const double spacing = std::nextafter(std::abs(r), std::numeric_limits<double>::infinity()) - std::abs(r);
  return static_cast<double>(std::abs(static_cast<long double>(a) - ref) / spacing);
}

struct MaxError {
  double sin_vs_true = 0, cos_vs_true = 0, sin_vs_std = 0, cos_vs_std = 0;
  double worst_x = 0;
};

MaxError check(const std::vector<double>& x) {
  std::vector<double> s(x.size()), c(x.size());
  detail::sincos_batch(x.data(), s.data(), c.data(), static_cast<int>(x.size()));
  MaxError m;
  for (std::size_t i = 0; i < x.size(); ++i) {
    const long double xl = x[i];
    const double es = ulp_error(s[i], std::sin(xl));
    const double ec = ulp_error(c[i], std::cos(xl));
    if (es > m.sin_vs_true || ec > m.cos_vs_true) m.worst_x = x[i];
    m.sin_vs_true = std::max(m.sin_vs_true, es);
    m.cos_vs_true = std::max(m.cos_vs_true, ec);
    m.sin_vs_std = std::max(m.sin_vs_std, ulp_error(s[i], std::sin(x[i])));
    m.cos_vs_std = std::max(m.cos_vs_std, ulp_error(c[i], std::cos(x[i])));
  }
  return m;
}

void expect_within_one_ulp(const std::vector<double>& x, const char* what) {
  const MaxError m = check(x);
  // Below one ulp of the true value, so either the correctly rounded double or its neighbour.
  EXPECT_LT(m.sin_vs_true, 1.0) << what << " worst x = " << m.worst_x;
  EXPECT_LT(m.cos_vs_true, 1.0) << what << " worst x = " << m.worst_x;
  EXPECT_LE(m.sin_vs_std, 1.0) << what;
  EXPECT_LE(m.cos_vs_std, 1.0) << what;
  std::printf("%s: max error sin %.3f ulp, cos %.3f ulp (vs std:: %.3f, %.3f)\n", what, m.sin_vs_true,
              m.cos_vs_true, m.sin_vs_std, m.cos_vs_std);
}

std::vector<double> uniform(double lo, double hi, int n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> d(lo, hi);
  std::vector<double> x(n);
  for (double& v : x) v = d(rng);
  return x;
}

TEST(SinCosBatch, JointRange) {
  expect_within_one_ulp(uniform(-2 * M_PI, 2 * M_PI, 1 << 20, 1), "[-2pi, 2pi]");
}

TEST(SinCosBatch, SmallArguments) {
  std::vector<double> x;
  for (double v = 1e-300; v < 1.0; v *= 1.37) {
    x.push_back(v);
    x.push_back(-v);
  }
  expect_within_one_ulp(x, "tiny to 1");
}

TEST(SinCosBatch, WiderRanges) {
  expect_within_one_ulp(uniform(-100.0, 100.0, 1 << 18, 2), "[-100, 100]");
  expect_within_one_ulp(uniform(-detail::kSinCosFastLimit, detail::kSinCosFastLimit, 1 << 18, 3),
                        "[-1e5, 1e5]");
}

// The doubles nearest the multiples of π/2, where the reduction cancels most digits; one call
// per multiple, so the small ones take the short reduction (all |x| ≤ 8) and the others the
// long one. Includes fl(29·π/2), the double nearest a multiple of π/2 below 10⁵.
TEST(SinCosBatch, NearMultiplesOfHalfPi) {
  const long double half_pi = 1.570796326794896619231321691639751442L;
  std::vector<long long> ks;
  for (long long k = -80; k <= 80; ++k) ks.push_back(k);
  for (long long k = 81; k < 60000; k = k * 3 / 2) {
    ks.push_back(k);
    ks.push_back(-k);
  }
  MaxError worst;
  for (long long k : ks) {
    double v = static_cast<double>(k * half_pi);
    if (std::abs(v) > detail::kSinCosFastLimit) continue;
    std::vector<double> x;
    for (int step = 0; step < 3; ++step) v = std::nextafter(v, -INFINITY);
    for (int step = 0; step < 7; ++step) {
      if (std::abs(v) <= 8.0 || std::abs(k) > 5) x.push_back(v);
      v = std::nextafter(v, INFINITY);
    }
    const MaxError m = check(x);
    EXPECT_LT(m.sin_vs_true, 1.0) << "k = " << k << " worst x = " << m.worst_x;
    EXPECT_LT(m.cos_vs_true, 1.0) << "k = " << k << " worst x = " << m.worst_x;
    worst.sin_vs_true = std::max(worst.sin_vs_true, m.sin_vs_true);
    worst.cos_vs_true = std::max(worst.cos_vs_true, m.cos_vs_true);
  }
  std::printf("near k pi/2: max error sin %.3f ulp, cos %.3f ulp\n", worst.sin_vs_true, worst.cos_vs_true);
}

TEST(SinCosBatch, FallbackAndSpecialValues) {
  const std::vector<double> x = {0.0, -0.0, 1e5 + 1, -3e5, 1e10, 1e300, -1e300, INFINITY, -INFINITY, NAN};
  std::vector<double> s(x.size()), c(x.size());
  detail::sincos_batch(x.data(), s.data(), c.data(), static_cast<int>(x.size()));
  EXPECT_EQ(s[0], 0.0);
  EXPECT_EQ(c[0], 1.0);
  EXPECT_EQ(s[1], 0.0);
  EXPECT_EQ(c[1], 1.0);
  for (std::size_t i = 2; i < x.size(); ++i) {
    if (std::isnan(std::sin(x[i]))) {
      EXPECT_TRUE(std::isnan(s[i]) && std::isnan(c[i])) << x[i];
    } else {
      EXPECT_EQ(s[i], std::sin(x[i])) << x[i];
      EXPECT_EQ(c[i], std::cos(x[i])) << x[i];
    }
  }
}

// Every length (vector bodies and scalar tails) gives the same values as one at a time.
TEST(SinCosBatch, LengthsAgreeElementwise) {
  const std::vector<double> x = uniform(-7.0, 7.0, 33, 4);
  for (int n = 0; n <= 33; ++n) {
    std::vector<double> s(n + 1, 42.0), c(n + 1, 42.0);
    detail::sincos_batch(x.data(), s.data(), c.data(), n);
    for (int i = 0; i < n; ++i) {
      double s1, c1;
      detail::sincos_batch(&x[i], &s1, &c1, 1);
      EXPECT_EQ(s[i], s1);
      EXPECT_EQ(c[i], c1);
    }
    EXPECT_EQ(s[n], 42.0) << "wrote past n";
    EXPECT_EQ(c[n], 42.0) << "wrote past n";
  }
}

}  // namespace
}  // namespace nullspace
