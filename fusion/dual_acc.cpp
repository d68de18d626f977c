#include "fusion/dual_acc.hpp"
#include "mathf/trig.hpp"

#include <cmath>

#include "fusion/attitude.hpp"

namespace fusion {

using mathf::sin_rad;
using mathf::cos_rad;

namespace {
float clamp_sin(float incl_deg, float min_sin, bool* floored) {
  float s = finite(incl_deg) ? sin_rad(deg_to_rad(incl_deg)) : 0.0f;
  if (s < 0.0f) s = -s;  // ty outside [0, 180] only by noise; sin(ty) >= 0 on the rig
  const bool f = s < min_sin;
  if (floored != nullptr) *floored = f;
  return f ? min_sin : s;
}
// Rates are bounded to keep every later product finite: 1e5 deg/s is far
// beyond any sensor range (ADIS16448: 1000 deg/s).
float bound(float x, float lim) {
  if (!finite(x)) return 0.0f;
  return x > lim ? lim : (x < -lim ? -lim : x);
}
constexpr float kMaxRate_dps = 1.0e5f;
constexpr float kMaxRate_radps = 1.0e5f * kRadPerDeg_f;
}  // namespace

DualAccSample dual_acc_sample(const Vec3f& a, const Vec3f& b, const Geometry& g) {
  DualAccSample r;
  const float d_m = g.d_m();
  if (!finite(a) || !finite(b) || !finite(d_m) || !(d_m > 0.0f) || !finite(g.rho_a_m)) return r;
  const Vec3f diff = b - a;  // g
  if (!finite(diff)) return r;
  const float k = kG_mps2_f / d_m;  // g -> m/s^2, per metre of D
  r.centripetal_radps2 = -diff.x * k;
  r.tangential_y_radps2 = diff.y * k;
  r.tangential_z_radps2 = diff.z * k;
  if (!finite(r.centripetal_radps2) || !finite(r.tangential_y_radps2) || !finite(r.tangential_z_radps2)) {
    r = DualAccSample{};
    return r;
  }
  r.perp_rate_dps = rad_to_deg(std::sqrt(std::fabs(r.centripetal_radps2)));
  r.centre_accel_g = a - (g.rho_a_m / d_m) * diff;  // the rotational part is rho (f_B - f_A) / D
  const AttitudeFix c = gravity_attitude(r.centre_accel_g);
  r.centre_inclination_valid = c.inclination_valid();
  r.centre_inclination_deg = c.rig_inclination_deg;
  r.valid = true;
  return r;
}

void TangentialRate::init(float dt_s, float min_sin) {
  *this = TangentialRate{};
  dt_s_ = dt_s;
  min_sin_ = min_sin;
}

void TangentialRate::reset() {
  wy_ = wz_ = 0.0f;
  have_prev_ = false;
}

void TangentialRate::hold(float inclination_deg) {
  have_prev_ = false;
  if (!holding_) held_tz_ = -wz_ / sin_ty_;
  holding_ = true;
  sin_ty_ = clamp_sin(inclination_deg, min_sin_, nullptr);
  wz_ = bound(-held_tz_ * sin_ty_, kMaxRate_radps);
}

void TangentialRate::step(float ty, float tz, float inclination_deg) {
  holding_ = false;
  if (!finite(ty) || !finite(tz)) {
    have_prev_ = false;
    return;
  }
  bool floored = false;
  sin_ty_ = clamp_sin(inclination_deg, min_sin_, &floored);
  const float cos_ty = finite(inclination_deg) ? cos_rad(deg_to_rad(inclination_deg)) : 0.0f;
  // Spin about the arm, w_x = -theta_z' cos ty with theta_z' = -w_z / sin ty
  // (rig constraint). Unobservable near vertical: taken as 0 there.
  const float wx = floored ? 0.0f : wz_ * cos_ty / sin_ty_;
  const float ay = ty - wx * wy_;  // alpha_z = Df_y/D - w_x w_y   (eq 3.3.25, general)
  const float az = wx * wz_ - tz;  // alpha_y = w_x w_z - Df_z/D   (eq 3.3.26, general)
  if (have_prev_) {
    wz_ += 0.5f * dt_s_ * (prev_ay_ + ay);
    wy_ += 0.5f * dt_s_ * (prev_az_ + az);
  } else {
    wz_ += dt_s_ * ay;
    wy_ += dt_s_ * az;
  }
  wz_ = bound(wz_, kMaxRate_radps);
  wy_ = bound(wy_, kMaxRate_radps);
  prev_ay_ = ay;
  prev_az_ = az;
  have_prev_ = true;
}

void TangentialRate::constrain_magnitude(float perp_rate_dps) {
  // Eq 4.1.3 gives |w_perp| = W without integration; the tangential terms
  // (eq 3.3.25/3.3.26) give its direction by integration, which drifts. Keep
  // the direction of the integrated state and take its length from W.
  const float w = finite(perp_rate_dps) && perp_rate_dps > 0.0f ? deg_to_rad(bound(perp_rate_dps, kMaxRate_dps)) : 0.0f;
  const float n = std::sqrt(wy_ * wy_ + wz_ * wz_);
  if (!(w > 0.0f) || !(n > 1.0e-9f) || !finite(n)) {
    wy_ = wz_ = 0.0f;  // at rest, or no direction yet: from rest
    return;
  }
  const float k = w / n;
  wy_ *= k;
  wz_ *= k;
}

RatioRates TangentialRate::rates() const {
  RatioRates r;
  r.inclination_rate_dps = rad_to_deg(wy_);
  r.azimuth_rate_dps = bound(rad_to_deg(-wz_ / sin_ty_), kMaxRate_dps);
  r.valid = true;
  return r;
}

void AngleRate::init(float dt_s, uint32_t window) {
  *this = AngleRate{};
  dt_s_ = dt_s;
  window_ = window < 1 ? 1 : (window > kMaxWindow ? kMaxWindow : window);
}

void AngleRate::reset() { head_ = count_ = 0; }

void AngleRate::push(float azimuth_deg, float inclination_deg) {
  if (!finite(azimuth_deg) || !finite(inclination_deg)) {
    reset();
    return;
  }
  az_[head_] = wrap360_deg(azimuth_deg);
  inc_[head_] = inclination_deg;
  head_ = (head_ + 1) % (kMaxWindow + 1);
  if (count_ < kMaxWindow + 1) ++count_;
}

RatioRates AngleRate::rates() const {
  RatioRates r;
  if (count_ < window_ + 1) return r;
  const uint32_t n = kMaxWindow + 1;
  const uint32_t newest = (head_ + n - 1) % n;
  const uint32_t oldest = (head_ + n - 1 - window_) % n;
  const float span_s = static_cast<float>(window_) * dt_s_;
  r.azimuth_rate_dps = circular_diff_deg(az_[newest], az_[oldest]) / span_s;
  r.inclination_rate_dps = bound((inc_[newest] - inc_[oldest]) / span_s, kMaxRate_dps);
  r.valid = true;
  return r;
}

void AccAzimuth::init(const Settings& settings) {
  *this = AccAzimuth{};
  s_ = settings;
}

void AccAzimuth::start(float azimuth_deg, float inclination_deg) {
  azimuth_deg_ = wrap360_deg(azimuth_deg);
  inclination_deg_ = finite(inclination_deg) ? inclination_deg : 0.0f;
  prev_dz_ = prev_dy_ = 0.0f;
  last_gz_ = last_gy_ = 0.0f;
  direction_age_s_ = 1.0e9f;
  filt_rz_ = filt_ry_ = 0.0f;
  have_filt_ = false;
  have_prev_ = false;
  started_ = true;
}

uint32_t AccAzimuth::step(float perp_rate_dps, const RatioRates& ratio, float inclination_deg) {
  uint32_t flags = 0;
  if (!started_) return kAccNoDirection;
  const float w = finite(perp_rate_dps) && perp_rate_dps > 0.0f ? bound(perp_rate_dps, kMaxRate_dps) : 0.0f;
  if (w < s_.threshold_dps) flags |= kAccBelowThreshold;
  bool floored = false;
  (void)clamp_sin(inclination_deg, s_.min_sin, &floored);
  if (floored) flags |= kAccNearVertical;
  // The split uses the TRUE sine, not the floored one: with the floor, an
  // azimuth-dominated motion below 3 deg was given W / sin(3 deg) instead of
  // W / sin(ty) (too small), and the error went into the integral for good.
  // Where the true split gain is beyond 1/min_sin the azimuth is declared
  // unobservable instead (below).
  const float s = clamp_sin(inclination_deg, 1.0e-6f, nullptr);
  const float max_gain = 1.0f / s_.min_sin;
  direction_age_s_ = direction_age_s_ < 1.0e9f ? direction_age_s_ + s_.dt_s : direction_age_s_;
  Split split;
  if (!ratio.valid) {
    flags |= kAccRatioInvalid;
    // No rates this tick (a reset backward difference, a shock): the
    // direction of the rig's motion does not jump, so the last direction
    // splits W for up to direction_hold_s. Adding a zero rate while the arm
    // moves would lose that motion from the integral forever.
    if (direction_age_s_ <= s_.direction_hold_s) {
      split.gz = last_gz_;
      split.gy = last_gy_;
      split.have_dir = true;
      flags |= kAccDirectionHeld;
    } else {
      flags |= kAccNoDirection;
    }
  } else {
    split = ratio_split(ratio, w, s, max_gain, flags);
  }
  float dz = 0.0f, dy = 0.0f;
  if (split.have_dir) {
    dy = bound(w * split.gy, kMaxRate_dps);
    if ((flags & kAccAzimuthUnobservable) || std::fabs(split.gz) > max_gain) {
      // |gz| = |rz| / sqrt(ry^2 + rz^2 sin^2 ty) <= 1/sin ty: beyond 1/min_sin
      // the azimuth part of W (theta_z' sin ty) is too small to be divided
      // out; an azimuth turn about a vertical arm is a spin the two
      // accelerometers do not see at all (dual_acc.hpp).
      flags |= kAccAzimuthUnobservable;
    } else if (split.no_az_rate) {
      flags |= kAccNoAzimuthRate;
    } else {
      dz = bound(w * split.gz, kMaxRate_dps);
    }
  }
  integrate(dz, dy);
  return flags;
}

AccAzimuth::Split AccAzimuth::ratio_split(const RatioRates& ratio, float w, float s, float max_gain,
                                          uint32_t& flags) {
  Split split;
  float rz = bound(ratio.azimuth_rate_dps, kMaxRate_dps);
  float ry = bound(ratio.inclination_rate_dps, kMaxRate_dps);
  if (s_.direction_tc_s > 0.0f) {
    if (have_filt_) {
      const float a = s_.dt_s / (s_.direction_tc_s + s_.dt_s);
      filt_rz_ += a * (rz - filt_rz_);
      filt_ry_ += a * (ry - filt_ry_);
    } else {
      filt_rz_ = rz;
      filt_ry_ = ry;
      have_filt_ = true;
    }
    rz = filt_rz_;
    ry = filt_ry_;
  }
  const float perp_r = std::sqrt(ry * ry + (rz * s) * (rz * s));  // |w_perp| of the source
  // The ratio source sees the azimuth turn but the arm is near vertical:
  // the turn is (nearly) a spin about the arm, invisible to the
  // accelerometers (|rz| / perp_r = 1/sin ty beyond 1/min_sin), whatever W.
  if (std::fabs(rz) >= s_.ratio_min_rate_dps && std::fabs(rz) > max_gain * perp_r) {
    flags |= kAccAzimuthUnobservable;
  }
  const bool inconsistent = s_.consistency_rel >= 0.0f && w > s_.consistency_abs_dps &&
                            std::fabs(perp_r - w) > s_.consistency_rel * w + s_.consistency_abs_dps;
  if (inconsistent && direction_age_s_ <= s_.direction_hold_s) {
    split.gz = last_gz_;
    split.gy = last_gy_;
    split.have_dir = true;
    flags |= kAccDirectionHeld;
  } else if (inconsistent || !(perp_r >= s_.ratio_min_rate_dps)) {
    flags |= kAccNoDirection;
  } else {
    // eq 4.1.4-4.1.7 in the perpendicular-rate plane: k = W / perp_r.
    split.gz = rz / perp_r;
    split.gy = ry / perp_r;
    // Pure inclination motion: the ratio source's azimuth rate is within
    // its resolution of zero, and W is all inclination. Hold the azimuth
    // rather than scale the ratio noise by W / perp_r.
    split.no_az_rate = std::fabs(rz) < s_.ratio_min_rate_dps;
    split.have_dir = true;
    last_gz_ = split.gz;
    last_gy_ = split.gy;
    direction_age_s_ = 0.0f;
  }
  return split;
}

void AccAzimuth::integrate(float dz, float dy) {
  const float dt = s_.dt_s;
  const float inc_z = have_prev_ ? 0.5f * dt * (prev_dz_ + dz) : dt * dz;
  const float inc_y = have_prev_ ? 0.5f * dt * (prev_dy_ + dy) : dt * dy;
  azimuth_deg_ = wrap360_deg(azimuth_deg_ + inc_z);
  inclination_deg_ += inc_y;
  if (!finite(inclination_deg_) || std::fabs(inclination_deg_) > 1.0e6f) inclination_deg_ = 0.0f;
  prev_dz_ = dz;
  prev_dy_ = dy;
  have_prev_ = true;
}

}  // namespace fusion
