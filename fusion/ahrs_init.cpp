// Ahrs, its filters' and MagConsistency's set-up: run once (and on a
// settings change), so the Cortex-M4F image builds this file for size while
// ahrs.cpp, which runs for both units every tick, is built for speed
// (fusion/CMakeLists.txt).
#include <cmath>

#include "fusion/ahrs.hpp"
#include "fusion/angles.hpp"
#include "fusion/geometry.hpp"
#include "mathf/trig.hpp"

namespace fusion {

using mathf::sin_rad;
using mathf::cos_rad;
using mathf::tan_rad;

namespace {
bool positive(float v) { return finite(v) && v > 0.0f; }
}  // namespace

void Ahrs::Highpass2::init(float fc_hz, float dt_s) {
  // Bilinear-transform Butterworth (Q = 1/sqrt(2)); at fc/fs ~ 0.15 the
  // direct form is well conditioned in float.
  const float w = tan_rad(kPi_f * fc_hz * dt_s);
  const float k = 1.41421356f;  // 1/Q
  const float n = 1.0f / (1.0f + k * w + w * w);
  b0 = n;
  b1 = -2.0f * n;
  b2 = n;
  a1 = 2.0f * (w * w - 1.0f) * n;
  a2 = (1.0f - k * w + w * w) * n;
  x1 = x2 = y1 = y2 = Vec3f{};
  started = false;
}

void Ahrs::Lowpass2::init(float tau_s, float dt_s) {
  // Butterworth at fc = sqrt(2) / (2 pi tau) (a first-order filter's time
  // constant with a second-order roll-off: a hand's 1 Hz back-and-forth
  // acceleration is ~45 dB down at tau = 3 s), as a trapezoidal state-variable
  // filter: at this cutoff (fc/fs ~ 4e-4) a direct-form biquad's float
  // coefficients misplace the poles and its output walks by a tenth of a
  // degree at rest; the state-variable form's states move by small increments.
  const float fc = 1.41421356f / (kTwoPi_f * tau_s);
  const float g = tan_rad(kPi_f * fc * dt_s);
  const float k = 1.41421356f;  // 1/Q
  a1 = 1.0f / (1.0f + g * (g + k));
  a2 = g * a1;
  a3 = g * a2;
  ic1 = ic2 = sum = Vec3f{};
  n = 0;
  warm = tau_s / dt_s > 1.0f ? static_cast<uint32_t>(tau_s / dt_s) : 1u;
}

Ahrs::Status Ahrs::init(const Settings& settings) {
  Status st = Status::kOk;
  s_ = settings;
  const Settings d{};
  auto fix = [&st](float& v, float def, bool ok) {
    if (!ok) {
      v = def;
      st = Status::kSettingsAdjusted;
    }
  };
  fix(s_.dt_s, d.dt_s, positive(s_.dt_s) && s_.dt_s <= 1.0f);
  fix(s_.gyro_lag_ticks, d.gyro_lag_ticks, finite(s_.gyro_lag_ticks) && s_.gyro_lag_ticks >= 0.0f && s_.gyro_lag_ticks <= 1.0f);
  fix(s_.sample_lag_ticks, d.sample_lag_ticks,
      finite(s_.sample_lag_ticks) && s_.sample_lag_ticks >= 0.0f && s_.sample_lag_ticks <= 1.0f);
  fix(s_.declination_deg, d.declination_deg, finite(s_.declination_deg) && std::fabs(s_.declination_deg) <= 180.0f);
  fix(s_.latitude_deg, d.latitude_deg, finite(s_.latitude_deg) && std::fabs(s_.latitude_deg) <= 90.0f);
  for (float Settings::*m : {&Settings::acc_tau_s, &Settings::mag_tau_s, &Settings::mag_tau_min_s, &Settings::mag_corr_s, &Settings::mag_norm_frac,
                              &Settings::mag_dip_deg, &Settings::mag_new_s, &Settings::mag_new_min_rate_dps,
                              &Settings::mag_max_reject_s, &Settings::rest_gyro_dps, &Settings::rest_rate_dps, &Settings::rest_accel_g,
                              &Settings::rest_min_s, &Settings::rest_tau_s, &Settings::bias_sigma_init_dps,
                              &Settings::bias_walk_dps_per_s, &Settings::bias_sigma_rest_dps,
                              &Settings::bias_sigma_motion_dps, &Settings::bias_sigma_mag_dps, &Settings::bias_max_dps, &Settings::gyro_range_dps,
                              &Settings::scale_min_rate_dps, &Settings::scale_spin_s, &Settings::scale_sigma_init, &Settings::scale_max,
                              &Settings::accel_range_g, &Settings::saturation_hold_s, &Settings::hit_g,
                              &Settings::hit_hold_s, &Settings::arw_deg_per_sqrt_s,
                              &Settings::mag_heading_sigma_deg}) {
    fix(s_.*m, d.*m, positive(s_.*m));
  }
  fix(s_.mag_tau_min_s, s_.mag_tau_s, s_.mag_tau_min_s <= s_.mag_tau_s);
  // The high-pass's corner below the Nyquist rate (and well above a hand's motion).
  fix(s_.hit_hp_hz, d.hit_hp_hz, finite(s_.hit_hp_hz) && s_.hit_hp_hz >= 1.0f && s_.hit_hp_hz < 0.45f / s_.dt_s);
  if (s_.gap_bridge_ticks > 1000u) {
    s_.gap_bridge_ticks = d.gap_bridge_ticks;
    st = Status::kSettingsAdjusted;
  }
  fix(s_.mag_min_ok_s, d.mag_min_ok_s, finite(s_.mag_min_ok_s) && s_.mag_min_ok_s >= 0.0f);
  fix(s_.vertical_limit_deg, d.vertical_limit_deg,
      finite(s_.vertical_limit_deg) && s_.vertical_limit_deg >= 0.0f && s_.vertical_limit_deg < 90.0f);
  if (!set_lever_arm(s_.lever_arm_m)) {
    s_.lever_arm_m = Vec3f{};
    st = Status::kSettingsAdjusted;
  }
  out_ = AhrsOutput{};
  q_gyro_ = q_tilt_ = Quatf{};
  heading_rad_ = 0.0f;
  started_ = have_heading_ = false;
  acc_lp_.init(s_.acc_tau_s, s_.dt_s);
  hit_hp_.init(s_.hit_hp_hz, s_.dt_s);
  hit_hold_ = tilt_hold_ = 0;
  hit_peak_g_ = 0.0f;
  hist_i_ = hist_n_ = 0;
  bias_ = Vec3f{};
  const float b0 = deg_to_rad(s_.bias_sigma_init_dps);
  bias_var_ = b0 * b0;
  scale_x_ = 0.0f;
  scale_var_ = s_.scale_sigma_init * s_.scale_sigma_init;
  rate_x_dps_ = spin_x_lp_dps_ = 0.0f;
  var_tilt_ = var_heading_ = 0.0f;
  tilt_corr_rad_ = Vec3f{};
  rest_lp_started_ = false;
  rest_ticks_ = steady_ticks_ = off_bias_ticks_ = 0;
  have_ref_ = have_cand_ = false;
  mag_ok_ticks_ = reject_ticks_ = 0;
  mag_n_ = 0;
  innov_var_deg2_ = 0.0f;
  sat_hold_ = 0;
  triad_ok_ticks_ = 0;
  gap_ticks_ = 0;
  lost_ = false;
  past_n_ = 0;
  have_prev_w_ = have_lever_w_ = false;
  set_declination(s_.declination_deg);
  return st;
}

void Ahrs::set_declination(float declination_deg) {
  if (!finite(declination_deg) || std::fabs(declination_deg) > 180.0f) return;
  s_.declination_deg = declination_deg;
  // Earth rate in the magnetic NED frame the filter works in.
  if (!s_.earth_rate) {
    earth_rate_ned_dps_ = Vec3f{};
    return;
  }
  const float lat = deg_to_rad(s_.latitude_deg), dec = deg_to_rad(declination_deg);
  const float h = kEarthRate_dps_f * cos_rad(lat);
  earth_rate_ned_dps_ = Vec3f{h * cos_rad(dec), -h * sin_rad(dec), -kEarthRate_dps_f * sin_rad(lat)};
}

bool Ahrs::set_lever_arm(const Vec3f& r_m) {
  if (!finite(r_m) || max_abs(r_m) > kGeometryMaxOffsetM) return false;
  s_.lever_arm_m = r_m;
  return true;
}

void MagConsistency::init(const Settings& s) {
  s_ = s;
  const Settings d{};
  if (!positive(s_.dt_s)) s_.dt_s = d.dt_s;
  if (!positive(s_.tau_s)) s_.tau_s = d.tau_s;
  if (!positive(s_.disagree_mgauss)) s_.disagree_mgauss = d.disagree_mgauss;
  if (!positive(s_.mag_norm_frac)) s_.mag_norm_frac = d.mag_norm_frac;
  if (!positive(s_.mag_dip_deg)) s_.mag_dip_deg = d.mag_dip_deg;
  have_ = false;
  diff_ = Vec3f{};
  disagreeing_ = 0;
}

}  // namespace fusion
