// Deterministic elementary functions (see detmath.hpp): range reduction and
// Taylor/atanh series, IEEE basic operations only.
#include "probe_train/detmath.hpp"

#include <cmath>
#include <limits>

namespace probe_train::det {

namespace {

// ln 2 split so that k * kLn2Hi is exact for |k| < 2^11 (kLn2Hi has 32
// significant bits); kLn2Lo is the remainder.
constexpr double kLn2Hi = 6.93147180369123816490e-01;
constexpr double kLn2Lo = 1.90821492927058770002e-10;
constexpr double kInvLn2 = 1.44269504088896338700e+00;
// pi/2 split the same way.
constexpr double kPio2Hi = 1.57079632673412561417e+00;
constexpr double kPio2Lo = 6.07710050650619224932e-11;
constexpr double kTwoOverPi = 6.36619772367581382433e-01;

// 1/n, n = 0..14 (entry 0 unused): multiplications instead of divisions.
constexpr double kInverse[15] = {0.0,        1.0,        1.0 / 2.0,  1.0 / 3.0,  1.0 / 4.0,
                                 1.0 / 5.0,  1.0 / 6.0,  1.0 / 7.0,  1.0 / 8.0,  1.0 / 9.0,
                                 1.0 / 10.0, 1.0 / 11.0, 1.0 / 12.0, 1.0 / 13.0, 1.0 / 14.0};

double round_half_away(double v) { return v >= 0.0 ? std::floor(v + 0.5) : std::ceil(v - 0.5); }

// sin r and cos r for |r| <= pi/4, Taylor series to r^17 / r^18 (remainder
// < 1e-19).
double sin_kernel(double r) {
  const double r2 = r * r;
  double p = 1.0 / 355687428096000.0;          // 1/17!
  p = -1.0 / 1307674368000.0 + r2 * p;          // 1/15!
  p = 1.0 / 6227020800.0 + r2 * p;              // 1/13!
  p = -1.0 / 39916800.0 + r2 * p;               // 1/11!
  p = 1.0 / 362880.0 + r2 * p;                  // 1/9!
  p = -1.0 / 5040.0 + r2 * p;                   // 1/7!
  p = 1.0 / 120.0 + r2 * p;                     // 1/5!
  p = -1.0 / 6.0 + r2 * p;                      // 1/3!
  return r + r * r2 * p;
}
double cos_kernel(double r) {
  const double r2 = r * r;
  double p = 1.0 / 6402373705728000.0;         // 1/18!
  p = -1.0 / 20922789888000.0 + r2 * p;         // 1/16!
  p = 1.0 / 87178291200.0 + r2 * p;             // 1/14!
  p = -1.0 / 479001600.0 + r2 * p;              // 1/12!
  p = 1.0 / 3628800.0 + r2 * p;                 // 1/10!
  p = -1.0 / 40320.0 + r2 * p;                  // 1/8!
  p = 1.0 / 720.0 + r2 * p;                     // 1/6!
  p = -1.0 / 24.0 + r2 * p;                     // 1/4!
  p = 0.5 + r2 * p;                             // 1/2!
  return 1.0 - r2 * p;
}

}  // namespace

double exp(double x) {
  if (std::isnan(x)) return x;
  if (x > 709.78) return std::numeric_limits<double>::infinity();
  if (x < -745.2) return 0.0;
  const double k = round_half_away(x * kInvLn2);
  const double r = (x - k * kLn2Hi) - k * kLn2Lo;  // |r| <= 0.347
  // e^r = sum r^n/n!, n = 0..14 (remainder < 3e-19), nested as
  // 1 + r(1 + r/2 (1 + r/3 (... (1 + r/14)))).
  double q = 1.0;
  for (int n = 14; n >= 1; --n) q = 1.0 + r * q * kInverse[n];
  return std::ldexp(q, static_cast<int>(k));
}

double log(double x) {
  if (std::isnan(x) || x < 0.0) return std::numeric_limits<double>::quiet_NaN();
  if (x == 0.0) return -std::numeric_limits<double>::infinity();
  if (std::isinf(x)) return x;
  int e = 0;
  double m = std::frexp(x, &e);  // [0.5, 1), exact
  if (m < 0.70710678118654752440) {
    m *= 2.0;
    e -= 1;
  }
  const double s = (m - 1.0) / (m + 1.0);  // |s| <= 0.1716
  const double s2 = s * s;
  // ln m = 2 (s + s^3/3 + ... + s^23/23), remainder < 1e-19.
  double p = 1.0 / 23.0;
  for (int k = 21; k >= 1; k -= 2) p = 1.0 / static_cast<double>(k) + s2 * p;
  const double de = static_cast<double>(e);
  return (de * kLn2Hi + 2.0 * s * p) + de * kLn2Lo;
}

double pow(double x, double p) {
  if (x == 0.0) return p > 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return exp(p * log(x));
}

double sin(double x) {
  const double k = round_half_away(x * kTwoOverPi);
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const long q = static_cast<long>(k) & 3L;
  switch (q) {
    case 0: return sin_kernel(r);
    case 1: return cos_kernel(r);
    case 2: return -sin_kernel(r);
    default: return -cos_kernel(r);
  }
}

double cos(double x) {
  const double k = round_half_away(x * kTwoOverPi);
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const long q = static_cast<long>(k) & 3L;
  switch (q) {
    case 0: return cos_kernel(r);
    case 1: return -sin_kernel(r);
    case 2: return -cos_kernel(r);
    default: return sin_kernel(r);
  }
}

double tanh(double x) {
  if (std::isnan(x)) return x;
  const double ax = x < 0.0 ? -x : x;
  if (ax > 40.0) return x < 0.0 ? -1.0 : 1.0;
  const double e = exp(-2.0 * ax);
  const double t = (1.0 - e) / (1.0 + e);
  return x < 0.0 ? -t : t;
}

}  // namespace probe_train::det
