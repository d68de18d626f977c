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
/// log2(m) = (2/ln 2) * (s + s^3/3 + s^5/5 + s^7/7 + s^9/9), s = (m-1)/(m+1),
/// truncation error < 3e-9 relative. Cost: 1 div, 7 mul, 7 add, integer ops.
float log2_fast(float x);

/// 2^y for y in [-32, 100] (callers clamp). y = n + f with n = round(y),
/// |f| <= 1/2; 2^f by its degree-7 Taylor polynomial in f (coefficients
/// (ln 2)^k / k!), error < 6e-9 relative; 2^n added to the exponent bits.
/// Cost: 7 mul, 8 add, 2 conversions, integer ops.
float exp2_fast(float y);

}  // namespace detail

/// mu = 1 / (1 + v^b) with v = ((x - c)/a)^2, i.e. the generalized bell with
/// |u|^(2b) = (u^2)^b. Takes the precomputed v so the caller owns 1/a.
/// v < 2^-60: mu = 1 (v^b <= 2^-30 vanishes against 1 in float).
/// b*log2(v) > 100: mu = 0 (true value < 8e-31: no rule can be told apart
/// from "not firing" at that level). v NaN or Inf: mu = 0.
/// Cost: 2 div, 15 mul, 16 add/sub, 2 int<->float conversions, 4 compares.
float bell_of_square(float v, float b);

/// Convenience form of the same function: mu((x - c) * inv_a, b).
inline float bell(float x, float c, float inv_a, float b) {
  const float u = (x - c) * inv_a;
  return bell_of_square(u * u, b);
}

}  // namespace anfis
