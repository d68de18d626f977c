#pragma once
// A constant-curvature (circular) arc in an arbitrary plane, as test truth:
// r(s) = R[sin(s/R) t0 + (1 − cos(s/R)) n0], t(s) = cos(s/R) t0 + sin(s/R) n0,
// in (north, east, tvd). Minimum curvature is exact on it (wellpath.md §1).
#include <array>
#include <cmath>
#include <numbers>
#include <vector>

#include "fusion/wellpath.hpp"

namespace wptest {

using Vec3 = std::array<double, 3>;

inline Vec3 tangent_of(double inc_deg, double azi_deg) {
  const double i = inc_deg * std::numbers::pi / 180.0, a = azi_deg * std::numbers::pi / 180.0;
  return {std::sin(i) * std::cos(a), std::sin(i) * std::sin(a), std::cos(i)};
}

inline double norm(const Vec3& v) { return std::sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

struct Arc {
  Vec3 t0{}, n0{};
  double radius_m = 0;

  /// Start tangent (inc, azi) and a second direction that fixes the plane.
  Arc(double inc_deg, double azi_deg, Vec3 towards, double radius) : radius_m(radius) {
    t0 = tangent_of(inc_deg, azi_deg);
    const double d = towards[0] * t0[0] + towards[1] * t0[1] + towards[2] * t0[2];
    for (int k = 0; k < 3; ++k) n0[k] = towards[k] - d * t0[k];
    const double m = norm(n0);
    for (double& x : n0) x /= m;
  }
  Vec3 position(double s) const {
    const double u = s / radius_m;
    Vec3 r{};
    for (int k = 0; k < 3; ++k) r[k] = radius_m * (std::sin(u) * t0[k] + (1.0 - std::cos(u)) * n0[k]);
    return r;
  }
  Vec3 tangent(double s) const {
    const double u = s / radius_m;
    Vec3 t{};
    for (int k = 0; k < 3; ++k) t[k] = std::cos(u) * t0[k] + std::sin(u) * n0[k];
    return t;
  }
  template <typename T>
  fusion::wellpath::BasicStation<T> station(double s) const {
    const Vec3 t = tangent(s);
    const double inc = std::atan2(std::hypot(t[0], t[1]), t[2]) * 180.0 / std::numbers::pi;
    double azi = std::atan2(t[1], t[0]) * 180.0 / std::numbers::pi;
    if (azi < 0) azi += 360.0;
    return {s, static_cast<T>(inc), static_cast<T>(azi)};
  }
  /// DLS of the arc in deg/30 m.
  double dls_deg_30m() const { return 30.0 / radius_m * 180.0 / std::numbers::pi; }
};

}  // namespace wptest
