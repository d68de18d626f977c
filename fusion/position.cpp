#include "fusion/position.hpp"
#include "mathf/trig.hpp"

#include <cmath>

namespace fusion {

using mathf::sincos_rad;
using mathf::sin_rad;
using mathf::cos_rad;

namespace {

float safe_deg(float v) { return finite(v) ? v : 0.0f; }

}  // namespace

Vec3f arm_direction(float inclination_deg, float azimuth_deg) {
  const float ty = deg_to_rad(safe_deg(inclination_deg)), tz = deg_to_rad(wrap360_deg(azimuth_deg));
  float sy = 0.0f, cy = 0.0f, sz = 0.0f, cz = 0.0f;
  sincos_rad(ty, sy, cy);
  sincos_rad(tz, sz, cz);
  return {sy * cz, sy * sz, -cy};
}

RigAxes rig_axes(float inclination_deg, float azimuth_deg) {
  const float ty = deg_to_rad(safe_deg(inclination_deg)), tz = deg_to_rad(wrap360_deg(azimuth_deg));
  // One sincos per angle (sin_rad and cos_rad each compute both).
  float sy = 0.0f, cy = 0.0f, sz = 0.0f, cz = 0.0f;
  sincos_rad(ty, sy, cy);
  sincos_rad(tz, sz, cz);
  RigAxes a;
  a.x_s = {sy * cz, sy * sz, -cy};
  a.y_s = {sz, -cz, 0.0f};
  a.z_s = {-cy * cz, -cy * sz, -sy};
  return a;
}

Vec3f kinematic_accel_ned_mps2(const Vec3f& f_g, const RigAxes& ax) {
  const Vec3f f_ned = f_g.x * ax.x_s + f_g.y * ax.y_s + f_g.z * ax.z_s;
  return {kG_mps2_f * f_ned.x, kG_mps2_f * f_ned.y, kG_mps2_f * (f_ned.z + 1.0f)};
}

float along_arm_accel_mps2(float fx_g, float inclination_deg) {
  return kG_mps2_f * (fx_g - cos_rad(deg_to_rad(safe_deg(inclination_deg))));
}

float angular_arc_rad(float inc0_deg, float azi0_deg, float inc1_deg, float azi1_deg) {
  const float dty = deg_to_rad(safe_deg(inc1_deg) - safe_deg(inc0_deg));
  const float dtz = deg_to_rad(circular_diff_deg(azi1_deg, azi0_deg));
  const float s = sin_rad(deg_to_rad(0.5f * (safe_deg(inc0_deg) + safe_deg(inc1_deg))));
  const float arc = std::sqrt(dty * dty + s * s * dtz * dtz);
  return finite(arc) ? arc : 0.0f;
}

float chord_angle_rad(const Vec3f& u0, const Vec3f& u1) {
  float h = 0.5f * norm(u1 - u0);
  if (!finite(h)) return 0.0f;
  if (h > 1.0f) h = 1.0f;
  return 2.0f * std::asin(h);
}

bool radius_from_arc(float ds_m, float arc_rad, float min_arc_rad, float& rho_m) {
  rho_m = 0.0f;
  if (!finite(ds_m) || !finite(arc_rad) || !(arc_rad >= min_arc_rad) || !(arc_rad > 0.0f)) return false;
  const float r = std::fabs(ds_m) / arc_rad;
  if (!finite(r)) return false;
  rho_m = r;
  return true;
}

bool radius_single_acc(float ax_mps2, float w2, float min_w2, float& rho_m) {
  rho_m = 0.0f;
  if (!finite(ax_mps2) || !finite(w2) || !(w2 >= min_w2) || !(w2 > 0.0f)) return false;
  const float r = -ax_mps2 / w2;
  if (!finite(r) || r < 0.0f) return false;
  rho_m = r;
  return true;
}

bool radius_dual_acc(float ax_a, float ax_b, float d_m, float min_diff, float& rho_m) {
  rho_m = 0.0f;
  const float diff = ax_b - ax_a;
  if (!finite(ax_a) || !finite(diff) || !finite(d_m) || !(std::fabs(diff) >= min_diff) || diff == 0.0f) {
    return false;
  }
  const float r = d_m * ax_a / diff;
  if (!finite(r) || r < 0.0f) return false;
  rho_m = r;
  return true;
}

float perpendicular_rate2_radps2(float inclination_deg, float azimuth_rate_dps, float inclination_rate_dps) {
  const float s = sin_rad(deg_to_rad(safe_deg(inclination_deg)));
  const float wy = deg_to_rad(safe_deg(inclination_rate_dps)), wz = deg_to_rad(safe_deg(azimuth_rate_dps)) * s;
  const float w2 = wy * wy + wz * wz;
  return finite(w2) ? w2 : 0.0f;
}

void KahanVec3::add(const Vec3f& d) {
  if (!finite(d)) return;
  auto step = [](float& sum, float& c, float v) {
    const float y = v - c;
    const float t = sum + y;
    c = (t - sum) - y;
    sum = t;
    if (!finite(sum)) {  // saturate rather than produce Inf
      sum = sum > 0.0f ? 3.0e38f : -3.0e38f;
      c = 0.0f;
    }
  };
  step(sum_.x, c_.x, d.x);
  step(sum_.y, c_.y, d.y);
  step(sum_.z, c_.z, d.z);
}

void RadiusEstimator::init(const Settings& s) {
  s_ = s;
  if (!finite(s_.prior_m) || s_.prior_m < 0.0f) s_.prior_m = 0.0f;
  if (!finite(s_.rho_max_m) || s_.rho_max_m <= 0.0f) s_.rho_max_m = 1000.0f;
  if (s_.prior_m > s_.rho_max_m) s_.prior_m = s_.rho_max_m;
  if (!finite(s_.min_info) || s_.min_info < 0.0f) s_.min_info = 0.0f;
  if (!finite(s_.memory) || s_.memory < 0.0f) s_.memory = 0.0f;
  if (!finite(s_.gate_fraction) || s_.gate_fraction < 0.0f) s_.gate_fraction = 0.0f;
  if (!finite(s_.gate_after_info) || s_.gate_after_info < 0.0f) s_.gate_after_info = 0.0f;
  gated_ = 0;
  sxy_ = sxx_ = 0.0f;
  rho_ = s_.prior_m;
  estimated_ = false;
  rejected_ = 0;
}

void RadiusEstimator::add(float y, float x) {
  const float xy = x * y, xx = x * x;
  if (!finite(xy) || !finite(xx) || xx > 1.0e30f) {
    ++rejected_;
    return;
  }
  if (xx == 0.0f) return;
  if (estimated_ && s_.gate_fraction > 0.0f && sxx_ >= s_.gate_after_info &&
      std::fabs(y - rho_ * x) > s_.gate_fraction * rho_ * std::fabs(x)) {
    ++gated_;
    return;
  }
  if (s_.memory > 0.0f) {
    // Forget in proportion to the new excitation: lambda = M / (M + x^2).
    const float lambda = s_.memory / (s_.memory + xx);
    sxy_ *= lambda;
    sxx_ *= lambda;
  }
  sxy_ += xy;
  sxx_ += xx;
  if (sxx_ > 0.0f && sxx_ >= s_.min_info && sxx_ > 1.0e-30f) {
    float r = sxy_ / sxx_;
    if (!finite(r) || r < 0.0f) r = 0.0f;
    rho_ = r > s_.rho_max_m ? s_.rho_max_m : r;
    estimated_ = true;
  }
}

void DualAccRadius::init(float prior_m, float d_m, float min_info, float rho_max_m) {
  sxx_ = syy_ = sxy_ = 0.0f;
  d_m_ = finite(d_m) && d_m > 0.0f ? d_m : 0.6f;
  min_info_ = finite(min_info) && min_info >= 0.0f ? min_info : 0.0f;
  rho_max_m_ = finite(rho_max_m) && rho_max_m > 0.0f ? rho_max_m : 1000.0f;
  rho_ = finite(prior_m) && prior_m >= 0.0f ? (prior_m < rho_max_m_ ? prior_m : rho_max_m_) : 0.0f;
  estimated_ = false;
}

void DualAccRadius::add(float a_a, float a_b) {
  const float xx = a_b * a_b, yy = a_a * a_a, xy = a_a * a_b;
  if (!finite(xx) || !finite(yy) || !finite(xy) || xx > 1.0e12f || yy > 1.0e12f) return;
  sxx_ += xx;
  syy_ += yy;
  sxy_ += xy;
  if (sxx_ < min_info_ || !(sxy_ > 0.0f)) return;
  // Deming regression, error variance ratio 1: k = (Syy - Sxx + sqrt((Syy - Sxx)^2 + 4 Sxy^2)) / (2 Sxy).
  const float d = syy_ - sxx_;
  const float k = (d + std::sqrt(d * d + 4.0f * sxy_ * sxy_)) / (2.0f * sxy_);
  if (!finite(k) || k <= 0.0f) return;
  float r = k < 1.0f ? d_m_ * k / (1.0f - k) : rho_max_m_;
  if (!finite(r) || r > rho_max_m_) r = rho_max_m_;
  rho_ = r;
  estimated_ = true;
}

void DoubleIntegrator::reset(const Vec3f& pos) {
  pos_.reset(finite(pos) ? pos : Vec3f{});
  vel_ = Vec3f{};
  acc_prev_ = Vec3f{};
  have_prev_ = false;
  rejected_ = 0;
}

void DoubleIntegrator::update(const Vec3f& a_in, float dt_s) {
  if (!finite(a_in) || !finite(dt_s) || !(dt_s > 0.0f) || dt_s > 1.0f || max_abs(a_in) > 1.0e4f) {
    ++rejected_;
    return;
  }
  const Vec3f a0 = have_prev_ ? acc_prev_ : a_in;
  const Vec3f v1 = vel_ + (0.5f * dt_s) * (a0 + a_in);  // trapezoid
  const Vec3f step = (0.5f * dt_s) * (vel_ + v1);
  if (!finite(v1) || !finite(step)) {
    ++rejected_;
    return;
  }
  pos_.add(step);
  vel_ = v1;
  acc_prev_ = a_in;
  have_prev_ = true;
}

}  // namespace fusion
