#pragma once
// Gyro-integrated attitude of one IMU with quaternions (thesis §2.2.4, eq 2.3).
//
// q = [w x y z] (thesis q1..q4, q1 real) rotates sensor-axis vectors into
// (magnetic) NED: v_ned = q v_s q*. Eq 2.3, q' = 1/2 Omega(w) q with the
// thesis's 4x4 matrix, is exactly q' = 1/2 q (x) (0, w_s): body rates multiply
// on the right. Discretisation (second order, exact for a rate that is linear
// over the tick): the rotation vector of tick k is
//   phi = (w_{k-1} + w_k)/2 dt + (w_{k-1} x w_k) dt^2 / 12   (trapezoid + coning)
// and q_k = q_{k-1} (x) exp(phi/2) with the exact exponential (series below
// 1e-3 rad). The samples are taken as the rate AT the tick time, as the
// simulator produces them. q is renormalised every tick.
//
// Start: from the accelerometer + magnetometer attitude at rest (mean f and B
// over the init window; attitude.hpp's north/east/down), so the gyro azimuth
// starts on the magnetic one. Optional gyro bias from the same window
// (mean rate - Earth rate in sensor axes): a turn-on bias calibration at rest,
// which the thesis assumes done ("constant bias ... removed using calibration
// methods", §4.1.3). Earth rate (Omega (cos lat, 0, -sin lat) in true NED,
// turned into the magnetic frame by the declination) is subtracted in sensor
// axes each tick when enabled: ~11.7 deg/h about the vertical at Calgary,
// 0.2 deg over a 60 s run otherwise.
#include <cstdint>

#include "fusion/attitude.hpp"
#include "fusion/vec3f.hpp"

namespace fusion {

inline constexpr float kEarthRate_dps_f = 4.17807462e-3f;  ///< 7.2921150e-5 rad/s

struct Quatf {
  float w = 1.0f, x = 0.0f, y = 0.0f, z = 0.0f;
};

Quatf quat_mul(const Quatf& a, const Quatf& b);
/// exp(phi/2) for a rotation vector phi (rad); exact, with a series for small angles.
Quatf quat_from_rotation_vector(const Vec3f& phi_rad);
/// Body-to-NED quaternion from the NED axes expressed in sensor axes
/// (north, east, down unit vectors, orthonormal), Shepperd's method.
Quatf quat_from_ned_axes(const Vec3f& north_s, const Vec3f& east_s, const Vec3f& down_s);
/// Sensor axes in NED (the columns of the body-to-NED matrix).
Vec3f quat_x_ned(const Quatf& q);
Vec3f quat_y_ned(const Quatf& q);
Vec3f quat_z_ned(const Quatf& q);
/// NED vector into sensor axes (q* v q).
Vec3f quat_ned_to_sensor(const Quatf& q, const Vec3f& v_ned);
/// Normalise; a zero or non-finite q becomes identity and returns false.
bool quat_normalise(Quatf& q);

class GyroIntegrator {
 public:
  struct Settings {
    float dt_s = 1.0f / 204.8f;
    bool earth_rate_compensation = true;
    float latitude_deg = 51.08f;    ///< Calgary
    float declination_deg = 0.0f;   ///< turns the magnetic frame into true for the outputs
    bool bias_from_rest = true;     ///< subtract the mean rest rate (minus Earth rate)
    AttitudeLimits limits;
  };

  void init(const Settings& settings);
  /// Change the declination while running (a set-reference command): the
  /// outputs turn with it and the Earth-rate vector is recomputed; the
  /// integrated attitude and the turn-on bias are kept. Non-finite or
  /// |d| > 180: ignored, false.
  bool set_declination(float declination_deg);
  /// Starts from the mean specific force and field at rest (and the mean
  /// rate, for the bias). Returns false (not started) if they give no attitude.
  bool start(const Vec3f& mean_accel_g, const Vec3f& mean_mag_mgauss, const Vec3f& mean_rate_dps);
  /// One tick of body rate (deg/s). Ignored (returns false) before start() or
  /// for a non-finite rate.
  bool step(const Vec3f& rate_dps);
  /// A tick without data: the next step() restarts the trapezoid (one Euler
  /// step) and gap_ticks() counts what was lost.
  void mark_gap();

  bool started() const { return started_; }
  uint32_t gap_ticks() const { return gap_ticks_; }
  /// theta_y, theta_z (heading of y_s) and the tool-axis azimuth, + declination.
  RigAngles angles() const;
  /// The last rate used: measured - bias - Earth rate, deg/s (the KF's input).
  Vec3f corrected_rate_dps() const { return last_rate_dps_; }
  Vec3f bias_dps() const { return bias_dps_; }
  const Quatf& quaternion() const { return q_; }

 private:
  Vec3f earth_rate_sensor_dps() const;
  void update_earth_rate();
  Settings s_;
  Quatf q_;
  Vec3f earth_ned_dps_;
  Vec3f bias_dps_;
  Vec3f prev_rate_radps_;
  Vec3f last_rate_dps_;
  bool have_prev_ = false;
  bool started_ = false;
  uint32_t gap_ticks_ = 0;
};

}  // namespace fusion
