#pragma once
// Attitude from one IMU's accelerometer and magnetometer, valid at any
// attitude (DESIGN.md §4 and §10: not the near-level eq 2.8 / eq 2.10).
//
// Inputs are in sensor axes: the specific force f in g (at rest it points UP,
// as the ADIS16448 reads it: f = a - g), the field B in mgauss (calibrated:
// hard and soft iron removed). Nothing here keeps state; the caller
// (OrientationCore) holds the last good value where a quantity is ill-conditioned.
//
// ## Inclination (two conventions, named)
// * Rig inclination theta_y (DESIGN.md §4, thesis §4.1.3): the angle between
//   x_s and UP: theta_y = atan2(sqrt(f_y^2 + f_z^2), f_x) in [0, 180];
//   0 = arm up, 90 = arm horizontal. Eq 2.8's atan(g_x / sqrt(g_y^2+g_z^2))
//   is the pitch 90 - theta_y and covers only [-90, 90]; the atan2 form is
//   exact over the whole range and well conditioned everywhere.
// * Borehole (MWD) inclination: the tool axis is +x_s pointing DOWNHOLE and
//   inclination is measured from vertical down: inc = atan2(sqrt(f_y^2+f_z^2), -f_x)
//   = 180 - theta_y. 0 = vertical well, 90 = horizontal.
//
// ## Azimuths (tilt-compensated, any attitude)
// down = -f/|f|; the horizontal field h = B - (B.down) down (the tilt
// compensation); north = h/|h|; east = down x north (N x E = D). Any sensor
// axis v then has NED components (north.v, east.v, down.v) - this replaces
// eq 2.9/2.10, which hold only with x_s, y_s level.
// * Rig azimuth theta_z (DESIGN.md §4): heading of y_s, atan2(y_N, -y_E).
//   Defined with the arm vertical (y_s is horizontal on the rig at every
//   attitude). Ill-conditioned when y_s itself is near vertical (its
//   horizontal projection sqrt(1 - down_y^2) vanishes): that never happens on
//   the rig (y_s is the horizontal inclination axis), but does for a free tool
//   lying on its side with toolface +-90 deg. Flag kAttRigAxisVertical when y_s
//   is within `rig_axis_vertical_deg` of vertical.
// * Tool-axis azimuth atan2(x_E, x_N): equals the rig azimuth whenever the
//   arm is not vertical (y_s horizontal). Undefined with x_s vertical; an
//   attitude error delta becomes an azimuth error of about delta/sin(inc), so
//   it is flagged kAttToolVertical within `tool_vertical_deg` of vertical
//   (either end). The value is still computed and finite (atan2(0,0) = 0).
// * Magnetic azimuth of any kind needs a horizontal field: flag
//   kAttNoHorizontalField when |h| < min_horizontal_field_mgauss (magnetic
//   pole, or a disturbance that turns B vertical), and no gravity direction
//   (|f| < min_gravity_g: free fall, zero vector) invalidates everything.
// * declination_deg is added to every azimuth (true = magnetic + declination).
//
// ## Toolfaces (for telemetry), both measured clockwise looking downhole
// (along +x_s) FROM the reference direction TO the reference axis z_s:
// * gravity toolface GTF = atan2(f_y, f_z): reference = high side (the
//   cross-section projection of UP). On the rig with the arm horizontal z_s
//   points to the sky, so GTF = 0. Ill-conditioned with the tool near
//   vertical (high side undefined): kAttToolfaceUndefined within toolface_min_deg.
// * magnetic toolface MTF = atan2(B_y, B_z): reference = the cross-section
//   projection of the field (magnetic north for a vertical tool, where it
//   equals the azimuth of z_s). Ill-conditioned when B is near the tool axis.
//   Usual practice: use MTF below ~5 deg inclination and GTF above.
#include <cstdint>

#include "fusion/vec3f.hpp"

