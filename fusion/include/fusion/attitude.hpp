#pragma once
// Attitude from one IMU's accelerometer and magnetometer, valid at any
// attitude (DESIGN.md §4 and §10: not the near-level eq 2.8 / eq 2.10).
//
// Inputs are in sensor axes: the specific force f in g (at rest it points UP,
// as the ADIS16448 reads it: f = a - g), the field B in mgauss (calibrated:
// hard and soft iron removed). attitude_fix() gives the rig inclination
// theta_y (0 = x_s up) and the MWD inclination 180 - theta_y, the
// tilt-compensated rig azimuth (heading of y_s) and tool-axis azimuth (of
// x_s), both plus declination_deg, and the gravity and magnetic toolfaces
// (clockwise looking along +x_s, to z_s). Each quantity that is
// ill-conditioned at this attitude gets its kAtt* flag (AttitudeLimits sets
// the thresholds); every output is finite. Nothing here keeps state; the
// caller (OrientationCore) holds the last good value where a quantity is
// ill-conditioned. Conventions and formulas: fusion/README.md "Attitude fixes
// (attitude.hpp)".
#include <cstdint>

#include "fusion/angles.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

/// Unit vector of a, scaled by its largest component first so no finite input
/// overflows (|1e30 * 1e30| would). Returns false (out = 0) for a zero or
/// non-finite vector; `length` (optional) receives |a|, saturated at FLT_MAX.
bool unit_vector(const Vec3f& a, Vec3f& out, float* length = nullptr);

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
