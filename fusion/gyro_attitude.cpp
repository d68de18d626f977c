#include "fusion/gyro_attitude.hpp"
#include "mathf/trig.hpp"

#include <cmath>

namespace fusion {

using mathf::sincos_rad;
using mathf::sin_rad;
using mathf::cos_rad;

Quatf quat_mul(const Quatf& a, const Quatf& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

Quatf quat_from_rotation_vector(const Vec3f& phi) {
  const float a2 = dot(phi, phi);
  if (!finite(a2)) return Quatf{};
  if (a2 < 1.0e-6f) {  // |phi| < 1e-3 rad: cos(a/2) = 1 - a^2/8, sin(a/2)/a = 1/2 - a^2/48 (next terms < 1e-13)
    const float k = 0.5f - a2 / 48.0f;
    return {1.0f - a2 / 8.0f, k * phi.x, k * phi.y, k * phi.z};
  }
  const float a = std::sqrt(a2);
  float s = 0.0f, c = 0.0f;
  sincos_rad(0.5f * a, s, c);
  const float k = s / a;
  return {c, k * phi.x, k * phi.y, k * phi.z};
}

Quatf quat_from_ned_axes(const Vec3f& n, const Vec3f& e, const Vec3f& d) {
  // R (body-to-NED) has rows n, e, d: R[i][j] = component j of NED axis i.
  const float r00 = n.x, r01 = n.y, r02 = n.z, r10 = e.x, r11 = e.y, r12 = e.z, r20 = d.x, r21 = d.y, r22 = d.z;
  const float tr = r00 + r11 + r22;
  Quatf q;
  if (tr > 0.0f) {
    const float s = 2.0f * std::sqrt(1.0f + tr);
    q = {0.25f * s, (r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s};
  } else if (r00 > r11 && r00 > r22) {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + r00 - r11 - r22, 1.0e-12f));
    q = {(r21 - r12) / s, 0.25f * s, (r01 + r10) / s, (r02 + r20) / s};
  } else if (r11 > r22) {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + r11 - r00 - r22, 1.0e-12f));
    q = {(r02 - r20) / s, (r01 + r10) / s, 0.25f * s, (r12 + r21) / s};
  } else {
    const float s = 2.0f * std::sqrt(std::fmax(1.0f + r22 - r00 - r11, 1.0e-12f));
    q = {(r10 - r01) / s, (r02 + r20) / s, (r12 + r21) / s, 0.25f * s};
  }
  quat_normalise(q);
  return q;
}

Vec3f quat_x_ned(const Quatf& q) {
  return {1.0f - 2.0f * (q.y * q.y + q.z * q.z), 2.0f * (q.x * q.y + q.w * q.z), 2.0f * (q.x * q.z - q.w * q.y)};
}
Vec3f quat_y_ned(const Quatf& q) {
  return {2.0f * (q.x * q.y - q.w * q.z), 1.0f - 2.0f * (q.x * q.x + q.z * q.z), 2.0f * (q.y * q.z + q.w * q.x)};
}
Vec3f quat_z_ned(const Quatf& q) {
  return {2.0f * (q.x * q.z + q.w * q.y), 2.0f * (q.y * q.z - q.w * q.x), 1.0f - 2.0f * (q.x * q.x + q.y * q.y)};
}
Vec3f quat_down_in_sensor(const Quatf& q) {
  return {2.0f * (q.x * q.z - q.w * q.y), 2.0f * (q.y * q.z + q.w * q.x), 1.0f - 2.0f * (q.x * q.x + q.y * q.y)};
}
Vec3f quat_ned_to_sensor(const Quatf& q, const Vec3f& v) {
  return {dot(quat_x_ned(q), v), dot(quat_y_ned(q), v), dot(quat_z_ned(q), v)};
}

