#pragma once
// The probe's geometry (thesis §4.1.3, Fig 3.3.2; DESIGN.md §4): both IMUs
// on one rigid arm through the centre of rotation, IMU A at rho_A and IMU B
// at rho_B from it, D = rho_B - rho_A apart. One struct that the orientation
// core (dual-accelerometer rates, eq 4.1.3, and f_c), the acceleration
// correction (eq 3.3.20-3.3.32) and the DAD-KF (eq 5.1.13, 5.1.22) all read.
// There is no radial offset from the tool axis: the full-attitude filters
// (ahrs.hpp) low-pass the centripetal terms away instead of modelling them.
// Probe path: float, no heap.
#include "fusion/angles.hpp"

namespace fusion {

struct Geometry {
  float rho_a_m = 0.4f;  ///< centre of rotation to IMU A (the rig: 0.4 m)
  float rho_b_m = 1.0f;  ///< centre of rotation to IMU B (the rig: 1.0 m)
  constexpr float d_m() const { return rho_b_m - rho_a_m; }  ///< IMU A to IMU B
};

/// What every filter's init() accepts: rho_A in [0, 100] m, rho_B at most
/// 100 m, and D = rho_B - rho_A in [0.01, 100] m (IMU B beyond IMU A).
inline constexpr float kGeometryMaxM = 100.0f;
inline constexpr float kGeometryMinDM = 0.01f;
/// Out of line (geometry.cpp): every init() and set_runtime() calls it, and
/// one copy is what the M4's flash can spare.
bool geometry_valid(const Geometry& g);

/// set-d: IMU B moves to rho_A + D, IMU A stays.
inline Geometry with_d(const Geometry& g, float d_m) { return Geometry{g.rho_a_m, g.rho_a_m + d_m}; }

}  // namespace fusion
