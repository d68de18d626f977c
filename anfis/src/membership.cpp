// Generalized bell membership function and its float log2/exp2 (see
// membership.hpp for the accuracy and cost of each).
#include "anfis/membership.hpp"

#include <bit>
#include <cstdint>

namespace anfis {
namespace detail {

namespace {

constexpr double kLn2 = 0.69314718055994530942;

// 2^f = sum_k (ln 2)^k / k! * f^k, k = 0..7 (Taylor series of e^(f ln 2)).
constexpr float exp2_coef(int k) {
  double c = 1.0;
  for (int i = 1; i <= k; ++i) c = c * kLn2 / static_cast<double>(i);
  return static_cast<float>(c);
}
constexpr float kE1 = exp2_coef(1), kE2 = exp2_coef(2), kE3 = exp2_coef(3), kE4 = exp2_coef(4),
                kE5 = exp2_coef(5), kE6 = exp2_coef(6), kE7 = exp2_coef(7);

constexpr float kTwoOverLn2 = static_cast<float>(2.0 / kLn2);
constexpr float kSqrt2 = 1.41421356f;

}  // namespace

float log2_fast(float x) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  int e = static_cast<int>((bits >> 23) & 0xFFu) - 127;
  float m = std::bit_cast<float>((bits & 0x007FFFFFu) | 0x3F800000u);  // [1, 2)
  if (m > kSqrt2) {
    m *= 0.5f;
    e += 1;
  }
  const float s = (m - 1.0f) / (m + 1.0f);  // |s| <= 0.1716
  const float s2 = s * s;
  // (2/ln2) * s * (1 + s2/3 + s2^2/5 + s2^3/7 + s2^4/9), Horner in s2.
  const float p = 1.0f + s2 * (1.0f / 3.0f + s2 * (0.2f + s2 * (1.0f / 7.0f + s2 * (1.0f / 9.0f))));
  return static_cast<float>(e) + kTwoOverLn2 * s * p;
}

float exp2_fast(float y) {
  // y in [-32, 100]: y + 32.5 > 0, so truncation is floor(y + 0.5) = round(y).
  const int n = static_cast<int>(y + 32.5f) - 32;
  const float f = y - static_cast<float>(n);  // [-0.5, 0.5]
  const float p =
      1.0f + f * (kE1 + f * (kE2 + f * (kE3 + f * (kE4 + f * (kE5 + f * (kE6 + f * kE7))))));
  // p in [0.70, 1.42]: adding n to the exponent field stays a normal float
  // for n in [-32, 100].
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(p);
  const std::int32_t scaled = static_cast<std::int32_t>(bits) + n * (1 << 23);
  return std::bit_cast<float>(static_cast<std::uint32_t>(scaled));
}

}  // namespace detail

float bell_of_square(float v, float b) {
  constexpr float kTiny = 8.6736174e-19f;  // 2^-60
  constexpr float kHuge = 3.40282347e38f;  // FLT_MAX
  if (!(v < kHuge)) return 0.0f;           // NaN or +Inf: far outside every MF
  if (v < kTiny) return 1.0f;              // at the centre (also catches v <= 0)
  const float y = b * detail::log2_fast(v);  // log2 |u|^(2b)
  if (!(y <= 100.0f)) return 0.0f;  // (also NaN, from an invalid b)
  if (y < -32.0f) return 1.0f;  // |u|^(2b) < 2^-32: 1 + t == 1 in float
  return 1.0f / (1.0f + detail::exp2_fast(y));
}

}  // namespace anfis
