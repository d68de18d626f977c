// A scenario simulated whole, with the simulated probe's calibration blob:
// what a test hands probe_eval::evaluate, as `probe-eval --scenario S --seed N`
// runs it.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <vector>

#include "fw_host/run.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace test_common {

struct SimRun {
  probe::sim::Scenario scenario;
  std::vector<probe::SampleRow> samples;
  std::vector<probe::TruthRow> truth;
  std::vector<uint8_t> calibration_blob;
};

/// `scenario` is a built-in name or a path (probe::sim::find_scenario).
inline SimRun simulate(const std::string& scenario, uint64_t seed) {
  SimRun r;
  r.scenario = probe::sim::load_scenario_file(probe::sim::find_scenario(scenario));
  probe::sim::Simulator sim(r.scenario, seed);
  r.samples.resize(sim.tick_count());
  r.truth.resize(sim.tick_count());
  for (size_t k = 0; k < r.samples.size(); ++k) sim.step(r.samples[k], r.truth[k]);
  std::string err;
  EXPECT_TRUE(fw_host::read_blob_file(fw_host::sim_probe_calibration_path(), r.calibration_blob, err)) << err;
  return r;
}

}  // namespace test_common
