#include "probe_sim/attitude.hpp"

#include <cmath>

namespace probe::sim {

double inclination_deg(const Vec3& f) {
  return std::atan2(std::sqrt(f.y * f.y + f.z * f.z), f.x) * kDegPerRad;
}

void north_east(const Vec3& f, const Vec3& m, Vec3& north, Vec3& east) {
  const Vec3 down = -normalized(f);
  const Vec3 h = m - dot(m, down) * down;  // horizontal field component
  north = normalized(h);
  east = cross(down, north);  // N x E = D  =>  E = D x N
}

double rig_azimuth_deg(const Vec3& f, const Vec3& m) {
  Vec3 n, e;
  north_east(f, m, n, e);
  return wrap360(std::atan2(n.y, -e.y) * kDegPerRad);
}

double tool_azimuth_deg(const Vec3& f, const Vec3& m) {
  Vec3 n, e;
  north_east(f, m, n, e);
  return wrap360(std::atan2(e.x, n.x) * kDegPerRad);
}

double rig_azimuth_deg(const Mat3& R) {
  const Vec3& y = R.row[1];
  return wrap360(std::atan2(y.x, -y.y) * kDegPerRad);
}

Quat quat_from_matrix(const Mat3& m) {
  // Shepperd's method on C = body-to-NED.
  const double a = m.row[0].x, b = m.row[1].y, c = m.row[2].z, tr = a + b + c;
  Quat q;
  if (tr > 0.0) {
    const double s = 2.0 * std::sqrt(1.0 + tr);
    q = {0.25 * s, (m.row[2].y - m.row[1].z) / s, (m.row[0].z - m.row[2].x) / s, (m.row[1].x - m.row[0].y) / s};
  } else if (a > b && a > c) {
    const double s = 2.0 * std::sqrt(1.0 + a - b - c);
    q = {(m.row[2].y - m.row[1].z) / s, 0.25 * s, (m.row[0].y + m.row[1].x) / s, (m.row[0].z + m.row[2].x) / s};
  } else if (b > c) {
    const double s = 2.0 * std::sqrt(1.0 + b - a - c);
    q = {(m.row[0].z - m.row[2].x) / s, (m.row[0].y + m.row[1].x) / s, 0.25 * s, (m.row[1].z + m.row[2].y) / s};
  } else {
    const double s = 2.0 * std::sqrt(1.0 + c - a - b);
    q = {(m.row[1].x - m.row[0].y) / s, (m.row[0].z + m.row[2].x) / s, (m.row[1].z + m.row[2].y) / s, 0.25 * s};
  }
  return q;
}

Mat3 matrix_from_quat(const Quat& q) {
  const double w = q.w, x = q.x, y = q.y, z = q.z;
  return Mat3{{Vec3{1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
               Vec3{2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
               Vec3{2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)}}};
}

Quat quat_mul(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

Quat quat_integrate(const Quat& q, const Vec3& w, double dt) {
  const double ang = norm(w) * dt;
  Quat d;
  if (ang > 1e-12) {
    const Vec3 ax = normalized(w);
    const double s = std::sin(0.5 * ang);
    d = {std::cos(0.5 * ang), ax.x * s, ax.y * s, ax.z * s};
  } else {
    d = {1.0, 0.5 * w.x * dt, 0.5 * w.y * dt, 0.5 * w.z * dt};
  }
  Quat r = quat_mul(q, d);  // body rate: right multiplication
  const double n = std::sqrt(r.w * r.w + r.x * r.x + r.y * r.y + r.z * r.z);
  return {r.w / n, r.x / n, r.y / n, r.z / n};
}

}  // namespace probe::sim