bool quat_normalise(Quatf& q) {
  const float n2 = q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z;
  if (!finite(n2) || !(n2 > 1.0e-12f)) {
    q = Quatf{};
    return false;
  }
  if (n2 != 1.0f) {
    const float k = 1.0f / std::sqrt(n2);
    q = {k * q.w, k * q.x, k * q.y, k * q.z};
  }
  if (q.w < 0.0f) q = {-q.w, -q.x, -q.y, -q.z};  // same rotation; keeps the sign canonical
  return true;
}

void GyroIntegrator::init(const Settings& settings) {
  *this = GyroIntegrator{};
  s_ = settings;
  if (!finite(s_.dt_s) || !(s_.dt_s > 0.0f) || s_.dt_s > 1.0f) s_.dt_s = kTickDt_s_f;
  if (!finite(s_.latitude_deg) || std::fabs(s_.latitude_deg) > 90.0f) s_.latitude_deg = 0.0f;
  if (!finite(s_.declination_deg)) s_.declination_deg = 0.0f;
  update_earth_rate();
}

void GyroIntegrator::update_earth_rate() {
  // Earth rate in the magnetic NED frame: true north lies at magnetic azimuth -declination.
  const float lat = deg_to_rad(s_.latitude_deg), dec = deg_to_rad(s_.declination_deg);
  const float h = kEarthRate_dps_f * cos_rad(lat);
  earth_ned_dps_ = s_.earth_rate_compensation
                       ? Vec3f{h * cos_rad(dec), -h * sin_rad(dec), -kEarthRate_dps_f * sin_rad(lat)}
                       : Vec3f{};
}

bool GyroIntegrator::set_declination(float declination_deg) {
  if (!finite(declination_deg) || std::fabs(declination_deg) > 180.0f) return false;
  s_.declination_deg = declination_deg;
  update_earth_rate();
  return true;
}

Vec3f GyroIntegrator::earth_rate_sensor_dps() const { return quat_ned_to_sensor(q_, earth_ned_dps_); }

bool GyroIntegrator::start(const Vec3f& mean_accel_g, const Vec3f& mean_mag_mgauss, const Vec3f& mean_rate_dps) {
  const AttitudeFix fix = attitude_fix(mean_accel_g, mean_mag_mgauss, 0.0f, s_.limits);
  if (!fix.heading_frame_valid()) return false;
  q_ = quat_from_ned_axes(fix.north, fix.east, fix.down);
  bias_dps_ = (s_.bias_from_rest && finite(mean_rate_dps)) ? mean_rate_dps - earth_rate_sensor_dps() : Vec3f{};
  if (!finite(bias_dps_)) bias_dps_ = Vec3f{};
  have_prev_ = false;
  started_ = true;
  return true;
}

bool GyroIntegrator::step(const Vec3f& rate_dps) {
  if (!started_ || !finite(rate_dps)) return false;
  const Vec3f w_dps = rate_dps - bias_dps_ - earth_rate_sensor_dps();
  const Vec3f w = kRadPerDeg_f * w_dps;
  const float dt = s_.dt_s;
  Vec3f phi;
  // A rate sample is the mean over the tick that ends at it (the device's
  // decimation; fusion/README.md "Full attitude"): the turn over the tick
  // is that sample, plus the coning term of two consecutive intervals.
  phi = dt * w;
  if (have_prev_) phi = phi + (dt * dt / 12.0f) * cross(prev_rate_radps_, w);
  const Quatf before = q_;
  q_ = quat_mul(q_, quat_from_rotation_vector(phi));
  if (!quat_normalise(q_)) {
    q_ = before;  // cannot happen for finite rates; keep the attitude rather than reset
    return false;
  }
  prev_rate_radps_ = w;
  last_rate_dps_ = w_dps;
  have_prev_ = true;
  if (shock_pending_) {  // only after a hit, and until the next rest's bias
    int_x_ = int_x_ + dt * quat_x_ned(q_);
    int_y_ = int_y_ + dt * quat_y_ned(q_);
    int_z_ = int_z_ + dt * quat_z_ned(q_);
  }
  return true;
}

