#include "fusion/slkf.hpp"

#include <cmath>

#include "fusion/angles.hpp"

namespace fusion {

namespace {
constexpr float kSqrtHalfPi = 1.25331414f;  // sigma / E|e| for a zero-mean Gaussian
constexpr float kHalfPi = kSqrtHalfPi * kSqrtHalfPi;  // sigma^2 / E|e|^2 likewise

// Peak-hold with release: `held` follows `e` up at once and decays towards
// it by `decay` (exp(-dt/release), 0 = no hold) per tick.
float hold(float& held, float e, float decay) {
  const float released = held * decay;
  held = e > released ? e : released;
  return held;
}

// The uncertainty model's error for these features (kSlkfModelClamped when
// it clamped them); `fallback` without a model (kSlkfUntrained) or for a
// value that is not a positive finite error.
template <class Features>
float modelled_error(float (*model)(const Features&, uint8_t&), const Features& f, float fallback, uint32_t& flags) {
  if (model == nullptr) {
    flags |= kSlkfUntrained;
    return fallback;
  }
  uint8_t mf = 0;
  const float e = model(f, mf);
  if (mf & kModelClamped) flags |= kSlkfModelClamped;
  return finite(e) && e > 0.0f ? e : fallback;
}
}

[[gnu::cold]] SlKf::Status SlKf::init(const Settings& s) {
  s_ = s;
  Status st = Status::kOk;
  const Settings def{};
  auto fix = [&](float& v, float d) {
    if (!(finite(v) && v > 0.0f)) {
      v = d;
      st = Status::kSettingsAdjusted;
    }
  };
  fix(s_.dt_s, def.dt_s);
  if (s_.dt_s > 1.0f) {
    s_.dt_s = def.dt_s;
    st = Status::kSettingsAdjusted;
  }
  fix(s_.bias_walk_dps_per_sqrt_s, def.bias_walk_dps_per_sqrt_s);
  fix(s_.initial_bias_sigma_dps, def.initial_bias_sigma_dps);
  fix(s_.min_q_angle_deg2, def.min_q_angle_deg2);
  fix(s_.min_r_deg2, def.min_r_deg2);
  fix(s_.no_model_rate_error_dps, def.no_model_rate_error_dps);
  fix(s_.no_model_angle_error_deg, def.no_model_angle_error_deg);
  auto decay = [&](float& release_s) -> float {
    if (!finite(release_s) || release_s < 0.0f || release_s > 100.0f) {
      release_s = def.r_release_s;
      st = Status::kSettingsAdjusted;
    }
    return release_s > 0.0f ? std::exp(-s_.dt_s / release_s) : 0.0f;
  };
  if (!(finite(s_.sigma_floor_deg) && s_.sigma_floor_deg >= 0.0f && s_.sigma_floor_deg <= 90.0f)) {
    s_.sigma_floor_deg = def.sigma_floor_deg;
    st = Status::kSettingsAdjusted;
  }
  if (s_.restart_blind_ticks > 1'000'000u) {
    s_.restart_blind_ticks = def.restart_blind_ticks;
    st = Status::kSettingsAdjusted;
  }
  r_decay_ = decay(s_.r_release_s);
  q_decay_ = decay(s_.q_release_s);
  out_ = SlkfOutput{};
  az_ = Axis{};
  inc_ = Axis{};
  return st;
}

void SlKf::shift_azimuth(float delta_deg) {
  if (!finite(delta_deg) || !az_.started) return;
  az_.x[kAngle] = wrap360_deg(az_.x[kAngle] + delta_deg);
  out_.azimuth.angle_deg = az_.x[kAngle];
}

void SlKf::update(const SlfOutput& slf) {
  const SlkfModels* m = s_.models;
  step(az_, out_.azimuth, true, slf.azimuth_valid, slf.azimuth_deg, slf.azimuth_modelled_error_deg,
       slf.azimuth_rate.valid, slf.azimuth_rate.rate_dps, slf.azimuth_rate.modelled_error_dps,
       slf.azimuth_rate.rate_source_dps[2], slf.azimuth_rate.source_valid[2], slf.shock_g,
       m ? m->q_azimuth : nullptr, m ? m->r_azimuth : nullptr);
  step(inc_, out_.inclination, false, slf.inclination_valid, slf.inclination_deg,
       slf.inclination_modelled_error_deg, slf.inclination_rate.valid, slf.inclination_rate.rate_dps,
       slf.inclination_rate.modelled_error_dps, slf.inclination_rate.rate_source_dps[2],
       slf.inclination_rate.source_valid[2], slf.shock_g, m ? m->q_inclination : nullptr,
       m ? m->r_inclination : nullptr);
}

void SlKf::step(Axis& a, SlkfAxisOutput& out, bool circular, bool have_z, float z, float z_err,
                bool have_rate, float rate, float rate_err, float angle_rate, bool angle_rate_valid,
                float shock, float (*qm)(const SlkfQFeatures&, uint8_t&),
                float (*rm)(const SlkfRFeatures&, uint8_t&)) {
  uint32_t flags = 0;
  have_z = have_z && finite(z) && finite(z_err);
  have_rate = have_rate && finite(rate) && finite(rate_err);
  if (!a.started) {
    if (!have_z) {
      out.flags = kSlkfNotStarted;
      out.valid = false;
      return;
    }
    start_axis(a, z, z_err);
  }
  // Blind (neither an angle nor a rate) for longer than the limit: the
  // state is unknown; the next angle starts the axis again.
  if (!have_z && !have_rate && a.blind_ticks < UINT32_MAX) ++a.blind_ticks;
  const bool blind = a.blind_ticks > s_.restart_blind_ticks;
  if (have_z) {
    if (blind) {
      const Axis held = a;
      start_axis(a, z, z_err);
      a.e_rate_held = held.e_rate_held;
      a.e_angle_held = held.e_angle_held;
    }
    a.blind_ticks = 0;
  }
  const Noise q = predict(a, out.q_features, circular, have_rate, rate, rate_err, angle_rate, angle_rate_valid,
                          shock, qm, flags);
  float innov = 0.0f;
  const float r = correct(a, out.r_features, out.q_features, circular, have_z, z, z_err, rm, flags, innov);
  guard_axis(a, circular, have_z, z, q.bias, flags);
  out.angle_deg = a.x[kAngle];
  out.bias_dps = a.x[kBias];
  out.valid = a.started && a.blind_ticks <= s_.restart_blind_ticks;
  if (a.blind_ticks > s_.restart_blind_ticks) flags |= kSlkfBlind;
  out.flags = a.started ? flags : (flags | kSlkfNotStarted);
  out.q_angle_deg2 = q.angle;
  out.r_deg2 = r;
  out.var_angle_deg2 = a.p_aa;
  if (have_z) {
    // The output is this far from the SLF angle it filters, and that angle
    // is e off the truth: the output's error is bounded by their sum.
    const float resid = circular ? circular_diff_deg(z, a.x[kAngle]) : z - a.x[kAngle];
    const float e0 = s_.sigma_floor_deg;
    a.floor_var = kHalfPi * (z_err * z_err + e0 * e0) + resid * resid;
  }
  out.sigma_deg = std::sqrt(a.p_aa + a.floor_var);
  out.var_bias_dps2 = a.p_bb;
  out.innovation_deg = innov;
}

void SlKf::start_axis(Axis& a, float z, float z_err) const {
  a.x[kAngle] = z;
  a.x[kBias] = 0.0f;
  const float e0 = kSqrtHalfPi * (z_err > 0.0f ? z_err : s_.no_model_angle_error_deg);
  a.p_aa = e0 * e0 + s_.min_r_deg2;
  a.p_ab = 0.0f;
  a.p_bb = s_.initial_bias_sigma_dps * s_.initial_bias_sigma_dps;
  a.started = true;
}

SlKf::Noise SlKf::predict(Axis& a, SlkfQFeatures& qf, bool circular, bool have_rate, float rate, float rate_err,
                          float angle_rate, bool angle_rate_valid, float shock,
                          float (*qm)(const SlkfQFeatures&, uint8_t&), uint32_t& flags) const {
  const float dt = s_.dt_s;
  // --- process (Fig 4.2.1): angle += (fused rate - bias) dt -----------------
  const float u = have_rate ? rate : 0.0f;
  if (!have_rate) flags |= kSlkfNoRate;
  float pred = a.x[kAngle] + (u - a.x[kBias]) * dt;
  if (circular) pred = wrap360_deg(pred);
  // Q from the uncertainty model (Fig 4.2.4): process vs measurement rates.
  qf[kQRateDisagreement] = squash((have_rate && angle_rate_valid) ? std::fabs(u - angle_rate) : 1000.0f, kRateScaleDps);
  qf[kQFusedRateError] = squash(have_rate ? rate_err : 1000.0f, kRateScaleDps);
  qf[kQShock] = squash(finite(shock) ? shock : 0.0f, kShockScaleG);
  float e_rate = !have_rate ? 10.0f * s_.no_model_rate_error_dps
                            : modelled_error(qm, qf, s_.no_model_rate_error_dps, flags);
  e_rate = hold(a.e_rate_held, e_rate, q_decay_);
  const float sq = kSqrtHalfPi * e_rate * dt;
  float q_angle = sq * sq;
  if (!(q_angle >= s_.min_q_angle_deg2)) q_angle = s_.min_q_angle_deg2;
  const float q_bias = s_.bias_walk_dps_per_sqrt_s * s_.bias_walk_dps_per_sqrt_s * dt;
  // P = F P F' + Q with F = [1 -dt; 0 1] (block of three distinct entries).
  const float p_aa = a.p_aa - 2.0f * dt * a.p_ab + dt * dt * a.p_bb + q_angle;
  const float p_ab = a.p_ab - dt * a.p_bb;
  const float p_bb = a.p_bb + q_bias;
  a.x[kAngle] = pred;
  a.p_aa = p_aa;
  a.p_ab = p_ab;
  a.p_bb = p_bb;
  return {q_angle, q_bias};
}

float SlKf::correct(Axis& a, SlkfRFeatures& rf, const SlkfQFeatures& qf, bool circular, bool have_z, float z,
                    float z_err, float (*rm)(const SlkfRFeatures&, uint8_t&), uint32_t& flags,
                    float& innov) const {
  // --- measurement (Fig 4.2.2): the SLF angle, R from the uncertainty model -
  const float pred = a.x[kAngle];
  innov = 0.0f;
  if (have_z) innov = circular ? circular_diff_deg(z, pred) : z - pred;
  rf[kRInnovation] = squash(have_z ? std::fabs(innov) : 180.0f, kAngleScaleDeg);
  rf[kRFusedAngleError] = squash(have_z ? z_err : 180.0f, kAngleScaleDeg);
  rf[kRShock] = qf[kQShock];
  float r = 0.0f;
  if (have_z) {
    float e_angle = modelled_error(rm, rf, s_.no_model_angle_error_deg, flags);
    e_angle = hold(a.e_angle_held, e_angle, r_decay_);
    const float sr = kSqrtHalfPi * e_angle;
    r = sr * sr;
    if (!(r >= s_.min_r_deg2)) r = s_.min_r_deg2;
    // Scalar update, H = [1 0]: S = P_aa + R, K = P[:,0] / S.
    const float s = a.p_aa + r;
    const float k_a = a.p_aa / s;
    const float k_b = a.p_ab / s;
    float angle = a.x[kAngle] + k_a * innov;
    if (circular) angle = wrap360_deg(angle);
    a.x[kAngle] = angle;
    a.x[kBias] += k_b * innov;
    // P = (I - K H) P, written on the distinct entries so it stays symmetric:
    // P_aa' = P_aa - k_a P_aa, P_ab' = P_ab - k_a P_ab, P_bb' = P_bb - k_b P_ab.
    const float n_aa = a.p_aa - k_a * a.p_aa;
    const float n_ab = a.p_ab - k_a * a.p_ab;
    const float n_bb = a.p_bb - k_b * a.p_ab;
    a.p_aa = n_aa;
    a.p_ab = n_ab;
    a.p_bb = n_bb;
  } else {
    flags |= kSlkfCoasting;
  }
  return r;
}

void SlKf::guard_axis(Axis& a, bool circular, bool have_z, float z, float q_bias, uint32_t& flags) const {
  // Keep P positive definite against float round-off (|p_ab|^2 < p_aa p_bb).
  if (!(a.p_aa > 0.0f)) a.p_aa = s_.min_q_angle_deg2;
  if (!(a.p_bb > 0.0f)) a.p_bb = q_bias;
  const float lim = 0.999f * std::sqrt(a.p_aa * a.p_bb);
  if (a.p_ab > lim) a.p_ab = lim;
  if (a.p_ab < -lim) a.p_ab = -lim;
  if (!finite(a.x[kAngle]) || !finite(a.x[kBias]) || !finite(a.p_aa) || !finite(a.p_bb)) {
    // Unreachable with finite inputs; the last guard so no NaN ever leaves.
    a = Axis{};
    flags |= kSlkfReset;
    if (have_z) {
      a.x[kAngle] = circular ? wrap360_deg(z) : z;
      a.p_aa = s_.no_model_angle_error_deg * s_.no_model_angle_error_deg;
      a.p_bb = s_.initial_bias_sigma_dps * s_.initial_bias_sigma_dps;
      a.started = true;
    }
  }
  if (!circular) {
    if (a.x[kAngle] < 0.0f) a.x[kAngle] = 0.0f;
    if (a.x[kAngle] > 180.0f) a.x[kAngle] = 180.0f;
  }
}

}  // namespace fusion
