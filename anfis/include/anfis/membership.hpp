#pragma once
// Generalized bell membership function for the probe path (thesis §4.1.2,
// Fig 4.1.2 layer 1: "usually, the bell-shaped membership function"):
//
//     mu(x) = 1 / (1 + |(x - c) / a|^(2b))
//
// |u|^(2b) with a trained, non-integer b is computed as 2^(b * log2(u^2))
// with a float log2/exp2 pair of our own: basic float operations only (one
// division each, short polynomials), no libm call, no errno, no table, so the
// cost is fixed and the result identical on the host and on the Cortex-M4F.
// Accuracy: |relative error| of mu below ~1e-6 for b <= 16 (tested against
// double), well inside the 1e-5 fuzzylite cross-check.
//
// Every function here is total: it returns a finite value for every input,
// NaN and +-Inf included (DESIGN.md §3).
#include <bit>
#include <cstdint>

namespace anfis {

/// Allowed range of the bell slope b. b >= 0.5 keeps mu continuous with a
/// bounded derivative at the centre and lets tiny |u| short-cut to mu = 1;
/// the upper bound keeps the exponent 2b*log2|u| inside float range for any
/// clamped input. The trainer projects b into [0.5, 5] (tools/probe-train).
inline constexpr float kBellSlopeMin = 0.5f;
inline constexpr float kBellSlopeMax = 16.0f;

namespace detail {

/// log2(x) for finite normal x > 0 (callers guarantee it). Range reduction to
/// m in [sqrt(1/2), sqrt(2)), then the atanh series
/// log2(m) = (2/ln 2) * (s + s^3/3 + s^5/5 + s^7/7), s = (m-1)/(m+1),
/// truncation error < 4.2e-8 absolute. Cost: 1 div, 6 mul, 6 add, integer ops.
float log2_fast(float x);

/// 2^y for y in [-32, 100] (callers clamp). y = n + f with n = round(y),
/// |f| <= 1/2; 2^f by its degree-6 Taylor polynomial in f (coefficients
/// (ln 2)^k / k!), error < 1.2e-7 relative; 2^n added to the exponent bits.
/// Cost: 6 mul, 7 add, 2 conversions, integer ops.
float exp2_fast(float y);

// Inline pieces of bell_of_square (below): in the header so a model's
// evaluate() loop inlines them and keeps the constants in registers.
namespace inl {

inline constexpr double kLn2 = 0.69314718055994530942;

constexpr float exp2_coef(int k) {
  double c = 1.0;
  for (int i = 1; i <= k; ++i) c = c * kLn2 / static_cast<double>(i);
  return static_cast<float>(c);
}
inline constexpr float kE1 = exp2_coef(1), kE2 = exp2_coef(2), kE3 = exp2_coef(3), kE4 = exp2_coef(4),
                       kE5 = exp2_coef(5), kE6 = exp2_coef(6);
inline constexpr float kTwoOverLn2 = static_cast<float>(2.0 / kLn2);

inline float log2_inline(float x) {
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(x);
  // Subtracting sqrt(1/2)'s bit pattern splits x = 2^e m with m in
  // [sqrt(1/2), sqrt(2)) without a branch: e is the (arithmetic) high part of
  // the difference, and taking e off the exponent field leaves m.
  const auto off = static_cast<std::int32_t>(bits - 0x3F3504F3u);
  const std::int32_t e = off >> 23;
  const float m = std::bit_cast<float>(bits - (static_cast<std::uint32_t>(e) << 23));
  const float s = (m - 1.0f) / (m + 1.0f);  // |s| <= 0.1716
  const float s2 = s * s;
  // (2/ln2) * s * (1 + s2/3 + s2^2/5 + s2^3/7), Horner in s2. The next term,
  // s^9/9, is below 4.2e-8 in log2 (absolute) at |s| = 0.1716.
  const float p = 1.0f + s2 * (1.0f / 3.0f + s2 * (0.2f + s2 * (1.0f / 7.0f)));
  return static_cast<float>(e) + kTwoOverLn2 * s * p;
}

inline float exp2_inline(float y) {
  // y in [-32, 100]: y + 32.5 > 0, so truncation is floor(y + 0.5) = round(y).
  const int n = static_cast<int>(y + 32.5f) - 32;
  const float f = y - static_cast<float>(n);  // [-0.5, 0.5]
  // Degree 6: the remainder (f ln2)^7 / 7! is below 1.2e-7 (relative).
  const float p = 1.0f + f * (kE1 + f * (kE2 + f * (kE3 + f * (kE4 + f * (kE5 + f * kE6)))));
  // p in [0.70, 1.42]: adding n to the exponent field stays a normal float
  // for n in [-32, 100].
  const std::uint32_t bits = std::bit_cast<std::uint32_t>(p);
  const std::int32_t scaled = static_cast<std::int32_t>(bits) + n * (1 << 23);
  return std::bit_cast<float>(static_cast<std::uint32_t>(scaled));
}

}  // namespace inl

}  // namespace detail

/// mu = 1 / (1 + v^b) with v = ((x - c)/a)^2, i.e. the generalized bell with
/// |u|^(2b) = (u^2)^b. Takes the precomputed v so the caller owns 1/a.
/// v < 2^-60: mu = 1 (v^b <= 2^-30 vanishes against 1 in float).
/// b*log2(v) > 100: mu = 0 (true value < 8e-31: no rule can be told apart
/// from "not firing" at that level). v NaN or Inf: mu = 0.
/// Cost: 2 div, 13 mul, 14 add/sub, 2 int<->float conversions, 4 compares;
/// on the Cortex-M4F image 76 instructions as an out-of-line call (94 with
/// the degree 9/7 polynomials and log2/exp2 called), less inlined into a
/// model's loop (the SLF and SL-KF stage counts: bench/README.md).
inline float bell_of_square(float v, float b) {
  constexpr float kTiny = 8.6736174e-19f;  // 2^-60
  constexpr float kHuge = 3.40282347e38f;  // FLT_MAX
  if (!(v < kHuge)) return 0.0f;           // NaN or +Inf: far outside every MF
  if (v < kTiny) return 1.0f;              // at the centre (also catches v <= 0)
  const float y = b * detail::inl::log2_inline(v);  // log2 |u|^(2b)
  if (!(y <= 100.0f)) return 0.0f;  // (also NaN, from an invalid b)
  if (y < -32.0f) return 1.0f;  // |u|^(2b) < 2^-32: 1 + t == 1 in float
  return 1.0f / (1.0f + detail::inl::exp2_inline(y));
}


/// Convenience form of the same function: mu((x - c) * inv_a, b).
inline float bell(float x, float c, float inv_a, float b) {
  const float u = (x - c) * inv_a;
  return bell_of_square(u * u, b);
}

}  // namespace anfis
