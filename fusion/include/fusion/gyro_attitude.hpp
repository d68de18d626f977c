#pragma once
// Gyro-integrated attitude of one IMU with quaternions (thesis §2.2.4, eq 2.3).
//
// q = [w x y z] (thesis q1..q4, q1 real) rotates sensor-axis vectors into
// (magnetic) NED: v_ned = q v_s q*. Eq 2.3, q' = 1/2 Omega(w) q with the
// thesis's 4x4 matrix, is exactly q' = 1/2 q (x) (0, w_s): body rates multiply
// on the right. A rate sample is the mean over the tick that ends at it (what
// the BROAD recordings show and probe-sim makes), so the rotation vector of
// tick k is
//   phi = w_k dt + (w_{k-1} x w_k) dt^2 / 12   (interval mean + coning)
// and q_k = q_{k-1} (x) exp(phi/2) with the exact exponential (series below
// 1e-3 rad). q is renormalised every tick.
//
// More: fusion/README.md "Header notes", gyro_attitude.hpp.
#include <cstdint>

#include "fusion/attitude.hpp"
#include "fusion/angles.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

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
/// quat_ned_to_sensor(q, Down), from the rotation's third row alone.
Vec3f quat_down_in_sensor(const Quatf& q);
/// Normalise; a zero or non-finite q becomes identity and returns false.
bool quat_normalise(Quatf& q);

