// OrientationCore's settings: checked and applied by init(), and the two
// the surface may change while the probe runs (set_runtime).
#include <cmath>

#include "fusion/orientation.hpp"
#include "fusion/settings_fix.hpp"
#include "mathf/trig.hpp"

namespace fusion {

using mathf::sin_rad;

namespace {

// Settings outside their limits take their defaults; true if any did.
[[gnu::cold]] bool adjust_to_limits(OrientationCore::Settings& s) {
  const OrientationCore::Settings def{};
  SettingsFix fix;
  if (!geometry_valid(s.geometry)) {
    s.geometry = def.geometry;
    fix.adjusted = true;
  }
  fix(s.declination_deg, def.declination_deg, finite(s.declination_deg) && std::fabs(s.declination_deg) <= 180.0f);
  fix(s.dt_s, def.dt_s, positive_finite(s.dt_s, 1.0f));
  fix(s.latitude_deg, def.latitude_deg, finite(s.latitude_deg) && std::fabs(s.latitude_deg) <= 90.0f);
  fix(s.kf_min_q_deg2, def.kf_min_q_deg2, positive_finite(s.kf_min_q_deg2, 1.0e6f));
  fix(s.kf_min_r_deg2, def.kf_min_r_deg2, positive_finite(s.kf_min_r_deg2, 1.0e6f));
  fix(s.acc_rate_threshold_dps, def.acc_rate_threshold_dps,
      finite(s.acc_rate_threshold_dps) && s.acc_rate_threshold_dps >= 0.0f);
  fix(s.acc_ratio_min_rate_dps, def.acc_ratio_min_rate_dps, positive_finite(s.acc_ratio_min_rate_dps, 1.0e4f));
  fix(s.acc_min_inclination_deg, def.acc_min_inclination_deg, positive_finite(s.acc_min_inclination_deg, 45.0f));
  fix(s.acc_ratio_direction_tc_s, def.acc_ratio_direction_tc_s,
      finite(s.acc_ratio_direction_tc_s) && s.acc_ratio_direction_tc_s >= 0.0f && s.acc_ratio_direction_tc_s <= 10.0f);
  fix(s.max_rate_dps, def.max_rate_dps, positive_finite(s.max_rate_dps, 1.0e6f));
  fix(s.max_accel_g, def.max_accel_g, positive_finite(s.max_accel_g, 1.0e6f));
  fix(s.max_field_mgauss, def.max_field_mgauss, positive_finite(s.max_field_mgauss, 1.0e8f));
  fix(s.accel_gate_g, def.accel_gate_g, positive_finite(s.accel_gate_g, 100.0f));
  fix(s.gravity_hold_max_s, def.gravity_hold_max_s, finite(s.gravity_hold_max_s) && s.gravity_hold_max_s >= 0.0f &&
                                                        s.gravity_hold_max_s <= 60.0f);
  fix(s.kf_q_scale, def.kf_q_scale, positive_finite(s.kf_q_scale, 1.0e12f));
  fix(s.gravity_tc_s, def.gravity_tc_s, finite(s.gravity_tc_s) && s.gravity_tc_s >= 0.0f && s.gravity_tc_s <= 60.0f);
  fix(s.field_tc_s, def.field_tc_s, finite(s.field_tc_s) && s.field_tc_s >= 0.0f && s.field_tc_s <= 60.0f);
  fix(s.field_jump_mgauss, def.field_jump_mgauss, positive_finite(s.field_jump_mgauss, 1.0e6f));
  fix(s.accel_settle_s, def.accel_settle_s, finite(s.accel_settle_s) && s.accel_settle_s >= 0.0f && s.accel_settle_s <= 60.0f);
  fix(s.rest_bias_max_change_dps, def.rest_bias_max_change_dps, positive_finite(s.rest_bias_max_change_dps, 100.0f));
  fix(s.rest_bias_shock_g, def.rest_bias_shock_g, positive_finite(s.rest_bias_shock_g, 1000.0f));
  fix(s.gyro_bridge_gap_ticks, def.gyro_bridge_gap_ticks, s.gyro_bridge_gap_ticks <= 1000u);
  fix(s.reanchor_field_frac, def.reanchor_field_frac, positive_finite(s.reanchor_field_frac, 10.0f));
  fix(s.reanchor_dip_deg, def.reanchor_dip_deg, positive_finite(s.reanchor_dip_deg, 180.0f));
  fix(s.reanchor_still_s, def.reanchor_still_s,
      finite(s.reanchor_still_s) && s.reanchor_still_s >= 0.0f && s.reanchor_still_s <= 60.0f);
  fix(s.reanchor_still_mgauss, def.reanchor_still_mgauss, positive_finite(s.reanchor_still_mgauss, 1.0e4f));
  fix(s.reanchor_mag_agree_deg, def.reanchor_mag_agree_deg,
      finite(s.reanchor_mag_agree_deg) && s.reanchor_mag_agree_deg >= 0.0f && s.reanchor_mag_agree_deg <= 180.0f);
  fix(s.rest_heading_mag_agree_deg, def.rest_heading_mag_agree_deg,
      finite(s.rest_heading_mag_agree_deg) && s.rest_heading_mag_agree_deg >= 0.0f && s.rest_heading_mag_agree_deg <= 180.0f);
  fix(s.rest_heading_band_deg, def.rest_heading_band_deg,
      finite(s.rest_heading_band_deg) && s.rest_heading_band_deg >= 0.0f && s.rest_heading_band_deg <= 180.0f);
  fix(s.rest_bias.block_s, def.rest_bias.block_s, positive_finite(s.rest_bias.block_s, 600.0f) && s.rest_bias.block_s >= 0.05f);
  fix(s.rest_bias.max_turn_deg, def.rest_bias.max_turn_deg, positive_finite(s.rest_bias.max_turn_deg, 10.0f));
  fix(s.rest_bias.max_dynamic_g, def.rest_bias.max_dynamic_g, positive_finite(s.rest_bias.max_dynamic_g, 10.0f));
  fix(s.rest_bias.max_rate_step_dps, def.rest_bias.max_rate_step_dps,
      positive_finite(s.rest_bias.max_rate_step_dps, 100.0f));
  bool adjusted = fix.adjusted;
  if (s.init_samples < 1) {
    s.init_samples = def.init_samples;
    adjusted = true;
  }
  if (s.kf_init_samples < 2) {
    s.kf_init_samples = def.kf_init_samples;
    adjusted = true;
  }
  if (s.ratio_window_samples < 1 || s.ratio_window_samples > AngleRate::kMaxWindow) {
    s.ratio_window_samples = def.ratio_window_samples;
    adjusted = true;
  }
  return adjusted;
}

}  // namespace

[[gnu::cold]] OrientationCore::Status OrientationCore::init(const Settings& settings) {
  Settings s = settings;
  bool adjusted = adjust_to_limits(s);
  s_ = s;
  out_ = OrientationOutput{};
  unit_ = {};
  acc_started_ = false;
  acc_gap_ = false;
  if (!init_sources()) adjusted = true;
  return adjusted ? Status::kSettingsAdjusted : Status::kOk;
}

[[gnu::cold]] bool OrientationCore::init_sources() {
  GyroIntegrator::Settings gs;
  gs.dt_s = s_.dt_s;
  gs.earth_rate_compensation = s_.earth_rate_compensation;
  gs.latitude_deg = s_.latitude_deg;
  gs.declination_deg = s_.declination_deg;
  gs.bias_from_rest = s_.gyro_bias_from_rest;
  gs.limits = s_.limits;
  BaselineKf::Settings ks;
  ks.init_samples = s_.kf_init_samples;
  ks.dt_s = s_.dt_s;
  ks.min_q_deg2 = s_.kf_min_q_deg2;
  ks.min_r_deg2 = s_.kf_min_r_deg2;
  ks.q_scale = s_.kf_q_scale;
  RestBias::Settings rs = s_.rest_bias;
  rs.dt_s = s_.dt_s;
  for (auto& u : unit_) {
    u.gyro.init(gs);
    u.rest.init(rs);
    u.kf.init(ks);
    u.angle_rate.init(s_.dt_s, s_.ratio_window_samples);
  }
  const float min_sin = sin_rad(deg_to_rad(s_.acc_min_inclination_deg));
  tangential_.init(s_.dt_s, min_sin);
  AccAzimuth::Settings as;
  as.dt_s = s_.dt_s;
  as.threshold_dps = s_.acc_rate_threshold_dps;
  as.ratio_min_rate_dps = s_.acc_ratio_min_rate_dps;
  as.min_sin = min_sin;
  acc_[0].init(as);  // the integrated tangential direction is smooth already: no low-pass (no lag)
  if (s_.acc_correction && s_.acc_correction_dual_acc) {
    as.direction_tc_s = s_.acc_ratio_direction_tc_s;
    as.consistency_rel = 0.5f;  // |perp_r - W| > 0.5 W + 3 deg/s: disturbed magnetometer
  }
  acc_[1].init(as);
  acc_[2].init(as);
  AccCorrection::Settings cs = s_.acc_correction_settings;
  cs.geometry = s_.geometry;
  cs.dt_s = s_.dt_s;
  const bool corr_ok = corr_.init(cs);
  s_.acc_correction_settings = corr_.settings();
  return corr_ok;
}

bool OrientationCore::set_runtime(const Geometry& geometry, float declination_deg) {
  if (!finite(declination_deg) || std::fabs(declination_deg) > 180.0f) return false;
  if (!corr_.set_geometry(geometry)) return false;
  s_.geometry = geometry;
  s_.declination_deg = declination_deg;
  s_.acc_correction_settings.geometry = geometry;
  for (UnitState& u : unit_) u.gyro.set_declination(declination_deg);
  return true;
}

}  // namespace fusion
