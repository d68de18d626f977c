#pragma once
// Rigid-body kinematics of the two-IMU arm (DESIGN.md §4, thesis §3.2, §4.1.3):
// the lab rig (turntable on a linear stage) and the field cart (§5.2.4).
//
// Both are described by the two encoder angles theta_y (inclination, 0 = arm
// up, 90 deg = horizontal) and theta_z (azimuth) and a reference point p_ref.
// The arm direction is u = (sin ty cos tz, sin ty sin tz, -cos ty) in NED and
// IMU i sits at p_ref + rho_i u. Sensor axes (both units aligned):
//   x_s = u, z_s = (-cos ty cos tz, -cos ty sin tz, -sin ty), y_s = z_s x x_s
//   = (sin tz, -cos tz, 0). Body rates w_s = (-tz' cos ty, ty', -tz' sin ty).
// Hand tumble (calibration runs only): the probe may also be turned about its
// own axis x_s by a roll angle phi (tool face). The rig's y_s, z_s are then
// turned about x_s: y_s' = cos phi y_s + sin phi z_s, z_s' = -sin phi y_s +
// cos phi z_s, and the body rate gains phi' about x_s. The IMUs sit on the
// axis, so positions and accelerations do not change. With phi = 0 (every
// rig and field scenario but `tumble`) nothing differs from DESIGN.md §4.
// Everything here is analytic: values, first and second derivatives.
// The general rigid-body motion of the tool (rolling, free 3-D motion) is
// ToolTrajectory in tool_motion.hpp; it fills the same BodyState.
#include <array>
#include <memory>
#include <vector>

#include "probe_sim/profile.hpp"
#include "probe_sim/vec3.hpp"

namespace probe::sim {

constexpr double kG_mps2 = 9.80665;           ///< m/s^2 per g (DESIGN.md §4)
constexpr double kEarthRate_radps = 7.2921150e-5;  ///< WGS-84 Earth rotation rate

/// Attitude angles and their derivatives, radians.
struct Angles {
  double ty = 0.0, tz = 0.0;      ///< inclination theta_y, azimuth theta_z
  double dty = 0.0, dtz = 0.0;    ///< rad/s
  double ddty = 0.0, ddtz = 0.0;  ///< rad/s^2
  double roll = 0.0, droll = 0.0; ///< hand-tumble roll about x_s, rad and rad/s
};

/// Sensor-axes vector v in NED for an attitude R (rows x_s, y_s, z_s in NED): R^T v.
inline Vec3 to_ned(const Mat3& R, const Vec3& v) { return v.x * R.row[0] + v.y * R.row[1] + v.z * R.row[2]; }

/// Kinematic state of the arm (or of the tool) at one instant.
struct BodyState {
  double t_s = 0.0;
  Angles ang;
  Mat3 R;              ///< rows x_s, y_s, z_s in NED: v_s = R v_ned
  Vec3 u, du, ddu;     ///< arm direction and its time derivatives (NED)
  Vec3 ref_pos_m, ref_vel_mps, ref_acc_mps2;  ///< reference point (NED)
  std::array<double, 2> rho_m{};  ///< arm positions of IMU A, IMU B along u

  /// General rigid body (ToolTrajectory, tool_motion.hpp): the attitude is not
  /// the rig's (ang holds inclination, azimuth and toolface there), the body
  /// rate and angular acceleration are given in sensor axes, and the IMUs sit
  /// at lever arms from the reference point (sensor axes, off the axis too).
  /// False for the rig and the cart: then nothing below is used.
  bool general = false;
  Vec3 omega_s_radps;    ///< body rate, sensor axes, without Earth rate
  Vec3 alpha_s_radps2;   ///< its time derivative (the same in body and NED axes)
  std::array<Vec3, 2> lever_s_m{};  ///< IMU A, IMU B from the reference point, sensor axes

