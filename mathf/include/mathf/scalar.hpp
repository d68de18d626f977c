#pragma once
// Float constants, degree conversions and finite() for the probe path
// (DESIGN.md §3: float maths): the floor fusion and hal/sim stand on.
#include <bit>
#include <cstdint>

namespace mathf {

inline constexpr float kPi_f = 3.14159265358979f;
inline constexpr float kTwoPi_f = 6.28318530717959f;
inline constexpr float kDegPerRad_f = 57.2957795130823f;
inline constexpr float kRadPerDeg_f = 0.0174532925199433f;
inline constexpr float kG_mps2_f = 9.80665f;  ///< m/s^2 per g (DESIGN.md §4)
/// The loop's sample period, 1/204.8 s = 4.8828125 ms (DESIGN.md §4): every
/// filter's default dt_s.
inline constexpr float kTickDt_s_f = 1.0f / 204.8f;

inline constexpr float deg_to_rad(float deg) { return deg * kRadPerDeg_f; }
inline constexpr float rad_to_deg(float rad) { return rad * kDegPerRad_f; }

/// True if x is neither NaN nor +-Inf (works with -ffast-math off and on the M4).
/// A bit test instead of std::isfinite, so it also holds under
/// -ffinite-math-only. Inline: it guards nearly every filter input, and as an
/// out-of-line call it would be 3.7 % of the host replay.
inline bool finite(float x) {
  const auto bits = std::bit_cast<uint32_t>(x);
  return (bits & 0x7F800000u) != 0x7F800000u;
}

}  // namespace mathf
