#include "fusion/slf.hpp"

#include <cmath>

#include "fusion/angles.hpp"
#include "fusion/settings_fix.hpp"

namespace fusion {

namespace {

/// A peer that is not valid this tick counts as maximal disagreement: the
/// model clamps it to the largest difference it was trained with, so a lone
/// source is never made to look better by its peers' absence.
constexpr float kMissingDiffDeg = 180.0f;
constexpr float kMissingRateDiffDps = 1000.0f;

float absdiff_circ(float a, float b) { return std::fabs(circular_diff_deg(a, b)); }

float peer_diff(const AzimuthOutput& c, const AzimuthOutput& peer) {
  return squash(peer.valid ? absdiff_circ(c.azimuth_deg, peer.azimuth_deg) : kMissingDiffDeg, kAngleScaleDeg);
}

float finite_or(float v, float fallback) { return finite(v) ? v : fallback; }

float rate_diff(bool valid, float a, float b) {
  return squash(valid ? std::fabs(a - b) : kMissingRateDiffDps, kRateScaleDps);
}

uint32_t model_flags_to_slf(uint8_t f) {
  uint32_t out = 0;
  if (f & kModelClamped) out |= kSlfModelClamped;
  if (f & kModelFallback) out |= kSlfModelFallback;
  return out;
}

/// Block d of Fig 4.1.3: normalised inverse-variance weights over the valid
/// entries; returns sum w_i e_i (the fused estimate's expected |error|).
template <std::size_t N>
float weights_from_errors(const std::array<float, N>& err, const std::array<bool, N>& valid, float floor,
                          std::array<float, N>& w) {
  float sum = 0.0f;
  for (std::size_t i = 0; i < N; ++i) {
    w[i] = 0.0f;
    if (!valid[i]) continue;
    const float e = finite(err[i]) && err[i] > 0.0f ? err[i] : 0.0f;
    const float v = e * e + floor * floor;
    w[i] = 1.0f / (v * v);
    sum += w[i];
  }
  float expected = 0.0f;
  if (sum > 0.0f) {
    const float inv = 1.0f / sum;
    for (std::size_t i = 0; i < N; ++i) {
      w[i] *= inv;
      if (valid[i]) expected += w[i] * (err[i] > 0.0f ? err[i] : 0.0f);
    }
  }
  return expected;
}

/// Model call with the untrained fallback (equal weights: any constant error).
template <typename F, typename X>
float call(F fn, const X& x, uint32_t& flags) {
  if (fn == nullptr) {
    flags |= kSlfUntrained;
    return 1.0f;
  }
  uint8_t mf = 0;
  const float e = fn(x, mf);
  flags |= model_flags_to_slf(mf);
  return finite(e) && e > 0.0f ? e : 0.0f;
}

/// A valid azimuth source other than a magnetometer whose field is off its
/// reference (Slf::Settings::mag_only_field_frac).
bool witnessed(const std::array<bool, kAzimuthSourceCount>& valid, const std::array<bool, kUnitCount>& field_off) {
  for (std::size_t i = 0; i < kAzimuthSourceCount; ++i) {
    const bool disturbed_mag = (i == static_cast<std::size_t>(AzimuthSource::mag_a) && field_off[kUnitA]) ||
                               (i == static_cast<std::size_t>(AzimuthSource::mag_b) && field_off[kUnitB]);
    if (valid[i] && !disturbed_mag) return true;
  }
  return false;
}

}  // namespace

[[gnu::cold]] Slf::Status Slf::init(const Settings& s) {
  s_ = s;
  Status st = Status::kOk;
  const Settings def{};
  SettingsFix fix;
  fix(s_.dt_s, def.dt_s, finite(s_.dt_s) && s_.dt_s > 0.0f && s_.dt_s <= 1.0f);
  fix(s_.error_floor_deg, def.error_floor_deg, finite(s_.error_floor_deg) && s_.error_floor_deg > 0.0f);
  fix(s_.rate_error_floor_dps, def.rate_error_floor_dps,
      finite(s_.rate_error_floor_dps) && s_.rate_error_floor_dps > 0.0f);
  fix(s_.shock_hold_s, def.shock_hold_s, finite(s_.shock_hold_s) && s_.shock_hold_s > 0.0f);
  fix(s_.shock_dose_threshold_g, def.shock_dose_threshold_g, finite(s_.shock_dose_threshold_g) && s_.shock_dose_threshold_g >= 0.0f);
  fix(s_.max_rate_dps, def.max_rate_dps, finite(s_.max_rate_dps) && s_.max_rate_dps > 0.0f);
  fix(s_.mag_only_field_frac, def.mag_only_field_frac, finite(s_.mag_only_field_frac) && s_.mag_only_field_frac > 0.0f);
  fix(s_.mag_only_dip_deg, def.mag_only_dip_deg, finite(s_.mag_only_dip_deg) && s_.mag_only_dip_deg > 0.0f);
  if (fix.adjusted) st = Status::kSettingsAdjusted;
  if (s_.rate_window_samples < 1 || s_.rate_window_samples > kMaxWindow) {
    s_.rate_window_samples = def.rate_window_samples;
    st = Status::kSettingsAdjusted;
  }
  out_ = SlfOutput{};
  feat_ = SlfFeatures{};
  ref_field_sum_ = {};
  ref_dip_sum_ = {};
  ref_count_ = {};
  shock_hold_g_ = 0.0f;
  shock_dose_gs_ = 0.0f;
  shock_decay_ = std::exp(-s_.dt_s / s_.shock_hold_s);
  have_prev_gyro_ = {};
  hist_count_ = 0;
  hist_head_ = 0;
  return st;
}

void Slf::learn_reference(const OrientationOutput& o) {
  for (std::size_t u = 0; u < kUnitCount; ++u) {
    const UnitOutput& uo = o.unit[u];
    if (ref_count_[u] >= s_.reference_samples || !uo.present) continue;
    if (!finite(uo.field_mgauss) || !finite(uo.dip_deg) || uo.field_mgauss <= 0.0f) continue;
    ref_field_sum_[u] += uo.field_mgauss;
    ref_dip_sum_[u] += uo.dip_deg;
    ++ref_count_[u];
  }
}

void Slf::shift_azimuth(float delta_deg) {
  if (!finite(delta_deg)) return;
  for (float& a : az_hist_) a = wrap360_deg(a + delta_deg);
  for (float& a : prev_gyro_az_) a = wrap360_deg(a + delta_deg);
  out_.azimuth_deg = wrap360_deg(out_.azimuth_deg + delta_deg);
}

void Slf::update(const OrientationOutput& o) {
  out_.flags &= ~(kSlfModelClamped | kSlfModelFallback | kSlfUntrained | kSlfNoReference | kSlfPeerFloor);
  learn_reference(o);
  // Shock indicator: peak-held | |f| - 1 g | over both units (decays with shock_hold_s).
  float shock_now = 0.0f;
  for (const UnitOutput& uo : o.unit) {
    if (uo.present && finite(uo.gravity_g)) shock_now = std::fmax(shock_now, std::fabs(uo.gravity_g - 1.0f));
  }
  shock_hold_g_ = std::fmax(shock_now, shock_hold_g_ * shock_decay_);
  if (!finite(shock_hold_g_)) shock_hold_g_ = 0.0f;
  out_.shock_g = shock_hold_g_;
  const float over = shock_now - s_.shock_dose_threshold_g;
  if (over > 0.0f && finite(over) && shock_dose_gs_ < 1.0e6f) shock_dose_gs_ += (over < 1.0e3f ? over : 1.0e3f) * s_.dt_s;
  fuse_azimuth(o);
  fuse_inclination(o);
  fuse_rates(o);
}

void Slf::fuse_azimuth(const OrientationOutput& o) {
  const SlfModels* m = s_.models;
  const AzimuthOutput* gyro[2] = {&o[AzimuthSource::gyro_a], &o[AzimuthSource::gyro_b]};
  std::array<bool, kAzimuthSourceCount> valid{};
  std::array<float, kAzimuthSourceCount> err{};
  uint32_t flags = 0;
  std::array<bool, kUnitCount> field_off{};  // Settings::mag_only_field_frac

  for (std::size_t u = 0; u < kUnitCount; ++u) {
    const std::size_t v = 1 - u;
    const AzimuthOutput& c = (u == 0) ? o[AzimuthSource::mag_a] : o[AzimuthSource::mag_b];
    const AzimuthOutput& other = (u == 0) ? o[AzimuthSource::mag_b] : o[AzimuthSource::mag_a];
    MagFeatures& f = feat_.mag[u];
    f[kMagDiffOtherMag] = peer_diff(c, other);
    f[kMagDiffOwnGyro] = peer_diff(c, *gyro[u]);
    f[kMagDiffOtherGyro] = peer_diff(c, *gyro[v]);
    const UnitOutput& uo = o.unit[u];
    if (ref_count_[u] >= s_.reference_samples) {
      const float n = static_cast<float>(ref_count_[u]);
      const float field_ref = ref_field_sum_[u] / n;
      const float d_field = std::fabs(finite_or(uo.field_mgauss, 0.0f) - field_ref);
      const float d_dip = std::fabs(finite_or(uo.dip_deg, 0.0f) - ref_dip_sum_[u] / n);
      f[kMagFieldAnomaly] = squash(d_field, kFieldScaleMgauss);
      f[kMagDipAnomaly] = squash(d_dip, kAngleScaleDeg);
      field_off[u] = !(d_field <= s_.mag_only_field_frac * field_ref) || !(d_dip <= s_.mag_only_dip_deg);
    } else {
      f[kMagFieldAnomaly] = 0.0f;
      f[kMagDipAnomaly] = 0.0f;
      flags |= kSlfNoReference;
    }
    if (uo.field_moving) field_off[u] = true;
    f[kMagShock] = squash(shock_hold_g_, kShockScaleG);
    feat_.mag_valid[u] = c.valid;
    const std::size_t idx = static_cast<std::size_t>(u == 0 ? AzimuthSource::mag_a : AzimuthSource::mag_b);
    valid[idx] = c.valid;
    if (c.valid) err[idx] = call(m ? m->mag : nullptr, f, flags);
  }
  for (std::size_t u = 0; u < kUnitCount; ++u) {
    const std::size_t v = 1 - u;
    const AzimuthOutput& c = *gyro[u];
    GyroFeatures& f = feat_.gyro[u];
    f[kGyroDiffOwnMag] = peer_diff(c, u == 0 ? o[AzimuthSource::mag_a] : o[AzimuthSource::mag_b]);
    f[kGyroDiffOtherMag] = peer_diff(c, u == 0 ? o[AzimuthSource::mag_b] : o[AzimuthSource::mag_a]);
    f[kGyroDiffOtherGyro] = peer_diff(c, *gyro[v]);
    f[kGyroShock] = squash(shock_hold_g_, kShockScaleG);
    f[kGyroOwnMagAnomaly] = feat_.mag[u][kMagFieldAnomaly];
    f[kGyroOtherMagAnomaly] = feat_.mag[v][kMagFieldAnomaly];
    f[kGyroShockDose] = squash(shock_dose_gs_, kShockDoseScaleGs);
    feat_.gyro_valid[u] = c.valid;
    const std::size_t idx = static_cast<std::size_t>(u == 0 ? AzimuthSource::gyro_a : AzimuthSource::gyro_b);
    valid[idx] = c.valid;
    if (c.valid) err[idx] = call(m ? m->gyro : nullptr, f, flags);
  }
  const AzimuthSource acc_src[3] = {AzimuthSource::acc_tangential, AzimuthSource::acc_ratio_a,
                                    AzimuthSource::acc_ratio_b};
  for (std::size_t k = 0; k < 3; ++k) {
    const AzimuthOutput& c = o[acc_src[k]];
    AccAzFeatures& f = feat_.acc[k];
    f[kAccDiffMagA] = peer_diff(c, o[AzimuthSource::mag_a]);
    f[kAccDiffMagB] = peer_diff(c, o[AzimuthSource::mag_b]);
    f[kAccDiffGyroA] = peer_diff(c, *gyro[0]);
    f[kAccDiffGyroB] = peer_diff(c, *gyro[1]);
    feat_.acc_valid[k] = c.valid;
    const std::size_t idx = static_cast<std::size_t>(acc_src[k]);
    // A dual-accelerometer source with no model is not weighed: its errors
    // (Fig 4.1.9) are far larger than the others' and an equal weight would
    // let it pull the mean. Untrained mode (models null) weighs everything.
    const bool usable = c.valid && (m == nullptr || m->acc_azimuth != nullptr);
    valid[idx] = usable;
    if (usable) err[idx] = call(m ? m->acc_azimuth : nullptr, f, flags);
  }

  if (s_.peer_floor && m != nullptr) {
    std::array<float, kAzimuthSourceCount> angle{};
    for (std::size_t i = 0; i < kAzimuthSourceCount; ++i) angle[i] = o.azimuth[i].azimuth_deg;
    if (apply_peer_floor(angle, valid, err)) flags |= kSlfPeerFloor;
  }
  out_.azimuth_error_deg = err;
  out_.azimuth_modelled_error_deg =
      weights_from_errors(err, valid, s_.error_floor_deg, out_.azimuth_weight);
  CircularMean mean;
  for (std::size_t i = 0; i < kAzimuthSourceCount; ++i) {
    if (valid[i]) mean.add(o.azimuth[i].azimuth_deg, out_.azimuth_weight[i]);
  }
  out_.flags &= ~(kSlfNoAzimuthSource | kSlfFieldsDisturbed);
  float az = 0.0f;
  const bool have = mean.get(az);
  if (have && witnessed(valid, field_off)) {
    out_.azimuth_deg = az;
    out_.azimuth_valid = true;
  } else {
    // No source, directions that cancel, or only disturbed magnetometers:
    // hold the last fused value.
    out_.azimuth_valid = false;
    out_.flags |= have ? kSlfFieldsDisturbed : kSlfNoAzimuthSource;
    out_.azimuth_weight.fill(0.0f);
  }
  out_.flags |= flags;
}

void Slf::fuse_inclination(const OrientationOutput& o) {
  const SlfModels* m = s_.models;
  uint32_t flags = 0;
  // Sources: [acc_a, acc_b, gyro_a, gyro_b] inclinations (rig theta_y).
  std::array<float, kInclinationSlfSources> value{};
  std::array<bool, kInclinationSlfSources> valid{};
  for (std::size_t u = 0; u < kUnitCount; ++u) {
    const InclinationOutput& io = o.inclination[u];
    value[u] = io.inclination_deg;
    valid[u] = io.valid && finite(io.inclination_deg);
    const AzimuthOutput& g = u == 0 ? o[AzimuthSource::gyro_a] : o[AzimuthSource::gyro_b];
    value[2 + u] = o.unit[u].gyro_inclination_deg;
    valid[2 + u] = g.valid && finite(o.unit[u].gyro_inclination_deg);
  }
  auto d = [&](std::size_t i, std::size_t j, float missing) {
    return squash(valid[j] ? std::fabs(value[i] - value[j]) : missing, kAngleScaleDeg);
  };
  std::array<float, kInclinationSlfSources> err{};
  for (std::size_t u = 0; u < kUnitCount; ++u) {
    const std::size_t v = 1 - u;
    InclAccFeatures& fa = feat_.incl_acc[u];
    fa[kIaDiffOtherAcc] = d(u, v, kMissingDiffDeg);
    fa[kIaDiffOwnGyro] = d(u, 2 + u, kMissingDiffDeg);
    fa[kIaDiffOtherGyro] = d(u, 2 + v, kMissingDiffDeg);
    fa[kIaGravityAnomaly] =
        squash(o.unit[u].present ? std::fabs(finite_or(o.unit[u].gravity_g, 0.0f) - 1.0f) : 0.0f, kGravityScaleG);
    feat_.incl_acc_valid[u] = valid[u];
    if (valid[u]) err[u] = call(m ? m->incl_acc : nullptr, fa, flags);
    InclGyroFeatures& fg = feat_.incl_gyro[u];
    fg[kIgDiffOwnAcc] = d(2 + u, u, kMissingDiffDeg);
    fg[kIgDiffOtherAcc] = d(2 + u, v, kMissingDiffDeg);
    fg[kIgDiffOtherGyro] = d(2 + u, 2 + v, kMissingDiffDeg);
    fg[kIgShock] = squash(shock_hold_g_, kShockScaleG);
    feat_.incl_gyro_valid[u] = valid[2 + u];
    if (valid[2 + u]) err[2 + u] = call(m ? m->incl_gyro : nullptr, fg, flags);
  }
  out_.inclination_error_deg = err;
  out_.inclination_modelled_error_deg =
      weights_from_errors(err, valid, s_.error_floor_deg, out_.inclination_weight);
  float sw = 0.0f, sv = 0.0f;
  for (std::size_t i = 0; i < kInclinationSlfSources; ++i) {
    if (!valid[i]) continue;
    sw += out_.inclination_weight[i];
    sv += out_.inclination_weight[i] * value[i];
  }
  if (sw > 0.0f && finite(sv / sw)) {
    float inc = sv / sw;
    inc = inc < 0.0f ? 0.0f : (inc > 180.0f ? 180.0f : inc);
    out_.inclination_deg = inc;
    out_.inclination_valid = true;
    out_.flags &= ~kSlfNoInclinationSource;
  } else {
    out_.inclination_valid = false;
    out_.flags |= kSlfNoInclinationSource;
    out_.inclination_weight.fill(0.0f);
  }
  out_.flags |= flags;
}

void Slf::fuse_rates(const OrientationOutput& o) {
  const SlfModels* m = s_.models;
  uint32_t flags = 0;
  const float inv_dt = 1.0f / s_.dt_s;
  // Angle history for the backward difference (only valid fused angles).
  const uint32_t win = s_.rate_window_samples;
  bool angle_rate_valid = false;
  float az_angle_rate = 0.0f, inc_angle_rate = 0.0f;
  if (out_.azimuth_valid && out_.inclination_valid) {
    hist_head_ = (hist_head_ + 1) % (kMaxWindow + 1);
    az_hist_[hist_head_] = out_.azimuth_deg;
    inc_hist_[hist_head_] = out_.inclination_deg;
    if (hist_count_ < kMaxWindow + 1) ++hist_count_;
    if (hist_count_ > win) {
      const uint32_t old = (hist_head_ + (kMaxWindow + 1) - win) % (kMaxWindow + 1);
      const float span = static_cast<float>(win) * s_.dt_s;
      az_angle_rate = circular_diff_deg(az_hist_[hist_head_], az_hist_[old]) / span;
      inc_angle_rate = (inc_hist_[hist_head_] - inc_hist_[old]) / span;
      angle_rate_valid = finite(az_angle_rate) && finite(inc_angle_rate);
    }
  } else {
    hist_count_ = 0;  // a gap breaks the difference
  }
  // Per-tick gyro rates (difference of the integrals: the rig-frame rates).
  std::array<float, 2> gaz{}, ginc{};
  std::array<bool, 2> gvalid{};
  for (std::size_t u = 0; u < kUnitCount; ++u) {
    const AzimuthOutput& g = u == 0 ? o[AzimuthSource::gyro_a] : o[AzimuthSource::gyro_b];
    const float inc = o.unit[u].gyro_inclination_deg;
    if (g.valid && finite(inc)) {
      if (have_prev_gyro_[u]) {
        gaz[u] = circular_diff_deg(g.azimuth_deg, prev_gyro_az_[u]) * inv_dt;
        ginc[u] = (inc - prev_gyro_inc_[u]) * inv_dt;
        gvalid[u] = std::fabs(gaz[u]) <= s_.max_rate_dps && std::fabs(ginc[u]) <= s_.max_rate_dps;
      }
      prev_gyro_az_[u] = g.azimuth_deg;
      prev_gyro_inc_[u] = inc;
      have_prev_gyro_[u] = true;
    } else {
      have_prev_gyro_[u] = false;
    }
  }
  auto axis = [&](SlfAxisRate& r, const std::array<float, 2>& g, float angle_rate,
                  std::array<RateGyroFeatures, kUnitCount>& fg, RateAngleFeatures& fa,
                  float (*gyro_model)(const RateGyroFeatures&, uint8_t&),
                  float (*angle_model)(const RateAngleFeatures&, uint8_t&), std::array<float, 3>& src,
                  std::array<bool, 3>& src_valid) {
    src = {g[0], g[1], angle_rate};
    src_valid = {gvalid[0], gvalid[1], angle_rate_valid};
    std::array<float, 3> err{};
    for (std::size_t u = 0; u < kUnitCount; ++u) {
      const std::size_t v = 1 - u;
      RateGyroFeatures& f = fg[u];
      f[kRgDiffOtherGyro] = rate_diff(src_valid[v], g[u], g[v]);
      f[kRgDiffAngleRate] = rate_diff(angle_rate_valid, g[u], angle_rate);
      f[kRgShock] = squash(shock_hold_g_, kShockScaleG);
      if (src_valid[u]) err[u] = call(m ? gyro_model : nullptr, f, flags);
    }
    fa[kRaDiffGyroA] = rate_diff(src_valid[0], angle_rate, g[0]);
    fa[kRaDiffGyroB] = rate_diff(src_valid[1], angle_rate, g[1]);
    fa[kRaShock] = squash(shock_hold_g_, kShockScaleG);
    if (src_valid[2]) err[2] = call(m ? angle_model : nullptr, fa, flags);
    r.error_dps = err;
    r.rate_source_dps = src;
    r.source_valid = src_valid;
    r.modelled_error_dps = weights_from_errors(err, src_valid, s_.rate_error_floor_dps, r.weight);
    float sw = 0.0f, sv = 0.0f;
    for (std::size_t i = 0; i < 3; ++i) {
      if (!src_valid[i]) continue;
      sw += r.weight[i];
      sv += r.weight[i] * src[i];
    }
    r.valid = sw > 0.0f && finite(sv / sw);
    r.rate_dps = r.valid ? sv / sw : 0.0f;
  };
  axis(out_.azimuth_rate, gaz, az_angle_rate, feat_.rate_az_gyro, feat_.rate_az_angle,
       m ? m->rate_az_gyro : nullptr, m ? m->rate_az_angle : nullptr, feat_.az_rate_dps, feat_.az_rate_valid);
  axis(out_.inclination_rate, ginc, inc_angle_rate, feat_.rate_inc_gyro, feat_.rate_inc_angle,
       m ? m->rate_inc_gyro : nullptr, m ? m->rate_inc_angle : nullptr, feat_.inc_rate_dps,
       feat_.inc_rate_valid);
  if (out_.azimuth_rate.valid && out_.inclination_rate.valid) {
    out_.flags &= ~kSlfNoRate;
  } else {
    out_.flags |= kSlfNoRate;
  }
  out_.flags |= flags;
}

}  // namespace fusion