namespace fusion {

/// Why a quantity of `AttitudeFix` is not valid (bit field).
// AttitudeFlag bits (uint32_t constants, so they mix with plain masks without casts).
inline constexpr uint32_t kAttNonFinite = 1u << 0;          ///< an input component is NaN/Inf
inline constexpr uint32_t kAttNoGravity = 1u << 1;          ///< |f| < min_gravity_g (or zero): no down direction
inline constexpr uint32_t kAttNoField = 1u << 2;            ///< |B| zero: no magnetic quantity
inline constexpr uint32_t kAttNoHorizontalField = 1u << 3;  ///< |B_horizontal| < min_horizontal_field_mgauss
inline constexpr uint32_t kAttRigAxisVertical = 1u << 4;    ///< y_s near vertical: rig azimuth ill-conditioned
inline constexpr uint32_t kAttToolVertical = 1u << 5;       ///< x_s near vertical: tool-axis azimuth ill-conditioned
inline constexpr uint32_t kAttToolfaceUndefined = 1u << 6;  ///< gravity toolface: tool near vertical
inline constexpr uint32_t kAttMagToolfaceUndefined = 1u << 7;  ///< magnetic toolface: B near the tool axis
inline constexpr uint32_t kAttDynamic = 1u << 8;            ///< | |f| - 1 g | > dynamic_tol_g (informational only)

struct AttitudeLimits {
  float min_gravity_g = 0.1f;                 ///< below: no usable down direction
  float min_horizontal_field_mgauss = 20.0f;  ///< Calgary Bh = 161 mgauss (DESIGN.md §4)
  float rig_axis_vertical_deg = 5.0f;         ///< y_s within this of vertical: rig azimuth flagged
  float tool_vertical_deg = 5.0f;             ///< x_s within this of vertical: tool azimuth flagged
  float toolface_min_deg = 5.0f;              ///< GTF: x_s within this of vertical; MTF: B within this of x_s
  float dynamic_tol_g = 0.05f;                ///< | |f| - 1 | above: kAttDynamic (informational)
};

/// Everything one accelerometer + magnetometer sample gives.
struct AttitudeFix {
  float rig_inclination_deg = 0.0f;   ///< theta_y, [0, 180], 0 = x_s up (rig)
  float mwd_inclination_deg = 0.0f;   ///< 180 - theta_y, 0 = x_s down (borehole)
  float rig_azimuth_deg = 0.0f;       ///< theta_z = heading of y_s, [0, 360), + declination
  float tool_azimuth_deg = 0.0f;      ///< azimuth of x_s, [0, 360), + declination
  float gravity_toolface_deg = 0.0f;  ///< [0, 360)
  float magnetic_toolface_deg = 0.0f; ///< [0, 360)
  float gravity_g = 0.0f;             ///< |f|
  float field_mgauss = 0.0f;          ///< |B|
  float horizontal_field_mgauss = 0.0f;
  float dip_deg = 0.0f;               ///< field below the horizontal, positive down
  Vec3f down;                         ///< unit down in sensor axes (0 if no gravity)
  Vec3f north, east;                  ///< unit magnetic north/east in sensor axes (0 if none)
  uint32_t flags = 0;                 ///< AttitudeFlag bits

  bool inclination_valid() const { return (flags & (kAttNonFinite | kAttNoGravity)) == 0; }
  bool heading_frame_valid() const {
    return (flags & (kAttNonFinite | kAttNoGravity | kAttNoField | kAttNoHorizontalField)) == 0;
  }
  bool rig_azimuth_valid() const { return heading_frame_valid() && (flags & kAttRigAxisVertical) == 0; }
  bool tool_azimuth_valid() const { return heading_frame_valid() && (flags & kAttToolVertical) == 0; }
  bool gravity_toolface_valid() const { return inclination_valid() && (flags & kAttToolfaceUndefined) == 0; }
  bool magnetic_toolface_valid() const {
    return (flags & (kAttNonFinite | kAttNoField | kAttMagToolfaceUndefined)) == 0;
  }
};

/// Gravity-only part (inclination, GTF); magnetic fields are left 0 and
/// flagged kAttNoField.
AttitudeFix gravity_attitude(const Vec3f& accel_g, const AttitudeLimits& limits = {});

/// Full fix from gravity and the (calibrated) field. Every output is finite
/// for every input; the flags say which ones mean something.
AttitudeFix attitude_fix(const Vec3f& accel_g, const Vec3f& mag_mgauss, float declination_deg = 0.0f,
                         const AttitudeLimits& limits = {});

/// Rig angles of an attitude given as the NED components of x_s and y_s
/// (used by the gyro integrator): theta_y = atan2(|x_s horizontal|, -x_D),
/// theta_z = atan2(y_N, -y_E), tool azimuth atan2(x_E, x_N). Flags as above.
struct RigAngles {
  float inclination_deg = 0.0f;  ///< theta_y
  float azimuth_deg = 0.0f;      ///< theta_z (heading of y_s), [0, 360)
  float tool_azimuth_deg = 0.0f; ///< [0, 360)
  uint32_t flags = 0;
};
RigAngles rig_angles_from_axes(const Vec3f& x_ned, const Vec3f& y_ned, const AttitudeLimits& limits = {});

}  // namespace fusion
