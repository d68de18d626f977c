// Every built-in scenario, through the simulated ADIS16448 and the driver:
// the firmware's samples equal probe-sim's within one LSB per channel, no
// tick lost, no CRC error, no protocol violation.
#include <gtest/gtest.h>

#include <cmath>

#include "fw_host/run.hpp"
#include "probe_sim/scenario.hpp"
#include "probe_sim/simulator.hpp"

namespace {

class ChipRoundTrip : public ::testing::TestWithParam<const char*> {};

TEST_P(ChipRoundTrip, WithinOneLsb) {
  const auto sc = probe::sim::load_scenario_file(probe::sim::find_scenario(GetParam()));
  probe::sim::Simulator sim(sc, 4242);
  std::vector<probe::SampleRow> rows(sim.tick_count());
  probe::TruthRow truth;
  for (auto& r : rows) sim.step(r, truth);

  std::vector<firmware::Tick> ticks;
  ticks.reserve(rows.size());
  fw_host::RunReport report;
  std::string err;
  ASSERT_TRUE(fw_host::run_sim(rows, "", "", [&](const firmware::Tick& t) { ticks.push_back(t); },
                               report, err))
      << err;
  ASSERT_EQ(ticks.size(), rows.size());
  double worst[4] = {0, 0, 0, 0};  // gyro, accel, mag, temp: worst |error| / LSB
  for (size_t i = 0; i < rows.size(); ++i) {
    for (int u = 0; u < 2; ++u) {
      const auto& in = u == 0 ? rows[i].a : rows[i].b;
      ASSERT_TRUE(in.has_value());
      ASSERT_TRUE(ticks[i].valid[u]) << "tick " << i << " unit " << u;
      const adis16448::Sample& s = ticks[i].sample[u];
      for (size_t k = 0; k < 3; ++k) {
        worst[0] = std::max(worst[0], std::fabs(static_cast<double>(s.gyro_dps[k]) - in->gyro_dps[k]) / 0.04);
        worst[1] = std::max(worst[1], std::fabs(static_cast<double>(s.accel_g[k]) - in->accel_g[k]) * 1200.0);
        worst[2] = std::max(worst[2], std::fabs(static_cast<double>(s.mag_mgauss[k]) - in->mag_mgauss[k]) / 0.1429);
      }
      worst[3] = std::max(worst[3], std::fabs(static_cast<double>(s.temp_c) - in->temp_c) / 0.07386);
    }
  }
  for (int c = 0; c < 4; ++c) EXPECT_LE(worst[c], 1.0) << "channel class " << c;
  for (int u = 0; u < 2; ++u) {
    EXPECT_EQ(report.unit[u].counters.crc_errors, 0u);
    EXPECT_EQ(report.unit[u].violations, 0u);
  }
  EXPECT_EQ(report.timing.overruns, 0u);
}

INSTANTIATE_TEST_SUITE_P(BuiltIn, ChipRoundTrip,
                         ::testing::Values("case1", "case2", "verify1", "verify2", "field65", "drilling",
                                           "freehand", "sweep", "rotation_magnet", "axial_interference",
                                           "saturation"));

}  // namespace
