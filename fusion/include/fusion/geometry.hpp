#pragma once
// The probe's geometry (thesis §4.1.3, Fig 3.3.2; DESIGN.md §4): both IMUs
// on one rigid arm through the centre of rotation, IMU A at rho_A and IMU B
// at rho_B from it, D = rho_B - rho_A apart. One struct that the orientation
// core (dual-accelerometer rates, eq 4.1.3, and f_c), the acceleration
// correction (eq 3.3.20-3.3.32) and the DAD-KF (eq 5.1.13, 5.1.22) all read.
// Each IMU's offset from the tool axis (y_s, z_s; a tool whose sensors sit
// off its axis) is what the full-attitude filters (ahrs.hpp) take the
// lever-arm acceleration of before they use the specific force.
// Probe path: float, no heap.
#include "fusion/angles.hpp"
#include "mathf/vec3f.hpp"

namespace fusion {

using mathf::Vec3f;

struct Geometry {
  float rho_a_m = 0.4f;  ///< centre of rotation to IMU A (the rig: 0.4 m)
  float rho_b_m = 1.0f;  ///< centre of rotation to IMU B (the rig: 1.0 m)
  /// Each IMU's offset from the tool axis x_s, along its y_s and z_s (m):
  /// a spin about x_s at w turns it on a circle, with w^2 r centripetal.
  float offset_a_y_m = 0.0f, offset_a_z_m = 0.0f;
  float offset_b_y_m = 0.0f, offset_b_z_m = 0.0f;
  constexpr float d_m() const { return rho_b_m - rho_a_m; }  ///< IMU A to IMU B
};

/// What every filter's init() accepts: rho_A in [0, 100] m, rho_B at most
/// 100 m, D = rho_B - rho_A in [0.01, 100] m (IMU B beyond IMU A), and each
/// offset from the tool axis within +-0.5 m (a tool's radius, not an arm's).
inline constexpr float kGeometryMaxM = 100.0f;
inline constexpr float kGeometryMinDM = 0.01f;
inline constexpr float kGeometryMaxOffsetM = 0.5f;
/// Out of line (geometry.cpp): every init() and set_runtime() calls it, and
/// one copy is what the M4's flash can spare.
bool geometry_valid(const Geometry& g);

/// set-d: IMU B moves to rho_A + D, IMU A stays (and the offsets).
inline Geometry with_d(const Geometry& g, float d_m) {
  Geometry r = g;
  r.rho_b_m = g.rho_a_m + d_m;
  return r;
}

/// Unit u's (0: A, 1: B) position from the tool axis, sensor axes (x 0).
inline Vec3f axis_offset_m(const Geometry& g, int u) {
  return u == 0 ? Vec3f{0.0f, g.offset_a_y_m, g.offset_a_z_m} : Vec3f{0.0f, g.offset_b_y_m, g.offset_b_z_m};
}

}  // namespace fusion
