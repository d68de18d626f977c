#pragma once
// Circular angle arithmetic in float for the probe path (DESIGN.md §3: every
// azimuth average, difference and filter innovation is circular).
//
// All functions are total: a non-finite input gives a defined finite result
// (documented per function) and never NaN/Inf.
#include <cstddef>
#include <cstdint>

#include "mathf/scalar.hpp"

namespace fusion {

// The float constants, degree conversions and finite() are mathf's
// (mathf/scalar.hpp); fusion names them as its own.
using mathf::deg_to_rad;
using mathf::finite;
using mathf::kDegPerRad_f;
using mathf::kG_mps2_f;
using mathf::kPi_f;
using mathf::kRadPerDeg_f;
using mathf::kTickDt_s_f;
using mathf::kTwoPi_f;
using mathf::rad_to_deg;

/// atan2(y, x) in radians, in [-pi, pi], within 3.5e-7 rad (2e-5 deg) of
/// the exact value for every finite input (1.3e-7 from the polynomial, the
/// rest float rounding of results near pi, where half an ulp is 1.2e-7),
/// and within 3.2e-7 relative for |y/x| <= 1 (small angles stay precise).
/// A degree-15 odd polynomial with P(0) = 1 (7 float coefficients: least
/// squares of (atan(t)/t - 1)/t^2 on Chebyshev nodes of t^2 in [0, 1],
/// reweighted towards minimax of the absolute error of atan, then checked in
/// float on 2 million points) after the reduction
/// t = min(|x|,|y|) / max(|x|,|y|). Why not std::atan2: the attitude fixes
/// take ~50 of them per tick, and glibc's float atan2 (which calls atanf)
/// would be 10 % of a host replay; newlib's is as slow on the M4, and with
/// every float caller on this one its atan2f and atanf (756 B) are not linked.
/// 2e-5 deg is three orders below the 0.01 deg the host and M4 builds are
/// compared to, and both builds use this same function.
/// Edge cases: (0, 0) gives 0; a -0 is treated as +0 (libm would give -pi
/// for (-0, -1): every caller here wraps the result, so the two agree);
/// NaN in gives NaN, and two infinite inputs give NaN (libm: +-pi/4, +-3pi/4).
float fast_atan2(float y, float x);

namespace detail {
/// wrap360_deg beyond one turn either way (fmod) and non-finite input.
float wrap360_far(float deg);
}  // namespace detail

/// Wrap to [0, 360). Exact for every finite input (fmod is exact); a tiny
/// negative input that would round to 360 returns 0. Non-finite input: 0.
/// The common cases, at most one turn out, are inline and bit-identical to
/// the fmod path (angles.cpp): in [360, 720) the one-turn subtraction is
/// exact (Sterbenz: the operands are within a factor of two), as fmod is; in
/// (-360, 0) fmod returns its input, so both paths add 360 to the same value
/// (-360 itself is left to fmod, which gives -0).
inline float wrap360_deg(float deg) {
  if (deg >= 0.0f && deg < 360.0f) return deg;
  if (deg > -360.0f && deg < 0.0f) {
    const float w = deg + 360.0f;
    return w >= 360.0f ? 0.0f : w;  // -tiny + 360 rounds to 360
  }
  if (deg >= 360.0f && deg < 720.0f) return deg - 360.0f;
  return detail::wrap360_far(deg);
}

/// Wrap to (-180, 180]. Non-finite input: 0.
inline float wrap180_deg(float deg) {
  const float w = wrap360_deg(deg);
  return w > 180.0f ? w - 360.0f : w;
}

/// Circular difference a - b in (-180, 180]: 1 - 359 = +2. Non-finite: 0.
/// Both are wrapped first: a - b of two huge finite angles could overflow or
/// lose everything; two values in [0, 360) differ by less than 360 exactly.
inline float circular_diff_deg(float a_deg, float b_deg) {
  if (!finite(a_deg) || !finite(b_deg)) return 0.0f;
  return wrap180_deg(wrap360_deg(a_deg) - wrap360_deg(b_deg));
}

/// Weighted circular mean by accumulating unit vectors (the mean direction
/// of sum w_i (cos a_i, sin a_i)). Used by SLF (thesis §4.1.2) to average the
/// seven azimuth sources: a weighted average of 359 and 1 is 0, not 180.
class CircularMean {
 public:
  void reset();
  /// Adds one angle with weight w >= 0. Non-finite or negative weights and
  /// non-finite angles are ignored and counted in rejected().
  void add(float angle_deg, float weight = 1.0f);
  /// Mean in [0, 360) and the mean resultant length R in [0, 1]
  /// (1 = all equal, 0 = balanced). Returns false (mean_deg = 0) when the sum
  /// of weights is 0 or R < kMinResultant (directions cancel: no mean exists).
  bool get(float& mean_deg, float* resultant = nullptr) const;
  float weight_sum() const { return w_; }
  uint32_t rejected() const { return rejected_; }

  static constexpr float kMinResultant = 1.0e-4f;

 private:
  float c_ = 0.0f, s_ = 0.0f, w_ = 0.0f;
  uint32_t rejected_ = 0;
};

/// One-call form of CircularMean over n angles and weights (weights may be
/// nullptr: equal weights). Same return convention.
bool circular_weighted_mean_deg(const float* angles_deg, const float* weights, std::size_t n,
                                float& mean_deg, float* resultant = nullptr);

/// Running mean and variance of an angle, for the KF's R from the first 1000
/// samples (§4.1.3). Welford's algorithm on circular differences from the
/// first sample, so a sequence dithering across 0/360 has the small variance
/// it really has. Valid while the spread stays well inside +-180 deg about
/// the first sample (true for a sensor at rest).
class CircularStats {
 public:
  void reset();
  void add(float angle_deg);  ///< non-finite input is ignored
  uint32_t count() const { return n_; }
  float mean_deg() const;      ///< [0, 360); 0 when empty
  float variance_deg2() const; ///< population variance; 0 when n < 2
  float stddev_deg() const;

 private:
  uint32_t n_ = 0;
  float ref_deg_ = 0.0f, mean_ = 0.0f, m2_ = 0.0f;
};

/// The same for a linear quantity (rates, inclination).
class LinearStats {
 public:
  void reset();
  void add(float x);  ///< non-finite input is ignored
  uint32_t count() const { return n_; }
  float mean() const { return mean_; }
  float variance() const;  ///< population variance; 0 when n < 2
  float stddev() const;

 private:
  uint32_t n_ = 0;
  float mean_ = 0.0f, m2_ = 0.0f;
};

}  // namespace fusion