bool GyroIntegrator::turn(const Vec3f& turn_deg) {
  if (!started_ || !finite(turn_deg)) return false;
  Quatf n = quat_mul(q_, quat_from_rotation_vector(kRadPerDeg_f * turn_deg));
  if (!quat_normalise(n)) return false;
  q_ = n;
  return true;
}

void GyroIntegrator::mark_shock() {
  int_x_ = int_y_ = int_z_ = Vec3f{};
  shock_pending_ = started_;
}

bool GyroIntegrator::update_bias(const Vec3f& mean_rest_rate_dps, float max_change_dps, bool undo_since_shock) {
  if (!started_ || !finite(mean_rest_rate_dps) || !s_.bias_from_rest) return false;
  const Vec3f b = mean_rest_rate_dps - earth_rate_sensor_dps();
  if (!finite(b) || !(max_abs(b - bias_dps_) <= max_change_dps)) return false;
  last_undo_deg_ = 0.0f;
  if (undo_since_shock && shock_pending_) {
    const Vec3f db = kRadPerDeg_f * (b - bias_dps_);
    const Vec3f eps = db.x * int_x_ + db.y * int_y_ + db.z * int_z_;
    Quatf n = quat_mul(quat_from_rotation_vector(-eps), q_);
    if (finite(eps) && quat_normalise(n)) {
      q_ = n;
      last_undo_deg_ = rad_to_deg(norm(eps));
    }
  }
  shock_pending_ = false;
  int_x_ = int_y_ = int_z_ = Vec3f{};
  bias_dps_ = b;
  return true;
}

void RestBias::init(const Settings& settings) {
  s_ = settings;
  const float dt = finite(s_.dt_s) && s_.dt_s > 0.0f ? s_.dt_s : kTickDt_s_f;
  const float blk = finite(s_.block_s) && s_.block_s > 0.0f ? s_.block_s : 2.0f;
  const float ticks = blk / dt;
  block_ticks_ = ticks >= 2.0f && ticks < 1.0e6f ? static_cast<uint32_t>(ticks + 0.5f) : 410u;
  const float turn = finite(s_.max_turn_deg) && s_.max_turn_deg > 0.0f ? s_.max_turn_deg : 0.05f;
  sin_turn_ = sin_rad(deg_to_rad(turn < 10.0f ? turn : 10.0f));
  if (s_.min_blocks == 0) s_.min_blocks = 1;
  rests_ = 0;
  reset();
}

void RestBias::reset() {
  cur_ = prev_ = Block{};
  have_prev_ = false;
  run_w_ = Vec3f{};
  run_n_ = run_blocks_ = 0;
}

bool RestBias::same_direction(const Vec3f& a, const Vec3f& b) const {
  // |a x b| < sin(turn) |a| |b|, and not opposite.
  const float na = norm(a), nb = norm(b);
  if (!(na > 0.0f) || !(nb > 0.0f) || dot(a, b) <= 0.0f) return false;
  return norm(cross(a, b)) < sin_turn_ * na * nb;
}

