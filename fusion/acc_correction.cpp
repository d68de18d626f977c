#include "fusion/acc_correction.hpp"

#include <cmath>

#include "fusion/settings_fix.hpp"

namespace fusion {

namespace {

float clip(float x, float lim) {
  if (!finite(x)) return 0.0f;
  return x > lim ? lim : (x < -lim ? -lim : x);
}
Vec3f clip(const Vec3f& v, float lim) { return {clip(v.x, lim), clip(v.y, lim), clip(v.z, lim)}; }
float comp(const Vec3f& v, std::size_t j) { return j == 0 ? v.x : (j == 1 ? v.y : v.z); }

// Inputs are bounded before any product so every intermediate stays finite:
// far beyond the ADIS16448's ranges (18 g, 1000 deg/s), yet squares of them
// are ~1e6 at most.
constexpr float kMaxAccel_g = 50.0f;
constexpr float kMaxRate_dps = 2000.0f;

}  // namespace

[[gnu::cold]] bool AccCorrection::init(const Settings& settings, const AccCorrModels& models) {
  const Settings def{};
  Settings s = settings;
  SettingsFix fix;
  if (!geometry_valid(s.geometry)) {
    s.geometry = def.geometry;
    fix.adjusted = true;
  }
  fix(s.dt_s, def.dt_s, positive_finite(s.dt_s, 1.0f));
  fix(s.feature_tc_s, def.feature_tc_s, finite(s.feature_tc_s) && s.feature_tc_s >= 0.0f && s.feature_tc_s <= 60.0f);
  fix(s.innovation_tc_s, def.innovation_tc_s,
      finite(s.innovation_tc_s) && s.innovation_tc_s >= 0.0f && s.innovation_tc_s <= 60.0f);
  fix(s.innovation_max_g, def.innovation_max_g, positive_finite(s.innovation_max_g, 100.0f));
  fix(s.gyro_disagree_max_dps, def.gyro_disagree_max_dps, positive_finite(s.gyro_disagree_max_dps, 1.0e4f));
  fix(s.settle_s, def.settle_s, finite(s.settle_s) && s.settle_s >= 0.0f && s.settle_s <= 60.0f);
  fix(s.saturation_g, def.saturation_g, positive_finite(s.saturation_g, kMaxAccel_g));
  fix(s.radius_min_rate_dps, def.radius_min_rate_dps, positive_finite(s.radius_min_rate_dps, 1.0e4f));
  bool ok = !fix.adjusted;
  if (s.alpha_window < 4 || s.alpha_window > kMaxWindow || (s.alpha_window % 2u) != 0u) {
    s.alpha_window = def.alpha_window;
    ok = false;
  }
  s_ = s;
  models_ = models;
  out_ = AccCorrectionOutput{};
  reset_filters();
  return ok;
}

bool AccCorrection::set_geometry(const Geometry& geometry) {
  if (!geometry_valid(geometry)) return false;
  s_.geometry = geometry;
  return true;
}

void AccCorrection::reset_filters() {
  head_ = count_ = 0;
  have_lp_ = false;
  quiet_ = 0;
  feat_lp_ = {};
  innov_lp_ = disagree_lp_ = Vec3f{};
}

void AccCorrection::update(const AccCorrectionInput& in) {
  AccCorrectionOutput& o = out_;
  if (!in.valid_a || !in.valid_b) {
    o = AccCorrectionOutput{};
    o.flags = kAccCorrNeedsBothUnits | kAccCorrWarmup;
    reset_filters();
    return;
  }
  if (!finite(in.accel_a_g) || !finite(in.accel_b_g) || !finite(in.rate_a_dps) || !finite(in.rate_b_dps)) {
    o = AccCorrectionOutput{};
    o.flags = kAccCorrBadInput | kAccCorrWarmup;
    reset_filters();
    return;
  }
  uint32_t flags = 0;
  const Vec3f fa = clip(in.accel_a_g, kMaxAccel_g), fb = clip(in.accel_b_g, kMaxAccel_g);
  const Vec3f wa = clip(in.rate_a_dps, kMaxRate_dps), wb = clip(in.rate_b_dps, kMaxRate_dps);
  if (max_abs(fa) >= s_.saturation_g || max_abs(fb) >= s_.saturation_g) flags |= kAccCorrSaturated;

  // Kinematic prediction k_gyro from the mean of the two gyros (same body rate).
  const Vec3f w = (0.5f * kRadPerDeg_f) * (wa + wb);  // rad/s
  const Vec3f alpha = angular_acceleration(w, flags);
  const float perp2 = w.y * w.y + w.z * w.z;
  const Vec3f kg{-perp2, alpha.z + w.x * w.y, -alpha.y + w.x * w.z};  // eq 3.3.19, 3.3.25, 3.3.26 (general)
  o.k_gyro_radps2 = kg;
  o.gyro_perp_rate_dps = rad_to_deg(std::sqrt(perp2));

  // Err terms (g). D k / g is the predicted difference (eq 3.3.19).
  const float ra = s_.geometry.rho_a_m, rb = s_.geometry.rho_b_m, d = s_.geometry.d_m();
  const Vec3f diff = fb - fa;
  o.k_meas_radps2 = (kG_mps2_f / d) * diff;
  const Vec3f err1 = diff - (d / kG_mps2_f) * kg;                       // eq 3.3.20, 3.3.27, 3.3.28
  Vec3f err2, err3;
  if (in.up_valid && finite(in.up_a) && finite(in.up_b)) {
    o.raw_dyn_a_g = fa - clip(in.up_a, 2.0f);
    o.raw_dyn_b_g = fb - clip(in.up_b, 2.0f);
    const Vec3f sum = o.raw_dyn_a_g + o.raw_dyn_b_g;
    err2 = sum - ((2.0f * ra + d) / kG_mps2_f) * kg;                    // eq 3.3.22, 3.3.29, 3.3.30
    err3 = sum - ((2.0f * rb - d) / kG_mps2_f) * kg;                    // eq 3.3.23, 3.3.31, 3.3.32
  } else {
    o.raw_dyn_a_g = o.raw_dyn_b_g = Vec3f{};
    flags |= kAccCorrNoGravity;
  }
  for (std::size_t j = 0; j < 3; ++j) {
    o.err1_g[j] = comp(err1, j);
    o.err2_g[j] = comp(err2, j);
    o.err3_g[j] = comp(err3, j);
  }

  filter_features(err1, err2, wa - wb, flags);
  const Vec3f r = model_residuals(flags);
  o.features_valid = true;

  // Corrected k and accelerations a_i = rho_i k (g).
  const Vec3f k = kg + (kG_mps2_f / d) * r;
  o.k_radps2 = k;
  o.dyn_a_g = (ra / kG_mps2_f) * k;
  o.dyn_b_g = (rb / kG_mps2_f) * k;
  const float w2 = k.x < 0.0f ? -k.x : 0.0f;
  o.perp_rate_dps = rad_to_deg(std::sqrt(w2));
  // Radii, eq 3.3.24 on the corrected x accelerations (0/0 guard).
  o.radius_valid = o.perp_rate_dps >= s_.radius_min_rate_dps && w2 > 0.0f;
  if (o.radius_valid) {
    o.radius_a_m = -o.dyn_a_g.x * kG_mps2_f / w2;
    o.radius_b_m = -o.dyn_b_g.x * kG_mps2_f / w2;
  }
  o.flags = flags;
  o.trusted = acc_corr_trusted(flags);
}

Vec3f AccCorrection::angular_acceleration(const Vec3f& w, uint32_t& flags) {
  w_ring_[head_] = w;
  head_ = (head_ + 1u) % kMaxWindow;
  if (count_ < kMaxWindow) ++count_;
  Vec3f alpha;
  const uint32_t n = s_.alpha_window, half = n / 2u;
  if (count_ >= n) {
    // alpha = (mean of the newest half - mean of the oldest half) / (half dt).
    Vec3f newest, oldest;
    for (uint32_t i = 0; i < half; ++i) {
      newest = newest + w_ring_[(head_ + kMaxWindow - 1u - i) % kMaxWindow];
      oldest = oldest + w_ring_[(head_ + kMaxWindow - n + i) % kMaxWindow];
    }
    const float h = static_cast<float>(half);
    alpha = (1.0f / (h * h * s_.dt_s)) * (newest - oldest);
  } else {
    flags |= kAccCorrWarmup;
  }
  return alpha;
}

void AccCorrection::filter_features(const Vec3f& err1, const Vec3f& err2, const Vec3f& dis, uint32_t& flags) {
  // Low-passed features and gate signals (first order, a = dt / (tc + dt)).
  const float af = s_.dt_s / (s_.feature_tc_s + s_.dt_s);
  const float ai = s_.dt_s / (s_.innovation_tc_s + s_.dt_s);
  if (!have_lp_) {
    for (std::size_t j = 0; j < 3; ++j) feat_lp_[j] = {comp(err1, j), comp(err2, j)};
    innov_lp_ = err1;
    disagree_lp_ = dis;
    have_lp_ = true;
  } else {
    for (std::size_t j = 0; j < 3; ++j) {
      feat_lp_[j][0] += af * (comp(err1, j) - feat_lp_[j][0]);
      feat_lp_[j][1] += af * (comp(err2, j) - feat_lp_[j][1]);
    }
    innov_lp_ = innov_lp_ + ai * (err1 - innov_lp_);
    disagree_lp_ = disagree_lp_ + ai * (dis - disagree_lp_);
  }
  if (norm(innov_lp_) > s_.innovation_max_g) flags |= kAccCorrInnovation;
  if (norm(disagree_lp_) > s_.gyro_disagree_max_dps) flags |= kAccCorrGyroDisagree;
  const uint32_t gates = kAccCorrSaturated | kAccCorrWarmup | kAccCorrInnovation | kAccCorrGyroDisagree;
  if (flags & gates) {
    quiet_ = 0;
  } else if (quiet_ < 0xFFFFFFFFu) {
    ++quiet_;
  }
  if (static_cast<float>(quiet_) * s_.dt_s < s_.settle_s) flags |= kAccCorrSettling;
}

Vec3f AccCorrection::model_residuals(uint32_t& flags) {
  // ANFIS residual per axis (Fig 3.3.6), 3 calls.
  AccCorrectionOutput& o = out_;
  const float w_feat = clip(o.gyro_perp_rate_dps, kMaxRate_dps);
  Vec3f r;
  for (std::size_t j = 0; j < 3; ++j) {
    o.features[j] = {clip(feat_lp_[j][0], kFeatureClip_g), clip(feat_lp_[j][1], kFeatureClip_g), w_feat};
    float rj = 0.0f;
    const AccCorrModelFn fn = s_.use_models ? models_.axis[j] : nullptr;
    if (fn == nullptr) {
      flags |= kAccCorrNoModel;
    } else {
      uint32_t mf = 0;
      rj = fn(o.features[j], mf);
      flags |= mf & (kAccCorrModelClamped | kAccCorrModelFallback);
      if (mf & kAccCorrModelFallback) rj = 0.0f;
      rj = clip(rj, kResidualClip_g);
    }
    o.residual_g[j] = rj;
    (j == 0 ? r.x : (j == 1 ? r.y : r.z)) = rj;
  }
  return r;
}

}  // namespace fusion
