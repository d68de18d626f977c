#pragma once
// Float sine, cosine and tangent for the probe path (DESIGN.md §3: float
// maths, never a heap, no exceptions). Header-only, so the simulated chips'
// built-in source (hal/sim) uses the same functions as fusion's filters and
// the host build matches the M4 image.
//
// More: mathf/README.md "Header notes", trig.hpp.
#include <cmath>
#include <cstdint>

namespace mathf {

namespace trig_detail {
inline constexpr float kTwoOverPi = 0.636619772367581343f;
inline constexpr float kPio2Hi = 1.5703125f;                    // 12 bits
inline constexpr float kPio2Mid = 4.837512969970703125e-4f;     // 12 bits
inline constexpr float kPio2Lo = 7.549790126404332e-8f;         // the rest
inline constexpr float kTwoPi = 6.28318530717958648f;
inline constexpr float kReduceMax = 6000.0f;
}  // namespace trig_detail

/// sin x and cos x (x in rad); both NaN for a non-finite x. Not inlined:
/// one copy in the image (inlined at its ~30 call sites it cost 3 KB).
[[gnu::noinline]] inline void sincos_rad(float x, float& s, float& c) {
  using namespace trig_detail;
  if (!(std::fabs(x) <= 3.40282347e38f)) {  // NaN or +-Inf
    s = c = x - x;
    return;
  }
  if (!(std::fabs(x) <= kReduceMax)) x = std::fmod(x, kTwoPi);
  const float q = x * kTwoOverPi;
  const int32_t k = static_cast<int32_t>(q + (q >= 0.0f ? 0.5f : -0.5f));
  const float kf = static_cast<float>(k);
  const float r = ((x - kf * kPio2Hi) - kf * kPio2Mid) - kf * kPio2Lo;
  const float z = r * r;
  const float sr = r + r * z * (-0.166666672f + z * (8.33332818e-3f + z * (-1.98390451e-4f + z * 2.71602858e-6f)));
  const float cr =
      1.0f - 0.5f * z + z * z * (4.16666679e-2f + z * (-1.38888834e-3f + z * (2.47995213e-5f + z * -2.72103591e-7f)));
  switch (static_cast<uint32_t>(k) & 3u) {  // two's complement: k = -1 is quadrant 3
    case 0u:
      s = sr;
      c = cr;
      break;
    case 1u:
      s = cr;
      c = -sr;
      break;
    case 2u:
      s = -sr;
      c = -cr;
      break;
    default:
      s = -cr;
      c = sr;
      break;
  }
}

inline float sin_rad(float x) {
  float s, c;
  sincos_rad(x, s, c);
  return s;
}

inline float cos_rad(float x) {
  float s, c;
  sincos_rad(x, s, c);
  return c;
}

/// sin x / cos x (+-Inf only where the reduced cosine is exactly 0).
inline float tan_rad(float x) {
  float s, c;
  sincos_rad(x, s, c);
  return s / c;
}

}  // namespace mathf
