#pragma once
// Helpers for the calibration tests: simulated runs as probe-calib input, and
// the simulator's true per-unit parameters.
#include <unistd.h>

#include <cstdio>
#include <string>
#include <vector>

#include "probe_calib/calib.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"
#include "test_common/run_tool.hpp"

namespace calib_test {

using probe::calib::M3;
using probe::calib::V3;

inline probe::sim::Scenario builtin(const std::string& name) {
  return probe::sim::load_scenario_file(probe::sim::find_scenario(name));
}

struct SimRun {
  std::vector<probe::SampleRow> samples;
  std::vector<probe::TruthRow> truth;
  probe::sim::Scenario resolved;
};

inline SimRun simulate(const probe::sim::Scenario& sc, uint64_t seed,
                    probe::sim::SimOptions opt = probe::sim::SimOptions{}) {
  probe::sim::Simulator sim(sc, seed, opt);
  SimRun r;
  r.resolved = sim.resolved();
  r.samples.resize(sim.tick_count());
  r.truth.resize(sim.tick_count());
  for (size_t k = 0; k < sim.tick_count(); ++k) sim.step(r.samples[k], r.truth[k]);
  return r;
}

inline probe::calib::UnitData unit_data(const SimRun& r, int u) {
  probe::calib::UnitData d;
  for (const probe::SampleRow& row : r.samples) {
    const auto& s = u == 0 ? row.a : row.b;
    if (!s) continue;
    d.gyro_dps.emplace_back(s->gyro_dps[0], s->gyro_dps[1], s->gyro_dps[2]);
    d.accel_g.emplace_back(s->accel_g[0], s->accel_g[1], s->accel_g[2]);
    d.mag_mgauss.emplace_back(s->mag_mgauss[0], s->mag_mgauss[1], s->mag_mgauss[2]);
  }
  return d;
}

inline M3 to_m3(const probe::sim::Mat3& m) {
  M3 r;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) r(i, j) = m.row[static_cast<size_t>(i)][j];
  }
  return r;
}
inline V3 to_v3(const probe::sim::Vec3& v) { return {v.x, v.y, v.z}; }

/// The simulator's sensitivity M = I + diag(scale) + misalignment (imu_model.cpp).
inline M3 sensitivity(const probe::sim::SensorSpec& s) {
  M3 M = M3::Identity();
  const double k = 3.14159265358979323846 / 180.0;
  for (int i = 0; i < 3; ++i) M(i, i) += s.scale_factor[i];
  M(0, 1) = s.misalignment_deg[0] * k;
  M(0, 2) = s.misalignment_deg[1] * k;
  M(1, 0) = s.misalignment_deg[2] * k;
  M(1, 2) = s.misalignment_deg[3] * k;
  M(2, 0) = s.misalignment_deg[4] * k;
  M(2, 1) = s.misalignment_deg[5] * k;
  return M;
}

/// True magnetometer distortion of unit u: raw = S B + h with S = soft iron * M_mag.
inline M3 true_soft_iron(const probe::sim::Scenario& resolved, int u) {
  const probe::sim::SensorSpec& m = resolved.units[static_cast<size_t>(u)].mag;
  return to_m3(m.soft_iron) * sensitivity(m);
}

/// A command line's run (test_common::run_shell): exit code, stdout, stderr.
using Cmd = test_common::ToolResult;
using test_common::run_shell;

}  // namespace calib_test
