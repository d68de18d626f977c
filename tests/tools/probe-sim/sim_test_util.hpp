#pragma once
// Helpers shared by the probe-sim tests.
#include <array>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "probe_sim/attitude.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace probe::sim::test {

inline Vec3 v3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

inline Scenario builtin(const std::string& name) { return load_scenario_file(find_scenario(name)); }

struct SimRun {
  std::vector<SampleRow> samples;
  std::vector<TruthRow> truth;
  Scenario resolved;
  SimOptions options;
};

inline SimRun run(const Scenario& sc, uint64_t seed, SimOptions opt) {
  Simulator sim(sc, seed, opt);
  SimRun r;
  r.resolved = sim.resolved();
  r.options = opt;
  r.samples.resize(sim.tick_count());
  r.truth.resize(sim.tick_count());
  for (size_t k = 0; k < sim.tick_count(); ++k) sim.step(r.samples[k], r.truth[k]);
  return r;
}

inline const UnitSample& unit(const SampleRow& row, int u) { return u == 0 ? *row.a : *row.b; }

/// Magnetometer reading with the unit's true hard and soft iron removed (an
/// ideal calibration, as the thesis applies before Fig 4.1.7).
inline Vec3 calibrated_mag(const SimRun& r, const SampleRow& row, int u) {
  if (!r.options.sensor_errors) return v3(unit(row, u).mag_mgauss);  // ideal sensor: no iron
  const SensorSpec& m = r.resolved.units[static_cast<size_t>(u)].mag;
  const Vec3 raw = v3(unit(row, u).mag_mgauss) - m.hard_iron;
  return {raw.x / m.soft_iron.row[0].x, raw.y / m.soft_iron.row[1].y, raw.z / m.soft_iron.row[2].z};
}

/// Overlapping Allan deviation of rate samples y at averaging time m*dt.
inline double allan_dev(const std::vector<double>& y, double dt, size_t m) {
  std::vector<double> th(y.size() + 1, 0.0);
  for (size_t i = 0; i < y.size(); ++i) th[i + 1] = th[i] + y[i] * dt;
  const double tau = static_cast<double>(m) * dt;
  double s = 0.0;
  size_t n = 0;
  for (size_t k = 0; k + 2 * m < th.size(); ++k) {
    const double d = th[k + 2 * m] - 2.0 * th[k + m] + th[k];
    s += d * d;
    ++n;
  }
  return std::sqrt(s / (2.0 * tau * tau * static_cast<double>(n)));
}

/// Gyro-integrated rig azimuth per tick: quaternion integration from the true
/// initial attitude, gyro bias = mean over t < bias_until_s (the thesis's Rest1).
inline std::vector<double> gyro_azimuth(const SimRun& r, const Trajectory& traj, int u, double bias_until_s) {
  Vec3 bias;
  int n = 0;
  for (const auto& s : r.samples) {
    if (s.t_s >= bias_until_s) break;
    bias += v3(unit(s, u).gyro_dps);
    ++n;
  }
  bias = (1.0 / n) * bias;
  Quat q = quat_from_matrix(traj.eval(0.0).R.transposed());
  std::vector<double> out;
  const double dt = 1.0 / kSampleRate_hz;
  for (size_t k = 0; k < r.samples.size(); ++k) {
    if (k > 0) {
      // A rate sample is the mean over the tick that ends at it.
      const Vec3 w = v3(unit(r.samples[k], u).gyro_dps) - bias;
      q = quat_integrate(q, kRadPerDeg * w, dt);
    }
    out.push_back(rig_azimuth_deg(matrix_from_quat(q).transposed()));
  }
  return out;
}

}  // namespace probe::sim::test