bool RestBias::update(const Vec3f& rate_dps, const Vec3f& accel_g, const Vec3f& mag_mgauss, Vec3f& mean_rate_dps) {
  if (!finite(rate_dps) || !finite(accel_g) || !finite(mag_mgauss)) {
    reset();
    return false;
  }
  cur_.sum_w = cur_.sum_w + rate_dps;
  cur_.sum_f = cur_.sum_f + accel_g;
  cur_.sum_m = cur_.sum_m + mag_mgauss;
  ++cur_.n;
  if (!(std::fabs(norm(accel_g) - 1.0f) <= s_.max_dynamic_g)) cur_.quiet = false;
  if (cur_.n < block_ticks_) return false;

  const Block done = cur_;
  cur_ = Block{};
  // Means point as the sums do: the directions are compared on the sums.
  const bool still = have_prev_ && done.quiet && prev_.quiet && same_direction(done.sum_f, prev_.sum_f) &&
                     same_direction(done.sum_m, prev_.sum_m) &&
                     max_abs((1.0f / static_cast<float>(done.n)) * done.sum_w -
                             (1.0f / static_cast<float>(prev_.n)) * prev_.sum_w) <= s_.max_rate_step_dps;
  bool offered = false;
  if (!still) {
    run_w_ = Vec3f{};
    run_n_ = run_blocks_ = 0;
  } else {
    run_w_ = run_w_ + done.sum_w;
    run_n_ += done.n;
    ++run_blocks_;
    if (run_blocks_ >= s_.min_blocks && run_n_ > 0) {
      mean_rate_dps = (1.0f / static_cast<float>(run_n_)) * run_w_;
      offered = finite(mean_rate_dps);
      if (offered) ++rests_;
    }
  }
  prev_ = done;
  have_prev_ = true;
  return offered;
}

void GyroIntegrator::mark_gap() {
  have_prev_ = false;
  if (started_) ++gap_ticks_;
}

bool GyroIntegrator::level(const Vec3f& down_sensor) {
  if (!started_ || !finite(down_sensor)) return false;
  const float n2 = dot(down_sensor, down_sensor);
  if (!(std::fabs(n2 - 1.0f) < 1.0e-3f)) return false;
  // The measured down in NED (body-to-NED: the sensor axes' NED images),
  // and the turn in NED that takes it to (0, 0, 1).
  const Vec3f d = down_sensor.x * quat_x_ned(q_) + down_sensor.y * quat_y_ned(q_) + down_sensor.z * quat_z_ned(q_);
  const Vec3f axis = cross(d, Vec3f{0.0f, 0.0f, 1.0f});
  const float s = std::sqrt(dot(axis, axis));
  if (!(s > 1.0e-7f)) return true;  // level already
  const float angle = std::atan2(s, d.z);
  Quatf n = quat_mul(quat_from_rotation_vector((angle / s) * axis), q_);
  if (!quat_normalise(n)) return false;
  q_ = n;
  return true;
}

bool GyroIntegrator::turn_heading(float delta_deg) {
  if (!started_ || !finite(delta_deg)) return false;
  Quatf n = quat_mul(quat_from_rotation_vector(Vec3f{0.0f, 0.0f, kRadPerDeg_f * delta_deg}), q_);
  if (!quat_normalise(n)) return false;
  q_ = n;
  // The shock integrals (update_bias's undo) are of the body-to-NED
  // rotation, which turned with the attitude.
  float s = 0.0f, c = 1.0f;
  sincos_rad(kRadPerDeg_f * delta_deg, s, c);
  Vec3f* const cols[3] = {&int_x_, &int_y_, &int_z_};
  for (Vec3f* w : cols) *w = Vec3f{c * w->x - s * w->y, s * w->x + c * w->y, w->z};
  return true;
}

bool GyroIntegrator::reanchor(const Vec3f& accel_g, const Vec3f& mag_mgauss) {
  if (!started_) return false;
  const AttitudeFix fix = attitude_fix(accel_g, mag_mgauss, 0.0f, s_.limits);
  if (!fix.heading_frame_valid()) return false;
  q_ = quat_from_ned_axes(fix.north, fix.east, fix.down);
  have_prev_ = false;
  // The turn since the last shock is lost with the old attitude.
  int_x_ = int_y_ = int_z_ = Vec3f{};
  shock_pending_ = false;
  return true;
}

RigAngles GyroIntegrator::angles() const {
  RigAngles a = rig_angles_from_axes(quat_x_ned(q_), quat_y_ned(q_), s_.limits);
  a.azimuth_deg = wrap360_deg(a.azimuth_deg + s_.declination_deg);
  a.tool_azimuth_deg = wrap360_deg(a.tool_azimuth_deg + s_.declination_deg);
  return a;
}

}  // namespace fusion
