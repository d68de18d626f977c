// Settings files (probe/settings_toml.hpp): the tables of LoopSettings and
// the strict TOML reader every program applies them with. toml++ throws on
// syntax errors; everything is caught here, so a bad source is one line in
// `err`, never an exception out of the reader.
#include "probe/settings_toml.hpp"

#include "probe/line_source.hpp"
#include "probe/number_text.hpp"

#include <algorithm>
#include <cerrno>
#include <cfloat>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <optional>
#include <sstream>
#include <toml++/toml.h>

#include "hal/linux/toml_text.hpp"

namespace probe::settings {

namespace {

using fusion::Ahrs;
using fusion::DadKf;
using fusion::OrientationCore;
using fusion::RestBias;
using fusion::ShockGate;
using fusion::Slf;
using fusion::SlKf;
using fusion::SurveyTaker;
using firmware::LoopSettings;
using Orientation = OrientationCore::Settings;

// ---- The tables ------------------------------------------------------------
// Ranges are the ones each module's init() accepts (outside them it would
// silently put its default back), narrowed where a wider value means nothing.
// Not here: the declination and latitude (the board's [geomagnetic], the
// surface's set-reference), dt (the loop's 204.8 Hz), the model tables and
// the driver's settings. The geometry is (also the board's [geometry], the
// surface's set-d and rho keys).

constexpr EnumName kMountings[] = {{"rig", static_cast<int>(fusion::Mounting::kRig)},
                                   {"tool", static_cast<int>(fusion::Mounting::kTool)}};


// The 24 proper rotations that map sensor axes onto the tool frame, spelt
// "+x+y+z" (tool x, y, z as signed sensor axes), the form of probe.toml's
// [mounting] a/b lists run together.
constexpr EnumName kAxisMaps[] = {
    {"+x+y+z", 0},
    {"+x-y-z", 1},
    {"-x+y-z", 2},
    {"-x-y+z", 3},
    {"+x+z-y", 4},
    {"+x-z+y", 5},
    {"-x+z+y", 6},
    {"-x-z-y", 7},
    {"+y+x-z", 8},
    {"+y-x+z", 9},
    {"-y+x+z", 10},
    {"-y-x-z", 11},
    {"+y+z+x", 12},
    {"+y-z-x", 13},
    {"-y+z-x", 14},
    {"-y-z+x", 15},
    {"+z+x+y", 16},
    {"+z-x-y", 17},
    {"-z+x-y", 18},
    {"-z-x+y", 19},
    {"+z+y-x", 20},
    {"+z-y+x", 21},
    {"-z+y+x", 22},
    {"-z-y-x", 23},
};

fusion::calib::AxisMap axis_map_of(int v) {
  fusion::calib::AxisMap m;
  const char* n = kAxisMaps[v >= 0 && v < 24 ? v : 0].name;
  for (size_t k = 0; k < 3; ++k) {
    m.sign[k] = n[2 * k] == '-' ? int8_t{-1} : int8_t{1};
    m.axis[k] = static_cast<uint8_t>(n[2 * k + 1] - 'x');
  }
  return m;
}
int axis_map_index(const fusion::calib::AxisMap& m) {
  for (int v = 0; v < 24; ++v) {
    if (axis_map_of(v) == m) return v;
  }
  return 0;
}
template <int U>
Field<LoopSettings> axes_field(const char* key, const char* doc) {
  Field<LoopSettings> f;
  f.key = key;
  f.doc = doc;
  f.names = kAxisMaps;
  f.get_enum = [](const LoopSettings& s) { return axis_map_index(s.unit_axes[U]); };
  f.set_enum = [](LoopSettings& s, int v) { s.unit_axes[U] = axis_map_of(v); };
  return f;
}

const Field<LoopSettings> kLoop[] = {
    enum_field<&LoopSettings::mounting>(
        "mounting", kMountings,
        "which constraints the fusion uses (DESIGN.md §4): rig, the lab arm's no-roll 2-DOF sources, SLF and SL-KF; "
        "tool, the full-attitude filters; a program's --mounting, when given, wins"),
    axes_field<0>("axes_a", "IMU A's mounting: tool x, y, z as signed sensor axes (DESIGN.md §4), applied with the "
                            "calibration before any fusion"),
    axes_field<1>("axes_b", "IMU B's mounting, as axes_a"),
    {"run_dadkf", &LoopSettings::run_dadkf, {}, "run the DAD-KF positions (thesis §5.1.2) on the reported angles"},
    {"share_rate", &LoopSettings::ahrs_share_rate, {},
     "one body, one rate: a unit in a hit twice as hard as the other's, or whose gyro clips while the other's does "
     "not, integrates the other's bias-corrected rate that tick"},
    {"drdy_timeout_us", &LoopSettings::drdy_timeout_us, closed(1000, 1'000'000, "us"),
     "data-ready watchdog: a tick without an edge for this long is a timeout"},
    {"bringup_timeout_us", &LoopSettings::bringup_timeout_us, closed(10'000, 60'000'000, "us"),
     "bring-up gives up waiting for the units after this and runs with whatever is up"},
};

// Each radius alone; together they must leave D = rho_b - rho_a in [0.01, 100]
// m (fusion::geometry_valid), else the filters take the rig's and say so.
const Field<fusion::Geometry> kGeometry[] = {
    {"rho_a_m", &fusion::Geometry::rho_a_m, closed(0, 100, "m"),
     "centre of rotation to IMU A (thesis §4.1.3; the rig: 0.4); IMU B must be at least 0.01 m beyond it"},
    {"rho_b_m", &fusion::Geometry::rho_b_m, above(0, 100, "m"),
     "centre of rotation to IMU B (the rig: 1.0); D = rho_b_m - rho_a_m"},
    {"offset_a_y_m", &fusion::Geometry::offset_a_y_m, closed(-0.5, 0.5, "m"),
     "IMU A's offset from the tool axis along y_s: the full attitude takes off its lever-arm acceleration"},
    {"offset_a_z_m", &fusion::Geometry::offset_a_z_m, closed(-0.5, 0.5, "m"), "... along z_s"},
    {"offset_b_y_m", &fusion::Geometry::offset_b_y_m, closed(-0.5, 0.5, "m"), "IMU B's, along y_s"},
    {"offset_b_z_m", &fusion::Geometry::offset_b_z_m, closed(-0.5, 0.5, "m"), "... along z_s"},
};

const Field<Orientation> kOrientation[] = {
    {"acc_correction", &Orientation::acc_correction, {},
     "dynamic-acceleration correction (fusion/acc_correction.hpp): the gravity gates and pulls use f - a_dyn; false: "
     "raw accelerations everywhere (an ablation)"},
    {"acc_correction_dual_acc", &Orientation::acc_correction_dual_acc, {},
     "also feed the corrected accelerations into the dual-accelerometer azimuth sources (needs SLF tables trained "
     "with it)"},
    {"field_tc_s", &Orientation::field_tc_s, closed(0, 60, "s"),
     "time constant of the gyro-carried magnetic field the magnetometer sources use (0: each tick's raw reading)"},
    {"field_jump_mgauss", &Orientation::field_jump_mgauss, above(0, 1e6, "mgauss"),
     "a magnetometer reading this far from the carried field restarts its average"},
    {"gravity_tc_s", &Orientation::gravity_tc_s, closed(0, 60, "s"),
     "time constant of the carried gravity's pull towards the accelerometer (0: each tick's raw reading)"},
    {"accel_gate_g", &Orientation::accel_gate_g, above(0, 100, "g"),
     "| |f| - 1 g | above this: the accelerometer is not trusted for the tilt"},
    {"accel_settle_s", &Orientation::accel_settle_s, closed(0, 60, "s"),
     "after a gate trip the accelerometer passes the gate this long before it is trusted again"},
    {"gravity_hold_max_s", &Orientation::gravity_hold_max_s, closed(0, 60, "s"),
     "the inclinations report the carried gravity at most this long while the accelerometer is not trusted"},
    {"gyro_bias_from_rest", &Orientation::gyro_bias_from_rest, {},
     "the gyro sources subtract the mean rate of the initial rest window"},
    {"gyro_rest_bias", &Orientation::gyro_rest_bias, {},
     "re-estimate the gyro bias at every later rest (RestBias); false: the turn-on bias for the whole run (the "
     "thesis's gyro source)"},
    {"rest_bias_undo", &Orientation::rest_bias_undo, {},
     "a rest after a shock also undoes what the shifted bias integrated since the shock (GyroIntegrator::update_bias)"},
    {"rest_bias_max_change_dps", &Orientation::rest_bias_max_change_dps, above(0, 100, "deg/s"),
     "a rest whose bias differs from the current one by more than this on any axis is refused"},
    {"rest_bias_shock_g", &Orientation::rest_bias_shock_g, above(0, 1000, "g"),
     "| |f| - 1 g | above this on either unit is a hit on the body (the next rest undoes its bias shift)"},
    {"gyro_bridge_gap_ticks", &Orientation::gyro_bridge_gap_ticks, closed(0, 1000, "ticks"),
     "a gap in a unit's samples up to this long is bridged with the next sample's rate; a longer one re-anchors "
     "the gyro integral on that sample"},
    {"reanchor_field_frac", &Orientation::reanchor_field_frac, above(0, 10),
     "a re-anchor takes the sample's heading only where its field norm is within this share of the unit's at its "
     "start rest"},
    {"reanchor_dip_deg", &Orientation::reanchor_dip_deg, above(0, 180, "deg"),
     "and its dip within this of the start rest's"},
    {"reanchor_still_s", &Orientation::reanchor_still_s, closed(0, 60, "s"),
     "... and only where its field, turned by the gyro, stayed within reanchor_still_mgauss of itself this long "
     "(0: no such test)"},
    {"reanchor_still_mgauss", &Orientation::reanchor_still_mgauss, above(0, 1e4, "mgauss"),
     "how far the field may move in that time"},
    {"reanchor_mag_agree_deg", &Orientation::reanchor_mag_agree_deg, closed(0, 180, "deg"),
     "... and its magnetometer azimuth within this of the other unit's, where that one is valid and its field passes "
     "the same tests (0: no such test)"},
    {"rest_heading_mag_agree_deg", &Orientation::rest_heading_mag_agree_deg, closed(0, 180, "deg"),
     "at a rest each gyro source's heading is held to its magnetometer's where both units' magnetometer azimuths "
     "agree within this (0: never)"},
    {"rest_heading_band_deg", &Orientation::rest_heading_band_deg, closed(0, 180, "deg"),
     "... to within this of it: a gyro heading further off is turned back to this distance"},
    {"earth_rate_compensation", &Orientation::earth_rate_compensation, {},
     "remove the Earth's rotation from the gyro rates (latitude from the loop's orientation settings)"},
    {"no_roll_constraint", &Orientation::no_roll_constraint, {},
     "the carried gravity keeps a zero y_s component (the arm cannot roll); rig mounting only, off on the tool"},
    {"init_samples", &Orientation::init_samples, closed(1, 1'000'000, "ticks"),
     "rest window for the initial attitude"},
    {"kf_init_samples", &Orientation::kf_init_samples, closed(2, 1'000'000, "ticks"),
     "rest window for the baseline KF's Q and R (thesis §4.1.3)"},
    {"kf_min_q_deg2", &Orientation::kf_min_q_deg2, above(0, 1e6, "deg^2"), "baseline KF process variance floor"},
    {"kf_min_r_deg2", &Orientation::kf_min_r_deg2, above(0, 1e6, "deg^2"), "baseline KF measurement variance floor"},
    {"kf_q_scale", &Orientation::kf_q_scale, above(0, 1e12),
     "scales the baseline KF's learned Q (1: the thesis's Fig 4.1.11 filter)"},
    {"acc_rate_threshold_dps", &Orientation::acc_rate_threshold_dps, closed(0, 1e6, "deg/s"),
     "below this W the dual-accelerometer sources are not valid (weak signal)"},
    {"acc_ratio_min_rate_dps", &Orientation::acc_ratio_min_rate_dps, above(0, 1e4, "deg/s"),
     "a ratio source slower than this gives no direction"},
    {"acc_min_inclination_deg", &Orientation::acc_min_inclination_deg, above(0, 45, "deg"),
     "sin(theta_y) floor for the dual-accelerometer azimuth rate"},
    {"ratio_window_samples", &Orientation::ratio_window_samples, closed(1, 64, "ticks"),
     "backward difference of the mag/gravity angles"},
    {"acc_ratio_direction_tc_s", &Orientation::acc_ratio_direction_tc_s, closed(0, 10, "s"),
     "with acc_correction_dual_acc: low-pass of the ratio rates before the split"},
    {"max_rate_dps", &Orientation::max_rate_dps, above(0, 1e6, "deg/s"),
     "input sanity: a faster rate counts the unit as missing"},
    {"max_accel_g", &Orientation::max_accel_g, above(0, 1e6, "g"),
     "input sanity: a larger specific force counts the unit as missing"},
    {"max_field_mgauss", &Orientation::max_field_mgauss, above(0, 1e8, "mgauss"),
     "input sanity: a larger field counts the unit as missing"},
};

const Field<RestBias::Settings> kRestBias[] = {
    {"block_s", &RestBias::Settings::block_s, closed(0.05, 600, "s"), "length of one still block"},
    {"max_turn_deg", &RestBias::Settings::max_turn_deg, above(0, 10, "deg"),
     "gravity and field turn less than this between consecutive block means"},
    {"max_dynamic_g", &RestBias::Settings::max_dynamic_g, above(0, 10, "g"),
     "| |f| - 1 g | below this on every tick of a still block"},
    {"min_blocks", &RestBias::Settings::min_blocks, closed(1, 1000, "blocks"),
     "still blocks in a row before a bias is offered"},
    {"max_rate_step_dps", &RestBias::Settings::max_rate_step_dps, above(0, 100, "deg/s"),
     "block mean rates differ by less than this on every axis"},
};

using AccCorr = fusion::AccCorrection::Settings;
const Field<AccCorr> kAccCorrection[] = {
    {"use_models", &AccCorr::use_models, {}, "the trained ANFIS models refine the kinematic prediction"},
    {"feature_tc_s", &AccCorr::feature_tc_s, closed(0, 60, "s"), "low-pass of the model inputs"},
    {"innovation_tc_s", &AccCorr::innovation_tc_s, closed(0, 60, "s"), "low-pass of |Err1| for the trust gate"},
    {"innovation_max_g", &AccCorr::innovation_max_g, above(0, 100, "g"),
     "the low-passed |Err1| below this: the correction is trusted"},
    {"gyro_disagree_max_dps", &AccCorr::gyro_disagree_max_dps, above(0, 1e4, "deg/s"),
     "the two gyros agree within this for the correction to be trusted"},
    {"settle_s", &AccCorr::settle_s, closed(0, 60, "s"), "the gates pass this long before the correction is trusted"},
    {"saturation_g", &AccCorr::saturation_g, above(0, 50, "g"), "an axis at or above this: saturated"},
    {"radius_min_rate_dps", &AccCorr::radius_min_rate_dps, above(0, 1e4, "deg/s"),
     "the radius (eq 3.3.24) is estimated only above this W"},
};

const Field<ShockGate::Settings> kShockGate[] = {
    {"enabled", &ShockGate::Settings::enabled, {},
     "bridge both gyros' rates across a shock before every source; false: the raw rates (the thesis's baseline "
     "sources); off on the tool mounting"},
    {"correct_bridge", &ShockGate::Settings::correct_bridge, {},
     "hand the rig's angular acceleration while the gate held back as one turn (the bridge correction)"},
    {"trip_g", &ShockGate::Settings::trip_g, above(0, 50, "g"), "| |f| - 1 g | above this on either unit: a shock"},
    {"saturation_g", &ShockGate::Settings::saturation_g, above(1, 100, "g"), "an axis at or above this: a shock"},
    {"hold_s", &ShockGate::Settings::hold_s, closed(0, 10, "s"), "the gate stays open this long after the last trip"},
    {"max_gate_s", &ShockGate::Settings::max_gate_s, above(0, 60, "s"),
     "open longer than this: raw rates again (continuous vibration)"},
    {"pre_ticks", &ShockGate::Settings::pre_ticks, closed(2, ShockGate::kMaxPre, "ticks"),
     "ticks before the shock the bridging line is fitted to"},
    {"extrapolate_max_s", &ShockGate::Settings::extrapolate_max_s, closed(0, 10, "s"),
     "the line's slope is used this long, the rate held after (0 for correct_bridge)"},
    {"max_correction_deg", &ShockGate::Settings::max_correction_deg, above(0, 180, "deg"),
     "a larger bridge correction is dropped as implausible"},
};

const Field<Slf::Settings> kSlf[] = {
    {"peer_floor", &Slf::Settings::peer_floor, {},
     "bound each modelled azimuth error by its peers (apply_peer_floor); false: the error models alone (the "
     "thesis's Fig 4.1.3 block d as printed)"},
    {"error_floor_deg", &Slf::Settings::error_floor_deg, above(0, 1000, "deg"), "e0 of the weights, angles"},
    {"rate_error_floor_dps", &Slf::Settings::rate_error_floor_dps, above(0, 1000, "deg/s"), "e0 of the weights, rates"},
    {"reference_samples", &Slf::Settings::reference_samples, closed(1, 1'000'000, "ticks"),
     "rest window for each unit's field and dip reference"},
    {"rate_window_samples", &Slf::Settings::rate_window_samples, closed(1, 64, "ticks"),
     "backward difference of the SLF angle"},
    {"shock_hold_s", &Slf::Settings::shock_hold_s, above(0, 1000, "s"),
     "decay time constant of the peak-held shock indicator"},
    {"max_rate_dps", &Slf::Settings::max_rate_dps, above(0, 1e6, "deg/s"), "a per-tick rate beyond this is not a rate"},
    {"shock_dose_threshold_g", &Slf::Settings::shock_dose_threshold_g, closed(0, 100, "g"),
     "| |f| - 1 g | above this counts into the shock dose"},
    {"mag_only_field_frac", &Slf::Settings::mag_only_field_frac, above(0, 10),
     "an azimuth only magnetometers give is not valid where each one's field norm is off its reference by more "
     "than this share"},
    {"mag_only_dip_deg", &Slf::Settings::mag_only_dip_deg, above(0, 180, "deg"), "... or its dip by more than this"},
};

const Field<SlKf::Settings> kSlkf[] = {
    {"q_release_s", &SlKf::Settings::q_release_s, closed(0, 100, "s"),
     "release time of the modelled rate error (0: none): it may rise at once, falls at most by exp(-dt/release)"},
    {"r_release_s", &SlKf::Settings::r_release_s, closed(0, 100, "s"),
     "release time of the modelled angle error, the same way"},
    {"restart_blind_ticks", &SlKf::Settings::restart_blind_ticks, closed(0, 1'000'000, "ticks"),
     "ticks with neither an SLF angle nor a fused rate after which an axis is not valid and the next SLF angle "
     "restarts it"},
    {"sigma_floor_deg", &SlKf::Settings::sigma_floor_deg, closed(0, 90, "deg"),
     "e0 of the stated 1 sigma: sqrt(P + (pi/2)(e^2 + e0^2) + d^2), e the SLF's modelled error, d the "
     "output's distance from the SLF angle (0: none)"},
    {"bias_walk_dps_per_sqrt_s", &SlKf::Settings::bias_walk_dps_per_sqrt_s, above(0, 100, "deg/s/sqrt(s)"),
     "rate-bias random walk"},
    {"initial_bias_sigma_dps", &SlKf::Settings::initial_bias_sigma_dps, above(0, 100, "deg/s"),
     "initial rate-bias sigma"},
    {"min_q_angle_deg2", &SlKf::Settings::min_q_angle_deg2, above(0, 1e6, "deg^2"),
     "floor of the angle process variance"},
    {"min_r_deg2", &SlKf::Settings::min_r_deg2, above(0, 1e6, "deg^2"), "floor of the measurement variance"},
    {"no_model_rate_error_dps", &SlKf::Settings::no_model_rate_error_dps, above(0, 1e4, "deg/s"),
     "the rate error without a model"},
    {"no_model_angle_error_deg", &SlKf::Settings::no_model_angle_error_deg, above(0, 1e4, "deg"),
     "the angle error without a model"},
};

const Field<Ahrs::Settings> kAhrs[] = {
    {"gyro_lag_ticks", &Ahrs::Settings::gyro_lag_ticks, closed(0, 1, "ticks"),
     "how far a rate sample lags its tick: 0.5 the mean over the tick ending at it, 0 an instant"},
    {"sample_lag_ticks", &Ahrs::Settings::sample_lag_ticks, closed(0, 1, "ticks"),
     "how far an accelerometer and magnetometer sample lags its tick (0: the instant)"},
    {"mag_tau_s", &Ahrs::Settings::mag_tau_s, above(0, 600, "s"),
     "heading from the magnetometer: the slowest time constant of its Kalman gain"},
    {"mag_tau_min_s", &Ahrs::Settings::mag_tau_min_s, above(0, 600, "s"),
     "... and the fastest (a heading whose variance has grown, after a long refusal)"},
    {"mag_corr_s", &Ahrs::Settings::mag_corr_s, above(0, 3600, "s"),
     "correlation time of the field's heading error (mag_heading_sigma_deg)"},
    {"acc_tau_s", &Ahrs::Settings::acc_tau_s, above(0, 600, "s"), "low-pass of the strapdown-frame specific force"},
    {"mag_norm_frac", &Ahrs::Settings::mag_norm_frac, above(0, 10),
     "a field whose norm differs from the reference by more than this fraction is refused"},
    {"mag_dip_deg", &Ahrs::Settings::mag_dip_deg, above(0, 180, "deg"),
     "a field whose dip differs from the reference by more than this is refused"},
    {"mag_min_ok_s", &Ahrs::Settings::mag_min_ok_s, closed(0, 600, "s"),
     "a refused field agrees this long before it steers the heading again"},
    {"mag_new_s", &Ahrs::Settings::mag_new_s, above(0, 3600, "s"),
     "a refused field steady this long while the tool turns becomes the new reference"},
    {"mag_new_min_rate_dps", &Ahrs::Settings::mag_new_min_rate_dps, above(0, 1e4, "deg/s"),
     "... while the mean |rate| is at least this"},
    {"mag_max_reject_s", &Ahrs::Settings::mag_max_reject_s, above(0, 3600, "s"),
     "refused longer than this, the current field is taken regardless"},
    {"rest_gyro_dps", &Ahrs::Settings::rest_gyro_dps, above(0, 1000, "deg/s"),
     "rest: the rate within this of its low-pass"},
    {"rest_rate_dps", &Ahrs::Settings::rest_rate_dps, above(0, 1000, "deg/s"),
     "rest: the low-passed rate within this (or 3 sigma) of the bias"},
    {"rest_accel_g", &Ahrs::Settings::rest_accel_g, above(0, 10, "g"),
     "rest: the specific force within this of its low-pass"},
    {"rest_min_s", &Ahrs::Settings::rest_min_s, above(0, 600, "s"), "rest: the tests pass this long"},
    {"rest_tau_s", &Ahrs::Settings::rest_tau_s, above(0, 600, "s"), "rest: time constant of the low-passes"},
    {"bias_sigma_init_dps", &Ahrs::Settings::bias_sigma_init_dps, above(0, 100, "deg/s"), "bias KF: initial sigma"},
    {"bias_walk_dps_per_s", &Ahrs::Settings::bias_walk_dps_per_s, above(0, 100, "deg/s/s"), "bias KF: random walk"},
    {"bias_sigma_rest_dps", &Ahrs::Settings::bias_sigma_rest_dps, above(0, 100, "deg/s"),
     "bias KF: measurement noise of a rest"},
    {"bias_sigma_motion_dps", &Ahrs::Settings::bias_sigma_motion_dps, above(0, 100, "deg/s"),
     "bias KF: measurement noise of a correction in motion"},
    {"bias_sigma_mag_dps", &Ahrs::Settings::bias_sigma_mag_dps, above(0, 100, "deg/s"),
     "bias KF: the heading correction's measurement of the vertical bias"},
    {"bias_max_dps", &Ahrs::Settings::bias_max_dps, above(0, 1000, "deg/s"), "bias clip"},
    {"scale_min_rate_dps", &Ahrs::Settings::scale_min_rate_dps, above(0, 1e4, "deg/s"),
     "x_s gyro scale: learnt while the tool spins about x_s faster than this"},
    {"scale_spin_s", &Ahrs::Settings::scale_spin_s, above(0, 600, "s"),
     "x_s gyro scale: the spin must have lasted about this long (its low-pass)"},
    {"scale_sigma_init", &Ahrs::Settings::scale_sigma_init, above(0, 1), "x_s gyro scale: initial sigma"},
    {"scale_max", &Ahrs::Settings::scale_max, above(0, 1), "x_s gyro scale: clip"},
    {"gyro_range_dps", &Ahrs::Settings::gyro_range_dps, above(0, 1e5, "deg/s"),
     "gyro range: an axis within 2 % of it is clipped"},
    {"accel_range_g", &Ahrs::Settings::accel_range_g, above(0, 1000, "g"),
     "accelerometer range: an axis within 2 % of it is clipped"},
    {"saturation_hold_s", &Ahrs::Settings::saturation_hold_s, above(0, 60, "s"),
     "after the gyro clips, the attitude stays the TRIAD's this long"},
    {"gap_bridge_ticks", &Ahrs::Settings::gap_bridge_ticks, closed(0, 1000, "ticks"),
     "a gap in the unit's samples up to this long is bridged with the next sample's rate; after a longer one no "
     "angle is valid until a sample fit for the TRIAD restarts the attitude"},
    {"hit_hp_hz", &Ahrs::Settings::hit_hp_hz, above(0, 102, "Hz"),
     "hit: corner of the high-pass the specific force's hit content is taken above"},
    {"hit_g", &Ahrs::Settings::hit_g, above(0, 1000, "g"), "hit: content above hit_hp_hz beyond this is a hit"},
    {"hit_hold_s", &Ahrs::Settings::hit_hold_s, above(0, 60, "s"),
     "hit: the tilt low-pass holds its input this long after the hit"},
    {"arw_deg_per_sqrt_s", &Ahrs::Settings::arw_deg_per_sqrt_s, above(0, 100, "deg/sqrt(s)"),
     "uncertainty model: gyro angle random walk"},
    {"mag_heading_sigma_deg", &Ahrs::Settings::mag_heading_sigma_deg, above(0, 180, "deg"),
     "uncertainty model: heading noise of one magnetometer sample"},
    {"vertical_limit_deg", &Ahrs::Settings::vertical_limit_deg, below(0, 90, "deg"),
     "azimuth and gravity toolface are undefined this close to vertical"},
};

constexpr EnumName kDadModes[] = {{"measured_depth", static_cast<int>(DadKf::Mode::kMeasuredDepth)},
                                  {"accelerometers", static_cast<int>(DadKf::Mode::kAccelerometers)}};
constexpr EnumName kAccRadii[] = {{"dual_acc", static_cast<int>(DadKf::AccRadius::kDualAcc)},
                                  {"single_acc_a", static_cast<int>(DadKf::AccRadius::kSingleAccA)},
                                  {"single_acc_each", static_cast<int>(DadKf::AccRadius::kSingleAccEach)}};

const Field<DadKf::Settings> kDadkf[] = {
    enum_field<&DadKf::Settings::mode>("mode", kDadModes,
                                       "measured_depth (eq 5.1.7, holds its geometry prior until depth arrives) or "
                                       "accelerometers (the radius from eq 5.1.8/5.1.9)"),
    enum_field<&DadKf::Settings::acc_radius>("acc_radius", kAccRadii,
                                             "accelerometer radius: dual_acc (eq 5.1.9), single_acc_a or "
                                             "single_acc_each (eq 5.1.8)"),
    {"accel_sigma_mps2", &DadKf::Settings::accel_sigma_mps2, closed(1e-5, 1e3, "m/s^2"), "base acceleration error"},
    {"angle_sigma_deg", &DadKf::Settings::angle_sigma_deg, closed(1e-4, 90, "deg"), "fused angle error (R floor)"},
    {"rigid_sigma_m", &DadKf::Settings::rigid_sigma_m, closed(1e-7, 1, "m"), "per-tick separation process noise"},
    {"q_gain", &DadKf::Settings::q_gain, closed(0, 1e6), "scales the e_proc part of Q"},
    {"ref_noise_m", &DadKf::Settings::ref_noise_m, closed(0, 1, "m"), "only |e_proc| beyond this inflates Q"},
    {"r_gain", &DadKf::Settings::r_gain, closed(0, 1e6), "scales the e_meas part of R"},
    {"shock_threshold_m", &DadKf::Settings::shock_threshold_m, closed(0, 1e3, "m"), "|e_proc| above this: a shock"},
    {"max_accel_g", &DadKf::Settings::max_accel_g, closed(0.1, 1e3, "g"), "beyond this the input is saturated"},
    {"md_window_ticks", &DadKf::Settings::md_window_ticks, closed(1, 100'000, "ticks"),
     "md mode: eq 5.1.7 over windows of at least this many ticks"},
    {"min_arc_rad", &DadKf::Settings::min_arc_rad, closed(0, 1, "rad"),
     "md mode: a window sweeping less carries no radius information"},
    {"md_memory_rad2", &DadKf::Settings::md_memory_rad2, closed(0, 1e6, "rad^2"), "md LS forgetting (0: none)"},
    {"md_min_info_rad2", &DadKf::Settings::md_min_info_rad2, closed(0, 1e6, "rad^2"),
     "md LS: sum arc^2 before the estimate replaces the prior"},
    {"md_gate_fraction", &DadKf::Settings::md_gate_fraction, closed(0, 100), "md LS outlier gate"},
    {"acc_gate_fraction", &DadKf::Settings::acc_gate_fraction, closed(0, 100), "acc LS outlier gate"},
    {"acc_rate_consistency", &DadKf::Settings::acc_rate_consistency, closed(0, 100),
     "eq 5.1.9: the dual-accelerometer w^2 agrees with the fused rates' within this fraction"},
    {"acc_shock_g", &DadKf::Settings::acc_shock_g, closed(0, 100, "g"), "acc radius: | |f| - 1 g | above this is a hit"},
    {"acc_shock_holdoff_s", &DadKf::Settings::acc_shock_holdoff_s, closed(0, 1e4, "s"),
     "acc radius: no samples for this long after a hit"},
    {"acc_dual_min_info", &DadKf::Settings::acc_dual_min_info, closed(0, 1e9, "(m/s^2)^2"),
     "eq 5.1.9 regression: sum a_B^2 before it replaces the prior"},
    {"acc_memory", &DadKf::Settings::acc_memory, closed(0, 1e6), "acc LS forgetting (0: none)"},
    {"acc_min_info", &DadKf::Settings::acc_min_info, closed(0, 1e6, "(rad/s)^4"),
     "acc LS: sum x^2 before the estimate replaces the prior"},
    {"acc_min_rate_dps", &DadKf::Settings::acc_min_rate_dps, closed(0, 1e4, "deg/s"),
     "acc radius samples need w_perp above this"},
    {"rho_max_m", &DadKf::Settings::rho_max_m, closed(1e-3, 1e5, "m"), "largest radius taken"},
};

constexpr EnumName kSurveyMethods[] = {
    {"mcm", static_cast<int>(fusion::wellpath::Method::kMinimumCurvature)},
    {"tangential", static_cast<int>(fusion::wellpath::Method::kBalancedTangential)},
    {"radius", static_cast<int>(fusion::wellpath::Method::kRadiusOfCurvature)}};

const Field<SurveyTaker::Settings> kSurvey[] = {
    enum_field<&SurveyTaker::Settings::method>("method", kSurveyMethods,
                                               "the running well path between stations (probe-wellpath's names)"),
    {"window_ticks", &SurveyTaker::Settings::window_ticks, closed(1, 12'288, "ticks"),
     "a station averages this many still ticks"},
    {"still_rate_dps", &SurveyTaker::Settings::still_rate_dps, above(0, 1000, "deg/s"),
     "|w| per tick below this: still"},
    {"still_accel_g", &SurveyTaker::Settings::still_accel_g, above(0, 10, "g"),
     "| |f| - 1 g | per tick below this: still"},
    {"tie_tvd_from_md", &SurveyTaker::Settings::tie_tvd_from_md, {},
     "the first station's tvd is its md (as probe-wellpath's default)"},
};

// ---- Messages ----------------------------------------------------------------

using hal::linux_io::toml_number_text;
using hal::linux_io::toml_type_name;

std::string range_text(const Range& r) {
  std::string t = std::string(r.lo_open ? "(" : "[") + toml_number_text(r.lo) + ", " + toml_number_text(r.hi) +
                  (r.hi_open ? ")" : "]");
  if (r.unit[0] != '\0') t += std::string(" ") + r.unit;
  return t;
}

bool in_range(double v, const Range& r) {
  // Written so that NaN fails too (TOML allows nan and inf).
  const bool lo_ok = r.lo_open ? v > r.lo : v >= r.lo;
  const bool hi_ok = r.hi_open ? v < r.hi : v <= r.hi;
  return lo_ok && hi_ok;
}

std::string names_text(std::span<const EnumName> names, const char* sep) {
  std::string t;
  for (const EnumName& n : names) t += (t.empty() ? "" : sep) + std::string(n.name);
  return t;
}

/// A float in its shortest round-trip form, with a ".0" when it would read as an integer.
std::string float_text(float v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string t(buf, res.ptr);
  if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // 'n': inf, nan
  return t;
}

/// `s` for a one-line message: at most 80 characters of it, control
/// characters as \n, \t, \xNN (probe/number_text.hpp).
std::string printable(std::string_view s) { return probe::quote_text(s); }

std::string quoted(const std::string& s) {
  if (s.find_first_of("\"\\\x7f") == std::string::npos &&
      std::none_of(s.begin(), s.end(), [](char c) { return static_cast<unsigned char>(c) < 0x20; })) {
    return "\"" + s + "\"";
  }
  std::ostringstream o;  // toml++ escapes the rest
  o << toml::value<std::string>(s);
  return o.str();
}

// ---- Checking one value --------------------------------------------------------

/// A checked value, waiting to be set (a source sets nothing unless all of it is good).
struct Pending {
  const Entry* entry = nullptr;
  bool b = false;
  double number = 0.0;
  std::string text;
  int enum_value = 0;
};

/// `name` is the key as messages print it (with the source's prefix).
bool check_node(const Entry& e, const toml::node& n, const std::string& name, Pending& out, std::string& msg) {
  out.entry = &e;
  switch (e.kind) {
    case Kind::kBool:
      if (!n.is_boolean()) {
        msg = name + ": expected a boolean, got " + toml_type_name(n.type());
        return false;
      }
      out.b = n.as_boolean()->get();
      return true;
    case Kind::kFloat: {
      double v = 0.0;
      if (n.is_floating_point()) {
        v = n.as_floating_point()->get();
      } else if (n.is_integer()) {
        v = static_cast<double>(n.as_integer()->get());
      } else {
        msg = name + ": expected a number, got " + toml_type_name(n.type());
        return false;
      }
      // As --set (probe/number_text.hpp): a non-zero value below the smallest
      // normal float is no physical quantity.
      if (v != 0.0 && std::fabs(v) < static_cast<double>(FLT_MIN)) {
        msg = name + ": " + toml_number_text(v) + " is below the smallest float (" +
              toml_number_text(static_cast<double>(FLT_MIN)) + ")";
        return false;
      }
      // Judged as it is kept, a float too: 1e300 is no float at all.
      if (!in_range(v, e.range) || !in_range(static_cast<double>(static_cast<float>(v)), e.range)) {
        msg = name + ": " + toml_number_text(v) + " is out of range " + range_text(e.range) +
              (in_range(v, e.range) ? " as a float" : "");
        return false;
      }
      out.number = v;
      return true;
    }
    case Kind::kUint: {
      if (!n.is_integer()) {
        msg = name + ": expected an integer, got " + toml_type_name(n.type());
        return false;
      }
      const int64_t v = n.as_integer()->get();
      if (!in_range(static_cast<double>(v), e.range)) {
        msg = name + ": " + std::to_string(v) + " is out of range " + range_text(e.range);
        return false;
      }
      out.number = static_cast<double>(v);
      return true;
    }
    case Kind::kString:
    case Kind::kEnum: {
      if (!n.is_string()) {
        msg = name + ": expected a string, got " + toml_type_name(n.type());
        return false;
      }
      out.text = n.as_string()->get();
      if (e.kind == Kind::kString) return true;
      for (const EnumName& en : e.names) {
        if (out.text == en.name) {
          out.enum_value = en.value;
          return true;
        }
      }
      msg = name + ": '" + printable(out.text) + "' is not one of " + names_text(e.names, ", ");
      return false;
    }
  }
  return false;
}

void set(const Pending& p) {
  const Entry& e = *p.entry;
  switch (e.kind) {
    case Kind::kBool: *static_cast<bool*>(e.value) = p.b; break;
    case Kind::kFloat: *static_cast<float*>(e.value) = static_cast<float>(p.number); break;
    case Kind::kUint: *static_cast<uint32_t*>(e.value) = static_cast<uint32_t>(p.number); break;
    case Kind::kString: *static_cast<std::string*>(e.value) = p.text; break;
    case Kind::kEnum: e.set_enum(p.enum_value); break;
  }
}

}  // namespace

const char* kind_name(Kind k) {
  switch (k) {
    case Kind::kBool: return "bool";
    case Kind::kFloat: return "float";
    case Kind::kUint: return "uint";
    case Kind::kString: return "string";
    case Kind::kEnum: return "enum";
  }
  return "?";
}

const Entry* Schema::find(std::string_view table, std::string_view key) const {
  for (const Entry& e : entries_) {
    if (e.table == table && key == e.key) return &e;
  }
  return nullptr;
}

std::string Schema::value_text(const Entry& e) {
  switch (e.kind) {
    case Kind::kBool: return *static_cast<const bool*>(e.value) ? "true" : "false";
    case Kind::kFloat: return float_text(*static_cast<const float*>(e.value));
    case Kind::kUint: return std::to_string(*static_cast<const uint32_t*>(e.value));
    case Kind::kString: return quoted(*static_cast<const std::string*>(e.value));
    case Kind::kEnum: {
      const int v = e.get_enum();
      for (const EnumName& n : e.names) {
        if (n.value == v) return quoted(n.name);
      }
      return std::to_string(v);
    }
  }
  return "";
}

bool Schema::apply_toml(std::string_view text, const std::string& source, std::string& err, const std::string& prefix) {
  if (const std::string why = probe::toml_text_problem(text); !why.empty()) {
    err = source + ": " + why + " (not TOML)";
    return false;
  }
  std::vector<Pending> pending;
  try {
    const toml::table root = toml::parse(text, source);
    for (const auto& [tk, tv] : root) {
      const std::string table(tk.str());
      bool known = false;
      for (const TableInfo& t : tables_) known = known || t.name == table;
      if (!known) {
        err = source + ": " +
              (tv.is_table() ? "unknown table [" + prefix + printable(table) + "]" : "unknown key " + prefix + printable(table));
        return false;
      }
      if (!tv.is_table()) {
        err = source + ": " + prefix + printable(table) + ": expected a table, got " + toml_type_name(tv.type());
        return false;
      }
      for (const auto& [k, v] : *tv.as_table()) {
        const std::string name = prefix + table + "." + printable(k.str());
        const Entry* e = find(table, k.str());
        if (e == nullptr) {
          err = source + ": unknown key " + name;
          return false;
        }
        Pending p;
        std::string msg;
        if (!check_node(*e, v, name, p, msg)) {
          err = source + ": " + msg;
          return false;
        }
        pending.push_back(std::move(p));
      }
    }
  } catch (const toml::parse_error& e) {
    const auto& b = e.source().begin;
    err = source + ":" + std::to_string(b.line) + ":" + std::to_string(b.column) +
          ": parse error: " + probe::quote_text(e.description(), 200);
    return false;
  } catch (const std::exception& e) {
    err = source + ": " + e.what();
    return false;
  }
  for (const Pending& p : pending) set(p);
  return true;
}

bool Schema::apply_file(const std::string& path, std::string& err) {
  std::string text;
  if (!probe::read_text_file(path, kSettingsFileLimits, text, err)) return false;
  return apply_toml(text, path, err);
}

bool Schema::apply_assignment(std::string_view assignment, std::string& err) {
  const std::string source = "--set";
  const size_t eq = assignment.find('=');
  const auto trim = [](std::string_view s) {
    while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
    while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
    return s;
  };
  const std::string_view name = eq == std::string_view::npos ? std::string_view() : trim(assignment.substr(0, eq));
  const size_t dot = name.rfind('.');
  if (eq == std::string_view::npos || dot == std::string_view::npos || dot == 0 || dot + 1 == name.size()) {
    err = source + ": '" + printable(assignment) + "' is not table.key=value";
    return false;
  }
  const std::string_view table = name.substr(0, dot), key = name.substr(dot + 1);
  const Entry* e = find(table, key);
  if (e == nullptr) {
    bool known = false;
    for (const TableInfo& t : tables_) known = known || t.name == table;
    err = source + ": " +
          (known ? "unknown key " + printable(name) : "unknown table [" + printable(table) + "]");
    return false;
  }
  const std::string value(trim(assignment.substr(eq + 1)));
  // A number on the command line is a plain decimal: no hex, octal or
  // binary, no digit separators, no inf or nan, and no denormal where a
  // physical value is meant (TOML would take them all).
  if ((e->kind == Kind::kUint || e->kind == Kind::kFloat) && !value.empty() &&
      value.find_first_of("\r\n") == std::string::npos) {
    const bool plain = !value.empty() && value.find_first_not_of("0123456789+-.eE") == std::string::npos &&
                       value.find_first_of("0123456789") != std::string::npos;
    const double v = plain ? std::strtod(value.c_str(), nullptr) : 0.0;
    if (!plain || !std::isfinite(v) || (v != 0.0 && std::fabs(v) < 1.1754944e-38)) {
      err = source + ": " + std::string(name) + ": expected a plain decimal number, got '" + printable(value) + "'";
      return false;
    }
  }
  // The value in TOML syntax: what a settings file would have after "key = ".
  std::optional<toml::table> doc;
  if (value.find_first_of("\r\n") == std::string::npos) {
    try {
      doc = toml::parse("v = " + value);
    } catch (const std::exception&) {
      doc.reset();
    }
  }
  const toml::node* n = doc && doc->size() == 1 ? doc->get("v") : nullptr;
  Pending p;
  std::string msg;
  if ((e->kind == Kind::kString || e->kind == Kind::kEnum) && (n == nullptr || !n->is_string())) {
    const toml::value<std::string> bare(value);  // a bare word: loop.mounting=tool
    if (!check_node(*e, bare, std::string(name), p, msg)) {
      err = source + ": " + msg;
      return false;
    }
  } else if (n == nullptr) {
    const char* want = e->kind == Kind::kBool ? "a boolean" : e->kind == Kind::kFloat ? "a number" : "an integer";
    err = source + ": " + std::string(name) + ": expected " + want + ", got '" + printable(value) + "'";
    return false;
  } else if (!check_node(*e, *n, std::string(name), p, msg)) {
    err = source + ": " + msg;
    return false;
  }
  set(p);
  return true;
}

bool Schema::apply(const std::string& file, const std::vector<std::string>& assignments, std::string& err) {
  if (!file.empty() && !apply_file(file, err)) return false;
  for (const std::string& a : assignments) {
    if (!apply_assignment(a, err)) return false;
  }
  return true;
}

std::string Schema::list() const {
  std::string out =
      "# Settings: a file for --settings FILE.toml, or --set table.key=value (repeatable, applied after the file).\n"
      "# Every key at its default: key = default  # type, range: what it sets.\n";
  for (const TableInfo& t : tables_) {
    out += "\n[" + t.name + "]  # " + t.doc + "\n";
    for (const Entry& e : entries_) {
      if (e.table != t.name) continue;
      std::string line = std::string(e.key) + " = " + value_text(e);
      if (line.size() < 36) line.resize(36, ' ');
      line += "  # ";
      line += kind_name(e.kind);
      if (e.kind == Kind::kFloat || e.kind == Kind::kUint) line += " " + range_text(e.range);
      if (e.kind == Kind::kEnum) line += " " + names_text(e.names, "|");
      line += ": ";
      line += e.doc;
      out += line + "\n";
    }
  }
  return out;
}

void add_loop_settings(Schema& schema, LoopSettings& s) {
  schema.add("loop", "firmware::LoopSettings (firmware/probe_loop.hpp): the 204.8 Hz loop", s, kLoop);
  schema.add("geometry",
             "fusion::Geometry (fusion/geometry.hpp): both IMUs' radii from the centre of rotation, for the "
             "dual-accelerometer sources, the acceleration correction and the DAD-KF, and their offsets from the "
             "tool axis, for the full attitude (a scenario's own in probe-eval)",
             s.orientation.geometry, kGeometry);
  schema.add("orientation",
             "fusion::OrientationCore::Settings (fusion/orientation.hpp): the azimuth and inclination sources, the "
             "baseline KFs",
             s.orientation, kOrientation);
  schema.add("rest_bias", "fusion::RestBias::Settings (fusion/gyro_attitude.hpp): the gyro bias at rests",
             s.orientation.rest_bias, kRestBias);
  schema.add("acc_correction",
             "fusion::AccCorrection::Settings (fusion/acc_correction.hpp): the dynamic-acceleration correction "
             "(on with orientation.acc_correction)",
             s.orientation.acc_correction_settings, kAccCorrection);
  schema.add("shock_gate", "fusion::ShockGate::Settings (fusion/shock_gate.hpp): the gyro rates across a shock",
             s.shock_gate, kShockGate);
  schema.add("slf", "fusion::Slf::Settings (fusion/slf.hpp): the supervised learning filter", s.slf, kSlf);
  schema.add("slkf", "fusion::SlKf::Settings (fusion/slkf.hpp): the SL-KF on the SLF", s.slkf, kSlkf);
  schema.add("ahrs", "fusion::Ahrs::Settings (fusion/ahrs.hpp): each unit's full-attitude filter (tool mounting)",
             s.ahrs, kAhrs);
  schema.add("dadkf", "fusion::DadKf::Settings (fusion/dadkf.hpp): the DAD-KF positions (loop.run_dadkf)", s.dadkf,
             kDadkf);
  schema.add("survey", "fusion::SurveyTaker::Settings (fusion/survey.hpp): survey stations on measured-depth events",
             s.survey, kSurvey);
}

bool check_geometry(const LoopSettings& s, std::string& err) {
  const fusion::Geometry& g = s.orientation.geometry;
  if (fusion::geometry_valid(g)) return true;
  char line[160];
  for (float o : {g.offset_a_y_m, g.offset_a_z_m, g.offset_b_y_m, g.offset_b_z_m}) {
    if (!(o >= -fusion::kGeometryMaxOffsetM && o <= fusion::kGeometryMaxOffsetM)) {
      std::snprintf(line, sizeof line, "geometry: an offset from the tool axis (%g m) is beyond +-%g m",
                    static_cast<double>(o), static_cast<double>(fusion::kGeometryMaxOffsetM));
      err = line;
      return false;
    }
  }
  std::snprintf(line, sizeof line, "geometry.rho_b_m: %g is not at least %g m beyond geometry.rho_a_m %g",
                static_cast<double>(g.rho_b_m), static_cast<double>(fusion::kGeometryMinDM),
                static_cast<double>(g.rho_a_m));
  err = line;
  return false;
}

bool apply_loop_settings(LoopSettings& s, const std::string& file, const std::vector<std::string>& assignments,
                         std::string& err) {
  Schema schema;
  add_loop_settings(schema, s);
  return schema.apply(file, assignments, err) && check_geometry(s, err);
}

}  // namespace probe::settings
