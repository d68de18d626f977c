#pragma once
// Lab-scale positions without a filter (thesis §5.1.1, eq 5.1.1-5.1.15) and
// the plain double integration of accelerations (the baseline of Table 5.1.1).
// Probe path: float, no heap, no exceptions, every output finite.
//
// Frame (DESIGN.md §4): NED, origin at the centre of rotation of the rig.
// The arm direction for the rig angles theta_y (inclination, 0 = arm up) and
// theta_z (azimuth) is u = (sin ty cos tz, sin ty sin tz, -cos ty): this is
// eq 5.1.1-5.1.3 with the thesis's z counted down (its eq 5.1.12 writes the
// vertical step as rho [(1 - cos ty,t) - (1 - cos ty,t-1)], which is the NED
// down component). An IMU at radius rho sits at rho u.
//
// Sensor axes (both IMUs aligned, rig/cart convention, no roll): x_s = u,
// y_s = (sin tz, -cos tz, 0), z_s = (-cos ty cos tz, -cos ty sin tz, -sin ty).
// A free tool with roll needs its toolface as well; that is not modelled here.
//
// More: fusion/README.md "Header notes", position.hpp.
#include <cstdint>

#include "fusion/angles.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

/// Arm direction u (NED) for the rig angles, degrees (DESIGN.md §4).
Vec3f arm_direction(float inclination_deg, float azimuth_deg);

/// Sensor axes of the rig/cart (no roll) as NED vectors.
struct RigAxes {
  Vec3f x_s, y_s, z_s;
};
RigAxes rig_axes(float inclination_deg, float azimuth_deg);

/// Kinematic acceleration in NED, m/s^2, from the specific force in sensor
/// axes (g, +1 g up at rest) and the attitude: a = g0 (f_x x_s + f_y y_s +
/// f_z z_s) + (0, 0, g0). "Gravity removed using the fused attitude."
Vec3f kinematic_accel_ned_mps2(const Vec3f& f_g, const RigAxes& axes);

/// Along-arm kinematic acceleration a_x = g0 (f_x - cos ty), m/s^2: the
/// gravity reaction along x_s = u is +cos ty g (1 g with the arm up).
float along_arm_accel_mps2(float fx_g, float inclination_deg);

/// Angular arc of one step: sqrt(d ty^2 + (sin ty d tz)^2), rad (the
/// denominator of eq 5.1.7; azimuth difference circular; ty the mean).
float angular_arc_rad(float inc0_deg, float azi0_deg, float inc1_deg, float azi1_deg);

/// Angle between two unit arm directions, 2 asin(|u1 - u0| / 2), rad: the
/// arc of eq 5.1.7 over a window of ticks (noise in the per-tick angle
/// differences would inflate a sum of per-tick arcs; this does not).
float chord_angle_rad(const Vec3f& u0, const Vec3f& u1);

/// Eq 5.1.7. False (rho 0) when the arc is below min_arc_rad or inputs are not finite.
bool radius_from_arc(float ds_m, float arc_rad, float min_arc_rad, float& rho_m);
/// Eq 5.1.8 (general form): rho = -a_x / w_perp2. False when w_perp2 < min_w2_radps2.
bool radius_single_acc(float along_arm_accel_mps2, float w_perp2_radps2, float min_w2_radps2, float& rho_m);
/// Eq 5.1.9: rho_A = D a_xA / (a_xB - a_xA). False when the difference is
/// below min_diff_mps2 in magnitude (no rotation to see), or rho < 0.
bool radius_dual_acc(float ax_a_mps2, float ax_b_mps2, float d_m, float min_diff_mps2, float& rho_m);
/// w_perp^2 = ty'^2 + (tz' sin ty)^2, (rad/s)^2, from the rig rates (deg/s).
float perpendicular_rate2_radps2(float inclination_deg, float azimuth_rate_dps, float inclination_rate_dps);

/// Eq 5.1.10-5.1.12: rho (u_t - u_t-1).
inline Vec3f polar_displacement(float rho_m, const Vec3f& u_prev, const Vec3f& u_now) {
  return rho_m * (u_now - u_prev);
}

