#include "fusion/attitude.hpp"
#include "mathf/trig.hpp"

#include <cfloat>
#include <cmath>

namespace fusion {

bool unit_vector(const Vec3f& a_in, Vec3f& out, float* length) {
  const Vec3f a = a_in;  // a_in may alias out
  out = Vec3f{};
  if (length != nullptr) *length = 0.0f;
  if (!finite(a)) return false;
  const float s = max_abs(a);
  if (!(s > 0.0f)) return false;
  const Vec3f b = (1.0f / s) * a;  // largest component is +-1: no overflow below
  const float n = norm(b);          // in [1, sqrt 3]
  if (length != nullptr) {
    const float len = s * n;
    *length = finite(len) ? len : FLT_MAX;
  }
  out = (1.0f / n) * b;
  return true;
}

namespace {

// sin of a limit angle given in degrees, clamped to [0, 89]. Four of these
// per attitude fix (the flag thresholds) would be 12 % of OrientationCore's
// instructions through sin_rad's range reduction, which a clamped angle does
// not need: the odd Taylor series to x^11 on [0, 1.5533] rad is within 5e-8
// (the x^13/13! term at 89 deg), well inside what a threshold needs (test
// Attitude.SinLimitOfEveryClampedAngle).
float sin_limit(float deg) {
  if (!finite(deg) || deg < 0.0f) deg = 0.0f;
  if (deg > 89.0f) deg = 89.0f;
  const float x = deg_to_rad(deg);
  const float x2 = x * x;
  constexpr float k3 = -1.0f / 6.0f, k5 = 1.0f / 120.0f, k7 = -1.0f / 5040.0f, k9 = 1.0f / 362880.0f,
                  k11 = -1.0f / 39916800.0f;
  return x * (1.0f + x2 * (k3 + x2 * (k5 + x2 * (k7 + x2 * (k9 + x2 * k11)))));
}

// sqrt(1 - c^2) for a direction cosine c, never NaN.
float sin_from_cos(float c) {
  const float s2 = 1.0f - c * c;
  return s2 > 0.0f ? std::sqrt(s2) : 0.0f;
}

void fill_gravity(const Vec3f& f, const AttitudeLimits& lim, AttitudeFix& r) {
  if (!finite(f)) {
    r.flags |= kAttNonFinite;
    return;
  }
  Vec3f up;
  float g = 0.0f;
  if (!unit_vector(f, up, &g) || !(g >= lim.min_gravity_g)) {
    r.flags |= kAttNoGravity;
    r.gravity_g = g;
    return;
  }
  r.gravity_g = g;
  r.down = -up;
  if (std::fabs(g - 1.0f) > lim.dynamic_tol_g) r.flags |= kAttDynamic;
  // theta_y = angle(x_s, up): atan2(|up x x_s|, up . x_s), exact over [0, 180].
  const float cross_axial = std::sqrt(up.y * up.y + up.z * up.z);
  r.rig_inclination_deg = rad_to_deg(fast_atan2(cross_axial, up.x));
  r.mwd_inclination_deg = rad_to_deg(fast_atan2(cross_axial, -up.x));
  if (cross_axial < sin_limit(lim.toolface_min_deg)) r.flags |= kAttToolfaceUndefined;
  if (cross_axial < sin_limit(lim.tool_vertical_deg)) r.flags |= kAttToolVertical;
  if (sin_from_cos(up.y) < sin_limit(lim.rig_axis_vertical_deg)) r.flags |= kAttRigAxisVertical;
  // GTF: from the high side (up projected on y_s-z_s) to z_s, clockwise looking along +x_s.
  r.gravity_toolface_deg = wrap360_deg(rad_to_deg(fast_atan2(up.y, up.z)));
}

}  // namespace

AttitudeFix gravity_attitude(const Vec3f& accel_g, const AttitudeLimits& limits) {
  AttitudeFix r;
  fill_gravity(accel_g, limits, r);
  r.flags |= kAttNoField;
  return r;
}

AttitudeFix attitude_fix(const Vec3f& accel_g, const Vec3f& mag_mgauss, float declination_deg,
                         const AttitudeLimits& lim) {
  AttitudeFix r;
  fill_gravity(accel_g, lim, r);
  if (!finite(mag_mgauss) || !finite(declination_deg)) {
    r.flags |= kAttNonFinite;
    return r;
  }
  Vec3f b;
  float field = 0.0f;
  if (!unit_vector(mag_mgauss, b, &field)) {
    r.flags |= kAttNoField;
    return r;
  }
  r.field_mgauss = field;
  // Magnetic toolface uses the raw cross-axial field (no gravity needed).
  const float b_cross = std::sqrt(b.y * b.y + b.z * b.z);
  if (b_cross < sin_limit(lim.toolface_min_deg)) r.flags |= kAttMagToolfaceUndefined;
  r.magnetic_toolface_deg = wrap360_deg(rad_to_deg(fast_atan2(b.y, b.z)));
  if (!r.inclination_valid()) return r;

  // Tilt compensation in unit-vector space (b is |B|-normalised, so the
  // threshold below is compared after scaling back by |B|).
  const Vec3f& d = r.down;
  const float b_down = dot(b, d);
  const Vec3f h = b - b_down * d;
  const float h_unit = norm(h);
  const float h_mgauss = h_unit * field;
  r.horizontal_field_mgauss = finite(h_mgauss) ? h_mgauss : FLT_MAX;
  r.dip_deg = rad_to_deg(fast_atan2(b_down, h_unit));
  if (!(h_mgauss >= lim.min_horizontal_field_mgauss) || !(h_unit > 1.0e-6f)) {
    r.flags |= kAttNoHorizontalField;
    return r;
  }
  const Vec3f n = (1.0f / h_unit) * h;
  const Vec3f e = cross(d, n);
  r.north = n;
  r.east = e;
  // Sensor axis x_s has NED components (n.x, e.x, d.x); y_s has (n.y, e.y, d.y).
  r.rig_azimuth_deg = wrap360_deg(rad_to_deg(fast_atan2(n.y, -e.y)) + declination_deg);
  r.tool_azimuth_deg = wrap360_deg(rad_to_deg(fast_atan2(e.x, n.x)) + declination_deg);
  return r;
}

RigAngles rig_angles_from_axes(const Vec3f& x_ned, const Vec3f& y_ned, const AttitudeLimits& lim) {
  RigAngles r;
  if (!finite(x_ned) || !finite(y_ned)) {
    r.flags |= kAttNonFinite;
    return r;
  }
  const float xh = std::sqrt(x_ned.x * x_ned.x + x_ned.y * x_ned.y);
  r.inclination_deg = rad_to_deg(fast_atan2(xh, -x_ned.z));
  r.tool_azimuth_deg = wrap360_deg(rad_to_deg(fast_atan2(x_ned.y, x_ned.x)));
  r.azimuth_deg = wrap360_deg(rad_to_deg(fast_atan2(y_ned.x, -y_ned.y)));
  const float xn = norm(x_ned), yn = norm(y_ned);
  if (!(xn > 0.0f) || xh / xn < sin_limit(lim.tool_vertical_deg)) r.flags |= kAttToolVertical;
  const float yh = std::sqrt(y_ned.x * y_ned.x + y_ned.y * y_ned.y);
  if (!(yn > 0.0f) || yh / yn < sin_limit(lim.rig_axis_vertical_deg)) r.flags |= kAttRigAxisVertical;
  return r;
}

}  // namespace fusion
