#pragma once
// Attitude from sensor vectors, valid at any attitude (DESIGN.md §10: not the
// near-level eq 2.8 / 2.10), and a quaternion integrator for gyro data.
// Used by the tests and by the plot helper; host-only, double.
#include "probe_sim/vec3.hpp"

namespace probe::sim {

/// Rig inclination theta_y (angle between x_s and up), deg in [0, 180], from
/// the specific force (which points up at rest).
double inclination_deg(const Vec3& accel);

/// North and east unit vectors in sensor axes from the specific force (up) and
/// the magnetic field, using the tilt-compensated horizontal field component.
void north_east(const Vec3& accel, const Vec3& mag, Vec3& north, Vec3& east);

/// Rig azimuth: heading of y_s, atan2(y_N, -y_E), deg in [0, 360). Defined at
/// every attitude of the rig, also with the arm vertical (DESIGN.md §4).
double rig_azimuth_deg(const Vec3& accel, const Vec3& mag);

/// Tool-axis azimuth atan2(x_E, x_N), deg in [0, 360) (undefined with x_s vertical).
double tool_azimuth_deg(const Vec3& accel, const Vec3& mag);

/// Rig azimuth of an attitude matrix R (rows x_s, y_s, z_s in NED).
double rig_azimuth_deg(const Mat3& R);

struct Quat {
  double w = 1.0, x = 0.0, y = 0.0, z = 0.0;
};
Quat quat_from_matrix(const Mat3& R_body_to_ned);
Mat3 matrix_from_quat(const Quat& q);  ///< body-to-NED (columns are the sensor axes)
Quat quat_mul(const Quat& a, const Quat& b);
/// Propagate a body-to-NED attitude by a body rate (rad/s) held for dt.
Quat quat_integrate(const Quat& q, const Vec3& w_body_radps, double dt_s);

}  // namespace probe::sim
