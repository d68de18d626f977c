#include "fusion/angles.hpp"

#include <cmath>
#include <cstring>

namespace fusion {

bool finite(float x) {
  // Bit test instead of std::isfinite, so it also holds under -ffinite-math-only.
  uint32_t bits = 0;
  std::memcpy(&bits, &x, sizeof bits);
  return (bits & 0x7F800000u) != 0x7F800000u;
}

float wrap360_deg(float deg) {
  // Fast paths, bit-identical to the fmod path below: nearly every angle is
  // at most one turn out, and newlib's fmodf (a bit-by-bit remainder loop)
  // was a large part of the M4's per-tick cost. In [360, 720) the one-turn
  // subtraction is exact (Sterbenz: the operands are within a factor of
  // two), as fmod is; in (-360, 0) fmod returns its
  // input, so both paths add 360 to the same value (-360 itself is left to
  // fmod, which gives -0).
  if (deg >= 0.0f && deg < 360.0f) return deg;
  if (deg > -360.0f && deg < 0.0f) {
    const float w = deg + 360.0f;
    return w >= 360.0f ? 0.0f : w;  // -tiny + 360 rounds to 360
  }
  if (deg >= 360.0f && deg < 720.0f) return deg - 360.0f;
  if (!finite(deg)) return 0.0f;
  float w = std::fmod(deg, 360.0f);
  if (w < 0.0f) w += 360.0f;
  if (w >= 360.0f) w = 0.0f;  // -tiny + 360 rounds to 360
  return w;
}

float wrap180_deg(float deg) {
  const float w = wrap360_deg(deg);
  return w > 180.0f ? w - 360.0f : w;
}

float circular_diff_deg(float a_deg, float b_deg) {
  if (!finite(a_deg) || !finite(b_deg)) return 0.0f;
  // Wrap both first: a - b of two huge finite angles could overflow or lose
  // everything; two values in [0, 360) differ by less than 360 exactly.
  return wrap180_deg(wrap360_deg(a_deg) - wrap360_deg(b_deg));
}

void CircularMean::reset() { *this = CircularMean{}; }

void CircularMean::add(float angle_deg, float weight) {
  if (!finite(angle_deg) || !finite(weight) || weight < 0.0f || weight > 1.0e30f) {
    ++rejected_;
    return;
  }
  const float a = deg_to_rad(wrap360_deg(angle_deg));
  c_ += weight * std::cos(a);
  s_ += weight * std::sin(a);
  w_ += weight;
}

bool CircularMean::get(float& mean_deg, float* resultant) const {
  mean_deg = 0.0f;
  if (resultant != nullptr) *resultant = 0.0f;
  if (!(w_ > 0.0f) || !finite(w_) || !finite(c_) || !finite(s_)) return false;
  const float r = std::sqrt(c_ * c_ + s_ * s_) / w_;
  if (resultant != nullptr) *resultant = finite(r) ? (r > 1.0f ? 1.0f : r) : 0.0f;
  if (!(r >= kMinResultant)) return false;
  mean_deg = wrap360_deg(rad_to_deg(std::atan2(s_, c_)));
  return true;
}

bool circular_weighted_mean_deg(const float* angles_deg, const float* weights, std::size_t n,
                                float& mean_deg, float* resultant) {
  CircularMean m;
  if (angles_deg != nullptr) {
    for (std::size_t i = 0; i < n; ++i) m.add(angles_deg[i], weights != nullptr ? weights[i] : 1.0f);
  }
  return m.get(mean_deg, resultant);
}

void CircularStats::reset() { *this = CircularStats{}; }

void CircularStats::add(float angle_deg) {
  if (!finite(angle_deg)) return;
  if (n_ == 0) ref_deg_ = wrap360_deg(angle_deg);
  const float d = circular_diff_deg(angle_deg, ref_deg_);
  ++n_;
  const float delta = d - mean_;
  mean_ += delta / static_cast<float>(n_);
  m2_ += delta * (d - mean_);
}

float CircularStats::mean_deg() const { return n_ == 0 ? 0.0f : wrap360_deg(ref_deg_ + mean_); }
float CircularStats::variance_deg2() const { return n_ < 2 ? 0.0f : m2_ / static_cast<float>(n_); }
float CircularStats::stddev_deg() const { return std::sqrt(variance_deg2()); }

void LinearStats::reset() { *this = LinearStats{}; }

void LinearStats::add(float x) {
  if (!finite(x)) return;
  ++n_;
  const float delta = x - mean_;
  mean_ += delta / static_cast<float>(n_);
  m2_ += delta * (x - mean_);
}

float LinearStats::variance() const { return n_ < 2 ? 0.0f : m2_ / static_cast<float>(n_); }
float LinearStats::stddev() const { return std::sqrt(variance()); }

}  // namespace fusion