/// Compensated (Kahan) float sum of a 3-vector: eq 5.1.13-5.1.15 over a
/// 24-hour run (17.7 million steps) without float rounding drift.
class KahanVec3 {
 public:
  void reset(const Vec3f& v) {
    sum_ = v;
    c_ = Vec3f{};
  }
  void add(const Vec3f& d);
  const Vec3f& value() const { return sum_; }

 private:
  Vec3f sum_, c_;
};

/// Least-squares rotation radius from a stream of (y, x) with y = rho x:
/// rho = sum(w x y) / sum(w x^2), with exponential forgetting per unit of
/// excitation (x^2 / x_ref^2), so it adapts where the radius changes (a
/// borehole) and is not forgotten while nothing moves. For one sample it is
/// the literal equation (eq 5.1.7: y = dS, x = arc; eq 5.1.8: y = -a_x,
/// x = w_perp^2; eq 5.1.9: y = -a_xA, x = -(a_xB - a_xA)/D). Output clamped
/// to [0, rho_max_m]; until `min_info` of sum x^2 has been seen, the prior.
class RadiusEstimator {
 public:
  struct Settings {
    float prior_m = 0.4f;     ///< used until enough excitation (the rig geometry)
    float rho_max_m = 1000.0f;
    float min_info = 0.0f;    ///< sum x^2 needed before the estimate is used
    float memory = 0.0f;      ///< forgetting: sums scale by M / (M + x^2) per sample; 0 = never forget
    /// Outlier gate: once sum x^2 >= gate_after_info, a sample with
    /// |y - rho x| > gate_fraction rho |x| is rejected (a shock's spurious
    /// rotation, a saturated accelerometer). 0 = off.
    float gate_fraction = 0.0f;
    float gate_after_info = 0.0f;
  };
  void init(const Settings& s);
  /// Adds one sample; non-finite ones are ignored (counted).
  void add(float y, float x);
  float rho_m() const { return rho_; }
  bool estimated() const { return estimated_; }
  float information() const { return sxx_; }
  uint32_t rejected() const { return rejected_; }
  uint32_t gated() const { return gated_; }

 private:
  Settings s_;
  uint32_t gated_ = 0;
  float sxy_ = 0.0f, sxx_ = 0.0f, rho_ = 0.4f;
  bool estimated_ = false;
  uint32_t rejected_ = 0;
};

/// Eq 5.1.9 as a regression: on a rigid arm turning about a fixed centre
/// every rotational acceleration component of IMU A is rho_A / (rho_A + D)
/// times IMU B's, so k = a_A / a_B is estimated by orthogonal (Deming, equal
/// noise on both units) regression over many ticks - ordinary least squares
/// of the printed form rho (a_B - a_A) = D a_A would be biased towards zero
/// (and below), because A's noise sits on both sides. rho_A = D k / (1 - k).
class DualAccRadius {
 public:
  void init(float prior_m, float d_m, float min_info, float rho_max_m);
  /// One pair of matching components (m/s^2) of A and B; non-finite ignored.
  void add(float a_a, float a_b);
  float rho_m() const { return rho_; }
  bool estimated() const { return estimated_; }

 private:
  float sxx_ = 0.0f, syy_ = 0.0f, sxy_ = 0.0f;
  float d_m_ = 0.6f, min_info_ = 0.0f, rho_max_m_ = 1000.0f, rho_ = 0.4f;
  bool estimated_ = false;
};

/// Plain double integration of one IMU's accelerations (gravity removed with
/// the fused attitude, trapezoid rule), from its initial position at rest:
/// the thesis's baseline that drifts by metres (Table 5.1.1).
class DoubleIntegrator {
 public:
  void reset(const Vec3f& pos_ned_m);
  /// One tick; a non-finite acceleration holds the velocity (counted).
  void update(const Vec3f& accel_ned_mps2, float dt_s);
  const Vec3f& pos_ned_m() const { return pos_.value(); }
  const Vec3f& vel_ned_mps() const { return vel_; }
  uint32_t rejected() const { return rejected_; }

 private:
  KahanVec3 pos_;
  Vec3f vel_, acc_prev_;
  bool have_prev_ = false;
  uint32_t rejected_ = 0;
};

}  // namespace fusion
