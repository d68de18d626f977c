#include "fusion/ahrs.hpp"

#include <cmath>

#include "fusion/angles.hpp"
#include "mathf/trig.hpp"

namespace fusion {

using mathf::sincos_rad;
using mathf::sin_rad;
using mathf::cos_rad;

namespace {

/// v_ned = q v q* (q: sensor -> NED).
Vec3f rotate(const Quatf& q, const Vec3f& v) {
  const Vec3f u{q.x, q.y, q.z};
  const Vec3f t = 2.0f * cross(u, v);
  return v + q.w * t + cross(u, t);
}

/// A rotation about NED Down by `angle_rad`.
Quatf about_down(float angle_rad) {
  float s = 0.0f, c = 1.0f;
  sincos_rad(0.5f * angle_rad, s, c);
  return {c, 0.0f, 0.0f, s};
}

/// The shortest rotation taking unit vector `from` onto unit vector `to`.
Quatf rotation_between(const Vec3f& from, const Vec3f& to) {
  const float d = dot(from, to);
  if (d < -0.999999f) {  // opposite: any axis perpendicular to `from` (about NED north or east)
    const Vec3f axis = std::fabs(from.x) < 0.9f ? cross(from, Vec3f{1.0f, 0.0f, 0.0f}) : cross(from, Vec3f{0.0f, 1.0f, 0.0f});
    Vec3f a;
    if (!unit_vector(axis, a)) return Quatf{};
    return {0.0f, a.x, a.y, a.z};
  }
  const Vec3f c = cross(from, to);
  Quatf q{1.0f + d, c.x, c.y, c.z};
  quat_normalise(q);
  return q;
}

float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

constexpr Vec3f kUp{0.0f, 0.0f, -1.0f};  // NED: the specific force at rest points up

}  // namespace

Vec3f Ahrs::Highpass2::step(const Vec3f& x) {
  if (!started) {  // as if the first sample had always been there: no step response
    x1 = x2 = x;
    y1 = y2 = Vec3f{};
    started = true;
  }
  const Vec3f y = b0 * x + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
  x2 = x1;
  x1 = x;
  y2 = y1;
  y1 = y;
  return y;
}

float Ahrs::hit_level_g() const { return std::fmax(out_.hit_g, hit_hold_ > 0 ? hit_peak_g_ : 0.0f); }

Vec3f Ahrs::Lowpass2::step(const Vec3f& x) {
  if (n < warm) {  // the mean of the first tau_s, then the filter in its steady state there
    sum = sum + x;
    ++n;
    const Vec3f mean = (1.0f / static_cast<float>(n)) * sum;
    ic1 = Vec3f{};
    ic2 = mean;
    y = mean;
    return mean;
  }
  const Vec3f v3 = x - ic2;
  const Vec3f v1 = a1 * ic1 + a2 * v3;
  const Vec3f v2 = ic2 + a2 * ic1 + a3 * v3;
  ic1 = 2.0f * v1 - ic1;
  ic2 = 2.0f * v2 - ic2;
  y = v2;
  return v2;
}

namespace {
// How far from 1 g the specific force may be for the TRIAD attitude of a
// clipped-gyro tick: the tool's own acceleration and a hit's ring both show
// there, and a tilt error of ~asin(tol) follows from what passes.
constexpr float kTriadGravityTolG = 0.05f;
constexpr uint32_t kTriadSettleTicks = 20u;
// This tick's TRIAD stands where its tool axis is within ~2 deg of the one
// turned on from two ticks ago (cos 2 deg).
constexpr float kTriadAxisAgreeCos = 0.99939083f;
}  // namespace

void Ahrs::update(const AhrsInput& in) {
  out_.flags &= ~(kAhrsMagRejected | kAhrsRest | kAhrsGyroSaturated | kAhrsAccelSaturated | kAhrsBadInput |
                  kAhrsNewField | kAhrsHit | kAhrsRateShared | kAhrsCoasting);
  if (in.rate_shared) out_.flags |= kAhrsRateShared;
  if (!in.valid || !finite(in.gyro_dps) || !finite(in.accel_g) || !finite(in.mag_mgauss)) {
    skip_input();
    return;
  }
  const float gyro_clip_dps = 0.98f * s_.gyro_range_dps;
  const bool gyro_sat = max_abs(in.gyro_dps) >= gyro_clip_dps;
  const bool accel_sat = max_abs(in.accel_g) >= 0.98f * s_.accel_range_g;
  // The specific force at the tool axis: off it, a spin at 1000 deg/s puts
  // 0.93 g of centripetal acceleration on an IMU 3 cm out. A clipped gyro
  // gives too small a rate, and the TRIAD's gravity test sees the rest.
  const Vec3f accel_g = s_.lever_arm_m.x == 0.0f && s_.lever_arm_m.y == 0.0f && s_.lever_arm_m.z == 0.0f
                            ? in.accel_g
                            : in.accel_g - lever_accel_g(in.gyro_dps - bias_);
  out_.flags |= (gyro_sat ? kAhrsGyroSaturated : 0u) | (accel_sat ? kAhrsAccelSaturated : 0u);
  if (gyro_sat || accel_sat) ++out_.saturated_ticks;

  detect_hit(accel_g);
  detect_rest(in.gyro_dps, accel_g, in.mag_valid ? &in.mag_mgauss : nullptr);
  const Quatf q = quat_mul(about_down(heading_rad_), quat_mul(q_tilt_, q_gyro_));
  const Vec3f g = in.gyro_dps - bias_;
  rate_x_dps_ = g.x;
  spin_x_lp_dps_ += (s_.dt_s / s_.scale_spin_s) * (g.x - spin_x_lp_dps_);
  const Vec3f w = g - Vec3f{scale_x_ * g.x, 0.0f, 0.0f} - quat_ned_to_sensor(q, earth_rate_ned_dps_);
  if (back_from_gap(w)) {
    relocate(accel_g, in.mag_valid ? &in.mag_mgauss : nullptr, accel_sat);
    return;
  }
  // A clipped gyro integrates less turn than the tool made: while it clips
  // (and saturation_hold_s after) the attitude is the accelerometer's and
  // magnetometer's of each tick (TRIAD), and the low-pass starts afresh
  // from there; strapdown on clipped rates ends tens of degrees off.
  if (gyro_sat) sat_hold_ = static_cast<uint32_t>(s_.saturation_hold_s / s_.dt_s) + 1u;
  // Gravity fit for the TRIAD: no hit, no clipped accelerometer and (while
  // the gyro clips or just did, where the TRIAD is used) the specific force
  // within kTriadGravityTolG of 1 g, for kTriadSettleTicks in a row (the
  // ring of a hit outlasts its detection). The history of the last two
  // ticks is kept only there too.
  const bool clip_window = sat_hold_ > 0;
  bool off_g = accel_sat || (out_.flags & kAhrsHit) != 0;
  if (clip_window) {
    const float f2 = dot(accel_g, accel_g);
    constexpr float lo = 1.0f - kTriadGravityTolG, hi = 1.0f + kTriadGravityTolG;
    off_g = off_g || f2 < lo * lo || f2 > hi * hi;
  }
  triad_ok_ticks_ = off_g ? 0u : (triad_ok_ticks_ < kTriadSettleTicks ? triad_ok_ticks_ + 1u : triad_ok_ticks_);
  if (clip_window) {
    const Past one_ago = past_[0], two_ago = past_[1];
    const bool have_past = past_n_ >= 2;
    past_[1] = past_[0];
    past_[0] = Past{w, accel_g, in.mag_mgauss, in.mag_valid};
    if (past_n_ < 2) ++past_n_;
    --sat_hold_;
    const bool no_gravity = triad_ok_ticks_ < kTriadSettleTicks;
    // This tick's TRIAD where its tool axis agrees with the TRIAD of two
    // ticks ago turned on by the two rates since (they miss only turn about
    // x_s, so they keep the axis): a hit's onset, which can pass the
    // gravity test before the hit is detected, shows as a disagreement, and
    // the turned attitude stands for that tick.
    if (!no_gravity && have_past && two_ago.mag_valid && have_heading_ &&
        restart_from_triad(two_ago.accel_g, two_ago.mag_mgauss)) {
      prev_w_ = deg_to_rad(1.0f) * two_ago.w_dps;
      have_prev_w_ = true;
      predict(one_ago.w_dps);
      predict(w);
      const Quatf turned = q_gyro_;
      const float var_turned = var_tilt_;
      if (in.mag_valid && restart_from_triad(accel_g, in.mag_mgauss) &&
          dot(quat_x_ned(q_gyro_), quat_x_ned(turned)) < kTriadAxisAgreeCos) {
        q_gyro_ = turned;
        var_tilt_ = var_heading_ = var_turned;
      }
      publish();
      return;
    }
    // Clipping through a hit: the specific force is the hit's, so neither
    // a TRIAD nor a tilt or heading correction (the field heading needs
    // Down in sensor axes) can be had. The clipped rates still turn the
    // tool axis right where only x_s clips (the turn they miss is about
    // it); the toolface they give is not.
    if (gyro_sat && no_gravity && started_) {
      predict(w);
      publish();
      coast_validity(std::fmax(std::fabs(in.gyro_dps.y), std::fabs(in.gyro_dps.z)) >= gyro_clip_dps);
      return;
    }
  } else {
    past_n_ = 0;
  }
  q_sample_ = q_gyro_;
  if (started_) predict(w);
  started_ = true;
  out_.flags &= ~kAhrsNotStarted;
  correct_tilt(accel_g);
  if (in.mag_valid) correct_heading(in.mag_mgauss, w);
  publish();
}

Vec3f Ahrs::lever_accel_g(const Vec3f& w_dps) {
  // Rigid body: f(r) = f(0) + alpha x r + w x (w x r). A rate sample is its
  // tick's mean, half a tick before the accelerometer's instant: the rate
  // at the instant is the sample plus half a tick of alpha, the difference
  // of the last two samples (whose own time is a tick before; carried
  // forward, it rings on the sweeps' reversals).
  const Vec3f w = deg_to_rad(1.0f) * w_dps;
  const Vec3f alpha = have_lever_w_ ? (1.0f / s_.dt_s) * (w - lever_w_) : Vec3f{};
  lever_w_ = w;
  have_lever_w_ = true;
  const Vec3f wt = w + (0.5f * s_.dt_s) * alpha;
  const Vec3f& r = s_.lever_arm_m;
  return (1.0f / kG_mps2_f) * (cross(alpha, r) + cross(wt, cross(wt, r)));
}

void Ahrs::skip_input() {
  // No sample this tick (the unit out, or a non-finite input): a gap the
  // next valid one bridges or, when long, ends in kAhrsLost.
  out_.flags |= kAhrsBadInput;
  past_n_ = 0;
  have_lever_w_ = false;
  if (started_ && gap_ticks_ < UINT32_MAX) ++gap_ticks_;
}

bool Ahrs::back_from_gap(const Vec3f& w_dps) {
  if (gap_ticks_ > 0) {
    // The turn of a short gap is this sample's rate for each tick missed;
    // after a longer one the attitude is not known.
    if (gap_ticks_ <= s_.gap_bridge_ticks) {
      for (uint32_t k = 0; k < gap_ticks_; ++k) predict(w_dps);
    } else {
      lost_ = true;
    }
    gap_ticks_ = 0;
  }
  return lost_;
}

void Ahrs::relocate(const Vec3f& accel_g, const Vec3f* mag_mgauss, bool accel_sat) {
  // The first sample after a long gap that is fit for the TRIAD (as a
  // clipped gyro's: specific force near 1 g, no hit, a field) is the
  // attitude; the strapdown and the corrections go on from there. Until
  // then every angle is flagged not valid.
  const float f2 = dot(accel_g, accel_g);
  constexpr float lo = 1.0f - kTriadGravityTolG, hi = 1.0f + kTriadGravityTolG;
  const bool fit = !accel_sat && (out_.flags & kAhrsHit) == 0 && f2 >= lo * lo && f2 <= hi * hi;
  // And the field the Earth's (the norm and dip tests of correct_heading
  // against the accepted reference): a magnet near the unit as it comes
  // back would turn the heading by what it turns the field.
  bool earth = mag_mgauss != nullptr;
  if (earth && have_ref_) {
    const Vec3f& m = *mag_mgauss;
    const float fn = std::sqrt(f2), mn = norm(m);
    earth = fn > 0.0f && mn > 1.0f;
    if (earth) {
      const float sd = clampf(-dot(accel_g, m) / (fn * mn), -1.0f, 1.0f);  // sin(dip): the field along Down
      const float dip = rad_to_deg(fast_atan2(sd, std::sqrt(1.0f - sd * sd)));
      earth = std::fabs(mn - ref_norm_) < s_.mag_norm_frac * ref_norm_ && std::fabs(dip - ref_dip_) < s_.mag_dip_deg;
    }
  }
  if (fit && earth && restart_from_triad(accel_g, *mag_mgauss)) {
    lost_ = false;
    have_prev_w_ = false;
    out_.flags &= ~kAhrsLost;
    publish();
    return;
  }
  out_.flags |= kAhrsLost;
  publish();
  out_.angles.inclination_valid = out_.angles.azimuth_valid = false;
  out_.angles.toolface_valid = out_.angles.magnetic_toolface_valid = false;
}

void Ahrs::coast_validity(bool yz_clipped) {
  out_.flags |= kAhrsCoasting;
  out_.angles.toolface_valid = false;
  out_.angles.magnetic_toolface_valid = false;
  if (yz_clipped) {
    out_.angles.inclination_valid = false;
    out_.angles.azimuth_valid = false;
  }
}

bool Ahrs::restart_from_triad(const Vec3f& accel_g, const Vec3f& mag_mgauss) {
  Vec3f up, east, north;
  if (!unit_vector(accel_g, up)) return false;
  const Vec3f down = -up;
  if (!unit_vector(cross(down, mag_mgauss), east)) return false;
  north = cross(east, down);
  q_gyro_ = quat_from_ned_axes(north, east, down);
  q_tilt_ = Quatf{};
  heading_rad_ = 0.0f;
  acc_lp_.init(s_.acc_tau_s, s_.dt_s);
  hist_i_ = hist_n_ = 0;  // the strapdown frame starts afresh
  const float sm = deg_to_rad(s_.mag_heading_sigma_deg);
  var_tilt_ = var_heading_ = 4.0f * sm * sm;
  return true;
}

void Ahrs::predict(const Vec3f& w_dps) {
  // The turn between two ticks from the rate samples, which lag their tick
  // by gyro_lag_ticks: the rate at the interval's midpoint interpolated
  // between this sample and the last (0.5: this sample, an interval mean;
  // 0: the trapezoid of two instants), plus the coning term. Half a tick
  // wrong is 1.7 deg at 700 deg/s.
  const float dt = s_.dt_s;
  const Vec3f w = deg_to_rad(1.0f) * w_dps;
  const float c = 0.5f - s_.gyro_lag_ticks;
  const Vec3f phi = have_prev_w_ ? dt * ((1.0f - c) * w + c * prev_w_) + (dt * dt / 12.0f) * cross(prev_w_, w) : dt * w;
  prev_w_ = w;
  have_prev_w_ = true;
  q_gyro_ = quat_mul(q_gyro_, quat_from_rotation_vector(phi));
  // The accelerometer and magnetometer samples are the same window's means:
  // they belong to the attitude sample_lag_ticks before the tick.
  q_sample_ = s_.sample_lag_ticks > 0.0f ? quat_mul(q_gyro_, quat_from_rotation_vector((-s_.sample_lag_ticks * dt) * w))
                                         : q_gyro_;
  quat_normalise(q_gyro_);
  // Attitude error growth: angle random walk, and the bias error integrated.
  const float sb = std::sqrt(bias_var_) * s_.dt_s;
  const float arw = deg_to_rad(s_.arw_deg_per_sqrt_s);
  const float st = std::sqrt(var_tilt_) + sb, sh = std::sqrt(var_heading_) + sb;
  var_tilt_ = st * st + arw * arw * s_.dt_s;
  var_heading_ = sh * sh + arw * arw * s_.dt_s;
  bias_var_ += deg_to_rad(s_.bias_walk_dps_per_s) * deg_to_rad(s_.bias_walk_dps_per_s) * s_.dt_s;
}

void Ahrs::correct_tilt(const Vec3f& accel_g) {
  // The specific force in the strapdown frame, low-passed there; the tilt
  // correction turns its direction onto Up in full (the low-pass is the
  // smoothing), so q_tilt * q_gyro has gravity where the data says it is.
  // The input runs kTiltDelay ticks late, so the samples of a hit's onset
  // that came before its detection stay out with the rest of it; through a
  // hit the low-pass pauses (gravity barely moves in the strapdown frame in
  // a fifth of a second, and 10 ms late is nothing to a 3 s low-pass).
  const Vec3f f_now = rotate(q_sample_, accel_g);
  const Vec3f f_in = hist_n_ >= kTiltDelay ? f_hist_[hist_i_] : f_now;
  f_hist_[hist_i_] = f_now;
  hist_i_ = (hist_i_ + 1u) % kTiltDelay;
  if (hist_n_ < kTiltDelay) ++hist_n_;
  const bool hit = tilt_hold_ > 0 && acc_lp_.n > 0;
  if (tilt_hold_ > 0) --tilt_hold_;
  const Vec3f f_lp = hit ? acc_lp_.y : acc_lp_.step(f_in);
  Vec3f v;
  tilt_corr_rad_ = Vec3f{};
  if (!unit_vector(rotate(q_tilt_, f_lp), v)) return;
  const Quatf c = rotation_between(v, kUp);
  q_tilt_ = quat_mul(c, q_tilt_);
  quat_normalise(q_tilt_);
  tilt_corr_rad_ = 2.0f * Vec3f{c.x, c.y, c.z};
  // The low-passed direction's own error: a fixed share of a degree (the
  // residual of motion the low-pass lets through) that the filter keeps.
  const float sys = deg_to_rad(0.2f);
  const float k = s_.dt_s / s_.acc_tau_s;
  var_tilt_ = (1.0f - k) * (1.0f - k) * var_tilt_ + (1.0f - (1.0f - k) * (1.0f - k)) * sys * sys;
  if ((out_.flags & kAhrsRest) == 0 && acc_lp_.n >= acc_lp_.warm && !hit) {
    // In motion the correction rate is the horizontal bias error seen
    // through the attitude (bias b too small by e turns the estimate by e).
    const Quatf qt = quat_mul(q_tilt_, q_gyro_);
    const Vec3f c_body = (1.0f / deg_to_rad(s_.dt_s)) * quat_ned_to_sensor(qt, tilt_corr_rad_);
    bias_measure(bias_ - c_body, s_.bias_sigma_motion_dps);
  }
}

void Ahrs::correct_heading(const Vec3f& mag_mgauss, const Vec3f& w_dps) {
  const Quatf q6 = quat_mul(q_tilt_, q_gyro_);
  const Vec3f m = rotate(quat_mul(q_tilt_, q_sample_), mag_mgauss);
  const float horiz = std::sqrt(m.x * m.x + m.y * m.y);
  const float norm = std::sqrt(horiz * horiz + m.z * m.z);
  if (!(norm > 1.0f) || !(horiz > 0.02f * norm)) {
    out_.flags |= kAhrsMagRejected;
    return;
  }
  const float dip = rad_to_deg(fast_atan2(m.z, horiz));
  const float psi = fast_atan2(m.y, m.x);
  out_.field_mgauss = norm;
  out_.dip_deg = dip;
  if (!have_ref_) {  // the first field: reference and heading at once
    ref_norm_ = norm;
    ref_dip_ = dip;
    have_ref_ = true;
    heading_rad_ = -psi;
    have_heading_ = true;
    out_.flags &= ~kAhrsNoHeading;
    const float sm = deg_to_rad(s_.mag_heading_sigma_deg);
    var_heading_ = sm * sm;
    mag_ok_ticks_ = 1;
  }
  // Candidate: the field as it has been lately (a steady new one, or noise around the reference).
  const bool near_cand = have_cand_ && std::fabs(norm - cand_norm_) < s_.mag_norm_frac * cand_norm_ &&
                         std::fabs(dip - cand_dip_) < s_.mag_dip_deg;
  if (!near_cand) {
    cand_norm_ = norm;
    cand_dip_ = dip;
    cand_s_ = 0.0f;
    cand_turn_deg_ = 0.0f;
    have_cand_ = true;
  } else {
    const float k = s_.dt_s;  // 1 s low-pass of the candidate
    cand_norm_ += k * (norm - cand_norm_);
    cand_dip_ += k * (dip - cand_dip_);
    cand_s_ += s_.dt_s;
    cand_turn_deg_ += mathf::norm(w_dps) * s_.dt_s;
  }
  const bool earth = std::fabs(norm - ref_norm_) < s_.mag_norm_frac * ref_norm_ &&
                     std::fabs(dip - ref_dip_) < s_.mag_dip_deg;
  if (!earth) {
    ++reject_ticks_;
    const float rejected_s = static_cast<float>(reject_ticks_) * s_.dt_s;
    const bool steady_turning = cand_s_ >= s_.mag_new_s && cand_turn_deg_ >= s_.mag_new_min_rate_dps * cand_s_;
    if (steady_turning || rejected_s >= s_.mag_max_reject_s) {
      ref_norm_ = cand_norm_;
      ref_dip_ = cand_dip_;
      reject_ticks_ = 0;
      out_.flags |= kAhrsNewField;
    } else {
      mag_ok_ticks_ = 0;
      ++out_.mag_rejected_ticks;
      out_.flags |= kAhrsMagRejected;
      return;
    }
  } else {
    reject_ticks_ = 0;
  }
  ++mag_ok_ticks_;
  if (static_cast<float>(mag_ok_ticks_) * s_.dt_s < s_.mag_min_ok_s && mag_ok_ticks_ > 1) {
    out_.flags |= kAhrsMagRejected;  // agreeing again, not yet for long enough
    return;
  }
  // Heading update, a scalar Kalman step towards -psi (the offset that puts
  // the field at magnetic north). The magnetometer's heading error is mostly
  // systematic (calibration residuals, the local field, the tilt error times
  // tan(dip)), correlated over mag_corr_s, so one tick counts as
  // mag_corr_s / dt_s of a measurement of mag_heading_sigma_deg: while the
  // gyro's heading is good (a known bias) the field steers it little, as its
  // error grows the field takes over. The gain stays between dt/mag_tau_s
  // (slowest) and dt/mag_tau_min_s, and starts as the running mean of the
  // first samples.
  if (mag_n_ < 0xFFFFFFFFu) ++mag_n_;
  const float sm = deg_to_rad(s_.mag_heading_sigma_deg);
  const float r_tick = sm * sm * (s_.mag_corr_s / s_.dt_s);
  const float k_kf = var_heading_ / (var_heading_ + r_tick);
  const float k_lo = s_.dt_s / s_.mag_tau_s, k_hi = s_.dt_s / s_.mag_tau_min_s;
  const float k = std::fmax(clampf(k_kf, k_lo, k_hi), 1.0f / static_cast<float>(mag_n_));
  const float err = deg_to_rad(wrap180_deg(rad_to_deg(-psi - heading_rad_)));
  heading_rad_ = deg_to_rad(wrap180_deg(rad_to_deg(heading_rad_ + k * err)));
  // How far this unit's field disagrees with its own heading, lately: what
  // the tool fusion weighs the units by besides their sigmas.
  const float e_deg = rad_to_deg(err);
  const float ki = s_.dt_s / s_.mag_tau_s;
  innov_var_deg2_ = mag_n_ <= 1 ? e_deg * e_deg : innov_var_deg2_ + ki * (e_deg * e_deg - innov_var_deg2_);
  out_.heading_innovation_rms_deg = std::sqrt(innov_var_deg2_);
  var_heading_ = (1.0f - k) * (1.0f - k) * var_heading_ + k * k * r_tick;
  if ((out_.flags & kAhrsRest) == 0) {
    // Down in sensor axes: a turn about Down (the heading) does not move it.
    const Vec3f c_body = (k * err / deg_to_rad(s_.dt_s)) * quat_down_in_sensor(q6);
    bias_measure(bias_ - c_body, s_.bias_sigma_mag_dps);
  }
}

void Ahrs::detect_hit(const Vec3f& accel_g) {
  const float a = norm(hit_hp_.step(accel_g));
  out_.hit_g = a;
  if (a > s_.hit_g) {
    if (hit_hold_ == 0) ++out_.hits;
    hit_hold_ = static_cast<uint32_t>(s_.hit_hold_s / s_.dt_s) + 1u;
    tilt_hold_ = hit_hold_ + kTiltDelay;
    hit_peak_g_ = std::fmax(hit_peak_g_, std::fmin(a, 10.0f * s_.accel_range_g));
  } else if (hit_hold_ > 0 && --hit_hold_ == 0) {
    hit_peak_g_ = 0.0f;
  }
  if (hit_hold_ > 0) out_.flags |= kAhrsHit;
}

void Ahrs::detect_rest(const Vec3f& gyro_dps, const Vec3f& accel_g, const Vec3f* mag_mgauss) {
  if (!rest_lp_started_) {
    rest_w_lp_ = gyro_dps;
    rest_f_lp_ = accel_g;
    rest_m_lp_ = mag_mgauss != nullptr ? *mag_mgauss : Vec3f{};
    rest_lp_started_ = true;
  }
  const float k = s_.dt_s / s_.rest_tau_s;
  rest_w_lp_ = rest_w_lp_ + k * (gyro_dps - rest_w_lp_);
  rest_f_lp_ = rest_f_lp_ + k * (accel_g - rest_f_lp_);
  if (mag_mgauss != nullptr) rest_m_lp_ = rest_m_lp_ + k * (*mag_mgauss - rest_m_lp_);
  // Squared norms: the tests run on every tick of both units.
  const Vec3f dw = gyro_dps - rest_w_lp_, df = accel_g - rest_f_lp_, off = rest_w_lp_ - bias_;
  const float gyro2 = s_.rest_gyro_dps * s_.rest_gyro_dps;
  const bool steady = dot(dw, dw) < gyro2 && dot(df, df) < s_.rest_accel_g * s_.rest_accel_g;
  const float near2 = std::fmax(s_.rest_rate_dps * s_.rest_rate_dps, 9.0f * rad_to_deg(rad_to_deg(bias_var_)));
  const float off2 = dot(off, off);
  const bool near_bias = off2 < near2;
  rest_ticks_ = steady && near_bias ? rest_ticks_ + 1 : 0;
  // Steady but off the bias by more than twice the rest test: a slow, even
  // turn, or a bias gone wrong (a hit's shift, a long disturbed motion; a
  // rest that never came again would leave it wrong for good). The
  // specific force and the field tell them apart: if neither has turned by
  // a fifth of what rest_rate_dps would turn them over three rest windows,
  // the tool is still and the bias is wrong. The rest is taken, its
  // variance set to the distance. The rate must also have stood off the
  // bias for a whole rest window: at the onset of a turn that starts
  // slowly (a drill string taking up its rotation) it has left the bias
  // only for the low-passes' lag, and they have not turned yet.
  // Ahrs.ABiasStepAtRestIsLearntAtRest, Ahrs.ASlowlyStartingSpinTeachesTheBiasNothing.
  const bool anchored = mag_mgauss != nullptr && steady && dot(rest_w_lp_, rest_w_lp_) < gyro2;
  if (!anchored || steady_ticks_ == 0) {
    rest_f0_ = rest_f_lp_;
    rest_m0_ = rest_m_lp_;
  }
  steady_ticks_ = anchored ? steady_ticks_ + 1 : 0;
  const bool off_bias = anchored && off2 > 4.0f * near2;
  off_bias_ticks_ = off_bias ? off_bias_ticks_ + 1 : 0;
  bool stale_bias = false;
  const float window_s = 3.0f * s_.rest_min_s;
  if (off_bias && static_cast<float>(steady_ticks_) * s_.dt_s >= window_s &&
      static_cast<float>(off_bias_ticks_) * s_.dt_s >= s_.rest_min_s) {
    const float still_rad = deg_to_rad(0.2f * s_.rest_rate_dps * window_s);
    Vec3f f0, f1, m0, m1;
    stale_bias = unit_vector(rest_f0_, f0) && unit_vector(rest_f_lp_, f1) && unit_vector(rest_m0_, m0) &&
                 unit_vector(rest_m_lp_, m1) && norm(cross(f0, f1)) < still_rad && norm(cross(m0, m1)) < still_rad;
  }
  if (stale_bias) {
    bias_var_ = std::fmax(bias_var_, deg_to_rad(deg_to_rad(off2)));
  }
  if (stale_bias || static_cast<float>(rest_ticks_) * s_.dt_s >= s_.rest_min_s) {
    out_.flags |= kAhrsRest;
    const Quatf q = quat_mul(about_down(heading_rad_), quat_mul(q_tilt_, q_gyro_));
    bias_measure(rest_w_lp_ - quat_ned_to_sensor(q, earth_rate_ned_dps_), s_.bias_sigma_rest_dps);
  }
}

void Ahrs::bias_measure(const Vec3f& z_dps, float sigma_dps) {
  if (!finite(z_dps)) return;
  // One measurement of sigma_dps a second: consecutive ticks are not
  // independent (low-passed rates, low-passed tilt), so a tick counts dt_s.
  const float r = deg_to_rad(sigma_dps) * deg_to_rad(sigma_dps) / s_.dt_s;
  float kg = bias_var_ / (bias_var_ + r);
  // The motion corrections see the bias through the acc_tau_s low-pass: a
  // gain faster than a tenth of it would ring.
  if (sigma_dps >= s_.bias_sigma_motion_dps) kg = std::fmin(kg, s_.dt_s / (10.0f * s_.acc_tau_s));
  const float lim = s_.bias_max_dps;
  const Vec3f e = z_dps - bias_;
  // While the tool spins about x_s the x rate error is the scale's
  // (z_x = b_x + s w_x, the scale term dominating): a scalar Kalman step on
  // s with the rate as regressor, its gain held under dt / (4 acc_tau_s);
  // the x bias waits for a slower turn or a rest.
  const float m = s_.scale_min_rate_dps, w = rate_x_dps_, spin = spin_x_lp_dps_;
  const bool spinning = (w >= m && spin >= m) || (w <= -m && spin <= -m);
  if (spinning) {
    const float h = deg_to_rad(w);
    const float kh = std::fmin(scale_var_ * h * h / (scale_var_ * h * h + r), s_.dt_s / (4.0f * s_.acc_tau_s));
    scale_x_ = clampf(scale_x_ + (kh / h) * deg_to_rad(e.x), -s_.scale_max, s_.scale_max);
    scale_var_ *= 1.0f - kh;
  }
  bias_ = Vec3f{spinning ? bias_.x : clampf(bias_.x + kg * e.x, -lim, lim), clampf(bias_.y + kg * e.y, -lim, lim),
                clampf(bias_.z + kg * e.z, -lim, lim)};
  bias_var_ *= 1.0f - kg;
}

void Ahrs::publish() {
  const Quatf q6 = quat_mul(q_tilt_, q_gyro_);
  out_.q = quat_mul(about_down(heading_rad_), q6);
  out_.angles = tool_angles(out_.q, s_.declination_deg, s_.vertical_limit_deg);
  if (!have_heading_) out_.angles.azimuth_valid = false;
  const float st = rad_to_deg(std::sqrt(var_tilt_)), sh = rad_to_deg(std::sqrt(var_heading_));
  out_.angles.sigma_inclination_deg = st;
  out_.angles.sigma_azimuth_deg = sh;
  const float sin_inc = sin_rad(deg_to_rad(out_.angles.inclination_deg));
  const float cos_inc = cos_rad(deg_to_rad(out_.angles.inclination_deg));
  out_.angles.sigma_toolface_deg =
      std::sqrt(st * st + sh * sh * cos_inc * cos_inc) / std::fmax(std::fabs(sin_inc), 0.087f);
  out_.bias_dps = bias_;
  out_.scale_error_x = scale_x_;
  out_.bias_sigma_dps = rad_to_deg(std::sqrt(bias_var_));
  out_.field_ref_mgauss = ref_norm_;
  out_.dip_ref_deg = ref_dip_;
}

int MagConsistency::update(const Vec3f& mag_a, const Vec3f& mag_b, const AhrsOutput& prev_a,
                           const AhrsOutput& prev_b) {
  const Vec3f d = mag_a - mag_b;
  if (!finite(d)) return -1;
  if (!have_) {
    diff_ = d;
    have_ = true;
  }
  const float k = std::fmin(1.0f, s_.dt_s / s_.tau_s);
  diff_ = diff_ + k * (d - diff_);
  if (mathf::norm(diff_) <= s_.disagree_mgauss) return -1;
  // Both need an accepted field to be compared against.
  if (prev_a.field_ref_mgauss <= 0.0f || prev_b.field_ref_mgauss <= 0.0f) return -1;
  ++disagreeing_;
  auto off = [this](const AhrsOutput& o) {
    return std::fabs(o.field_mgauss - o.field_ref_mgauss) / (s_.mag_norm_frac * o.field_ref_mgauss) +
           std::fabs(o.dip_deg - o.dip_ref_deg) / s_.mag_dip_deg;
  };
  return off(prev_a) >= off(prev_b) ? 0 : 1;
}

ToolAngles tool_angles(const Quatf& q, float declination_deg, float vertical_limit_deg) {
  ToolAngles a;
  const Vec3f x = quat_x_ned(q);
  const float horiz = std::sqrt(x.x * x.x + x.y * x.y);
  a.inclination_deg = rad_to_deg(fast_atan2(horiz, -x.z));  // from Up
  a.inclination_valid = finite(a.inclination_deg);
  if (!a.inclination_valid) a.inclination_deg = 0.0f;
  const bool defined = horiz > sin_rad(deg_to_rad(vertical_limit_deg));
  a.azimuth_deg = wrap360_deg(rad_to_deg(fast_atan2(x.y, x.x)) + declination_deg);
  a.azimuth_valid = defined && finite(a.azimuth_deg);
  const Vec3f up_s = quat_ned_to_sensor(q, kUp);
  a.toolface_deg = wrap360_deg(rad_to_deg(fast_atan2(up_s.y, up_s.z)));
  a.toolface_valid = defined && finite(a.toolface_deg);
  // Magnetic toolface near vertical: from magnetic north's cross-axial
  // direction to z_s, the gravity toolface plus the high side's heading.
  const Vec3f n_s = quat_ned_to_sensor(q, Vec3f{1.0f, 0.0f, 0.0f});
  a.magnetic_toolface_deg = wrap360_deg(rad_to_deg(fast_atan2(n_s.y, n_s.z)));
  a.magnetic_toolface_valid = std::sqrt(n_s.y * n_s.y + n_s.z * n_s.z) > 0.1f;
  if (!a.azimuth_valid) a.azimuth_deg = 0.0f;
  if (!a.toolface_valid) a.toolface_deg = 0.0f;
  if (!finite(a.magnetic_toolface_deg)) {
    a.magnetic_toolface_deg = 0.0f;
    a.magnetic_toolface_valid = false;
  }
  return a;
}

ToolFusionOutput fuse_units(const AhrsOutput* a, const AhrsOutput* b, float declination_deg,
                            float vertical_limit_deg) {
  ToolFusionOutput r;
  const bool ua = a != nullptr && (a->flags & (kAhrsNotStarted | kAhrsBadInput)) == 0;
  const bool ub = b != nullptr && (b->flags & (kAhrsNotStarted | kAhrsBadInput)) == 0;
  if (!ua && !ub) return r;
  if (ua != ub) {
    const AhrsOutput& o = ua ? *a : *b;
    r.q = o.q;
    r.angles = o.angles;
    r.weight_a = ua ? 1.0f : 0.0f;
    return r;
  }
  // Heading weights from each unit's heading variance; tilt is averaged with
  // the same weights (the units share the body, so both see the same tilt).
  // Each unit's heading variance plus how far its field has lately
  // disagreed with its heading: a unit whose field is noisier or disturbed
  // (vibration, a nearby magnet under the norm and dip tests) weighs less.
  const float ia = a->heading_innovation_rms_deg, ib = b->heading_innovation_rms_deg;
  const float va = a->angles.sigma_azimuth_deg * a->angles.sigma_azimuth_deg + ia * ia + 1e-6f;
  const float vb = b->angles.sigma_azimuth_deg * b->angles.sigma_azimuth_deg + ib * ib + 1e-6f;
  // A unit without a heading, or coasting through a hit on clipped rates,
  // gives way to one that is not.
  const bool a_coast = (a->flags & kAhrsCoasting) != 0, b_coast = (b->flags & kAhrsCoasting) != 0;
  const float wa = (a->flags & kAhrsNoHeading)   ? 0.0f
                   : (b->flags & kAhrsNoHeading) ? 1.0f
                   : a_coast && !b_coast         ? 0.0f
                   : b_coast && !a_coast         ? 1.0f
                                                 : vb / (va + vb);
  Quatf qb = b->q;
  if (a->q.w * qb.w + a->q.x * qb.x + a->q.y * qb.y + a->q.z * qb.z < 0.0f) qb = Quatf{-qb.w, -qb.x, -qb.y, -qb.z};
  Quatf q{wa * a->q.w + (1.0f - wa) * qb.w, wa * a->q.x + (1.0f - wa) * qb.x, wa * a->q.y + (1.0f - wa) * qb.y,
          wa * a->q.z + (1.0f - wa) * qb.z};
  if (!quat_normalise(q)) q = a->q;
  r.q = q;
  r.weight_a = wa;
  r.angles = tool_angles(q, declination_deg, vertical_limit_deg);
  r.angles.azimuth_valid = r.angles.azimuth_valid && (a->angles.azimuth_valid || b->angles.azimuth_valid);
  r.angles.inclination_valid =
      r.angles.inclination_valid && (a->angles.inclination_valid || b->angles.inclination_valid);
  r.angles.toolface_valid = r.angles.toolface_valid && (a->angles.toolface_valid || b->angles.toolface_valid);
  r.angles.magnetic_toolface_valid = r.angles.magnetic_toolface_valid &&
                                     (a->angles.magnetic_toolface_valid || b->angles.magnetic_toolface_valid);
  const float vi = 1.0f / (1.0f / (a->angles.sigma_inclination_deg * a->angles.sigma_inclination_deg + 1e-6f) +
                           1.0f / (b->angles.sigma_inclination_deg * b->angles.sigma_inclination_deg + 1e-6f));
  const float vh = 1.0f / (1.0f / va + 1.0f / vb);
  const float vt = 1.0f / (1.0f / (a->angles.sigma_toolface_deg * a->angles.sigma_toolface_deg + 1e-6f) +
                           1.0f / (b->angles.sigma_toolface_deg * b->angles.sigma_toolface_deg + 1e-6f));
  r.angles.sigma_inclination_deg = std::sqrt(vi);
  r.angles.sigma_azimuth_deg = std::sqrt(vh);
  r.angles.sigma_toolface_deg = std::sqrt(vt);
  return r;
}

}  // namespace fusion
