#include "fusion/angles.hpp"
#include "mathf/trig.hpp"

#include <cmath>
#include <cstring>

namespace fusion {

using mathf::sincos_rad;

namespace detail {

// The rest of wrap360_deg (angles.hpp has the in-line cases).
float wrap360_far(float deg) {
  if (!finite(deg)) return 0.0f;
  float w = std::fmod(deg, 360.0f);
  if (w < 0.0f) w += 360.0f;
  if (w >= 360.0f) w = 0.0f;  // -tiny + 360 rounds to 360
  return w;
}

}  // namespace detail

float fast_atan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float hi = ax > ay ? ax : ay, lo = ax > ay ? ay : ax;
  if (!(hi > 0.0f)) return hi == 0.0f ? 0.0f : hi;  // (0, 0), or NaN passed on
  const float t = lo / hi;  // [0, 1]; NaN when both are infinite
  const float s = t * t;
  // atan(t) = t P(t^2) on [0, 1], P(0) = 1 exactly: max error 1.3e-7 rad
  // and 3.2e-7 relative in float arithmetic (so small angles keep their
  // relative precision too: the float well path's doglegs use it).
  float p = -4.355398938e-03f;
  p = p * s + 2.304011211e-02f;
  p = p * s - 5.777355283e-02f;
  p = p * s + 9.794232249e-02f;
  p = p * s - 1.397658139e-01f;
  p = p * s + 1.996270418e-01f;
  p = p * s - 3.333165944e-01f;
  p = p * s + 1.0f;
  float a = t * p;
  if (ay > ax) a = 0.5f * kPi_f - a;  // the octant above the diagonal
  if (x < 0.0f) a = kPi_f - a;
  return y < 0.0f ? -a : a;
}

void CircularMean::reset() { *this = CircularMean{}; }

void CircularMean::add(float angle_deg, float weight) {
  if (!finite(angle_deg) || !finite(weight) || weight < 0.0f || weight > 1.0e30f) {
    ++rejected_;
    return;
  }
  float s = 0.0f, c = 0.0f;
  sincos_rad(deg_to_rad(wrap360_deg(angle_deg)), s, c);  // one call for both (sin_rad and cos_rad each make it)
  c_ += weight * c;
  s_ += weight * s;
  w_ += weight;
}

bool CircularMean::get(float& mean_deg, float* resultant) const {
  mean_deg = 0.0f;
  if (resultant != nullptr) *resultant = 0.0f;
  if (!(w_ > 0.0f) || !finite(w_) || !finite(c_) || !finite(s_)) return false;
  const float r = std::sqrt(c_ * c_ + s_ * s_) / w_;
  if (resultant != nullptr) *resultant = finite(r) ? (r > 1.0f ? 1.0f : r) : 0.0f;
  if (!(r >= kMinResultant)) return false;
  mean_deg = wrap360_deg(rad_to_deg(fast_atan2(s_, c_)));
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
