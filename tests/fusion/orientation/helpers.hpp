#pragma once
// Shared helpers of the orientation tests: probe-sim rows -> fusion::ImuInput,
// the simulator's known magnetometer calibration (TEST ONLY: the calibration
// module is written separately), circular error statistics.
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "fusion/angles.hpp"
#include "fusion/orientation.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace orient_test {

/// Inverse of the simulator's magnetometer model out = S B + h (eq 3.3.6):
/// B = S^-1 (out - h), from the run's resolved per-unit constants.
struct MagCal {
  probe::sim::Mat3 s_inv = probe::sim::Mat3::identity();
  probe::sim::Vec3 h;
  static MagCal from(const probe::sim::Scenario& sc, int unit) {
    const auto& m = sc.units[static_cast<size_t>(unit)].mag;
    MagCal c;
    c.h = m.hard_iron;
    const auto& a = m.soft_iron.row;
    const double det = a[0].x * (a[1].y * a[2].z - a[1].z * a[2].y) - a[0].y * (a[1].x * a[2].z - a[1].z * a[2].x) +
                       a[0].z * (a[1].x * a[2].y - a[1].y * a[2].x);
    probe::sim::Mat3 inv;
    inv.row[0] = {(a[1].y * a[2].z - a[1].z * a[2].y) / det, (a[0].z * a[2].y - a[0].y * a[2].z) / det,
                  (a[0].y * a[1].z - a[0].z * a[1].y) / det};
    inv.row[1] = {(a[1].z * a[2].x - a[1].x * a[2].z) / det, (a[0].x * a[2].z - a[0].z * a[2].x) / det,
                  (a[0].z * a[1].x - a[0].x * a[1].z) / det};
    inv.row[2] = {(a[1].x * a[2].y - a[1].y * a[2].x) / det, (a[0].y * a[2].x - a[0].x * a[2].y) / det,
                  (a[0].x * a[1].y - a[0].y * a[1].x) / det};
    c.s_inv = inv;
    return c;
  }
  probe::sim::Vec3 apply(const std::array<double, 3>& m) const {
    return s_inv * (probe::sim::Vec3{m[0], m[1], m[2]} - h);
  }
};

inline fusion::ImuInput to_input(const std::optional<probe::UnitSample>& u, const MagCal* cal = nullptr) {
  fusion::ImuInput in;
  if (!u) return in;
  for (int i = 0; i < 3; ++i) {
    const auto k = static_cast<size_t>(i);
    in.gyro_dps[i] = static_cast<float>(u->gyro_dps[k]);
    in.accel_g[i] = static_cast<float>(u->accel_g[k]);
    in.mag_mgauss[i] = static_cast<float>(u->mag_mgauss[k]);
  }
  if (cal != nullptr) {
    const probe::sim::Vec3 m = cal->apply(u->mag_mgauss);
    in.mag_mgauss[0] = static_cast<float>(m.x);
    in.mag_mgauss[1] = static_cast<float>(m.y);
    in.mag_mgauss[2] = static_cast<float>(m.z);
  }
  in.temp_c = static_cast<float>(u->temp_c);
  in.valid = true;
  return in;
}

/// Circular error a - truth in (-180, 180], double.
inline double circ_err(double a, double truth) {
  return probe::sim::wrap180(a - truth);
}

struct ErrStats {
  double sum2 = 0.0, max_abs = 0.0;
  size_t n = 0;
  void add(double e) {
    sum2 += e * e;
    max_abs = std::fmax(max_abs, std::fabs(e));
    ++n;
  }
  double rms() const { return n ? std::sqrt(sum2 / static_cast<double>(n)) : 0.0; }
};

inline probe::sim::Scenario scenario_from_text(const std::string& text) {
  return probe::sim::parse_scenario(text, "test");
}

}  // namespace orient_test