  /// IMU `unit` from the reference point in sensor axes.
  Vec3 unit_offset_s(int unit) const {
    return general ? lever_s_m[static_cast<size_t>(unit)] : Vec3{rho_m[static_cast<size_t>(unit)], 0.0, 0.0};
  }
  Vec3 unit_pos_m(int unit) const {
    if (general) return ref_pos_m + to_ned(R, lever_s_m[static_cast<size_t>(unit)]);
    return ref_pos_m + rho_m[static_cast<size_t>(unit)] * u;
  }
  Vec3 unit_vel_mps(int unit) const {
    if (general) return ref_vel_mps + to_ned(R, cross(omega_s_radps, lever_s_m[static_cast<size_t>(unit)]));
    return ref_vel_mps + rho_m[static_cast<size_t>(unit)] * du;
  }
  /// a = a_ref + alpha x r + w x (w x r) (tangential and centripetal terms).
  Vec3 unit_acc_mps2(int unit) const {
    if (general) {
      const Vec3& r = lever_s_m[static_cast<size_t>(unit)];
      return ref_acc_mps2 + to_ned(R, cross(alpha_s_radps2, r) + cross(omega_s_radps, cross(omega_s_radps, r)));
    }
    return ref_acc_mps2 + rho_m[static_cast<size_t>(unit)] * ddu;
  }
};

/// Sensor axes (rows) for the angles: DESIGN.md §4.
Mat3 sensor_axes(double ty_rad, double tz_rad);
/// Fills R, u, du, ddu from the angles (analytic chain rule).
void fill_attitude(const Angles& a, BodyState& s);
/// Body rate in sensor axes, rad/s, without Earth rate (DESIGN.md §4).
Vec3 body_rate_radps(const Angles& a);

/// Something that moves the arm.
class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual BodyState eval(double t_s) const = 0;
};

/// The lab rig: encoders theta_y, theta_z and a linear stage along a fixed
/// horizontal direction. Origin at the centre of rotation (stage at 0).
class RigTrajectory final : public Trajectory {
 public:
  RigTrajectory(MotionAxis incl_deg, MotionAxis azi_deg, MotionAxis stage_m, Vec3 stage_dir_ned,
                double rho_a_m, double rho_b_m, MotionAxis roll_deg = MotionAxis());
  BodyState eval(double t_s) const override;

 private:
  MotionAxis incl_deg_, azi_deg_, stage_m_, roll_deg_;
  Vec3 stage_dir_;
  std::array<double, 2> rho_{};
};

/// Geometry of the field cart's path (§5.2.4): a gently curving path on almost
/// flat ground, parametrised by arc length s of IMU A's mounting point.
struct CartPath {
  double heading0_deg = 40.0;       ///< path heading at s = 0 (magnetic azimuth)
  double turn_deg = 25.0;           ///< total heading change, as (1 - cos(pi s/L))/2
  double length_m = 64.0;           ///< L
  double grade0_deg = 0.8;          ///< mean uphill grade
  double grade_amp_deg = 0.6;       ///< grade undulation amplitude
  double grade_wavelength_m = 40.0; ///< undulation wavelength

  double heading_rad(double s, double* d1 = nullptr, double* d2 = nullptr) const;
  double grade_rad(double s, double* d1 = nullptr, double* d2 = nullptr) const;
};

/// The field cart: the two IMUs on the cart along the direction of travel,
/// x_s forward (tool axis, "downhole" of a horizontal well), z_s up, y_s left;
/// the rig's angle mapping with theta_y = 90 deg - grade and theta_z = path
/// heading. IMU A rides on the path, IMU B is D ahead of it along x_s. No cart
/// roll: the cross slope is taken as zero so y_s stays horizontal (DESIGN §4).
class CartTrajectory final : public Trajectory {
 public:
  CartTrajectory(CartPath path, MotionAxis arc_m, double separation_m);
  BodyState eval(double t_s) const override;
  /// Position of the path point at arc length s (IMU A), NED, origin at s = 0.
  Vec3 path_pos_m(double s) const;
  const MotionAxis& arc() const { return arc_m_; }

 private:
  Angles angles_at(double s, double ds, double dds) const;
  CartPath path_;
  MotionAxis arc_m_;
  double sep_m_;
  double grid_m_ = 0.05;
  std::vector<Vec3> grid_pos_;  // p(k * grid_m_)
};

}  // namespace probe::sim
