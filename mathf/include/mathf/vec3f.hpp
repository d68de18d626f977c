#pragma once
// A plain float 3-vector for the attitude code (sensor axes x_s, y_s, z_s).
// Kept dependency-free so the per-tick maths compiles the same everywhere.
#include <cmath>

#include "mathf/scalar.hpp"

namespace mathf {

struct Vec3f {
  float x = 0.0f, y = 0.0f, z = 0.0f;
};

inline constexpr Vec3f operator+(const Vec3f& a, const Vec3f& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline constexpr Vec3f operator-(const Vec3f& a, const Vec3f& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline constexpr Vec3f operator-(const Vec3f& a) { return {-a.x, -a.y, -a.z}; }
inline constexpr Vec3f operator*(float s, const Vec3f& a) { return {s * a.x, s * a.y, s * a.z}; }
inline constexpr float dot(const Vec3f& a, const Vec3f& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline constexpr Vec3f cross(const Vec3f& a, const Vec3f& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline float norm(const Vec3f& a) { return std::sqrt(dot(a, a)); }
inline bool finite(const Vec3f& a) { return finite(a.x) && finite(a.y) && finite(a.z); }
inline float max_abs(const Vec3f& a) {
  const float x = std::fabs(a.x), y = std::fabs(a.y), z = std::fabs(a.z);
  return x > y ? (x > z ? x : z) : (y > z ? y : z);
}

}  // namespace mathf