class GyroIntegrator {
 public:
  struct Settings {
    float dt_s = kTickDt_s_f;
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
  /// After a gap: the attitude from this sample's specific force and field
  /// (the body may have turned while no rate came in, and an integral held
  /// through the gap would carry that turn as its error for good); the bias
  /// is kept. False (attitude kept) before start() or when they give no
  /// attitude.
  bool reanchor(const Vec3f& accel_g, const Vec3f& mag_mgauss);
  /// At a rest: turn the attitude about a horizontal axis so its down is
  /// `down_sensor` (unit down in sensor axes, the accelerometer's at rest).
  /// The turns a hit fakes into the integral stay out of its tilt; the
  /// heading is kept. False (attitude kept) before start() or for a down
  /// that is not a finite unit vector.
  bool level(const Vec3f& down_sensor);
  /// Turn the attitude about Down by `delta_deg` (clockwise from above, so
  /// every heading grows by it; the tilt is kept): a rest's heading from a
  /// magnetometer both units confirm (OrientationCore's rest headings).
  /// False (attitude kept) before start() or for a non-finite turn.
  bool turn_heading(float delta_deg);
  /// A shock hit the body now: a MEMS gyro's bias shifts at a hit, so the
  /// integral of the attitude (for update_bias's correction) restarts here.
  void mark_shock();
  /// A new bias from a rest (RestBias): mean measured rate minus the Earth
  /// rate in sensor axes, as start() does. Refused (false, bias kept) before
  /// start(), for a non-finite rate, or when the bias would move by more
  /// than max_change_dps on any axis (a rest that was really a slow turn).
  /// With undo_since_shock, and a shock marked since the last bias update,
  /// the attitude is also corrected for what the wrong bias put into it
  /// since that shock: the choice here is that the bias changed at the hit
  /// (the simulated and the observed shift of a MEMS gyro) and not
  /// gradually. The old bias added the body rate db = b_new - b_old, i.e.
  /// the NED rotation eps = integral of R(t) db dt (R = body to NED), kept
  /// as the three integrals of R's columns; q <- exp(-eps) (x) q (first
  /// order in eps, which is a few degrees). Without a marked shock only
  /// the drift from now on stops.
  bool update_bias(const Vec3f& mean_rest_rate_dps, float max_change_dps, bool undo_since_shock = false);
  /// Adds a turn the rates missed (body axes now, deg; the shock gate's
  /// bridge correction, ImuInput::turn_deg): q <- q (x) exp(turn). Refused
  /// (false) before start() or for a non-finite turn.
  bool turn(const Vec3f& turn_deg);
  /// Attitude turned by the last correction (deg; 0 if none).
  float last_undo_deg() const { return last_undo_deg_; }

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
  // Integrals since the last marked shock of the sensor axes in NED (s).
  Vec3f int_x_, int_y_, int_z_;
  bool shock_pending_ = false;
  float last_undo_deg_ = 0.0f;
};

/// In-run gyro bias at rests (a zero-rate update, as MWD gyro tools
/// re-zero at survey stations). Why: a shock shifts a MEMS gyro's bias
/// (probe-sim: 0.14 deg/s per kN), and the turn-on bias of start() then
/// leaves the gyro azimuth drifting ~0.13 deg/s for the rest of the run
/// (case1: 2.6 deg over the 21 s rest after the hits). The SLF cannot tell a
/// drifted pair of gyros from the truth when a disturbed magnetometer drifts
/// the same way (case1 at 43.5 s: mag_b 4.8 deg off, the gyros 4.1 and 3.5,
/// and the SLF gave mag_b 0.91 of the weight).
///
/// Rest test, per block of block_s (2 s): the block's mean specific force
/// and mean field (raw, not gyro-carried) point within max_turn_deg of the
/// previous block's, and | |f| - 1 g | stays below max_dynamic_g on every tick
/// (no shock, no vibration) in both blocks. Both vectors are needed: a turn
/// about the vertical moves only the field, a turn about the field only the
/// gravity. A static magnet near the unit keeps the field constant and
/// leaves the test valid; a moving one fails it (conservative). With 2 s
/// blocks, the ADIS16448's noise (mean direction ~0.02 deg) and 0.05 deg, a
/// turn of ~0.1 deg/s about the worst axis (the field, 17 deg from the
/// vertical at Calgary) is still seen as motion; slower turns can be taken
/// as bias, which the caller bounds (GyroIntegrator::update_bias).
/// A still block must also have a mean rate within max_rate_step_dps of
/// the previous block's: the bias is constant over a rest, while the start
/// or the end of a slow turn changes the rate from block to block. After
/// min_blocks still blocks in a row the mean rate over them (not over the
/// block before the first: it may hold the tail of the last turn) is
/// offered, and again at the end of every further still block, from the
/// growing rest.
class RestBias {
 public:
  struct Settings {
    float dt_s = kTickDt_s_f;
    float block_s = 2.0f;
    float max_turn_deg = 0.05f;   ///< between consecutive block means, gravity and field
    float max_dynamic_g = 0.05f;  ///< | |f| - 1 | on every tick of a still block
    uint32_t min_blocks = 2;      ///< still blocks in a row before a bias is offered
    float max_rate_step_dps = 0.05f;  ///< block mean rates, any axis (noise: 0.014 deg/s)
  };
  void init(const Settings& settings);
  /// Forget the blocks (a gap, an unusable sample).
  void reset();
  /// One tick of raw rate (deg/s), specific force (g) and field (mgauss).
  /// True at the end of a block that completes a rest; mean_rate_dps is
  /// then the mean measured rate over the rest. Non-finite input: reset().
  bool update(const Vec3f& rate_dps, const Vec3f& accel_g, const Vec3f& mag_mgauss, Vec3f& mean_rate_dps);
  uint32_t rests() const { return rests_; }  ///< blocks that offered a bias

 private:
  struct Block {
    Vec3f sum_w, sum_f, sum_m;
    uint32_t n = 0;
    bool quiet = true;
  };
  bool same_direction(const Vec3f& a, const Vec3f& b) const;
  Settings s_;
  uint32_t block_ticks_ = 410;
  float sin_turn_ = 8.7e-4f;
  Block cur_, prev_;
  bool have_prev_ = false;
  Vec3f run_w_;        // sum of rates over the rest so far
  uint32_t run_n_ = 0;  // its ticks
  uint32_t run_blocks_ = 0;
  uint32_t rests_ = 0;
};

}  // namespace fusion
